"""Serving rerun's web viewer on localhost, for a headless robot computer or server.

It runs the `rerun` program that comes with rerun-sdk (`rerun --serve-web`): rerun's own
viewer page and gRPC server, not a page of ours. `spatial-teach view FILE.rrd` serves a
file; `spatial-teach chat --serve` streams the live session to the same server.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any
from urllib.parse import quote

from agent.core.errors import RobotError

WEB_PORT = 9090
GRPC_PORT = 9876


class WebViewer:
    """rerun's own web viewer, served on localhost by the `rerun` program (not a page of ours).

    `rerun --serve-web` hosts the viewer's page on `web_port` and a gRPC server on `grpc_port`
    that holds the recording: the file given, and whatever a recorder streams to `grpc_url`
    (chat --serve). The server keeps the data, so closing the browser loses nothing and the
    URL can be opened again. Stop it with `close()` (or use it as a context manager).
    """

    def __init__(self, rrd: str | Path | None = None, *, web_port: int = WEB_PORT, grpc_port: int = GRPC_PORT,
                 rerun: str = "rerun", memory_limit: str = "25%") -> None:
        self.rrd = Path(rrd) if rrd is not None else None
        self.web_port, self.grpc_port = web_port, grpc_port
        self.rerun, self.memory_limit = rerun, memory_limit
        self.process: Any = None
        self._claims: list[Any] = []

    def _release(self) -> None:
        for claim in self._claims:
            claim.release()  # closing the file lets go of its lock
        self._claims.clear()

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://127.0.0.1:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        """The address to open in a browser: the viewer page, connected to this server's data."""
        return f"http://127.0.0.1:{self.web_port}/?url={quote(self.grpc_url, safe='')}"

    def start(self, timeout: float = 30.0) -> WebViewer:
        """Start serving; returns once both ports accept connections (or raises ViewerError).

        Each port is claimed with a lock file first, so two viewers started at the same moment
        cannot both find a port free and then share one server (one of them says the port is taken).
        """
        try:
            for port in (self.web_port, self.grpc_port):
                self._claims.append(_claim(port))
                if _port_open(port):
                    raise ViewerError(f"port {port} on localhost is already in use; choose others with --web-port/--grpc-port")
        except ViewerError:
            self._release()
            raise
        cmd = [self.rerun, "--serve-web", "--bind", "127.0.0.1", "--port", str(self.grpc_port),
               "--web-viewer-port", str(self.web_port), "--server-memory-limit", self.memory_limit]
        if self.rrd is not None:
            cmd.append(str(self.rrd))
        try:
            self.process = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                            stderr=subprocess.PIPE, text=True, start_new_session=True)
        except FileNotFoundError:
            raise ViewerError(f"cannot find the rerun program ({self.rerun}); it comes with rerun-sdk") from None
        deadline = time.monotonic() + timeout
        while not (_port_open(self.web_port) and _port_open(self.grpc_port)):
            if self.process.poll() is not None:
                err = (self.process.stderr.read() or "").strip().splitlines()
                raise ViewerError(f"rerun stopped serving: {err[-1] if err else 'exit code ' + str(self.process.returncode)}")
            if time.monotonic() > deadline:
                self.close()
                raise ViewerError(f"rerun did not start serving within {timeout:.0f} s")
            time.sleep(0.1)
        return self

    def wait(self) -> int:
        """Serve until rerun ends (or Ctrl-C, which the caller turns into close())."""
        return int(self.process.wait()) if self.process is not None else 0

    def close(self) -> None:
        """Stop serving. `rerun` is a launcher whose child does the serving: stop the whole group."""
        if self.process is not None:
            for sig in (signal.SIGTERM, signal.SIGKILL):
                try:
                    os.killpg(self.process.pid, sig)  # its own session (start_new_session), so only rerun's
                except ProcessLookupError:
                    break
                try:
                    self.process.wait(timeout=10)
                    break
                except subprocess.TimeoutExpired:  # it would not stop politely
                    continue
            deadline = time.monotonic() + 10
            while (_port_open(self.web_port) or _port_open(self.grpc_port)) and time.monotonic() < deadline:
                time.sleep(0.1)  # the child may outlive the launcher by a moment
        self.process = None
        self._release()

    def __enter__(self) -> WebViewer:
        return self.start() if self.process is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ViewerError(RobotError):
    """The web viewer could not be served (port taken, rerun missing)."""


def _claim(port: int) -> Any:
    """The lock file held for `port` (ViewerError if another viewer of this machine holds it)."""
    from agent.core.outputs import OutputInUse, hold_lock

    try:
        return hold_lock(Path(tempfile.gettempdir()) / f"spatial-teach-port-{port}.lock")
    except OutputInUse:
        raise ViewerError(f"port {port} on localhost is already taken by another spatial-teach viewer; "
                          "choose others with --web-port/--grpc-port") from None


def _port_open(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


RRD_MAGIC = b"RRF2"
"""The first bytes of every .rrd file rerun 0.41 writes."""


def check_recording(path: Path) -> None:
    """Refuse, in one sentence, what is not a readable recording (before a server is started for it)."""
    if not path.is_file():
        raise RobotError(f"no recording at {path}" + (" (it is a folder)" if path.is_dir() else ""))
    with path.open("rb") as f:
        head = f.read(len(RRD_MAGIC))
    if head != RRD_MAGIC:
        raise RobotError(f"{path} is not a rerun recording (.rrd): it does not start like one")


def stop_on_sigterm() -> None:
    """Turn SIGTERM into SystemExit, so `finally: viewer.close()` runs and rerun does not outlive us.

    rerun serves from its own process group (so Ctrl-C reaches only us, and we stop it in order);
    killed without this, the command would leave the server running.
    """
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
