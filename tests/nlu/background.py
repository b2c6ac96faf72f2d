"""The `nlu train` runs of tests/nlu/test_build.py, started as soon as those tests are collected.

The bit-for-bit rebuild trains the full model in a new process (about 80 CPU seconds), and the
suite's own process keeps one of CI's two cores busy, mostly leaving the other idle. So the
trainings start at collection (tests/nlu/conftest.py), one after another in the order the tests
need them, at a lower priority (`nice`), on what the rest of the suite leaves idle; a test waits
for its own and then compares, as before. Each is the same command with the same environment it
ran as inside the test; only when it starts differs. Once a test waits, its training gets the
normal priority back where the system allows it (root; elsewhere the idle core is its anyway).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NICE = 10
TIMEOUT = 600.0
"""Seconds one training may take once started (it may wait its turn at a lower priority first)."""


@dataclass(frozen=True)
class Training:
    """`spatial-teach nlu train --output DIR ARGS` under PYTHONHASHSEED=`hash_seed`."""

    name: str
    hash_seed: str
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class Trained:
    output: Path
    returncode: int
    stderr: str


class Trainings:
    """Trainings run one at a time on a thread, in a directory of their own (removed by `close`)."""

    def __init__(self) -> None:
        self.workdir = Path(tempfile.mkdtemp(prefix="nlu-build-tests-"))
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="nlu-train")
        self._futures: dict[str, Future[Trained]] = {}
        self._lock = threading.Lock()
        self._running: subprocess.Popen[str] | None = None
        self._closed = False

    def start(self, *trainings: Training) -> None:
        """Queue `trainings` (those already queued are not run again)."""
        with self._lock:
            for t in trainings:
                if t.name not in self._futures:
                    self._futures[t.name] = self._pool.submit(self._train, t)

    def wait(self, training: Training) -> Trained:
        """The finished run of `training` (queued now if it was not), at the normal priority while waited for."""
        self.start(training)
        future = self._futures[training.name]
        while not future.done():
            with self._lock:
                running = self._running
            if running is not None:
                _renice(running.pid, os.getpriority(os.PRIO_PROCESS, 0))
            try:
                return future.result(timeout=5.0)
            except TimeoutError:
                continue
        return future.result()

    def _train(self, t: Training) -> Trained:
        output = self.workdir / t.name
        cmd = [sys.executable, "-m", "app", "nlu", "train", "--output", str(output), *t.args]
        if shutil.which("nice") is not None:
            cmd = ["nice", "-n", str(NICE), *cmd]
        with self._lock:
            if self._closed:
                return Trained(output, -1, "not run: the test session ended first")
            process = subprocess.Popen(cmd, cwd=ROOT, env={**os.environ, "PYTHONHASHSEED": t.hash_seed},
                                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            self._running = process
        try:
            _, err = process.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            process.kill()
            _, err = process.communicate()
            err += f"\ntimed out after {TIMEOUT:.0f} s"
        finally:
            with self._lock:
                self._running = None
        return Trained(output, process.returncode, err)

    def close(self) -> None:
        """Stop a training still running (ours, by its pid), wait for the thread, remove the directory."""
        with self._lock:
            self._closed = True
            for f in self._futures.values():
                f.cancel()
            if self._running is not None and self._running.poll() is None:
                self._running.kill()
        self._pool.shutdown(wait=True)
        shutil.rmtree(self.workdir, ignore_errors=True)


def _renice(pid: int, priority: int) -> None:
    """Every thread of process `pid` to `priority`, where allowed (lowering a nice value needs root)."""
    try:
        threads = [int(t) for t in os.listdir(f"/proc/{pid}/task")]
    except OSError:
        threads = [pid]
    for tid in threads:
        try:
            if os.getpriority(os.PRIO_PROCESS, tid) > priority:
                os.setpriority(os.PRIO_PROCESS, tid, priority)
        except OSError:  # gone, or not allowed
            pass
