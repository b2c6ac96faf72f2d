"""The default learner's planner: density order with early stop, redraw-and-retry, typicality gate."""

import numpy as np

from agent.core.ports import CandidateCheck, Reason
from agent.model.learning import PlanningConfig
from agent.model.placement import INSUFFICIENT_MODEL, OK, UNTYPICAL, plan
from tests.agent.test_placement import TASK


class LineModel:
    """Proposes points along x, denser near 0; typical within |x| <= limit; records the draws asked
    for (a spread, or "within" for a draw evenly over the typical region)."""

    def __init__(self, planning, limit=1.0):
        self.planning, self.limit, self.spreads = planning, limit, []

    def propose(self, task, n, rng, spread=1.0):
        self.spreads.append(spread)
        x = np.linspace(-1, 1, n) * spread
        return np.column_stack([x, np.zeros(n), np.zeros(n)])

    def log_density(self, task, positions):
        return -np.abs(np.asarray(positions)[:, 0])

    def typical(self, task, positions, level):
        return np.abs(np.asarray(positions)[:, 0]) <= self.limit

    def propose_scored(self, task, n, rng, spread=1.0, within=None):
        if within is None:
            positions = self.propose(task, n, rng, spread)
        else:
            self.spreads.append("within")
            positions = np.column_stack([np.linspace(-self.limit, self.limit, n), np.zeros(n), np.zeros(n)])
        return positions, self.log_density(task, positions)

    def assess(self, task, positions, level):
        typical = np.ones(len(positions), bool) if level is None else self.typical(task, positions, level)
        return self.log_density(task, positions), typical

    def accepts(self, task, positions, tolerance=0.0):
        return np.abs(np.asarray(positions)[:, 0]) <= self.limit + tolerance

    def agrees(self, task):
        return True


class XChecker:
    """Feasible where x >= x_min; counts how many candidates it was asked about."""

    def __init__(self, x_min):
        self.x_min, self.checked = x_min, 0

    def check(self, task, positions):
        self.checked += len(positions)
        reasons = [Reason.OK if p[0] >= self.x_min else Reason.COLLISION for p in positions]
        return CandidateCheck(np.array(positions, float), reasons)


def run(model, checker, n=200):
    return plan(TASK, model, checker, n, np.random.default_rng(0))


def test_the_densest_feasible_candidate_is_chosen_and_the_rest_are_not_checked():
    checker = XChecker(0.0)
    result = run(LineModel(PlanningConfig()), checker)
    assert result.status == OK and abs(result.position[0]) < 0.01
    assert checker.checked == 16 and len(result.candidates) == 16 == len(result.reasons)


def test_when_nothing_is_feasible_it_widens_and_retries():
    model = LineModel(PlanningConfig(retries=3, growth=1.25), limit=2.0)
    result = run(model, XChecker(1.2))
    assert result.status == OK and result.position[0] >= 1.2
    assert model.spreads == [1.0, 1.25]


def test_redraw_typical_redraws_evenly_over_the_typical_region():
    model = LineModel(PlanningConfig(retries=3, redraw="typical"), limit=2.0)
    result = run(model, XChecker(1.2))
    assert result.status == OK and 1.2 <= result.position[0] <= 2.0
    assert model.spreads == [1.0, "within"]


def test_without_a_gate_even_typical_redraws_widen():
    model = LineModel(PlanningConfig(retries=3, gate=None, redraw="typical"), limit=2.0)
    run(model, XChecker(5.0), n=20)
    assert model.spreads == [1.0, 1.25, 1.25**2, 1.25**3]


def test_nothing_feasible_after_every_retry_is_an_insufficient_model_with_every_reason():
    model = LineModel(PlanningConfig(retries=3))
    result = run(model, XChecker(5.0), n=20)
    assert result.status == INSUFFICIENT_MODEL and len(model.spreads) == 4
    assert len(result.reasons) == 80 and set(result.reasons) == {Reason.COLLISION}


def test_feasible_but_untypical_candidates_make_the_robot_ask_after_every_retry():
    model = LineModel(PlanningConfig(retries=3), limit=0.5)
    result = run(model, XChecker(0.6))
    assert result.status == UNTYPICAL and result.position is None and Reason.OK in result.reasons
    assert len(model.spreads) == 4  # a redraw may hold a typical candidate the first one missed


def test_without_retry_untypical_the_first_feasible_round_decides():
    model = LineModel(PlanningConfig(retry_untypical=False), limit=0.5)
    assert run(model, XChecker(0.6)).status == UNTYPICAL
    assert model.spreads == [1.0]


def test_chunks_grow_until_one_holds_a_feasible_candidate_and_the_densest_of_it_wins():
    class Calls(XChecker):
        sizes: list = []

        def check(self, task, positions):
            self.sizes.append(len(positions))
            return super().check(task, positions)

    checker = Calls(0.5)
    result = run(LineModel(PlanningConfig(first_chunk=16, chunk_growth=4)), checker)
    assert checker.sizes == [16, 64, 120]  # |x| >= 0.5 ranks 100th of 200 by density
    assert result.status == OK and 0.5 <= result.position[0] < 0.51


def test_always_place_skips_the_gate():
    result = run(LineModel(PlanningConfig(gate=None), limit=0.5), XChecker(0.6))
    assert result.status == OK and result.position[0] >= 0.6


def test_a_budget_caps_the_candidates_checked_over_all_rounds():
    checker = XChecker(5.0)
    result = run(LineModel(PlanningConfig(retries=3, budget=250)), checker)
    assert result.status == INSUFFICIENT_MODEL and checker.checked == 250


def test_only_feasible_candidates_are_scored():
    result = run(LineModel(PlanningConfig()), XChecker(0.5))
    feasible = np.array([r is Reason.OK for r in result.reasons])
    assert result.status == OK and feasible.any() and not feasible.all()
    assert np.isnan(result.scores[~feasible]).all() and np.isfinite(result.scores[feasible]).all()
