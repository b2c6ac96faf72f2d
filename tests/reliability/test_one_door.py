"""Issue 29, class 1: every file the program writes goes through agent.core.outputs.

Each command that writes is tried onto the memory file, through a symbolic link to another
file, and onto a path another writer holds; what it refuses it refuses in one line before any
work, and the file it was pointed at is byte for byte what it was.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agent.core.outputs import OutputError, check_output, claim_stream, write_binary_atomically
from tests.agent.helpers import taught_memory
from tests.reliability.conftest import assert_one_readable_line, popen, spatial_teach
from tests.reliability.test_signals import read_until

PNG = b"\x89PNG\r\n\x1a\n" + b"\x00" * 24
UNCATALOGUED = Path(__file__).resolve().parents[1] / "evaluation" / "data" / "uncatalogued.jsonl"
RERUN = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


@pytest.fixture
def memory_file(tmp_path):
    return taught_memory(tmp_path / "memory.sqlite")


def test_say_out_onto_the_memory_is_refused_and_the_memory_unchanged(tmp_path, memory_file):
    before = memory_file.read_bytes()
    run = spatial_teach(tmp_path, "say", "hello", "--out", str(memory_file), SPATIAL_TEACH_MEMORY=str(memory_file))
    assert run.returncode == 1 and "memory file" in assert_one_readable_line(run.stderr)
    assert memory_file.read_bytes() == before


def test_say_out_onto_any_file_that_is_not_a_wav_is_refused(tmp_path, memory_file):
    notes = tmp_path / "notes.txt"
    notes.write_text("keep me")
    for target, why in ((memory_file, "SQLite"), (notes, "another kind")):
        before = target.read_bytes()
        run = spatial_teach(tmp_path, "say", "hello", "--out", str(target))
        assert run.returncode == 1 and why in assert_one_readable_line(run.stderr)
        assert target.read_bytes() == before


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng is not installed")
def test_speak_to_never_overwrites_a_memory_or_earlier_replies_in_its_folder(tmp_path, memory_file):
    from agent.memory.long_term import LongTermMemory

    replies, other = tmp_path / "replies", taught_memory(tmp_path / "other.sqlite")
    replies.mkdir()
    (replies / "001.wav").symlink_to(memory_file)  # the chat's own memory
    (replies / "002.wav").symlink_to(other)  # a memory the chat does not open: byte for byte
    write_binary_atomically(replies / "003.wav", b"RIFF\x00\x00\x00\x00WAVEearlier")
    before, earlier = other.read_bytes(), (replies / "003.wav").read_bytes()
    run = spatial_teach(tmp_path, "chat", "--memory", str(memory_file), "--no-record", "--speak-to", str(replies),
                        input=b"hello\nwhere is the cup\n")
    assert run.returncode == 0, run.stderr
    assert other.read_bytes() == before and (replies / "003.wav").read_bytes() == earlier
    with LongTermMemory(memory_file, read_only=True) as m:
        assert sorted(d.id for d in m.demonstrations()) == ["behind-001", "right_of-001", "right_of-002"]
    assert all((replies / n).is_symlink() for n in ("001.wav", "002.wav"))
    written = sorted(p.name for p in replies.iterdir())[3:]
    assert written and written[0] == "004.wav" and run.stdout.count(b"robot:") == len(written)


def test_evaluate_refuses_a_figure_linked_to_the_memory_before_it_runs(tmp_path, memory_file):
    out = tmp_path / "ev"
    out.mkdir()
    (out / "aggregate.png").symlink_to(memory_file)
    before = memory_file.read_bytes()
    run = spatial_teach(tmp_path, "evaluate", "--demos", str(UNCATALOGUED), "--out", str(out), "--workers", "1",
                        SPATIAL_TEACH_MEMORY=str(memory_file))
    assert run.returncode == 1 and "memory file" in assert_one_readable_line(run.stderr)
    assert memory_file.read_bytes() == before and not (out / "report.json").exists()


def test_evaluate_replaces_a_linked_figure_and_leaves_the_file_it_pointed_to(tmp_path):
    out, other = tmp_path / "ev", tmp_path / "mine.png"
    out.mkdir()
    other.write_bytes(PNG)
    (out / "aggregate.png").symlink_to(other)
    run = spatial_teach(tmp_path, "evaluate", "--demos", str(UNCATALOGUED), "--repetitions", "1", "--candidates",
                        "20", "--workers", "1", "--out", str(out), timeout=300)
    assert run.returncode == 0, run.stderr
    assert other.read_bytes() == PNG
    assert not (out / "aggregate.png").is_symlink() and (out / "aggregate.png").read_bytes().startswith(PNG[:8])


@pytest.mark.parametrize("target", ["memory", "sqlite"])
def test_diagram_out_never_replaces_a_database(tmp_path, memory_file, target):
    path = memory_file if target == "memory" else shutil.copy(memory_file, tmp_path / "other.db")
    before = Path(path).read_bytes()
    run = spatial_teach(tmp_path, "diagram", "--out", str(path), "--doc", str(tmp_path / "none.md"),
                        SPATIAL_TEACH_MEMORY=str(memory_file))
    assert run.returncode == 1
    assert ("memory file" if target == "memory" else "SQLite") in assert_one_readable_line(run.stderr)
    assert Path(path).read_bytes() == before


def test_nlu_train_refuses_a_folder_it_did_not_make_before_training(tmp_path):
    folder = tmp_path / "photos"
    (folder / "holiday").mkdir(parents=True)
    (folder / "holiday" / "beach.jpg").write_bytes(b"\xff\xd8 a photo")
    (folder / "meta.json").write_text(json.dumps({"pipeline": ["holiday"]}))
    (folder / "training.json").write_text("{}")
    before = sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))
    run = spatial_teach(tmp_path, "nlu", "train", "--output", str(folder), "--n-train", "10", "--n-dev", "5",
                        "--max-steps", "1", timeout=60)
    assert run.returncode == 1
    assert "not a folder this program wrote" in assert_one_readable_line(run.stderr)
    assert sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) == before


@pytest.mark.parametrize("suffix", ["-journal", "-wal", "-shm"])
def test_a_recording_onto_the_memorys_sqlite_files_is_refused(tmp_path, memory_file, suffix):
    run = spatial_teach(tmp_path, "chat", "--memory", str(memory_file), "--record", f"{memory_file}{suffix}",
                        input=b"hello\n")
    assert run.returncode == 1 and "memory file" in assert_one_readable_line(run.stderr)
    assert not Path(f"{memory_file}{suffix}").exists()


def test_the_default_recording_folder_is_checked_like_record(tmp_path):
    (tmp_path / "logs").write_text("not a folder")
    run = spatial_teach(tmp_path, "chat", "--memory", str(tmp_path / "m.sqlite"), input=b"hello\n")
    assert run.returncode == 1
    line = assert_one_readable_line(run.stderr)
    assert "logs" in line and "not a directory" in line and "--no-record" in line


def _read_only_folder(tmp_path) -> str:
    """A folder this process may not write into: a mode-555 one, or for root (who writes anywhere
    mode bits forbid) the kernel's /proc/sys, which nobody may create files in."""
    if os.geteuid() != 0:
        (tmp_path / "logs").mkdir(mode=0o555)
        return str(tmp_path / "logs")
    assert not os.access("/proc/sys", os.W_OK), "no folder here that root may not write into"
    return "/proc/sys"


def test_a_read_only_default_recording_folder_is_said_in_one_line(tmp_path):
    logs = _read_only_folder(tmp_path)
    run = spatial_teach(tmp_path, "chat", "--memory", str(tmp_path / "m.sqlite"), input=b"hello\n",
                        SPATIAL_TEACH_LOGS=logs)
    assert run.returncode == 1 and "not writable" in assert_one_readable_line(run.stderr)


def test_a_second_chat_recording_into_the_same_file_is_refused_and_the_first_completes(tmp_path):
    rec = tmp_path / "rec.rrd"
    first = popen(tmp_path, "chat", "--memory", str(tmp_path / "a.sqlite"), "--record", str(rec))
    try:
        first.stdin.write(b"hello\n")
        first.stdin.flush()
        read_until(first.stdout, b"robot:")
        second = spatial_teach(tmp_path, "chat", "--memory", str(tmp_path / "b.sqlite"), "--record", str(rec),
                               input=b"hello\n")
        assert second.returncode == 1
        assert "another process is writing it" in assert_one_readable_line(second.stderr)
        first.stdin.write(b"where is the cup\n")
    finally:
        _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    if Path(RERUN).exists():
        verify = subprocess.run([RERUN, "rrd", "verify", str(rec)], capture_output=True, timeout=60)
        assert verify.returncode == 0, verify.stderr


def test_a_claimed_stream_is_refused_to_any_other_writer_until_released(tmp_path):
    claim = claim_stream(tmp_path / "r.rrd", "rrd")
    probe = [sys.executable, "-c", "import sys; from agent.core.outputs import check_output; check_output(sys.argv[1], 'rrd')",
             str(tmp_path / "r.rrd")]
    root = str(Path(__file__).resolve().parents[2])
    held = subprocess.run(probe, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=root), timeout=60)
    assert held.returncode != 0 and "another process is writing it" in held.stderr
    claim.release()
    free = subprocess.run(probe, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=root), timeout=60)
    assert free.returncode == 0, free.stderr


def test_a_recording_is_not_written_through_a_symbolic_link(tmp_path):
    other = tmp_path / "other.rrd"
    other.write_bytes(b"RRF2 someone else's recording")
    (tmp_path / "link.rrd").symlink_to(other)
    with pytest.raises(OutputError, match="symbolic link"):
        claim_stream(tmp_path / "link.rrd", "rrd")
    assert other.read_bytes() == b"RRF2 someone else's recording"


@pytest.mark.parametrize("kind, good", [("wav", b"RIFF\x10\x00\x00\x00WAVEfmt "), ("png", PNG), ("parquet", b"PAR1\x00"),
                                        ("npz", b"PK\x03\x04")])
def test_a_binary_kind_overwrites_only_its_own_kind(tmp_path, kind, good):
    mine, other = tmp_path / f"mine.{kind}", tmp_path / "notes.txt"
    mine.write_bytes(good)
    other.write_text("text")
    assert check_output(mine, kind) == mine
    with pytest.raises(OutputError, match="another kind"):
        check_output(other, kind)


def test_an_atomic_write_through_a_link_replaces_the_link_not_its_target(tmp_path):
    target = tmp_path / "target.png"
    target.write_bytes(PNG)
    (tmp_path / "link.png").symlink_to(target)
    write_binary_atomically(check_output(tmp_path / "link.png", "png"), PNG + b"new")
    assert target.read_bytes() == PNG and (tmp_path / "link.png").read_bytes() == PNG + b"new"
    assert not (tmp_path / "link.png").is_symlink()


def test_an_atomic_write_never_replaces_a_database_even_unchecked(tmp_path, memory_file):
    from agent.core.outputs import write_atomically

    before = memory_file.read_bytes()
    with pytest.raises(OutputError, match="SQLite database"):
        write_atomically(memory_file, lambda fh: fh.write("{}\n"))
    with pytest.raises(OutputError, match="SQLite database"):
        write_binary_atomically(memory_file, PNG)
    assert memory_file.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["memory.sqlite"]


def test_a_held_lock_file_is_refused_to_another_holder_and_never_followed_through_a_link(tmp_path):
    from agent.core.outputs import OutputInUse, hold_lock

    root = str(Path(__file__).resolve().parents[2])
    probe = [sys.executable, "-c", "import sys; from agent.core.outputs import hold_lock; hold_lock(sys.argv[1])",
             str(tmp_path / "port.lock")]
    held = hold_lock(tmp_path / "port.lock")
    other = subprocess.run(probe, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=root), timeout=60)
    assert other.returncode != 0 and "OutputInUse" in other.stderr
    held.release()
    assert subprocess.run(probe, env=dict(os.environ, PYTHONPATH=root), timeout=60).returncode == 0
    (tmp_path / "victim").write_text("keep")
    (tmp_path / "evil.lock").symlink_to(tmp_path / "victim")
    with pytest.raises(OutputError, match="symbolic link"):
        hold_lock(tmp_path / "evil.lock")
    assert (tmp_path / "victim").read_text() == "keep"
    assert OutputInUse.__mro__[1] is OutputError
