"""The Memory port (agent.memory.ports): what the dialogue relies on, for the SQLite memory as used.

LongTermMemory on a file (as `chat` uses it, incremental and batch), and on ":memory:", the
stand-in the dialogue's unit tests use: every behaviour the dialogue branches on is the same.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

from agent.core.errors import MemoryFileError
from agent.core.relations import DEFAULT_RELATIONS, RelationSpec
from agent.memory.long_term import LongTermMemory
from agent.core.world import Demonstration
from agent.memory.ports import Memory, RelationEntry
from agent.model.learning import LEARNERS, LearnedModel
from tests.agent.helpers import demo


@pytest.fixture(params=["file", "file, batch", ":memory:", "file, default learner"])
def memory(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[LongTermMemory]:
    path = ":memory:" if request.param == ":memory:" else tmp_path / "memory.sqlite"
    mode = "batch" if "batch" in request.param else "incremental"
    config = LEARNERS["default" if "default" in request.param else "paper"]
    with LongTermMemory(path, mode=mode, config=config) as m:
        yield m


def taught(memory: Memory, relation: str = "right_of", xy: tuple[float, float] = (0.05, 0.10)) -> tuple[Demonstration, RelationEntry]:
    return memory.add_taught(demo(relation, xy, "ignored"))


def test_a_new_memory_knows_the_relations_and_has_learned_nothing(memory: Memory) -> None:
    assert [s.id for s in memory.relations] == [s.id for s in DEFAULT_RELATIONS]
    assert all(e.n_demonstrations == 0 and e.params is None for e in memory.entries())
    assert memory.model("right_of") is None and memory.distribution("right_of") is None and memory.newest() is None


def test_an_unknown_relation_has_no_entry_and_no_model(memory: Memory) -> None:
    assert memory.entry("under") is None and memory.model("under") is None


def test_a_taught_demonstration_gets_the_next_id_of_its_relation(memory: Memory) -> None:
    assert [taught(memory)[0].id for _ in range(2)] + [taught(memory, "behind", (-0.15, 0.3))[0].id] == [
        "right_of-001", "right_of-002", "behind-001"]


def test_a_taught_demonstration_updates_its_relation_at_once(memory: Memory) -> None:
    stored, entry = taught(memory)
    assert entry.n_demonstrations == 1 and entry.last_demo_id == stored.id and entry.params is not None
    model = memory.model("right_of")
    assert isinstance(model, LearnedModel) and model.planning == memory.config.planning
    assert memory.distribution("right_of") is not None


def test_demonstrations_come_back_in_the_order_they_were_given(memory: Memory) -> None:
    ids = [taught(memory, r, xy)[0].id for r, xy in [("right_of", (0.05, 0.1)), ("behind", (-0.15, 0.3)), ("right_of", (0.07, 0.12))]]
    assert [d.id for d in memory.demonstrations()] == ids
    assert [d.id for d in memory.demonstrations("right_of")] == [ids[0], ids[2]]


def test_undo_takes_back_the_newest_of_a_relation_or_of_all(memory: Memory) -> None:
    first, _ = taught(memory)
    other, _ = taught(memory, "behind", (-0.15, 0.3))
    assert memory.newest() == other
    assert memory.undo_last("right_of") == first and memory.entry("right_of").n_demonstrations == 0
    assert memory.undo_last() == other and memory.undo_last() is None and memory.newest() is None
    assert memory.model("right_of") is None


def test_forget_drops_a_relations_demonstrations_and_keeps_the_relation(memory: Memory) -> None:
    taught(memory), taught(memory, xy=(0.07, 0.12))
    assert memory.forget("right_of") == 2
    assert memory.model("right_of") is None and "right_of" in memory.relations and memory.demonstrations() == []


def test_what_was_forgotten_can_be_put_back_under_its_ids_and_gives_the_same_model(memory: Memory) -> None:
    taught(memory), taught(memory, xy=(0.07, 0.12))
    before, demos = memory.distribution("right_of"), memory.demonstrations("right_of")
    memory.forget("right_of")
    for d in demos:
        memory.add_demonstration(d)
    assert memory.demonstrations("right_of") == demos
    after = memory.distribution("right_of")
    assert before is not None and after is not None and np.allclose(after.mean, before.mean) and after.n == before.n


def test_a_new_relation_is_known_in_the_same_registry_and_adding_it_again_changes_nothing(memory: Memory) -> None:
    registry, spec = memory.relations, RelationSpec("under", "under")
    memory.add_relation(spec)
    memory.add_relation(spec)
    assert memory.relations is registry and registry["under"] == spec and memory.entry("under").n_demonstrations == 0
    assert taught(memory, "under")[0].id == "under-001"


def test_a_store_that_cannot_be_written_raises_memory_file_error(memory: LongTermMemory) -> None:
    memory.close()  # the file is gone from under the robot
    with pytest.raises(MemoryFileError):
        taught(memory)


def test_a_read_only_memory_refuses_to_store_with_memory_file_error_and_stores_nothing(tmp_path: Path) -> None:
    path = tmp_path / "memory.sqlite"
    LongTermMemory(path).close()
    with LongTermMemory(path, read_only=True) as m:
        with pytest.raises(MemoryFileError, match="read-only"):
            taught(m)
        assert m.demonstrations() == []


def test_a_relation_reset_away_by_another_session_is_a_failure_of_the_store(tmp_path: Path) -> None:
    path = tmp_path / "memory.sqlite"
    with LongTermMemory(path) as mine, LongTermMemory(path) as theirs:
        mine.add_relation(RelationSpec("under", "under"))
        theirs.reset()
        with pytest.raises(MemoryFileError, match="unknown relation 'under'"):
            taught(mine, "under")


def _three(memory: Memory) -> list[Demonstration]:
    return [taught(memory, xy=xy)[0] for xy in [(0.05, 0.10), (0.07, 0.12), (0.06, 0.08)]]


def test_forgetting_one_demonstration_by_id_refits_the_relation_from_the_others(memory: Memory) -> None:
    first, middle, last = _three(memory)
    forgotten = memory.forget_demonstrations([middle.id])
    assert forgotten.demonstrations == (middle,) and forgotten.relation == "right_of"
    assert [d.id for d in memory.demonstrations("right_of")] == [first.id, last.id]
    entry = memory.entry("right_of")
    assert entry is not None and entry.n_demonstrations == 2 and entry.last_demo_id == last.id
    with LongTermMemory(":memory:", mode="batch", config=memory.config) as fresh:
        for d in (first, last):
            fresh.add_demonstration(d)
        again = fresh.distribution("right_of")
    now = memory.distribution("right_of")
    assert now is not None and again is not None and now.n == again.n and np.allclose(now.mean, again.mean)


def test_forgetting_the_first_demonstration_makes_the_next_one_the_first(memory: Memory) -> None:
    first, middle, last = _three(memory)
    memory.forget_demonstrations([first.id])
    with LongTermMemory(":memory:", config=memory.config) as fresh:
        for d in (middle, last):
            fresh.add_demonstration(d)
        again = fresh.distribution("right_of")
    now = memory.distribution("right_of")
    assert now is not None and again is not None and now.n == again.n and np.allclose(now.mean, again.mean)


def test_a_forgotten_demonstration_is_restored_in_its_place_with_the_model_it_had(memory: Memory) -> None:
    demos = _three(memory)
    before = memory.distribution("right_of")
    memory.restore(memory.forget_demonstrations([demos[0].id]))
    assert memory.demonstrations("right_of") == demos
    after = memory.distribution("right_of")
    assert before is not None and after is not None and after.n == before.n and np.allclose(after.mean, before.mean)


def test_forgetting_every_demonstration_by_id_drops_the_model_and_restore_gives_it_back(memory: Memory) -> None:
    demos = _three(memory)
    before = memory.distribution("right_of")
    forgotten = memory.forget_demonstrations([d.id for d in demos])
    assert memory.model("right_of") is None and memory.entry("right_of").n_demonstrations == 0
    memory.restore(forgotten)
    after = memory.distribution("right_of")
    assert memory.demonstrations("right_of") == demos
    assert before is not None and after is not None and after.to_dict() == before.to_dict()


def test_forgetting_an_unknown_id_is_refused_and_changes_nothing(memory: Memory) -> None:
    demos = _three(memory)
    before = memory.distribution("right_of")
    with pytest.raises(ValueError, match="no demonstration with id 'right_of-009'"):
        memory.forget_demonstrations([demos[0].id, "right_of-009"])
    after = memory.distribution("right_of")
    assert memory.demonstrations("right_of") == demos
    assert before is not None and after is not None and after.to_dict() == before.to_dict()


def test_forgetting_demonstrations_of_two_relations_at_once_is_refused(memory: Memory) -> None:
    mine, _ = taught(memory)
    other, _ = taught(memory, "behind", (-0.15, 0.3))
    with pytest.raises(ValueError, match="several relations"):
        memory.forget_demonstrations([mine.id, other.id])
    assert len(memory.demonstrations()) == 2


def test_the_stored_list_names_each_demonstration_when_it_was_stored_and_what_was_said(memory: Memory) -> None:
    from dataclasses import replace

    stored, _ = memory.add_taught(replace(demo("right_of", (0.05, 0.10), "x"), command="put the cup right of the plate"))
    listed = memory.stored("right_of")
    assert [(s.id, s.command) for s in listed] == [(stored.id, "put the cup right of the plate")]
    assert listed[0].added_at[:4].isdigit() and memory.stored("behind") == []
