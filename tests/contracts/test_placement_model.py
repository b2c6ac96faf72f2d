"""The PlacementModel port (agent.core.ports): what the planner relies on, for every real model and every double.

Real: the learned model of each learner preset, and each relation's Table 1 baseline. Doubles:
FixedModel (planner tests), OffsetModel (evaluation tests) and LineModel (the search's tests, a
SearchedModel). The planner chooses how to plan from `planning` alone, so a model with a
PlanningConfig must be a SearchedModel; that is checked here rather than with hasattr in the planner.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pytest

from agent.core.planning import PlanningConfig
from agent.core.ports import PlacementModel, SearchedModel
from agent.core.relations import RelationRegistry
from agent.core.world import Task
from agent.model.baselines import BASELINES
from agent.model.learning import LEARNERS, LearnedModel, fit_demonstrations
from agent.model.placement import INSUFFICIENT_MODEL, OK, UNTYPICAL, plan
from tests.agent.helpers import demo, table_scene
from tests.agent.test_placement import FixedModel
from tests.agent.test_search import LineModel
from tests.dialogue.doubles import TableWorld
from tests.evaluation.doubles import OffsetModel

RELATIONS = RelationRegistry()


def task_for(relation: str) -> Task:
    references = ("plate", "milk") if RELATIONS[relation].min_references >= 2 else ("plate",)
    return Task(table_scene(), relation, "cup", references)


def learned(learner: str) -> LearnedModel:
    config = LEARNERS[learner]
    demos = [demo("right_of", xy, f"right_of-{i:03d}") for i, xy in enumerate([(0.05, 0.10), (0.07, 0.12), (0.06, 0.08)], 1)]
    return LearnedModel(fit_demonstrations(demos, RELATIONS["right_of"], config), RELATIONS["right_of"], config)


MODELS: dict[str, tuple[Callable[[], PlacementModel], str]] = {
    **{f"learned {name}": ((lambda name=name: learned(name)), "right_of") for name in LEARNERS},
    **{f"baseline {rid}": ((lambda rid=rid: BASELINES[rid]), rid) for rid in BASELINES},
    "FixedModel double": (lambda: FixedModel([[0.05, 0.1, 0.05], [0.3, 0.3, 0.05]], best=(0.05, 0.1)), "right_of"),
    "OffsetModel double": (lambda: OffsetModel(np.array([0.2, 0.0, 0.0])), "right_of"),
    "LineModel double": (lambda: LineModel(PlanningConfig()), "right_of"),
}


SEARCHED = sorted(name for name, (make, _) in MODELS.items() if make().planning is not None)
"""The models the planner searches: the default learner's and the search's double."""


@pytest.fixture(params=sorted(MODELS))
def case(request: pytest.FixtureRequest) -> tuple[PlacementModel, Task]:
    make, relation = MODELS[request.param]
    return make(), task_for(relation)


@pytest.fixture(params=SEARCHED)
def searched(request: pytest.FixtureRequest) -> tuple[SearchedModel, Task]:
    make, relation = MODELS[request.param]
    model = make()
    assert model.planning is not None
    return model, task_for(relation)  # type: ignore[return-value]  # the port's promise, tested below


def test_planning_is_none_or_a_planning_config(case: tuple[PlacementModel, Task]) -> None:
    model, _ = case
    assert model.planning is None or isinstance(model.planning, PlanningConfig)


def test_proposals_are_between_one_and_n_finite_world_positions(case: tuple[PlacementModel, Task]) -> None:
    model, task = case
    proposed = np.asarray(model.propose(task, 20, np.random.default_rng(0)), float)
    assert proposed.ndim == 2 and proposed.shape[1] == 3 and 1 <= len(proposed) <= 20
    assert np.isfinite(proposed).all()


def test_proposals_depend_only_on_the_generator_given(case: tuple[PlacementModel, Task]) -> None:
    model, task = case
    first = model.propose(task, 20, np.random.default_rng(7))
    again = model.propose(task, 20, np.random.default_rng(7))
    assert np.array_equal(first, again)


def test_every_position_gets_one_score(case: tuple[PlacementModel, Task]) -> None:
    model, task = case
    positions = np.array([[0.05, 0.10, 0.05], [0.3, -0.2, 0.05], [-0.3, 0.2, 0.05]])
    scores = np.asarray(model.log_density(task, positions), float)
    assert scores.shape == (3,) and not np.isposinf(scores).any()


def test_every_model_accepts_or_rejects_each_position(case: tuple[PlacementModel, Task]) -> None:
    model, task = case
    positions = np.array([[0.05, 0.10, 0.05], [0.3, -0.2, 0.05], [-0.3, 0.2, 0.05]])
    accepted = np.asarray(model.accepts(task, positions))
    assert accepted.shape == (3,) and accepted.dtype == bool
    assert (np.asarray(model.accepts(task, positions, 0.05)) >= accepted).all()  # a tolerance only adds


def test_a_searched_models_verdict_at_its_gate_is_its_acceptance(searched: tuple[SearchedModel, Task]) -> None:
    model, task = searched
    positions = np.asarray(model.propose(task, 200, np.random.default_rng(0)), float) * [1.0, 1.0, 1.0]
    positions = np.vstack([positions, positions * [3.0, 3.0, 1.0]])  # some far outside
    if model.planning.gate is not None:
        assert np.array_equal(model.assess(task, positions, model.planning.gate)[1], model.accepts(task, positions))


def test_a_gated_planner_places_only_what_its_model_accepts(searched: tuple[SearchedModel, Task]) -> None:
    model, task = searched
    for seed in range(5):
        result = plan(task, model, TableWorld(scene=task.scene), 200, np.random.default_rng(seed))
        if result.ok and model.planning.gate is not None:
            assert result.position is not None and model.accepts(task, result.position[None, :])[0]


def test_the_models_searched_include_the_default_learner() -> None:
    assert "learned default" in SEARCHED and "learned paper" not in SEARCHED


def test_a_searched_model_scores_its_proposals_as_log_density_does(searched: tuple[SearchedModel, Task]) -> None:
    model, task = searched
    proposed, scores = model.propose_scored(task, 20, np.random.default_rng(0))
    assert np.asarray(proposed).shape == (20, 3) and np.asarray(scores).shape == (20,)
    assert np.allclose(scores, model.log_density(task, np.asarray(proposed)), atol=1e-6)


def test_a_searched_model_assesses_density_and_typicality_in_one_call(searched: tuple[SearchedModel, Task]) -> None:
    model, task = searched
    positions = np.asarray(model.propose(task, 20, np.random.default_rng(0)))
    density, typical = model.assess(task, positions, None)
    assert np.allclose(density, model.log_density(task, positions), atol=1e-6) and np.asarray(typical).all()
    _, gated = model.assess(task, positions, model.planning.gate or 0.995)
    assert np.asarray(gated).shape == (20,) and np.asarray(gated).dtype == bool


def test_a_searched_model_draws_within_a_level_when_asked(searched: tuple[SearchedModel, Task]) -> None:
    model, task = searched
    proposed, _ = model.propose_scored(task, 20, np.random.default_rng(0), within=0.995)
    assert np.asarray(model.assess(task, np.asarray(proposed), 0.995)[1]).all()


def test_the_planner_plans_with_it_and_picks_a_feasible_candidate(case: tuple[PlacementModel, Task]) -> None:
    model, task = case
    result = plan(task, model, TableWorld(scene=task.scene), 50, np.random.default_rng(0))
    assert result.status in (OK, INSUFFICIENT_MODEL, UNTYPICAL)
    assert len(result.candidates) == len(result.scores) == len(result.reasons)
    if result.ok:
        assert result.best is not None and result.feasible[result.best]
        assert result.position is not None and np.array_equal(result.position, result.candidates[result.best])
