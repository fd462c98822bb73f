"""Starting the service: ``gameplan-sumo serve`` (uvicorn, one process, state in memory)."""

from __future__ import annotations

import ipaddress
from pathlib import Path

from ..model.errors import ScenarioError
from .building import NetworkReader
from .settings import load_settings

LOOPBACK_NAMES = ("localhost",)
#: Keep idle client connections open this long [s] (a simulation may pause between steps).
KEEP_ALIVE_S = 120


def is_loopback(host: str) -> bool:
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def read_token(path: Path) -> str:
    try:
        token = Path(path).read_text(encoding="utf-8").strip()
    except OSError as exc:
        raise ScenarioError(f"token-file: cannot read {path}: {exc}") from None
    if len(token) < 16 or any(c.isspace() for c in token):
        raise ScenarioError(f"token-file: {path} must hold one token of 16+ characters")
    return token


def serve(
    host: str,
    port: int,
    config: Path | None = None,
    token_file: Path | None = None,
    reader: NetworkReader | None = None,
) -> None:
    """Serve until interrupted. Off loopback only with a bearer token (ScenarioError if not)."""
    import uvicorn

    from .app import create_app

    settings = load_settings(config)
    token = read_token(token_file) if token_file is not None else None
    if token is None and not is_loopback(host):
        raise ScenarioError(f"host: {host} is not loopback; serving it needs --token-file")
    app = create_app(settings, reader, token)
    uvicorn.run(
        app,
        host=host,
        port=port,
        log_level="warning",
        access_log=False,
        timeout_keep_alive=KEEP_ALIVE_S,
    )
