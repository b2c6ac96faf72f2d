"""Issue 29, class 4: the NLU worker process dies (kill -9) or hangs (SIGSTOP) mid-session.

The chat says so in one line, restarts the worker once and answers every line, the one that
met the dead worker included; what was taught before is kept. The bound on an answer is made
short here through $SPATIAL_TEACH_NLU_TIMEOUT, so a hung worker costs the test seconds.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from agent.memory.long_term import LongTermMemory
from tests.reliability.conftest import assert_one_readable_line, popen
from tests.reliability.test_signals import alive, children_of, read_until

TEACH = b"put the cup to the right of the plate\n/demo\nput it here\n"
AFTER = [b"put the cup to the right of the plate", b"where is the cup", b"hello"]


def workers_of(pid: int) -> list[int]:
    kids = []
    for k in children_of(pid):
        try:
            if b"nlu.worker" in (Path("/proc") / str(k) / "cmdline").read_bytes():
                kids.append(k)
        except OSError:  # gone meanwhile
            pass
    return kids


def worker_of(pid: int) -> int:
    kids = workers_of(pid)
    assert len(kids) == 1, kids
    return kids[0]


@pytest.mark.parametrize("sig, said", [(signal.SIGKILL, "ended unexpectedly"), (signal.SIGSTOP, "did not answer within 3 s")])
def test_a_dead_or_hung_worker_is_said_restarted_and_every_line_answered(tmp_path, sig, said):
    memory = tmp_path / "m.sqlite"
    chat = popen(tmp_path, "chat", "--memory", str(memory), "--no-record", SPATIAL_TEACH_NLU_TIMEOUT="3")
    try:
        chat.stdin.write(TEACH)
        chat.stdin.flush()
        before = read_until(chat.stdout, b"Thanks")
        first = worker_of(chat.pid)
        os.kill(first, sig)
        out, err = chat.communicate(b"".join(line + b"\n" for line in AFTER), timeout=180)
    finally:
        if chat.poll() is None:
            chat.kill()
        os.kill(first, signal.SIGKILL) if alive(first) else None
    assert chat.returncode == 0, err
    line = assert_one_readable_line(err)
    assert said in line and "restarting it" in line
    replies = [r for r in out.splitlines() if r.startswith(b"robot:")]
    assert len(replies) >= len(AFTER), out  # every line answered (the task also says "Done.")
    assert b"right of the plate" in out and b"The cup is" in out
    assert not alive(first)
    with LongTermMemory(memory, read_only=True) as m:
        assert [d.relation for d in m.demonstrations()] == ["right_of"] * before.count(b"Thanks")


def test_a_worker_that_dies_again_after_its_restart_ends_the_chat_in_one_line_keeping_the_lessons(tmp_path):
    memory = tmp_path / "m.sqlite"
    chat = popen(tmp_path, "chat", "--memory", str(memory), "--no-record", SPATIAL_TEACH_NLU_TIMEOUT="3")
    try:
        chat.stdin.write(TEACH)
        chat.stdin.flush()
        before = read_until(chat.stdout, b"Thanks")
        first = worker_of(chat.pid)
        os.kill(first, signal.SIGSTOP)
        chat.stdin.write(b"hello\n")
        chat.stdin.flush()
        read_until(chat.stderr, b"restarting it", timeout=60)
        deadline = time.monotonic() + 60  # the restarted worker is killed as soon as it appears: the retry fails too
        while not (second := [k for k in workers_of(chat.pid) if k != first and alive(k)]):
            assert time.monotonic() < deadline and chat.poll() is None
            time.sleep(0.05)
        os.kill(second[0], signal.SIGKILL)
        out, err = chat.communicate(b"where is the cup\n", timeout=180)
    finally:
        if chat.poll() is None:
            chat.kill()
    assert chat.returncode == 1, err
    line = assert_one_readable_line(err)
    assert "again after a restart" in line and "every lesson acknowledged so far is kept" in line
    with LongTermMemory(memory, read_only=True) as m:
        assert [d.relation for d in m.demonstrations()] == ["right_of"] * before.count(b"Thanks")
