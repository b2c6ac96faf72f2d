"""The evaluation end to end on the real memory, model, planner, pybullet feasibility and judge."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main
from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.evaluation.scenarios import EvaluationConfig, evaluate, results_part
from agent.core.formats import read_demonstrations
from agent.evaluation.report import validate_report

UNCATALOGUED = Path(__file__).parent / "data" / "uncatalogued.jsonl"
"""Hand-made: a stapler put to the right of a teapot; neither is in the object catalogue."""

SMALL = dict(relations=("right_of", "between"), repetitions=2, candidates=20, seed=0)


@pytest.fixture(scope="module")
def demos():
    return read_demonstrations(DEFAULT_DEMOS)


@pytest.fixture(scope="module")
def report(demos):
    return evaluate(demos, EvaluationConfig(**SMALL, workers=1), make_sim_parts).to_dict()


def test_a_small_scenario_gives_a_valid_report(report):
    assert validate_report(report) == []
    assert list(report["relations"]) == ["right_of", "between"]
    assert all(len(r["repetitions"]) == 2 for r in report["relations"].values())


def test_the_robot_learns_from_the_first_demonstration(report):
    for rel, s in report["summary"]["relations"].items():
        assert s["demonstrations"]["mean"][1] == 1.0
        assert s["all"]["mean"][0] == 0.0 and s["all"]["mean"][-1] > 0.0, rel


def test_the_baselines_are_checked_for_feasibility_too(report):
    for rel in SMALL["relations"]:
        tasks = report["relations"][rel]["baseline"]["tasks"]
        assert len(tasks) == 10 and all(isinstance(o["solved"], bool) for o in tasks.values())


def test_batch_learning_gives_the_identical_report(demos, report):
    batch = evaluate(demos, EvaluationConfig(**SMALL, mode="batch", workers=1), make_sim_parts).to_dict()
    assert batch["run"]["mode"] == "batch"
    assert results_part(batch) == results_part(report)


def test_the_same_seed_reproduces_the_report_in_two_processes(demos, report):
    again = evaluate(demos, EvaluationConfig(**SMALL, workers=2), make_sim_parts).to_dict()
    assert again["run"]["workers"] == 2
    assert results_part(again) == results_part(report)


def test_a_hand_made_file_with_uncatalogued_objects_evaluates(tmp_path):
    code = main(["evaluate", "--demos", str(UNCATALOGUED), "--repetitions", "2", "--candidates", "30",
                 "--workers", "1", "--out", str(tmp_path)])
    assert code == 0
    assert {p.name for p in tmp_path.iterdir()} == {"report.json", "summary.md", "aggregate.png", "relations.png"}
    report = json.loads((tmp_path / "report.json").read_text())
    assert validate_report(report) == []
    demos = {d.id: d for d in read_demonstrations(UNCATALOGUED)}
    for rep in report["relations"]["right_of"]["repetitions"]:
        # ample free space: one demonstration teaches all three tasks, placed right of the teapot
        assert rep["interactions"][-1]["demonstrations"] == 1
        for tid, o in rep["interactions"][1]["tasks"].items():
            assert o["solved"] and o["correct"], (tid, o)
            teapot = demos[tid].scene.get("teapot")
            assert o["position"][0] > teapot.position[0] + teapot.size[0] / 2


def test_asking_for_a_relation_the_file_lacks_is_a_clear_error(tmp_path, capsys):
    code = main(["evaluate", "--demos", str(UNCATALOGUED), "--relations", "between", "--workers", "1",
                 "--out", str(tmp_path)])
    assert code == 2
    assert "no demonstrations of between" in capsys.readouterr().err


def test_a_negative_seed_is_a_clear_error_about_the_seed_not_the_file(tmp_path, capsys):
    code = main(["evaluate", "--demos", str(UNCATALOGUED), "--seed", "-1", "--workers", "1", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "--seed" in err and "uncatalogued" not in err
    assert not (tmp_path / "report.json").exists()


def test_a_relation_learned_under_a_new_name_evaluates_without_a_baseline(tmp_path):
    renamed = tmp_path / "next_to.jsonl"
    renamed.write_text(UNCATALOGUED.read_text().replace('"right_of"', '"next_to"'))
    report = evaluate(read_demonstrations(renamed), EvaluationConfig(repetitions=1, candidates=30), make_sim_parts).to_dict()
    assert validate_report(report) == []
    entry = report["relations"]["next_to"]
    assert entry["baseline"] is None
    after_one = entry["repetitions"][0]["interactions"][1]["tasks"].values()
    assert all(o["solved"] for o in after_one)
    assert report["summary"]["relations"]["next_to"]["all_correct"]["mean"][1] == 0.0  # the person has no sense of it
