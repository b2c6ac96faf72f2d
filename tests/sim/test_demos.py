"""`spatial-teach demos`: generated demonstrations are reproducible, judged correct and feasible."""

import json
from collections import Counter
from pathlib import Path

import pytest

from app.cli import main
from agent.core.formats import read_demonstrations
from agent.core.relations import RelationRegistry
from agent.core.world import SceneObject
from sim.demos import TASK_CONDITIONS, DemoValidator, command_text, generate
from sim.person import SimulatedPerson

DATA = Path(__file__).resolve().parents[2] / "data" / "demos.jsonl"
REGISTRY = RelationRegistry()


@pytest.fixture(scope="module")
def validator():
    v = DemoValidator.create(SimulatedPerson())
    yield v
    v.close()


def test_commands_read_as_english():
    assert command_text(REGISTRY["right_of"], "cup", ["plate"]) == "Put the cup to the right of the plate."
    assert command_text(REGISTRY["between"], "cup", ["milk", "bowl"]) == "Put the cup between the milk and the bowl."
    assert command_text(REGISTRY["among"], "cup", ["a", "b", "c"]) == "Put the cup among the a, the b and the c."
    assert command_text(REGISTRY["other_side"], "tea", ["jar"]) == "Put the tea on the other side of the jar."


def test_the_records_task_conditions_say_which_tasks_are_worth_demonstrating():
    plate = SceneObject("plate", "cylinder", (0.22, 0.22, 0.02), (0.0, 0.0, 0.01))
    ball = SceneObject("ball", "sphere", (0.3, 0.3, 0.3), (0.0, 0.0, 0.15))
    cup = SceneObject("cup", "cylinder", (0.08, 0.08, 0.1), (0.2, 0.0, 0.05))
    holds = TASK_CONDITIONS
    assert holds["min_distance"](cup, [plate], 0.15) and not holds["min_distance"](cup, [plate], 0.25)
    assert holds["max_distance"](cup, [plate], 0.30) and not holds["max_distance"](cup, [plate], 0.1)
    assert holds["support_ratio"](cup, [plate], 0.8) and not holds["support_ratio"](cup, [ball], 0.8)
    assert not holds["min_gap"](cup, [plate], 0.10)  # 5 cm apart: already close to it


def test_the_same_seed_gives_the_same_demonstrations(world):
    specs = [REGISTRY["close_to"], REGISTRY["between"]]
    a = generate(per_relation=2, seed=3, relations=specs, world=world)
    b = generate(per_relation=2, seed=3, relations=specs, world=world)
    assert a == b
    assert [d.id for d in a] == ["close_to-000", "close_to-001", "between-000", "between-001"]
    assert generate(per_relation=2, seed=4, relations=specs, world=world) != a


def test_a_relation_generated_alone_equals_the_same_relation_generated_with_others(world):
    together = generate(per_relation=1, seed=0, relations=[REGISTRY["closer"], REGISTRY["among"]], world=world)
    alone = generate(per_relation=1, seed=0, relations=[REGISTRY["among"]], world=world)
    assert together[1:] == alone


def test_committed_dataset_has_ten_of_each_relation():
    demos = read_demonstrations(DATA)
    assert Counter(d.relation for d in demos) == {s.id: 10 for s in REGISTRY}
    assert all(len(d.scene) >= 4 and any(not o.active for o in d.scene) for d in demos)


def test_committed_dataset_is_judged_correct_and_feasible(validator):
    problems = {d.id: validator.problem(d) for d in read_demonstrations(DATA)}
    assert {k: v for k, v in problems.items() if v} == {}


def test_generate_command_writes_checked_json_lines(tmp_path, capsys):
    out = tmp_path / "d.jsonl"
    assert main(["demos", "generate", "--out", str(out), "--per-relation", "1", "--relations", "on_top_of", "farther"]) == 0
    lines = out.read_text().splitlines()
    assert [json.loads(line)["id"] for line in lines] == ["on_top_of-000", "farther-000"]
    assert "wrote 2 demonstrations" in capsys.readouterr().out
    assert main(["demos", "check", str(out)]) == 0


def test_check_command_reports_a_demonstration_the_person_rejects(tmp_path, capsys):
    line = json.loads(DATA.read_text().splitlines()[0])  # a right_of demonstration
    ref = next(o for o in line["scene"]["objects"] if o["name"] == line["references"][0])
    pose = line["final"][line["target"]]
    pose["position"][0] = ref["position"][0] - 0.3  # now clearly not to the right
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps(line) + "\n")
    assert main(["demos", "check", str(bad)]) == 1
    assert "right_of-000: the judge does not accept" in capsys.readouterr().out


def test_unknown_relation_is_refused_by_the_command(tmp_path, capsys):
    assert main(["demos", "generate", "--out", str(tmp_path / "x.jsonl"), "--relations", "next_to"]) == 1
    assert "unknown relation" in capsys.readouterr().err


def test_an_unwritable_output_is_refused_before_generating(tmp_path, capsys):
    assert main(["demos", "generate", "--out", str(tmp_path / "missing" / "x.jsonl"), "--relations", "right_of"]) == 1
    assert "cannot write" in capsys.readouterr().err


def test_checking_a_missing_file_is_a_sentence_not_a_traceback(tmp_path, capsys):
    assert main(["demos", "check", str(tmp_path / "nothing.jsonl")]) == 1
    assert "cannot read" in capsys.readouterr().err


def test_a_negative_seed_is_refused_in_words(tmp_path, capsys):
    assert main(["demos", "generate", "--out", str(tmp_path / "x.jsonl"), "--seed", "-1"]) == 2
    assert "--seed must be a non-negative integer" in capsys.readouterr().err
