"""`spatial-teach chat` as a person at a keyboard uses it: a subprocess, lines in, lines out."""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

EXE = Path(sys.executable).parent / "spatial-teach"
ROOT = Path(__file__).resolve().parents[2]


def checkout_env(env: dict[str, str] | None) -> dict[str, str]:
    """`env` (default: ours) with this checkout first on PYTHONPATH.

    The entry point imports whatever the venv's editable install points at, which in a second
    git worktree is another checkout; the chat under test must run the code being tested.
    """
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


class Chat:
    """A running chat; `say` sends a line and collects what comes back until the output is quiet."""

    def __init__(self, args: list[str], env: dict[str, str] | None = None) -> None:
        self.process = subprocess.Popen([str(EXE), "chat", *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, env=checkout_env(env), bufsize=1)
        self.out: queue.Queue[str] = queue.Queue()
        self.err: list[str] = []
        threading.Thread(target=self._pump, args=(self.process.stdout, self.out.put), daemon=True).start()
        threading.Thread(target=self._pump, args=(self.process.stderr, self.err.append), daemon=True).start()

    @staticmethod
    def _pump(stream, sink) -> None:
        for line in stream:
            sink(line.rstrip("\n"))

    def say(self, text: str, *, first_timeout: float = 600.0, quiet: float = 3.0) -> list[str]:
        """Send `text`; the lines printed in reply (waits for the first, then until `quiet` s pass without one)."""
        assert self.process.stdin is not None
        self.process.stdin.write(text + "\n")
        self.process.stdin.flush()
        return self.read(first_timeout=first_timeout, quiet=quiet)

    def read(self, *, first_timeout: float, quiet: float = 3.0) -> list[str]:
        lines: list[str] = []
        deadline = time.monotonic() + first_timeout
        while not lines and time.monotonic() < deadline:
            try:
                lines.append(self.out.get(timeout=1.0))
            except queue.Empty:
                if self.process.poll() is not None:  # it ended: nothing more will come
                    raise RuntimeError(f"chat ended with exit code {self.process.returncode}; stderr: {self.err[-5:]}") from None
        try:
            while True:
                lines.append(self.out.get(timeout=quiet))
        except queue.Empty:
            return lines

    def wait_for_stderr(self, fragment: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in self.err:
                if fragment in line:
                    return line
            if self.process.poll() is not None:
                break
            time.sleep(0.2)
        raise TimeoutError(f"{fragment!r} not on stderr within {timeout:.0f} s; stderr: {self.err[-5:]}")

    def close(self, timeout: float = 120.0) -> int:
        if self.process.poll() is None:
            try:
                assert self.process.stdin is not None
                self.process.stdin.write("/quit\n")
                self.process.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return int(self.process.returncode)
