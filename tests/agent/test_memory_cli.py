"""`spatial-teach memory show | export | reset`, run in process."""

import numpy as np
import pytest

from app.cli import main
from agent.core.formats import read_demonstrations
from agent.memory.long_term import LongTermMemory
from agent.model.learning import LEARNERS
from tests.agent.helpers import demo, taught_memory


@pytest.fixture
def taught(tmp_path):
    return taught_memory(tmp_path / "memory.sqlite")


def test_show_describes_each_learned_relation_in_plain_words(taught, capsys):
    assert main(["memory", "--memory", str(taught), "show"]) == 0
    out = capsys.readouterr().out
    assert "(3 demonstrations)" in out
    assert "right_of (right of): 2 demonstrations" in out and "from 'right_of-002'" in out
    assert "behind (behind): 1 demonstration," in out and "direction (0° = the robot's right, 90° = away from it): 90°" in out
    assert "not learned yet: left_of" in out


def test_show_gives_the_model_in_centimetres_and_degrees(taught, capsys):
    assert main(["memory", "--memory", str(taught), "show"]) == 0
    behind = capsys.readouterr().out.split("behind (behind)")[1]
    # The cup was put 20 cm behind the plate's centre, once: no spread to speak of yet.
    assert "    distance from the middle of the reference object: 20.0 cm\n" in behind
    assert "    height of its bottom above the references' base: 0.0 cm\n" in behind
    assert "    angular spread: none yet (one demonstration)\n" in behind
    assert "-0.0" not in behind and "diagonal" not in behind


def test_a_default_learner_memory_is_shown_in_centimetres_of_gap(tmp_path, capsys):
    # The size-aware learner's radius is a gap in metres, not a multiple of the plate's size.
    with LongTermMemory(tmp_path / "default.sqlite", config=LEARNERS["default"]) as m:
        m.add_demonstration(demo("right_of", (0.05, 0.10), "right_of-001"))
    assert main(["memory", "--memory", str(tmp_path / "default.sqlite"), "show"]) == 0
    out = capsys.readouterr().out
    assert "    gap between the objects: 4.0 cm\n" in out and "diagonal" not in out


def test_show_of_a_file_whose_learner_settings_cannot_be_read_says_its_units_are_a_guess(tmp_path, capsys):
    import sqlite3

    path = tmp_path / "other-version.sqlite"
    with LongTermMemory(path, config=LEARNERS["default"]) as m:
        m.add_demonstration(demo("right_of", (0.05, 0.10), "right_of-001"))
    with sqlite3.connect(path) as db:  # as a later version might store them
        db.execute("UPDATE meta SET value = '{\"frame\": {\"kind\": \"future\"}}' WHERE key = 'model_config'")
    assert main(["memory", "--memory", str(path), "show"]) == 0
    out = capsys.readouterr().out
    assert "\nnote: this file does not say" in out and "right_of (right of): 1 demonstration" in out


def test_show_of_a_missing_file_says_so_without_creating_it(tmp_path, capsys):
    path = tmp_path / "nothing.sqlite"
    assert main(["memory", "--memory", str(path), "show"]) == 0
    assert "learned nothing" in capsys.readouterr().out and not path.exists()


def test_the_environment_variable_chooses_the_file(taught, monkeypatch, capsys):
    monkeypatch.setenv("SPATIAL_TEACH_MEMORY", str(taught))
    assert main(["memory", "show"]) == 0
    assert "(3 demonstrations)" in capsys.readouterr().out


def test_export_writes_the_demonstrations_as_json_lines(taught, tmp_path, capsys):
    out = tmp_path / "demos.jsonl"
    assert main(["memory", "--memory", str(taught), "export", str(out)]) == 0
    assert [d.id for d in read_demonstrations(out)] == ["right_of-001", "right_of-002", "behind-001"]
    assert "wrote 3 demonstrations" in capsys.readouterr().out


def test_reset_needs_confirmation_when_not_on_a_terminal(taught, monkeypatch):
    monkeypatch.setattr("sys.stdin.isatty", lambda: False, raising=False)
    assert main(["memory", "--memory", str(taught), "reset"]) == 1
    with LongTermMemory(taught) as m:
        assert len(m) == 3


def test_reset_with_yes_forgets_everything(taught, capsys):
    assert main(["memory", "--memory", str(taught), "reset", "--yes"]) == 0
    with LongTermMemory(taught) as m:
        assert len(m) == 0 and m.model("right_of") is None


def test_a_foreign_file_is_a_clear_error_with_its_own_exit_code(tmp_path, capsys):
    path = tmp_path / "notes.txt"
    path.write_text("not a memory")
    assert main(["memory", "--memory", str(path), "show"]) == 3
    assert f"{path}" in capsys.readouterr().err and path.read_text() == "not a memory"


def test_export_to_an_unwritable_place_is_a_sentence_not_a_traceback(taught, tmp_path, capsys):
    assert main(["memory", "--memory", str(taught), "export", str(tmp_path / "no" / "such" / "dir.jsonl")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("spatial-teach: cannot write") and "Traceback" not in err


def test_memory_may_also_be_named_after_the_action(taught, capsys):
    assert main(["memory", "show", "--memory", str(taught)]) == 0
    before = capsys.readouterr().out
    assert main(["memory", "--memory", str(taught), "show"]) == 0
    assert capsys.readouterr().out == before and str(taught) in before


def test_forget_takes_back_one_demonstration_by_id_and_refits_only_its_relation(taught, capsys):
    with LongTermMemory(taught, read_only=True) as m:
        behind = m.distribution("behind")
    assert main(["memory", "--memory", str(taught), "forget", "right_of-001"]) == 0
    assert capsys.readouterr().out == "forgot right_of-001; right_of now has 1 demonstration; `memory undo` puts it back\n"
    with LongTermMemory(taught, read_only=True) as m:
        assert [d.id for d in m.demonstrations()] == ["right_of-002", "behind-001"]
        assert m.entry("right_of").n_demonstrations == 1 and m.distribution("behind").to_dict() == behind.to_dict()


def test_forget_of_a_default_learner_memory_leaves_its_other_models_as_they_were(tmp_path, capsys):
    path = tmp_path / "default.sqlite"
    with LongTermMemory(path, config=LEARNERS["default"]) as m:
        for d in [demo("right_of", (0.05, 0.10), "right_of-001"), demo("behind", (-0.15, 0.30), "behind-001"),
                  demo("behind", (-0.13, 0.32), "behind-002")]:
            m.add_demonstration(d)
        right = m.distribution("right_of")
    assert main(["memory", "--memory", str(path), "forget", "behind-002"]) == 0
    with LongTermMemory(path, read_only=True) as m:
        assert m.distribution("right_of").to_dict() == right.to_dict() and m.config == LEARNERS["default"]


def test_forget_of_an_unknown_id_is_a_clear_error_and_changes_nothing(taught, capsys):
    before = taught.read_bytes()
    assert main(["memory", "--memory", str(taught), "forget", "right_of-009"]) == 1
    err = capsys.readouterr().err
    assert "no demonstration with id 'right_of-009'" in err and "right_of-001, right_of-002, behind-001" in err
    assert taught.read_bytes() == before


def test_forget_without_a_memory_file_is_an_error_and_creates_none(tmp_path, capsys):
    assert main(["memory", "--memory", str(tmp_path / "none.sqlite"), "forget", "right_of-001"]) == 1
    assert "no memory at" in capsys.readouterr().err and not (tmp_path / "none.sqlite").exists()


def test_show_lists_each_relations_demonstrations_with_their_ids(taught, capsys):
    assert main(["memory", "--memory", str(taught), "show"]) == 0
    lines = capsys.readouterr().out.splitlines()
    listed = [line.split()[0] for line in lines if line.startswith("  ") and not line.startswith("    ")]
    assert listed == ["right_of-001", "right_of-002", "behind-001"]
    assert all(" taught " in line and line.endswith(" UTC") for line in lines if line.split()[0] in listed)


def test_undo_puts_back_what_forget_took_away_in_its_place(taught, capsys):
    with LongTermMemory(taught, read_only=True) as m:
        before, model = m.demonstrations(), m.distribution("right_of")
    assert main(["memory", "--memory", str(taught), "forget", "right_of-001"]) == 0
    assert main(["memory", "--memory", str(taught), "undo"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "put back right_of-001; right_of now has 2 demonstrations"
    with LongTermMemory(taught, read_only=True) as m:
        assert m.demonstrations() == before and np.allclose(m.distribution("right_of").mean, model.mean)
    assert main(["memory", "--memory", str(taught), "undo"]) == 0
    assert capsys.readouterr().out.startswith("nothing to undo")


def test_undo_takes_back_the_forgets_newest_first(taught, capsys):
    for demo_id in ("behind-001", "right_of-002"):
        assert main(["memory", "--memory", str(taught), "forget", demo_id]) == 0
    assert main(["memory", "--memory", str(taught), "undo"]) == 0
    with LongTermMemory(taught, read_only=True) as m:
        assert [d.id for d in m.demonstrations()] == ["right_of-001", "right_of-002"]
    assert main(["memory", "--memory", str(taught), "undo"]) == 0
    with LongTermMemory(taught, read_only=True) as m:
        assert [d.id for d in m.demonstrations()] == ["right_of-001", "right_of-002", "behind-001"]
