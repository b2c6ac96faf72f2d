"""One criterion (issue 25): "is X right of Y?" is answered by the test the robot places by.

The committed demonstrations teach each relation (its first K), the planner places the others
(the real pybullet world's feasibility check), and the holds-test is asked about the target
where the planner put it: it must say yes, also a little off (the arm's settling).
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from agent.core.formats import read_demonstrations
from agent.core.paths import data_dir
from agent.core.ports import Reason
from agent.core.relations import RelationRegistry
from agent.core.world import Demonstration, Task
from agent.dialogue.checking import SETTLING, holds
from agent.dialogue.reasons import why_untypical
from agent.dialogue.replies import render
from agent.model.learning import LearnedModel, fit_demonstrations, learner_config
from agent.model.placement import plan
from sim import PybulletWorld, SimConfig

RELATIONS = RelationRegistry()


@pytest.fixture(scope="module")
def world():
    w = PybulletWorld(SimConfig())
    w.setup()
    yield w
    w.shutdown()


def by_relation() -> dict[str, list[Demonstration]]:
    out: dict[str, list[Demonstration]] = defaultdict(list)
    for d in read_demonstrations(data_dir() / "demos.jsonl"):
        out[d.relation].append(d)
    return out


DEMOS = by_relation()


def model_of(shown: list[Demonstration], learner: str = "default") -> LearnedModel:
    spec, config = RELATIONS[shown[0].relation], learner_config(learner)
    return LearnedModel(fit_demonstrations(shown, spec, config), spec, config)


def placed(task: Task, position: np.ndarray) -> Task:
    """The task's scene with the target where the robot put it (the holds-question's scene)."""
    p = [float(v) for v in position]
    return Task(task.scene.with_pose(task.target, (p[0], p[1], p[2])), task.relation, task.target, task.references)


@pytest.mark.parametrize("relation", sorted(DEMOS))
def test_what_the_planner_places_the_holds_test_calls_an_instance(relation: str, world: PybulletWorld) -> None:
    checked = 0
    for k in (1, 2, 3):
        shown = DEMOS[relation][:k]
        model = model_of(shown)
        for seed, d in enumerate(DEMOS[relation][k:]):
            result = plan(d.task, model, world, 1000, np.random.default_rng(seed))
            if not result.ok or result.position is None:
                continue
            checked += 1
            start = d.task.scene.position(d.target)
            assert model.accepts(d.task, result.position[None, :])[0]
            assert holds(model, placed(d.task, result.position), shown, start=start) is True
    assert checked >= 10  # the property was exercised


@pytest.mark.parametrize("relation", ["right_of", "close_to", "between", "on_top_of", "closer"])
def test_an_object_that_settled_within_the_tolerance_still_holds(relation: str, world: PybulletWorld) -> None:
    rng = np.random.default_rng(3)
    shown = DEMOS[relation][:2]
    model = model_of(shown)
    for d in DEMOS[relation][2:]:
        result = plan(d.task, model, world, 1000, np.random.default_rng(0))
        if not result.ok or result.position is None:
            continue
        for _ in range(20):
            u = rng.normal(size=3)
            settled = result.position + 0.9 * SETTLING * u / np.linalg.norm(u)
            assert holds(model, placed(d.task, settled), shown, start=d.task.scene.position(d.target)) is True


def test_a_target_far_from_the_demonstrations_does_not_hold() -> None:
    shown = DEMOS["right_of"][:3]
    d = DEMOS["right_of"][3]
    reference = d.task.scene.position(d.references[0])
    assert holds(model_of(shown), placed(d.task, reference - [0.25, 0.0, 0.0]), shown) is False


def test_the_tolerance_is_the_arms_place_tolerance() -> None:
    """An execution the world reports ok ended within SimConfig.place_tolerance of the plan."""
    assert SETTLING >= SimConfig().place_tolerance


def test_the_default_learner_judges_from_one_demonstration_as_it_places_from_one() -> None:
    shown = DEMOS["right_of"][:1]
    assert holds(model_of(shown), shown[0].task, shown) is not None


def test_the_paper_learner_waits_for_two_demonstrations_and_then_judges_by_its_own_region() -> None:
    shown = DEMOS["right_of"][:2]
    assert holds(model_of(shown[:1], "paper"), shown[0].task, shown[:1]) is None
    model = model_of(shown, "paper")
    for d in shown:  # each demonstration, in its own scene, lies inside the paper's MLE region
        assert holds(model, placed(d.task, d.target_final_position), shown) is True


def test_no_demonstrations_cannot_be_judged() -> None:
    shown = DEMOS["right_of"][:1]
    assert holds(model_of(shown), shown[0].task, []) is None


def test_the_untypical_reply_names_what_stops_the_places_the_model_accepts() -> None:
    d = DEMOS["right_of"][0]
    candidates = np.array([[0.1, 0.0, 0.05], [0.2, 0.0, 0.05], [0.4, 0.3, 0.05]])
    reasons = [Reason.COLLISION, Reason.COLLISION, Reason.OK]
    key, fields = why_untypical(d.task, candidates, reasons, np.array([True, True, False]))
    assert key == "untypical_collision" and fields["other"] in d.task.scene.names
    sentence = render("untypical", target="cup", phrase="to the right of", references="the plate",
                      why=render(key, **fields))
    assert sentence.startswith("I found places I can reach, but none I would call to the right of the plate by what "
                               "you showed me: the places that look like it collide with the ")
    assert sentence.endswith(". Can you show me?")


def test_the_untypical_reply_says_so_when_no_place_the_model_accepts_was_found() -> None:
    d = DEMOS["right_of"][0]
    key, _ = why_untypical(d.task, np.zeros((2, 3)), [Reason.OK, Reason.OFF_TABLE], np.array([False, False]))
    assert render(key) == "the free ones don't look like what you showed me"
