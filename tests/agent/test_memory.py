"""The robot's memory: working-memory segments, and the SQLite long-term memory across sessions."""

import json
import sqlite3
from datetime import datetime, timezone

import numpy as np
import pytest

from agent.core.errors import MemoryFileError
from agent.model.learning import LearnedModel, ModelConfig, fit_demonstrations
from agent.memory.long_term import LongTermMemory
from agent.memory.working import WorkingMemory
from agent.core.outcomes import GroundedCommand
from agent.core.relations import FrameMode, RelationRegistry, RelationSpec
from tests.agent.helpers import demo, table_scene

REL = RelationRegistry()
RIGHT = [demo("right_of", xy, f"right_of-{i:03d}") for i, xy in enumerate([(0.05, 0.10), (0.07, 0.13), (0.04, 0.05), (0.09, 0.08)], 1)]
BEHIND = [demo("behind", xy, f"behind-{i:03d}") for i, xy in enumerate([(-0.15, 0.30), (-0.10, 0.32)], 1)]


def fixed_clock(stamp: str = "2026-01-02T03:04:05+00:00"):
    return lambda: datetime.fromisoformat(stamp).astimezone(timezone.utc)


def assert_same_model(a, b):
    np.testing.assert_allclose(a.mean, b.mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.cov, b.cov, rtol=1e-9, atol=1e-12)
    assert a.n == b.n and a.kappa == pytest.approx(b.kappa, rel=1e-9) and a.mu_phi == pytest.approx(b.mu_phi, abs=1e-9)


@pytest.fixture
def path(tmp_path):
    return tmp_path / "memory.sqlite"


# --- working memory ----------------------------------------------------------------------------


def test_working_memory_recalls_the_scene_at_command_time():
    wm = WorkingMemory()
    t0 = wm.observe(table_scene())
    wm.set_command(GroundedCommand("cup", "right_of", ("plate",)), t0)
    t1 = wm.observe(table_scene(cup=(0.3, 0.3)))
    command, t = wm.latest_command
    assert (t0, t1) == (0, 1) and t == t0 and command.relation == "right_of"
    assert wm.scene_at(t) == table_scene() and wm.latest_scene == table_scene(cup=(0.3, 0.3))


def test_working_memory_forgets_the_command_when_cleared():
    wm = WorkingMemory()
    wm.set_command(GroundedCommand("cup", "right_of", ("plate",)), wm.observe(table_scene()))
    wm.clear_command()
    assert wm.latest_command is None


def test_working_memory_refuses_a_time_it_never_observed():
    wm = WorkingMemory()
    assert wm.latest_scene is None
    with pytest.raises(KeyError):
        wm.scene_at(0)
    with pytest.raises(KeyError):
        wm.set_command(GroundedCommand("cup", "right_of", ("plate",)), 3)


# --- long-term memory: learning ------------------------------------------------------------------


def test_a_new_memory_knows_the_relations_but_no_models():
    with LongTermMemory(":memory:") as m:
        assert len(m.relations) == 12 and m.model("right_of") is None and m.distribution("right_of") is None
        entry = m.entry("right_of")
        assert entry.params is None and entry.n_demonstrations == 0 and entry.last_demo_id is None
        assert m.entry("juggle") is None and m.demonstrations() == []


def test_adding_a_demonstration_stores_it_and_updates_the_relations_entry():
    with LongTermMemory(":memory:", clock=fixed_clock()) as m:
        entry = m.add_demonstration(RIGHT[0])
        assert entry.n_demonstrations == 1 and entry.last_demo_id == "right_of-001"
        assert entry.updated_at == "2026-01-02T03:04:05+00:00" and entry.params.n == 3  # 1 sample + 2 copies
        assert isinstance(m.model("right_of"), LearnedModel)
        assert [d.id for d in m.demonstrations("right_of")] == ["right_of-001"]


@pytest.mark.parametrize("mode", ["incremental", "batch"])
def test_both_modes_learn_the_batch_fit_of_the_stored_demonstrations(mode):
    with LongTermMemory(":memory:", mode=mode) as m:
        for d in RIGHT + BEHIND:
            m.add_demonstration(d)
        assert_same_model(m.distribution("right_of"), fit_demonstrations(m.demonstrations("right_of"), REL["right_of"]))
        assert_same_model(m.distribution("behind"), fit_demonstrations(m.demonstrations("behind"), REL["behind"]))
        assert m.entry("right_of").n_demonstrations == 4 and m.entry("behind").last_demo_id == "behind-002"


def test_incremental_and_batch_modes_give_the_same_model():
    with LongTermMemory(":memory:", mode="incremental") as a, LongTermMemory(":memory:", mode="batch") as b:
        for d in RIGHT:
            a.add_demonstration(d)
            b.add_demonstration(d)
            assert_same_model(a.distribution("right_of"), b.distribution("right_of"))


def test_a_demonstration_id_can_be_stored_only_once():
    with LongTermMemory(":memory:") as m:
        m.add_demonstration(RIGHT[0])
        with pytest.raises(ValueError, match="already in memory"):
            m.add_demonstration(RIGHT[0])
        assert m.entry("right_of").n_demonstrations == 1


def test_a_demonstration_of_an_unknown_relation_is_refused():
    with LongTermMemory(":memory:") as m, pytest.raises(ValueError, match="add_relation"):
        m.add_demonstration(demo("next_to", (0.0, 0.0)))


def test_undo_last_removes_the_newest_demonstration_and_refits_exactly():
    with LongTermMemory(":memory:") as m:
        for d in RIGHT[:3] + BEHIND[:1]:
            m.add_demonstration(d)
        assert m.undo_last("right_of").id == "right_of-003"
        assert_same_model(m.distribution("right_of"), fit_demonstrations(RIGHT[:2], REL["right_of"]))
        assert m.entry("right_of").n_demonstrations == 2 and m.entry("right_of").last_demo_id == "right_of-002"
        assert m.undo_last().id == "behind-001" and m.model("behind") is None
        m.add_demonstration(RIGHT[3])  # learning goes on incrementally from the refitted model
        assert_same_model(m.distribution("right_of"), fit_demonstrations([*RIGHT[:2], RIGHT[3]], REL["right_of"]))


def test_undo_on_an_empty_memory_returns_none():
    with LongTermMemory(":memory:") as m:
        assert m.undo_last() is None and m.undo_last("right_of") is None


def test_forget_drops_one_relations_samples_and_model_only():
    with LongTermMemory(":memory:") as m:
        for d in RIGHT[:2] + BEHIND:
            m.add_demonstration(d)
        assert m.forget("right_of") == 2
        assert m.model("right_of") is None and m.demonstrations("right_of") == [] and m.model("behind") is not None


def test_reset_forgets_everything_learned_including_taught_relations():
    with LongTermMemory(":memory:") as m:
        m.add_relation(RelationSpec("next_to", "next to"))
        m.add_demonstration(RIGHT[0])
        m.reset()
        assert len(m) == 0 and m.model("right_of") is None and "next_to" not in m.relations


# --- long-term memory: persistence -----------------------------------------------------------------


def test_reopening_restores_the_exact_parameters(path):
    with LongTermMemory(path) as m:
        for d in RIGHT + BEHIND:
            m.add_demonstration(d)
        before = {e.spec.id: (e.params.to_dict() if e.params else None, e.n_demonstrations, e.updated_at, e.last_demo_id)
                  for e in m.entries()}
    with LongTermMemory(path) as m:
        after = {e.spec.id: (e.params.to_dict() if e.params else None, e.n_demonstrations, e.updated_at, e.last_demo_id)
                 for e in m.entries()}
        assert after == before
        assert [d.id for d in m.demonstrations()] == [d.id for d in RIGHT + BEHIND]


def test_learning_continues_in_the_next_session(path):
    with LongTermMemory(path) as m:
        m.add_demonstration(RIGHT[0])
    with LongTermMemory(path) as m:
        m.add_demonstration(RIGHT[1])
        assert_same_model(m.distribution("right_of"), fit_demonstrations(RIGHT[:2], REL["right_of"]))


def test_relations_taught_at_run_time_persist(path):
    spec = RelationSpec("next_to", "next to", frame_mode=FrameMode.TOWARD_TARGET)
    with LongTermMemory(path) as m:
        m.add_relation(spec)
        m.add_demonstration(demo("next_to", (0.0, 0.1), "next_to-001"))
    with LongTermMemory(path) as m:
        assert m.relations["next_to"] == spec and m.entry("next_to").n_demonstrations == 1


def test_a_relation_cannot_be_redefined():
    with LongTermMemory(":memory:") as m:
        m.add_relation(REL["right_of"])  # the same definition: nothing to do
        with pytest.raises(ValueError, match="different definition"):
            m.add_relation(RelationSpec("right_of", "to the right of"))


def test_the_stored_demonstrations_are_formats_md_json(path):
    with LongTermMemory(path) as m:
        m.add_demonstration(RIGHT[0])
    (text,) = sqlite3.connect(path).execute("SELECT demonstration FROM samples").fetchone()
    d = json.loads(text)
    assert d["id"] == "right_of-001" and d["relation"] == "right_of" and d["final"]["cup"]["position"] == [0.05, 0.1, 0.05]


def test_a_changed_model_configuration_refits_the_stored_models(path):
    with LongTermMemory(path) as m:
        for d in RIGHT:
            m.add_demonstration(d)
    config = ModelConfig(augment_copies=4)
    with LongTermMemory(path, config=config) as m:
        assert_same_model(m.distribution("right_of"), fit_demonstrations(RIGHT, REL["right_of"], config))


def test_the_default_file_lives_under_the_users_data_directory(monkeypatch, tmp_path):
    from agent.core.paths import default_memory_path

    monkeypatch.delenv("SPATIAL_TEACH_MEMORY", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    assert default_memory_path() == tmp_path / "spatial-teach" / "memory.sqlite"
    monkeypatch.setenv("SPATIAL_TEACH_MEMORY", str(tmp_path / "elsewhere.sqlite"))
    assert default_memory_path() == tmp_path / "elsewhere.sqlite"


def test_a_missing_parent_folder_is_an_error_not_created(tmp_path):
    with pytest.raises(MemoryFileError, match="does not exist; create it or choose another path"):
        LongTermMemory(tmp_path / "a" / "b" / "memory.sqlite")
    assert not (tmp_path / "a").exists()


# --- foreign and corrupt files ------------------------------------------------------------------------


def test_a_file_that_is_not_a_database_is_refused_and_left_alone(path):
    path.write_bytes(b"shopping list: milk, tea\n" * 100)
    with pytest.raises(MemoryFileError, match=str(path)):
        LongTermMemory(path)
    assert path.read_bytes() == b"shopping list: milk, tea\n" * 100


def test_another_programs_database_is_refused_and_left_alone(path):
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE songs (title TEXT)")
    conn.commit()
    conn.close()
    before = path.read_bytes()
    with pytest.raises(MemoryFileError, match="not a spatial-teach memory"):
        LongTermMemory(path)
    assert path.read_bytes() == before


def test_a_memory_from_a_newer_version_is_refused(path):
    LongTermMemory(path).close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    conn.commit()
    conn.close()
    with pytest.raises(MemoryFileError, match="schema version 99"):
        LongTermMemory(path)


def test_a_damaged_memory_file_gets_a_clear_error(path):
    with LongTermMemory(path) as m:
        for i in range(40):
            m.add_demonstration(demo("right_of", (0.05, 0.1 + i * 1e-3), f"d{i}"))
    data = bytearray(path.read_bytes())
    data[4096 * 2: 4096 * 4] = b"\xff" * 8192  # scribble over pages 3 and 4
    path.write_bytes(bytes(data))
    with pytest.raises(MemoryFileError, match=f"{path}: the memory file is corrupt"):
        with LongTermMemory(path) as m:
            m.demonstrations()
    assert path.read_bytes() == bytes(data)


def test_a_corrupt_stored_model_gets_a_clear_error(path):
    with LongTermMemory(path) as m:
        m.add_demonstration(RIGHT[0])
    conn = sqlite3.connect(path)
    conn.execute("UPDATE models SET params = '{\"n\": 3}'")
    conn.commit()
    conn.close()
    with LongTermMemory(path) as m, pytest.raises(MemoryFileError, match="stored model is corrupt"):
        m.model("right_of")


def test_an_empty_file_becomes_a_new_memory(path):
    path.write_bytes(b"")
    with LongTermMemory(path) as m:
        assert len(m) == 0


def test_an_unknown_mode_is_a_bug():
    with pytest.raises(ValueError, match="mode"):
        LongTermMemory(":memory:", mode="lazy")


def test_a_file_another_process_initialised_meanwhile_is_opened_not_refused(path, monkeypatch):
    with LongTermMemory(path) as m:
        m.add_demonstration(demo("right_of", (0.05, 0.10), "first"))
    real, calls = LongTermMemory._header, []

    def seen_empty_at_first(self):  # what a second opener saw before the first created the schema
        calls.append(1)
        return (0, set()) if len(calls) == 1 else real(self)

    monkeypatch.setattr(LongTermMemory, "_header", seen_empty_at_first)
    with LongTermMemory(path) as m:
        assert len(m) == 1 and m.entry("right_of").n_demonstrations == 1


def test_a_kept_forget_is_restored_newest_first_and_reset_drops_what_was_kept(tmp_path):
    from tests.agent.helpers import taught_memory

    path = taught_memory(tmp_path / "m.sqlite")
    with LongTermMemory(path) as m:
        m.forget_demonstrations(["right_of-001"], keep=True)
        m.forget_demonstrations(["behind-001"], keep=True)
        assert m.restore_kept().demonstrations[0].id == "behind-001"
        m.reset()
        assert m.restore_kept() is None and len(m) == 0
