"""The planner: sample, check feasibility, rank by density, pick the best feasible candidate."""

import numpy as np
import pytest

from agent.model.placement import Plan, plan
from agent.core.ports import CandidateCheck, Reason
from agent.core.world import Scene, SceneObject, Task

PLATE = SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, -0.05, 0.01))
CUP = SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, -0.2, 0.05))
TASK = Task(Scene((PLATE, CUP)), "right_of", "cup", ("plate",))


@pytest.fixture(scope="module")
def world():
    from sim import PybulletWorld

    with PybulletWorld() as w:
        yield w


class FixedModel:
    """Test double of a PlacementModel: proposes given points, prefers those near `best`."""

    planning = None  # the paper's one round

    def __init__(self, points, best):
        self.points, self.best = np.asarray(points, float), np.asarray(best, float)
        self.asked, self.scored = None, None

    def propose(self, task, n, rng):
        self.asked = n
        return self.points[:n]

    def log_density(self, task, positions):
        self.scored = np.array(positions)
        return -np.linalg.norm(positions[:, :2] - self.best[:2], axis=1)

    def accepts(self, task, positions, tolerance=0.0):
        return np.linalg.norm(np.asarray(positions)[:, :2] - self.best[:2], axis=1) <= 0.05 + tolerance


class ListChecker:
    """Test double of the FeasibilityChecker port: fixed verdicts, resting z = 0.05."""

    def __init__(self, reasons):
        self.reasons = reasons

    def check(self, task, positions):
        rest = np.array(positions, float)
        rest[:, 2] = 0.05
        return CandidateCheck(rest, list(self.reasons))


def test_no_model_means_no_plan_and_no_candidates():
    result = plan(TASK, None, ListChecker([]), 50, np.random.default_rng(0))
    assert result.status == "no_model" and not result.ok
    assert result.candidates.shape == (0, 3) and result.scores.shape == (0,) and result.best is None


def test_the_densest_feasible_candidate_wins(world):
    # the model likes (0, -0.05) most: on the plate (collision), then 0.12 right (too close), then 0.2 right
    model = FixedModel([[0.30, -0.05, 0], [0.0, -0.05, 0], [0.20, -0.05, 0], [0.13, -0.05, 0]], best=(0.0, -0.05))
    result = plan(TASK, model, world, 4, np.random.default_rng(0))
    assert result.ok and result.best == 2
    assert result.reasons == [Reason.OK, Reason.COLLISION, Reason.OK, Reason.COLLISION]
    np.testing.assert_allclose(result.position, (0.20, -0.05, 0.05))


def test_ties_go_to_the_lowest_index():
    model = FixedModel([[0.3, 0.1, 0], [0.3, -0.1, 0], [0.3, 0.1, 0]], best=(0.3, 0.0))
    result = plan(TASK, model, ListChecker([Reason.COLLISION, Reason.OK, Reason.OK]), 3, np.random.default_rng(0))
    assert result.best == 1


def test_no_feasible_candidate_means_insufficient_model_with_every_reason_kept():
    reasons = [Reason.COLLISION, Reason.OFF_TABLE, Reason.UNREACHABLE]
    model = FixedModel([[0.3, 0, 0], [0.6, 0, 0], [0.3, 0.3, 0]], best=(0.3, 0.0))
    result = plan(TASK, model, ListChecker(reasons), 3, np.random.default_rng(0))
    assert result.status == "insufficient_model" and result.position is None and result.best is None
    assert result.reasons == reasons and result.candidates.shape == (3, 3) and result.scores.shape == (3,)


def test_candidates_are_scored_where_they_would_rest():
    model = FixedModel([[0.3, 0.0, 0.9]], best=(0.3, 0.0))
    result = plan(TASK, model, ListChecker([Reason.OK]), 1, np.random.default_rng(0))
    assert model.scored[0, 2] == 0.05 and result.candidates[0, 2] == 0.05


def test_the_planner_asks_the_model_for_n_candidates():
    model = FixedModel(np.zeros((60, 3)), best=(0, 0))
    plan(TASK, model, ListChecker([Reason.OK] * 7), 7, np.random.default_rng(0))
    assert model.asked == 7


def test_nan_scores_never_win():
    class NanModel(FixedModel):
        def log_density(self, task, positions):
            return np.array([np.nan, -5.0])

    result = plan(TASK, NanModel([[0.3, 0, 0], [0.3, 0.1, 0]], (0, 0)), ListChecker([Reason.OK, Reason.OK]), 2, np.random.default_rng(0))
    assert result.best == 1


def test_a_plan_without_a_generator_is_refused():
    with pytest.raises(ValueError):
        plan(TASK, FixedModel([[0.3, 0, 0]], (0, 0)), ListChecker([Reason.OK]), 1, None)


def test_plan_is_a_frozen_value():
    result = plan(TASK, None, ListChecker([]), 1, np.random.default_rng(0))
    assert isinstance(result, Plan)
    with pytest.raises(AttributeError):
        result.status = "ok"


def test_with_the_learned_model_plans_are_feasible_reproducible_and_mostly_right(world):
    from pathlib import Path

    from agent.core.formats import read_demonstrations
    from agent.model.learning import LearnedModel, fit_demonstrations
    from agent.core.relations import RelationRegistry
    from sim.person import SimulatedPerson

    spec = RelationRegistry()["right_of"]
    data = Path(__file__).resolve().parents[2] / "data" / "demos.jsonl"
    demos = [d for d in read_demonstrations(data) if d.relation == "right_of"]
    model = LearnedModel(fit_demonstrations(demos, spec), spec)
    person, right = SimulatedPerson(), 0
    for i, demo in enumerate(demos):
        first = plan(demo.task, model, world, 50, np.random.default_rng(i))
        again = plan(demo.task, model, world, 50, np.random.default_rng(i))
        np.testing.assert_array_equal(first.candidates, again.candidates)
        if first.ok:
            assert world.check(demo.task, first.position[None]).reasons == [Reason.OK]
            assert first.scores[first.best] == first.scores[first.feasible].max()
            right += person.judge(demo.task, first.position)
    assert right >= 7


def test_with_degree_small_the_accepted_candidate_that_moves_the_target_least_wins():
    # "a bit closer": the cup stands at (-0.3, -0.2); of the accepted (within 5 cm of the mode)
    # the one nearest the cup wins, not the densest; an unaccepted nearer one does not.
    model = FixedModel([[0.0, 0.0, 0], [-0.03, -0.04, 0], [-0.2, -0.15, 0]], best=(0.0, 0.0))
    small = Task(TASK.scene, "closer", "cup", ("plate",), degree="small")
    checker = ListChecker([Reason.OK] * 3)
    assert plan(small, model, checker, 3, np.random.default_rng(0)).best == 1
    assert plan(Task(TASK.scene, "closer", "cup", ("plate",)), model, checker, 3, np.random.default_rng(0)).best == 0
