"""The docs' commands run ahead of their tests: one thread from collection, a second once the tests are reached.

Each command is a program in a process of its own (about 70 CPU seconds all told), and the tests
before tests/docs/ keep one of CI's two cores busy, mostly leaving the other idle; so the first
thread starts at collection (tests/docs/conftest.py) and works through the commands meanwhile,
and the test that first needs a result adds the second, so that what is left runs two at a time,
as it did. Each command runs as before, in a sandbox of its own (tests/docs/sandbox.py).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import threading
from collections import deque
from concurrent.futures import Future
from pathlib import Path
from typing import Callable, Hashable

from tests.docs import sandbox
from tests.docs.commands import Command

WORKERS = 2


def run_unit(commands: list[Command], into: Path,
             started: Callable[[subprocess.Popen[str]], None] | None = None) -> dict[Command, sandbox.Ran]:
    """A block's commands in order in one sandbox, or an inline command once (the same text wherever it stands)."""
    box = sandbox.make(into)
    if commands[0].inline:
        ran = sandbox.run(commands[0].text, box, started)
        return {c: ran for c in commands}
    return {c: sandbox.run(c.text, box, started) for c in commands}


class Runs:
    """The units (what runs together) in order, on up to `WORKERS` threads; `futures[key]` holds each one's runs."""

    def __init__(self, units: dict[Hashable, list[Command]]) -> None:
        self.workdir = Path(tempfile.mkdtemp(prefix="doc-commands-"))
        self.futures: dict[Hashable, Future[dict[Command, sandbox.Ran]]] = {key: Future() for key in units}
        self._pending = deque(units.items())
        self._lock = threading.Lock()
        self._threads: list[threading.Thread] = []
        self._processes: list[subprocess.Popen[str]] = []
        self._stopped = False

    def add_worker(self) -> None:
        """One more thread working through the units not yet started (up to `WORKERS`)."""
        with self._lock:
            if self._stopped or len(self._threads) >= WORKERS:
                return
            thread = threading.Thread(target=self._work, name=f"doc-commands-{len(self._threads)}", daemon=True)
            self._threads.append(thread)
        thread.start()

    def _work(self) -> None:
        while True:
            with self._lock:
                if self._stopped or not self._pending:
                    return
                key, commands = self._pending.popleft()
                into = self.workdir / f"unit-{len(self.futures) - len(self._pending):03d}"
            future = self.futures[key]
            if not future.set_running_or_notify_cancel():
                continue
            try:
                into.mkdir()
                future.set_result(run_unit(commands, into, self._started))
            except BaseException as e:  # a broken sandbox is the tests' failure, not the thread's end
                future.set_exception(e)

    def _started(self, process: subprocess.Popen[str]) -> None:
        with self._lock:
            self._processes.append(process)
            stopped = self._stopped
        if stopped:  # the session ended while it started
            _stop(process)

    def close(self) -> None:
        """Start nothing more, stop the commands still running (the session is over: no test will read them), remove
        the sandboxes."""
        with self._lock:
            self._stopped = True
            threads, processes = list(self._threads), list(self._processes)
        for f in self.futures.values():
            f.cancel()
        for process in processes:
            _stop(process)
        for t in threads:
            t.join()
        shutil.rmtree(self.workdir, ignore_errors=True)


def _stop(process: subprocess.Popen[str]) -> None:
    """Kill a command still running, with its own process group (sandbox.run starts each in a new session)."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
