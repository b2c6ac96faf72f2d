"""Class 3 and 8: output paths never destroy data, are checked before the work, and fail cleanly."""

from __future__ import annotations

import errno
import resource
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from agent.core.outputs import KINDS, OutputError, check_output, write_atomically
from tests.agent.helpers import taught_memory
from tests.reliability.conftest import assert_one_readable_line, cli_env, spatial_teach


@pytest.fixture
def memory_file(tmp_path):
    return taught_memory(tmp_path / "memory.sqlite")


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_no_output_kind_may_be_written_over_the_memory_file(memory_file, kind):
    with pytest.raises(OutputError, match="memory file"):
        check_output(memory_file, kind, protect=[memory_file])


@pytest.mark.parametrize("kind", sorted(KINDS))
@pytest.mark.parametrize("suffix", ["-journal", "-wal", "-shm"])
def test_no_output_kind_may_be_written_over_the_memorys_sqlite_files(memory_file, kind, suffix):
    with pytest.raises(OutputError, match="memory file"):
        check_output(f"{memory_file}{suffix}", kind, protect=[memory_file])


@pytest.mark.parametrize("kind", ["jsonl", "rrd"])
def test_an_sqlite_file_is_not_overwritten_whoever_owns_it(tmp_path, kind):
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.close()
    with pytest.raises(OutputError, match="SQLite"):
        check_output(other, kind)


def test_a_directory_or_a_missing_folder_is_refused_with_a_sentence(tmp_path):
    with pytest.raises(OutputError, match="is a directory"):
        check_output(tmp_path, "jsonl")
    with pytest.raises(OutputError, match="does not exist; create it or choose another path"):
        check_output(tmp_path / "nope" / "x.jsonl", "jsonl")


def test_a_failed_write_leaves_the_old_file_as_it_was(tmp_path):
    path = tmp_path / "out.jsonl"
    path.write_text('{"old": true}\n')

    def fail_halfway(fh):
        fh.write('{"new": ')
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OutputError, match="out.jsonl.*old file is unchanged"):
        write_atomically(path, fail_halfway)
    assert path.read_text() == '{"old": true}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["out.jsonl"]


def _limit_file_size():  # runs in the child: a "full disk" after 512 bytes written to any one file
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (512, 512))


def test_export_on_a_full_disk_keeps_the_old_export_and_says_so(tmp_path, memory_file):
    out = tmp_path / "export.jsonl"
    out.write_text("")
    run = subprocess.run([sys.executable, "-m", "app", "memory", "--memory", str(memory_file), "export", str(out)],
                         capture_output=True, cwd=tmp_path, env=cli_env(tmp_path), preexec_fn=_limit_file_size,
                         timeout=60)
    assert run.returncode != 0
    assert "export.jsonl" in assert_one_readable_line(run.stderr)
    assert out.read_text() == ""


@pytest.mark.parametrize("args", [
    ["memory", "--memory", "{m}", "export", "{m}"],
    ["demos", "generate", "--per-relation", "1", "--out", "{m}"],
    ["chat", "--memory", "{m}", "--record", "{m}"],
])
def test_commands_refuse_to_write_over_the_memory_file_and_leave_it_byte_for_byte(tmp_path, memory_file, args):
    before = memory_file.read_bytes()
    run = spatial_teach(tmp_path, *[a.format(m=memory_file) for a in args], input=b"hello\n",
                        SPATIAL_TEACH_MEMORY=str(memory_file))
    assert run.returncode == 1
    assert "memory file" in assert_one_readable_line(run.stderr)
    assert memory_file.read_bytes() == before


def test_record_into_a_directory_is_refused_before_the_session(tmp_path):
    run = spatial_teach(tmp_path, "chat", "--memory", str(tmp_path / "m.sqlite"), "--record", str(tmp_path),
                        input=b"hello\n")
    assert run.returncode == 1 and "directory" in assert_one_readable_line(run.stderr)
    assert not (tmp_path / "m.sqlite").exists()


def test_evaluate_refuses_an_out_that_is_a_file_before_it_runs(tmp_path):
    (tmp_path / "taken").write_text("mine")
    start = time.perf_counter()
    run = spatial_teach(tmp_path, "evaluate", "--out", "taken", "--workers", "1")
    assert run.returncode == 1 and time.perf_counter() - start < 30
    assert "not a directory" in assert_one_readable_line(run.stderr)
    assert (tmp_path / "taken").read_text() == "mine"


def test_evaluate_of_empty_input_is_an_error(tmp_path):
    run = spatial_teach(tmp_path, "evaluate", "--demos", "/dev/null", "--out", "ev")
    assert run.returncode == 2 and "no demonstrations" in assert_one_readable_line(run.stderr)
    assert not (tmp_path / "ev" / "report.json").exists()


def test_non_ascii_relation_names_get_distinct_ids():
    from agent.core.relations import RELATION_ID, slug

    names = ["旁边", "附近", "рядом", "à côté de", "next to", "ذ", "😀 near"]
    ids = [slug(n) for n in names]
    assert len(set(ids)) == len(ids) and all(RELATION_ID.match(i) for i in ids)
    assert slug("next to") == "next_to" and slug("à côté de") == "a_cote_de"


@pytest.mark.parametrize("command", [["parse", "put the cup right of the plate"],
                                     ["evaluate", "--no-plots", "--relations", "right_of", "--out", "results"]])
def test_a_deleted_working_folder_is_said_at_once_in_one_line(tmp_path, command):
    gone = tmp_path / "gone"
    gone.mkdir()
    args = " ".join(f"'{a}'" for a in command)
    run = subprocess.run(["sh", "-c", f"cd '{gone}' && rmdir '{gone}' && exec '{sys.executable}' -m app {args}"],
                         capture_output=True, timeout=120, env=cli_env(tmp_path))
    assert run.returncode == 1
    assert "the folder you are in no longer exists" in assert_one_readable_line(run.stderr)


def test_a_second_viewer_on_ports_another_viewer_is_claiming_says_so():
    from app.viewer import ViewerError, WebViewer, _claim

    held = _claim(59_123)
    try:
        with pytest.raises(ViewerError, match="port 59123 on localhost is already taken by another spatial-teach viewer"):
            WebViewer(web_port=59_123, grpc_port=59_124).start()
        second = WebViewer(web_port=59_125, grpc_port=59_123)
        with pytest.raises(ViewerError, match="already taken"):
            second.start()
        assert second._claims == []  # the port it did claim first is let go again
    finally:
        held.close()
