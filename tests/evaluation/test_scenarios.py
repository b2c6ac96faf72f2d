"""The learning-scenario loop (paper §5.1), run on test doubles of the memory, planner and checker."""

from __future__ import annotations

import pytest

from agent.evaluation.scenarios import (
    EvaluationConfig,
    evaluate,
    group_by_relation,
    plan_rng,
    results_part,
    stable_key,
    task_order,
)
from agent.evaluation.report import validate_report

from .doubles import demo, make_double_parts

REF_X = (-0.2, 0.0, 0.05, 0.12, 0.2, -0.1)
"""With the wall at x = 0.3 the tasks whose plate stands at 0.12 or 0.2 can rarely be solved."""


def demos(relation: str = "right_of", dx: float = 0.2):
    return [demo(i, relation, dx, x) for i, x in enumerate(REF_X)]


def run(ds=None, **kw):
    config = EvaluationConfig(**({"repetitions": 3, "candidates": 8} | kw))
    return evaluate(demos() if ds is None else ds, config, make_double_parts).to_dict()


def repetitions(report, relation="right_of"):
    return report["relations"][relation]["repetitions"]


def test_before_the_first_interaction_no_task_is_solved():
    for rep in repetitions(run()):
        first = rep["interactions"][0]
        assert first["demonstrations"] == 0
        assert all(o == {"solved": False, "position": None, "correct": None} for o in first["tasks"].values())


def test_the_first_interaction_always_brings_a_demonstration():
    assert all(rep["interactions"][1]["demonstrations"] == 1 for rep in repetitions(run()))


def test_a_demonstration_is_given_exactly_when_the_attempt_fails():
    for rep in repetitions(run()):
        its = rep["interactions"]
        for k in range(1, len(its)):
            task = rep["order"][k - 1]
            failed = not its[k - 1]["tasks"][task]["solved"]
            assert its[k]["demonstrated"] is failed
            assert its[k]["demonstrations"] == its[k - 1]["demonstrations"] + failed


def test_an_interaction_without_a_demonstration_leaves_the_evaluation_unchanged():
    for rep in repetitions(run()):
        its = rep["interactions"]
        for k in range(1, len(its)):
            if not its[k]["demonstrated"]:
                assert its[k]["tasks"] == its[k - 1]["tasks"]


def test_every_interaction_evaluates_all_tasks_of_the_relation():
    report = run()
    ids = {d.id for d in demos()}
    for rep in repetitions(report):
        assert sorted(rep["order"]) == sorted(ids)
        assert len(rep["interactions"]) == len(ids) + 1
        assert all(set(it["tasks"]) == ids for it in rep["interactions"])


def test_the_report_validates():
    assert validate_report(run()) == []


def test_positions_are_rounded_to_a_micrometre():
    for rep in repetitions(run()):
        for it in rep["interactions"]:
            for o in it["tasks"].values():
                if o["solved"]:
                    assert all(round(v, 6) == v for v in o["position"])


def test_the_judge_is_asked_only_about_solved_tasks():
    for rep in repetitions(run()):
        for it in rep["interactions"]:
            for o in it["tasks"].values():
                assert (o["correct"] is None) == (not o["solved"])


def test_the_same_seed_reproduces_the_report():
    assert results_part(run(seed=3)) == results_part(run(seed=3))


def test_another_seed_shuffles_the_tasks_differently():
    orders = lambda r: [rep["order"] for rep in repetitions(r)]  # noqa: E731
    assert orders(run(seed=0)) != orders(run(seed=1))


def test_mode_and_workers_are_recorded_outside_the_results():
    report = run(mode="batch")
    assert report["run"]["mode"] == "batch" and "mode" not in report["config"]
    assert set(report["run"]["plans"]) == {"count", "median_ms", "p95_ms"}


def test_the_baseline_is_evaluated_once_on_all_tasks():
    base = run()["relations"]["right_of"]["baseline"]
    assert set(base["tasks"]) == {d.id for d in demos()}


def test_a_relation_without_a_baseline_reports_null():
    report = run(demos("next_to"))
    assert report["relations"]["next_to"]["baseline"] is None
    assert validate_report(report) == []


def test_relations_are_evaluated_in_the_order_asked():
    ds = demos("left_of", -0.2) + demos("right_of")
    assert list(run(ds, relations=("right_of", "left_of"))["relations"]) == ["right_of", "left_of"]
    assert list(run(ds)["relations"]) == ["left_of", "right_of"]


def test_asking_for_a_relation_the_file_lacks_is_an_error():
    with pytest.raises(ValueError, match="between"):
        group_by_relation(demos(), ["between"])


def test_task_order_is_a_seeded_permutation():
    ids = [f"t{i}" for i in range(10)]
    order = task_order(0, "right_of", 4, ids)
    assert sorted(order) == ids
    assert order == task_order(0, "right_of", 4, ids)
    assert order != task_order(0, "right_of", 5, ids)


def test_stable_key_does_not_depend_on_the_process():
    assert stable_key("right_of") == int.from_bytes(bytes.fromhex(
        __import__("hashlib").sha256(b"right_of").hexdigest())[:8], "little")


def test_plan_rng_depends_on_every_part_of_its_key():
    draw = lambda *key: plan_rng(*key).random()  # noqa: E731
    base = draw(0, "right_of", 0, 1, "t1")
    assert base == draw(0, "right_of", 0, 1, "t1")
    for other in [(1, "right_of", 0, 1, "t1"), (0, "left_of", 0, 1, "t1"), (0, "right_of", 1, 1, "t1"),
                  (0, "right_of", 0, 2, "t1"), (0, "right_of", 0, 1, "t2")]:
        assert draw(*other) != base


def test_progress_is_reported_for_every_unit():
    calls = []
    evaluate(demos(), EvaluationConfig(repetitions=2, candidates=4), make_double_parts,
             progress=lambda done, total: calls.append((done, total)))
    assert calls[0] == (0, 3) and calls[-1] == (3, 3)


def test_a_process_pool_gives_the_same_report_as_one_process():
    ds = demos("left_of", -0.2) + demos("right_of")
    assert results_part(run(ds, workers=2)) == results_part(run(ds, workers=1))
