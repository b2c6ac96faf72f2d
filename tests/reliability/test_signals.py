"""Class 7: interrupts end cleanly (one line, workers gone, recording finalised, memory intact),
and odd terminal encodings do not crash."""

from __future__ import annotations

import os
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest

from agent.memory.long_term import LongTermMemory
from tests.reliability.conftest import assert_one_readable_line, popen, spatial_teach

RERUN = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def read_until(stream, needle: bytes, timeout: float = 90) -> bytes:
    """Lines of a child's stream until one contains `needle` (os.read: no buffering surprises)."""
    seen, deadline = b"", time.monotonic() + timeout
    while needle not in seen:
        assert time.monotonic() < deadline, seen
        chunk = os.read(stream.fileno(), 4096)
        assert chunk, seen
        seen += chunk
    return seen


def children_of(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(entry.name))
    return kids


def alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("sig, status, said", [(signal.SIGTERM, 143, "terminated"),
                                               (signal.SIGHUP, 129, "its terminal was closed")])
def test_sigterm_or_sighup_to_a_recording_chat_finalises_the_recording_and_keeps_what_was_acknowledged(
        tmp_path, sig, status, said):
    memory, rec = tmp_path / "m.sqlite", tmp_path / "rec.rrd"
    chat = popen(tmp_path, "chat", "--memory", str(memory), "--record", str(rec))
    chat.stdin.write(b"put the cup to the right of the plate\n/demo\nput it here\n")
    chat.stdin.flush()
    out = read_until(chat.stdout, b"Thanks")
    chat.stdin.write(b"put the cup to the left of the plate\n/demo\n")  # taught, never acknowledged
    chat.stdin.flush()
    chat.send_signal(sig)
    _, err = chat.communicate(timeout=60)
    assert chat.returncode == status
    assert said in assert_one_readable_line(err)
    with LongTermMemory(memory, read_only=True) as m:
        assert [d.relation for d in m.demonstrations()] == ["right_of"] * out.count(b"Thanks")
    if not Path(RERUN).exists():
        pytest.skip("the rerun CLI is not installed here")
    import subprocess

    verify = subprocess.run([RERUN, "rrd", "verify", str(rec)], capture_output=True, timeout=60)
    assert verify.returncode == 0, verify.stderr


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_evaluation_ends_in_one_line_and_leaves_no_workers(tmp_path, sig, status):
    from agent.core.paths import ROOT

    run = popen(tmp_path, "evaluate", "--demos", str(ROOT / "data" / "demos.jsonl"), "--relations", "right_of",
                "--repetitions", "4", "--workers", "2", "--no-plots", "--out", "ev")
    read_until(run.stderr, b"evaluating")
    deadline = time.monotonic() + 60
    while len(children_of(run.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = children_of(run.pid)
    run.send_signal(sig)
    if sig == signal.SIGINT:  # Ctrl-C on a terminal reaches every process of the group
        for w in workers:
            if alive(w):
                os.kill(w, sig)
    _, err = run.communicate(timeout=60)
    assert run.returncode == status
    lines = [ln for ln in err.decode().splitlines() if ln.strip() and not ln.startswith("evaluating [")]
    assert assert_one_readable_line("\n".join(lines).encode()).startswith("spatial-teach: ")
    time.sleep(1.0)
    assert not [w for w in workers if alive(w)]
    assert not (tmp_path / "ev" / "report.json").exists()


def test_chat_on_an_ascii_terminal_answers_every_line_even_of_invalid_bytes(tmp_path):
    run = spatial_teach(tmp_path, "chat", "--no-record", "--memory", str(tmp_path / "m.sqlite"),
                        input="hello\nput the café left of the plate\n".encode() + b"\xff\xfe\xfd\n"
                        b"put the \xc3\x28 cup left of the plate\nwhat do you know?\n", PYTHONIOENCODING="ascii")
    assert run.returncode == 0, run.stderr
    assert b"Traceback" not in run.stderr and run.stdout.count(b"robot:") >= 5


def test_memory_show_on_an_ascii_terminal_escapes_what_it_cannot_show(tmp_path):
    from agent.core.relations import RelationSpec
    from tests.agent.helpers import demo

    memory = tmp_path / "m.sqlite"
    with LongTermMemory(memory) as m:
        m.add_relation(RelationSpec("pres_de", "près de"))
        m.add_taught(demo("pres_de", (0.2, 0.1), "x"))
    run = spatial_teach(tmp_path, "memory", "--memory", str(memory), "show", PYTHONIOENCODING="ascii")
    assert run.returncode == 0 and b"Traceback" not in run.stderr
    assert b"pr\\xe8s de" in run.stdout
