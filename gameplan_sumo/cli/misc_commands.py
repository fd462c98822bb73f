"""Bundled networks (``networks list|build``) and the decision service (``serve``)."""

from __future__ import annotations

import errno
from pathlib import Path

import click

from ..model.errors import ScenarioError
from .common import examples, fail, main


@main.group()
def networks() -> None:
    """Bundled networks (plain-XML sources built with netconvert)."""


@networks.command("list", epilog=examples("gameplan-sumo networks list"))
def networks_list() -> None:
    """List the bundled networks."""
    from ..sumo.networks import BUNDLED

    width = max(map(len, BUNDLED))
    for name, source in BUNDLED.items():
        click.echo(f"{name:<{width}}  {source.description}")


@networks.command("build", epilog=examples("gameplan-sumo networks build intersection --out nets/"))
@click.argument("name", required=False)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("build/networks"),
    show_default=True,
)
def networks_build(name: str | None, out_dir: Path) -> None:
    """Build NAME (or every bundled network) into a folder for netedit / sumo-gui."""
    from ..sumo.networks import BUNDLED, build_network

    names = [name] if name else list(BUNDLED)
    for n in names:
        try:
            click.echo(str(build_network(n, out_dir)))
        except ScenarioError as exc:
            fail(str(exc))


def _check_port(host: str, port: int) -> None:
    """Exit 2 with a clear message when HOST:PORT cannot be bound (taken, or no such
    address), before the server starts (it would log a traceback-like error, exit 3)."""
    import socket

    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
        with socket.socket(family, kind, proto) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server does
            probe.bind(address)
    except OSError as exc:
        taken = getattr(exc, "errno", None) == errno.EADDRINUSE
        why = "is in use (another server runs there?)" if taken else f"cannot be bound ({exc})"
        fail(f"--port {port}: {host}:{port} {why}; give another --port or --host")


@main.command(
    epilog=examples("gameplan-sumo serve --port 8080", "curl http://127.0.0.1:8080/openapi.json")
)
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind.")
@click.option("--port", type=click.IntRange(0, 65535), default=8080, show_default=True)
@click.option(
    "--config",
    "config_file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="YAML/JSON limits (docs/guide/service.md).",
)
@click.option(
    "--token-file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Require this bearer token (needed to bind beyond loopback).",
)
@click.option("--tls-cert", type=click.Path(path_type=Path), help="Serve HTTPS: certificate (PEM).")
@click.option("--tls-key", type=click.Path(path_type=Path), help="The certificate's key (PEM).")
@click.option(
    "--tls-client-ca",
    type=click.Path(path_type=Path),
    help="Require client certificates signed by this CA (PEM).",
)
def serve(
    host: str,
    port: int,
    config_file: Path | None,
    token_file: Path | None,
    tls_cert: Path | None,
    tls_key: Path | None,
    tls_client_ca: Path | None,
) -> None:
    """Run the decision service (HTTP/JSON, OpenAPI at /openapi.json) until interrupted."""
    from ..service.server import serve as serve_forever
    from ..service.transport import TlsFiles
    from ..sumo.netread import load_network_model

    if (tls_cert is None) != (tls_key is None) or (tls_client_ca and not tls_cert):
        fail("tls-cert: --tls-cert and --tls-key go together (and --tls-client-ca needs them)")
    tls = TlsFiles(tls_cert, tls_key, tls_client_ca) if tls_cert and tls_key else None
    _check_port(host, port)
    try:
        serve_forever(host, port, config_file, token_file, reader=load_network_model, tls=tls)
    except ScenarioError as exc:
        fail(str(exc))
