"""A service in a child process on a free loopback port (for tests and benchmarks)."""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from .client import ServiceClient


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def service_process(*args: str, startup_s: float = 30.0, log: Path | None = None) -> Iterator[str]:
    """``gameplan-sumo serve --port P *args`` in a child process; yields its URL once
    ``/healthz`` answers (at most ``startup_s``), and stops it afterwards."""
    port = free_port()
    cmd = [sys.executable, "-m", "gameplan_sumo.cli", "serve", "--port", str(port), *args]
    sink = open(log, "wb") if log else subprocess.DEVNULL  # noqa: SIM115 - closed below
    proc = subprocess.Popen(cmd, stdout=sink, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        client, deadline = ServiceClient(url, timeout_s=2.0), time.monotonic() + startup_s
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"the service exited with {proc.returncode}: {cmd}")
            try:
                if client.call("GET", "/healthz")[0] == 200:
                    break
            except Exception:  # noqa: BLE001 - not listening yet
                client.close()
            if time.monotonic() > deadline:
                raise TimeoutError(f"the service did not answer within {startup_s} s")
            time.sleep(0.1)
        client.close()
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)
        if log:
            sink.close()
