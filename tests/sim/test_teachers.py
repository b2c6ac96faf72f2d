"""Imperfect simulated teachers: genuine mistakes, sloppy aim, extreme sizes (`demos generate --mistakes/--noise/--sizes`)."""

import json
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from agent.core.formats import read_demonstrations
from agent.core.relations import RelationRegistry
from sim.demos import JUDGE_REJECTS, DemoValidator, generate, teach
from sim.mistakes import MISTAKE_KINDS, kinds_for, mistaken_relation
from sim.person import SLOPPY, SimulatedPerson
from sim.scenes import ACTIVE_REACH, EXTREME_OBJECT_COUNT, extreme_scene

DATA = Path(__file__).resolve().parents[2] / "data" / "demos.jsonl"
REGISTRY = RelationRegistry()
SOME = ["right_of", "on_top_of", "far_from"]
"""Relations with mistakes of their own kinds (mirrored, beside, opposite); "swapped" works like them."""


@pytest.fixture(scope="module")
def validator():
    v = DemoValidator.create(SimulatedPerson())
    yield v
    v.close()


@pytest.fixture(scope="module")
def twins(world):
    """The same imperfect teacher with half its demonstrations mistaken, and its clean twin."""
    specs = [REGISTRY[r] for r in SOME]
    sloppy = SimulatedPerson(SLOPPY)
    wrong = teach(2, 5, specs, world, sloppy, mistakes=0.5, sizes="extreme")
    clean = teach(2, 5, specs, world, sloppy, mistakes=0.0, sizes="extreme")
    return wrong, clean


def test_default_options_still_give_the_committed_demonstrations(world):
    committed = [d for d in read_demonstrations(DATA) if d.relation in ("behind", "among")]
    made = generate(per_relation=2, seed=0, relations=[REGISTRY["behind"], REGISTRY["among"]], world=world)
    assert made == [d for d in committed if d.id.endswith(("-000", "-001"))]


def test_with_no_mistakes_the_file_is_the_same_but_each_mistake_replaced_by_the_correct_one(twins):
    wrong, clean = twins
    assert 0 < len(wrong.mistakes) < len(wrong.demos) and clean.mistakes == {}
    assert [d.id for d in wrong.demos] == [d.id for d in clean.demos]
    for w, c in zip(wrong.demos, clean.demos):
        assert (w != c) == (w.id in wrong.mistakes)


def test_mistakes_are_judged_wrong_but_physically_sound(twins, validator):
    wrong, _ = twins
    by_id = {d.id: d for d in wrong.demos}
    for demo_id in wrong.mistakes:
        assert validator.problem(by_id[demo_id]) == JUDGE_REJECTS
        assert validator.unsound(by_id[demo_id]) is None


def test_the_correct_demonstrations_of_a_sloppy_teacher_are_still_judged_correct(twins, validator):
    wrong, clean = twins
    for demo in clean.demos + [d for d in wrong.demos if d.id not in wrong.mistakes]:
        assert validator.problem(demo) is None


def test_each_relation_has_its_own_kind_of_mistake_or_an_unrelated_one():
    assert mistaken_relation("right_of", "mirrored") == "left_of"
    assert mistaken_relation("behind", "mirrored") == "in_front_of"
    assert mistaken_relation("on_top_of", "beside") == "close_to"
    assert mistaken_relation("closer", "swapped") == "farther"
    assert mistaken_relation("close_to", "opposite") == "far_from"
    assert kinds_for("between") == ("unrelated",)
    assert {k for r in REGISTRY.ids for k in kinds_for(r)} == set(MISTAKE_KINDS)


def test_extreme_tables_are_dense_and_hold_objects_far_from_the_catalogue_sizes():
    rng = np.random.default_rng(0)
    scenes = [extreme_scene(rng) for _ in range(12)]
    assert all(EXTREME_OBJECT_COUNT[0] <= len(s) <= EXTREME_OBJECT_COUNT[1] for s in scenes)
    sides = [max(o.size[:2]) for s in scenes for o in s.objects]
    assert min(sides) < 0.02 and max(sides) > 0.35
    far = [o for s in scenes for o in s.objects
           if o.active and np.hypot(o.position[0] - s.robot_base[0], o.position[1] - s.robot_base[1]) > ACTIVE_REACH[1]]
    assert far  # some active objects (references) stand near the reach limit


def _generate(tmp_path: Path, name: str, *options: str) -> Path:
    out = tmp_path / name
    assert main(["demos", "generate", "--out", str(out), "--per-relation", "2", "--relations", "right_of", "closer",
                 "--seed", "2", *options]) == 0
    return out


IMPERFECT = ("--mistakes", "0.5", "--noise", "sloppy", "--sizes", "extreme")


@pytest.fixture(scope="module")
def imperfect(tmp_path_factory):
    """An imperfect teacher's small file, made once for the tests that only read it."""
    return _generate(tmp_path_factory.mktemp("imperfect"), "d.jsonl", *IMPERFECT)


def test_the_sidecar_names_the_mistakes_and_the_lines_do_not(imperfect):
    sidecar = json.loads(Path(f"{imperfect}.mistakes.json").read_text())
    assert sidecar["file"] == "d.jsonl" and sidecar["mistakes"]
    assert set(sidecar["mistakes"]) <= {d.id for d in read_demonstrations(imperfect)}
    assert set(sidecar["mistakes"].values()) <= set(MISTAKE_KINDS)
    for line in imperfect.read_text().splitlines():
        assert "mistake" not in line and set(json.loads(line)) == set(json.loads(DATA.read_text().splitlines()[0]))


def test_the_same_options_and_seed_give_byte_identical_files(tmp_path, imperfect):
    again = _generate(tmp_path, "d.jsonl", *IMPERFECT)
    assert again.read_bytes() == imperfect.read_bytes()
    assert Path(f"{again}.mistakes.json").read_bytes() == Path(f"{imperfect}.mistakes.json").read_bytes()


def test_check_ignores_a_sidecar_written_for_another_version_of_the_file(tmp_path, imperfect, capsys):
    copy = tmp_path / "d.jsonl"
    copy.write_text(imperfect.read_text().replace("Put the", "Place the", 1))
    Path(f"{copy}.mistakes.json").write_text(Path(f"{imperfect}.mistakes.json").read_text())
    assert main(["demos", "check", str(copy)]) == 1  # the mistakes are judged wrong and no longer excused
    assert "was written for another version" in capsys.readouterr().out


def test_a_careful_default_run_writes_no_sidecar(tmp_path):
    _generate(tmp_path, "c.jsonl")
    assert not (tmp_path / "c.jsonl.mistakes.json").exists()


def test_check_reports_the_intended_mistakes_as_judged_wrong(imperfect, capsys):
    n = len(json.loads(Path(f"{imperfect}.mistakes.json").read_text())["mistakes"])
    assert main(["demos", "check", str(imperfect)]) == 0
    said = capsys.readouterr().out
    assert said.count("an intended mistake") == n
    assert f"{n} of the {n} intended mistakes (sidecar) are judged wrong and physically sound" in said


@pytest.mark.parametrize("option, value, said", [
    ("--mistakes", "1.5", "is not a share from 0 to 1"),
    ("--mistakes", "-0.1", "is not a share from 0 to 1"),
    ("--mistakes", "some", "is not a number"),
    ("--mistakes", "nan", "is not a share from 0 to 1"),
    ("--noise", "messy", "invalid choice: 'messy'"),
    ("--sizes", "huge", "invalid choice: 'huge'"),
])
def test_bad_option_values_get_a_clear_answer(tmp_path, capsys, option, value, said):
    with pytest.raises(SystemExit) as stop:
        main(["demos", "generate", "--out", str(tmp_path / "x.jsonl"), option, value])
    assert stop.value.code == 2
    assert said in capsys.readouterr().err
    assert not (tmp_path / "x.jsonl").exists()
