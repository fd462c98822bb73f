"""A service in a child process on a loopback port (for tests and benchmarks)."""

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


class ServiceProcess:
    """``gameplan-sumo serve --port P *args`` as a child process that can be stopped,
    killed and started again on the same port."""

    def __init__(
        self,
        *args: str,
        port: int | None = None,
        log: Path | None = None,
        https: bool = False,
        ca_file: str | None = None,
    ) -> None:
        self.args, self.port, self.log = args, port or free_port(), log
        self.url = f"{'https' if https else 'http'}://127.0.0.1:{self.port}"
        self.ca_file = ca_file
        self.proc: subprocess.Popen | None = None

    def start(self, startup_s: float = 30.0, client_cert: tuple[str, str] | None = None) -> str:
        """Start it; its URL once ``/healthz`` answers (at most ``startup_s``; asked with
        ``client_cert`` if the service wants one)."""
        cmd = [sys.executable, "-m", "gameplan_sumo.cli", "serve", "--port", str(self.port)]
        sink = open(self.log, "ab") if self.log else subprocess.DEVNULL  # noqa: SIM115
        try:
            self.proc = subprocess.Popen([*cmd, *self.args], stdout=sink, stderr=subprocess.STDOUT)
        finally:
            if self.log:
                sink.close()
        client = ServiceClient(
            self.url, timeout_s=2.0, ca_file=self.ca_file, client_cert=client_cert
        )
        deadline = time.monotonic() + startup_s
        try:
            while True:
                if self.proc.poll() is not None:
                    raise RuntimeError(f"the service exited with {self.proc.returncode}: {cmd}")
                try:
                    if client.call("GET", "/healthz")[0] == 200:
                        return self.url
                except Exception:  # noqa: BLE001 - not listening yet
                    client.close()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the service did not answer within {startup_s} s")
                time.sleep(0.1)
        finally:
            client.close()

    def kill(self) -> None:
        """SIGKILL: no shutdown, the state is lost (as in a crash)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)

    def stop(self) -> None:
        if self.proc is None or self.proc.poll() is not None:
            return
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.kill()


@contextlib.contextmanager
def service_process(*args: str, startup_s: float = 30.0, log: Path | None = None) -> Iterator[str]:
    """``gameplan-sumo serve --port P *args`` in a child process; yields its URL once
    ``/healthz`` answers, and stops it afterwards."""
    service = ServiceProcess(*args, log=log)
    try:
        yield service.start(startup_s)
    finally:
        service.stop()
