"""Starting the service: ``gameplan-sumo serve`` (uvicorn, one process, state in memory)."""

from __future__ import annotations

import gc
import ipaddress
import stat
import sys
from pathlib import Path

from ..model.errors import ScenarioError
from .building import NetworkReader
from .guard import LOOPBACK_HOSTS
from .settings import load_settings
from .transport import TlsFiles, timed_protocol

LOOPBACK_NAMES = ("localhost",)
#: Keep idle client connections open this long [s] (a simulation may pause between steps).
KEEP_ALIVE_S = 120
#: How often a running thread hands over the interpreter [s] (Python's default: 0.005).
SWITCH_INTERVAL_S = 0.0005
#: The cycle collector's thresholds in the server (Python's default: 700, 10, 10).
GC_THRESHOLDS = (20_000, 20, 20)


def is_loopback(host: str) -> bool:
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def read_token(path: Path) -> str:
    """The token in ``path``; refused if others may read the file (mode beyond 0600)."""
    try:
        mode = Path(path).stat().st_mode
        token = Path(path).read_text(encoding="utf-8").strip()
    except OSError as exc:
        raise ScenarioError(f"token-file: cannot read {path}: {exc}") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise ScenarioError(
            f"token-file: {path} may be read by others (mode {stat.S_IMODE(mode):o}); "
            f"chmod 600 {path}"
        )
    if len(token) < 16 or any(c.isspace() for c in token):
        raise ScenarioError(f"token-file: {path} must hold one token of 16+ characters")
    return token


def serve(
    host: str,
    port: int,
    config: Path | None = None,
    token_file: Path | None = None,
    reader: NetworkReader | None = None,
    tls: TlsFiles | None = None,
) -> None:
    """Serve until interrupted. Off loopback only with a bearer token (ScenarioError if not);
    on loopback only for requests naming a loopback Host (no DNS rebinding)."""
    import uvicorn

    from .app import create_app
    from .warmup import warm_up

    settings = load_settings(config)
    token = read_token(token_file) if token_file is not None else None
    loopback = is_loopback(host)
    if token is None and not loopback:
        raise ScenarioError(f"host: {host} is not loopback; serving it needs --token-file")
    if tls is not None:
        tls.check()
    hosts = frozenset(LOOPBACK_HOSTS | {host}) if loopback else None
    app = create_app(settings, reader, token, hosts)
    if not settings.area_processes:  # else each area's worker process warms up itself
        warm_up()  # the first area's first decision then pays no deferred import
    # hand the interpreter between the event loop and the decision threads every
    # SWITCH_INTERVAL_S (Python's default 5 ms would add up to that to a small request
    # while a heavy area's decision runs)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    # the modules and the app are kept for good: out of the cycle collector's sight, and
    # its young generation collected less often (batches make many short-lived objects;
    # a full collection stops every area's requests while it runs)
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)
    uvicorn.run(
        app,
        host=host,
        port=port,
        log_level="warning",
        access_log=False,
        timeout_keep_alive=KEEP_ALIVE_S,
        http=timed_protocol(settings.read_timeout_s, settings.max_connections),
        **(tls.uvicorn_options() if tls else {}),
    )
