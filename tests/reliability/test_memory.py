"""Class 4 and 5: inspecting never writes; two processes on one memory never lose or mix anything."""

from __future__ import annotations

import multiprocessing
import os
import sqlite3

import pytest

from agent.core.errors import MemoryFileError
from agent.core.relations import RelationSpec
from agent.memory import long_term
from agent.memory.long_term import LongTermMemory
from agent.model.learning import learner_config
from tests.agent.helpers import demo
from tests.reliability.conftest import spatial_teach


def test_memory_show_on_an_empty_file_leaves_it_empty(tmp_path):
    path = tmp_path / "empty.sqlite"
    path.write_bytes(b"")
    run = spatial_teach(tmp_path, "memory", "--memory", str(path), "show")
    assert run.returncode == 0, run.stderr
    assert path.read_bytes() == b""


def test_inspecting_a_foreign_database_changes_no_byte(tmp_path):
    path = tmp_path / "other.db"
    sqlite3.connect(path).execute("CREATE TABLE t (x)").connection.close()
    before = path.read_bytes()
    for action in (["show"], ["export", str(tmp_path / "x.jsonl")]):
        run = spatial_teach(tmp_path, "memory", "--memory", str(path), *action)
        assert run.returncode == 3 and b"not a spatial-teach memory" in run.stderr
    assert path.read_bytes() == before


def test_a_memory_in_a_missing_folder_is_an_error_and_no_folder_is_made(tmp_path):
    with pytest.raises(MemoryFileError, match="does not exist; create it or choose another path"):
        LongTermMemory(tmp_path / "no" / "such" / "m.sqlite")
    run = spatial_teach(tmp_path, "chat", "--no-record", "--memory", str(tmp_path / "missing" / "m.sqlite"),
                        input=b"hello\n")
    assert run.returncode == 3 and b"does not exist" in run.stderr
    assert not (tmp_path / "missing").exists() and not (tmp_path / "no").exists()


def _teach(path: str, n: int, queue) -> None:  # a child process teaching n demonstrations
    with LongTermMemory(path) as m:
        for i in range(n):
            stored, _ = m.add_taught(demo("right_of", (0.25 + 0.001 * i, 0.1), "ignored"))
            queue.put(stored.id)


def test_two_processes_teaching_at_once_get_distinct_ids_and_lose_nothing(tmp_path):
    path = str(tmp_path / "m.sqlite")
    LongTermMemory(path).close()
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    workers = [ctx.Process(target=_teach, args=(path, 8, queue)) for _ in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(60)
    acknowledged = [queue.get(timeout=5) for _ in range(16)]
    assert all(w.exitcode == 0 for w in workers)
    with LongTermMemory(path) as m:
        stored = [d.id for d in m.demonstrations()]
        assert sorted(stored) == sorted(acknowledged) and len(set(stored)) == 16
        assert m.entry("right_of").n_demonstrations == 16


def test_a_relation_taught_by_another_process_is_known_at_once(tmp_path):
    path = tmp_path / "m.sqlite"
    with LongTermMemory(path) as mine, LongTermMemory(path) as theirs:
        shared = mine.relations
        theirs.add_relation(RelationSpec("next_to", "next to"))
        theirs.add_taught(demo("next_to", (0.2, 0.1), "x"))
        undone = mine.undo_last()
        assert undone.relation == "next_to" and "next_to" in mine.relations
        assert mine.relations is shared  # the NLU's registry object sees it too


def test_a_reset_by_another_process_refuses_a_sample_of_a_relation_no_longer_there(tmp_path):
    path = tmp_path / "m.sqlite"
    with LongTermMemory(path) as mine, LongTermMemory(path) as theirs:
        mine.add_relation(RelationSpec("next_to", "next to"))
        theirs.reset()
        with pytest.raises(MemoryFileError, match="unknown relation 'next_to'"):
            mine.add_taught(demo("next_to", (0.2, 0.1), "x"))
        assert len(mine) == 0 and "next_to" not in mine.relations


def _state(m: LongTermMemory) -> tuple:
    e = m.entry("right_of")
    return e.params.to_dict(), e.n_demonstrations, e.updated_at, e.last_demo_id, [d.id for d in m.demonstrations()]


def test_forget_then_restore_gives_back_exactly_what_was_stored(tmp_path):
    with LongTermMemory(tmp_path / "m.sqlite") as m:
        for i in range(3):
            m.add_taught(demo("right_of", (0.25 + 0.01 * i, 0.1), "x"))
        before = _state(m)
        forgotten = m.forget_returning("right_of")
        assert [d.id for d in forgotten.demonstrations] == before[-1] and len(m) == 0
        m.restore(forgotten)
        assert _state(m) == before


def test_restore_refuses_to_mix_histories(tmp_path):
    with LongTermMemory(tmp_path / "m.sqlite") as m:
        m.add_taught(demo("right_of", (0.25, 0.1), "x"))
        forgotten = m.forget_returning("right_of")
        m.add_taught(demo("right_of", (0.3, 0.1), "x"))
        with pytest.raises(ValueError, match="taught again"):
            m.restore(forgotten)
        assert [d.id for d in m.demonstrations()] == ["right_of-001"]


def test_taught_ids_continue_after_the_newest_and_reuse_after_undo(tmp_path):
    with LongTermMemory(tmp_path / "m.sqlite") as m:
        ids = [m.add_taught(demo("right_of", (0.25, 0.1), "x"))[0].id for _ in range(3)]
        m.undo_last()
        assert ids == ["right_of-001", "right_of-002", "right_of-003"]
        assert m.add_taught(demo("right_of", (0.25, 0.1), "x"))[0].id == "right_of-003"
        assert m.add_taught(demo("behind", (0.0, 0.3), "x"))[0].id == "behind-001"


def test_a_memory_path_that_looks_like_an_sqlite_uri_is_a_plain_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with LongTermMemory("file:x?mode=memory") as m:
        m.add_taught(demo("right_of", (0.25, 0.1), "ignored"))
    assert (tmp_path / "file:x?mode=memory").is_file()
    with LongTermMemory("file:x?mode=memory", read_only=True) as m:
        assert len(m) == 1


def test_a_named_pipe_is_refused_before_sqlite_opens_it(tmp_path):
    pipe = tmp_path / "memory.sqlite"
    os.mkfifo(pipe)
    with pytest.raises(MemoryFileError, match="not a regular file"):
        LongTermMemory(pipe, read_only=True)
    run = spatial_teach(tmp_path, "memory", "--memory", str(pipe), "show", timeout=60)
    assert run.returncode == 3 and b"not a regular file" in run.stderr


def test_a_memory_locked_by_another_program_is_reported_as_locked(tmp_path, monkeypatch):
    path = tmp_path / "m.sqlite"
    LongTermMemory(path).close()
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    monkeypatch.setattr(long_term, "LOCK_WAIT", 0.2)
    try:
        with pytest.raises(MemoryFileError, match="locked by another program"):
            LongTermMemory(path)
    finally:
        holder.execute("ROLLBACK")
        holder.close()


def test_a_declined_reset_of_a_memory_fitted_by_another_learner_changes_no_byte(tmp_path):
    path = tmp_path / "m.sqlite"
    with LongTermMemory(path, config=learner_config("default")) as m:
        m.add_taught(demo("right_of", (0.25, 0.1), "ignored"))
    before = path.read_bytes()
    run = spatial_teach(tmp_path, "memory", "--memory", str(path), "reset")
    assert run.returncode == 1 and b"refusing to reset without --yes" in run.stderr
    assert path.read_bytes() == before
    run = spatial_teach(tmp_path, "memory", "--memory", str(path), "reset", "--yes")
    assert run.returncode == 0, run.stderr
    with LongTermMemory(path, read_only=True) as m:
        assert len(m) == 0


def _taught_dialogue(path):
    """A dialogue on the memory file `path` that has just been taught right_of once (its own lesson)."""
    import numpy as np

    from agent.dialogue.manager import DialogueManager
    from tests.dialogue.doubles import RegexUnderstander, TableWorld

    world = TableWorld()
    dialogue = DialogueManager(understander=RegexUnderstander(), world=world, memory=LongTermMemory(path),
                               rng=np.random.default_rng(0))
    dialogue.respond("put the cup right of the plate")
    world.move("cup", 0.25, 0.05)
    assert dialogue.respond("put it here")[0].startswith("Thanks")
    return dialogue


def test_undo_takes_back_this_sessions_lesson_not_another_sessions_newer_one(tmp_path):
    path = tmp_path / "m.sqlite"
    dialogue = _taught_dialogue(path)
    with LongTermMemory(path) as other:
        theirs, _ = other.add_taught(demo("right_of", (0.3, 0.1), "ignored"))
    dialogue.respond("undo")
    with LongTermMemory(path, read_only=True) as m:
        assert [d.id for d in m.demonstrations()] == [theirs.id]


def test_undo_of_a_lesson_another_session_took_back_says_so_and_changes_nothing(tmp_path):
    path = tmp_path / "m.sqlite"
    dialogue = _taught_dialogue(path)
    with LongTermMemory(path) as other:
        other.reset()
        theirs, _ = other.add_taught(demo("right_of", (0.3, 0.1), "ignored"))
    (reply,) = dialogue.respond("undo")
    assert "no longer in my memory: another session" in reply
    with LongTermMemory(path, read_only=True) as m:
        assert [d.id for d in m.demonstrations()] == [theirs.id]


def test_undoing_a_forget_after_another_session_taught_the_relation_again_is_refused_in_a_sentence(tmp_path):
    path = tmp_path / "m.sqlite"
    dialogue = _taught_dialogue(path)
    dialogue.respond("forget 'right of'")
    assert dialogue.respond("yes")[0].startswith("OK, I forgot everything")
    with LongTermMemory(path) as other:
        other.add_taught(demo("right_of", (0.3, 0.1), "ignored"))
    (reply,) = dialogue.respond("undo")
    assert reply.startswith("Sorry, I could not change my memory") and "taught again" in reply
    with LongTermMemory(path, read_only=True) as m:
        assert len(m.demonstrations()) == 1


def test_a_forget_confirmed_after_another_session_reset_the_memory_says_there_was_nothing(tmp_path):
    path = tmp_path / "m.sqlite"
    dialogue = _taught_dialogue(path)
    dialogue.respond("forget 'right of'")
    with LongTermMemory(path) as other:
        other.reset()
    (reply,) = dialogue.respond("yes")
    assert reply.startswith("I don't know anything about 'to the right of' yet")


def test_a_memory_locked_mid_session_is_said_as_locked_and_the_session_goes_on(tmp_path, monkeypatch):
    monkeypatch.setattr(long_term, "LOCK_WAIT", 0.2)
    path = tmp_path / "m.sqlite"
    dialogue = _taught_dialogue(path)
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        replies = dialogue.respond("put the cup left of the plate")
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    assert "locked by another program" in replies[-1] and dialogue.state == "idle"
    assert dialogue.respond("put the cup left of the plate")[-1].startswith("I am sorry, I don't know what")
