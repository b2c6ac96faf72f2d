"""The NLU in a worker process (nlu.worker): the same answers, its errors, its lifetime."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agent.core.outcomes import GroundedCommand
from agent.core.relations import RelationRegistry, RelationSpec
from nlu.pipeline import ModelMissingError
from nlu.worker import NluWorker, WorkerError

from .conftest import SCENE

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def worker():
    with NluWorker() as w:
        yield w


def gone(pid: int) -> bool:
    """No such process, or a zombie waiting to be reaped (it has ended)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1].startswith("Z")
    except (OSError, IndexError):
        return False


def wait_until(condition, seconds: float = 20.0) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def test_the_worker_answers_as_the_understander_in_this_process_does(worker, understander) -> None:
    for text in ("put the cup left of the plate", "no, put it here", "what do you know?", "put the gizmo on the plate"):
        assert worker.understand(text, SCENE, context_target="cup") == understander.understand(text, SCENE, "cup")


def test_relations_set_in_the_parent_reach_the_worker(worker) -> None:
    registry = RelationRegistry()
    registry.add(RelationSpec("next_to", "next to"))
    worker.set_relations(registry)
    try:
        assert worker.understand("put the cup next to the plate", SCENE) == GroundedCommand("cup", "next_to", ("plate",))
    finally:
        worker.set_relations(RelationRegistry())
    assert worker.understand("put the cup next to the plate", SCENE) == GroundedCommand("cup", "close_to", ("plate",))


def test_an_exception_in_the_worker_is_raised_in_the_parent(tmp_path: Path) -> None:
    with pytest.raises(ModelMissingError, match="no trained language model"):
        NluWorker(model_path=tmp_path).setup()


def test_an_exception_in_one_call_leaves_the_worker_serving(worker) -> None:
    with pytest.raises(ValueError, match="no method 'parse'"):
        worker._call("parse", "put the cup left of the plate")
    assert worker.understand("put the cup left of the plate", SCENE) == GroundedCommand("cup", "left_of", ("plate",))


def test_the_worker_ignores_ctrl_c(worker) -> None:
    """Ctrl-C reaches the whole process group; the parent decides what it means."""
    assert worker.pid is not None
    os.kill(worker.pid, signal.SIGINT)
    time.sleep(0.2)
    assert worker.understand("put the cup left of the plate", SCENE) == GroundedCommand("cup", "left_of", ("plate",))


def test_closing_the_worker_ends_it() -> None:
    w = NluWorker()
    w.setup()
    pid = w.pid
    assert pid is not None
    w.close()
    assert wait_until(lambda: gone(pid), 5)
    with pytest.raises(WorkerError):
        w.understand("hello", SCENE)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL")
def test_the_worker_ends_when_its_parent_is_killed() -> None:
    parent = subprocess.Popen(
        [sys.executable, "-c", "import sys, time\nfrom nlu.worker import NluWorker\n"
         "w = NluWorker(); w.setup(); print(w.pid, flush=True); time.sleep(60)"],
        cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout is not None
        child = int(parent.stdout.readline())
        assert not gone(child)
    finally:
        parent.kill()  # no clean-up in the parent: the worker must notice by itself
        parent.wait()
    assert wait_until(lambda: gone(child), 10), f"the worker {child} outlived its parent"


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL, SIGSTOP")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGSTOP])
def test_a_dead_or_hung_worker_is_restarted_told_the_relations_and_answers(monkeypatch, sig) -> None:
    monkeypatch.setenv("SPATIAL_TEACH_NLU_TIMEOUT", "2")
    registry = RelationRegistry()
    registry.add(RelationSpec("next_to", "next to"))
    with NluWorker() as w:
        w.set_relations(registry)
        first = w.pid
        assert first is not None
        os.kill(first, sig)
        assert w.understand("put the cup next to the plate", SCENE) == GroundedCommand("cup", "next_to", ("plate",))
        assert w.restarts == 1 and w.pid != first and wait_until(lambda: gone(first), 5)
