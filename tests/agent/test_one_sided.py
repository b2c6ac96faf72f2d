"""One-sided radii: "far from" is at least the demonstrated distance, "closer" at least that much closer."""

from dataclasses import replace

import numpy as np
import pytest

from agent.core.relations import RelationRegistry, parse_definitions, radius_side
from agent.model.learning import LEARNERS, LearnedModel, fit_demonstrations
from agent.model.predictive import Predictive
from tests.agent.helpers import demo, task

REL = RelationRegistry()
TWO_SIDED = replace(LEARNERS["default"], one_sided=())
ONE_SIDED = replace(LEARNERS["default"], one_sided=("far_from", "closer", "farther", "close_to"))
FAR_DEMOS = [demo("far_from", (0.30, 0.10), "far_from-001"), demo("far_from", (0.31, 0.12), "far_from-002"),
             demo("far_from", (0.29, 0.08), "far_from-003")]  # 44-46 cm right of the plate at (-0.15, 0.10)


def far_model(config):
    return LearnedModel(fit_demonstrations(FAR_DEMOS, REL["far_from"], config), REL["far_from"], config)


def at(x: float, y: float = 0.10) -> np.ndarray:
    return np.array([[x, y, 0.05]])


def test_the_records_say_which_way_more_radius_is_still_the_relation():
    sides = {r: radius_side(r) for r in ("far_from", "farther", "close_to", "closer", "right_of", "between")}
    assert sides == {"far_from": 1, "farther": 1, "close_to": -1, "closer": -1, "right_of": 0, "between": 0}


def test_a_relation_taught_at_run_time_has_an_exact_radius():
    assert radius_side("beside") == 0


def test_a_record_with_an_unknown_radius_side_is_refused_by_name():
    record = {"phrase": "near", "references": [1, 1], "frame": "toward_target", "judge": {"rule": "close_to"},
              "radius": "roughly"}
    with pytest.raises(ValueError, match="relation 'near': radius must be one of"):
        parse_definitions({"near": record})


def test_far_from_accepts_a_candidate_farther_than_every_demonstration():
    assert far_model(ONE_SIDED).accepts(task("far_from"), at(0.60)).all()


def test_far_from_two_sided_refuses_that_candidate():
    assert not far_model(TWO_SIDED).accepts(task("far_from"), at(0.60)).any()


def test_far_from_still_refuses_a_candidate_nearer_than_the_demonstrations():
    assert not far_model(ONE_SIDED).accepts(task("far_from"), at(0.00)).any()


def test_the_gate_and_accepts_are_the_same_test_on_the_open_side():
    model, t = far_model(ONE_SIDED), task("far_from")
    points = np.vstack([at(x) for x in np.linspace(-0.05, 0.70, 16)])
    _, typical = model.assess(t, points, model.level)
    np.testing.assert_array_equal(typical, model.accepts(t, points))


def test_beyond_the_mean_on_the_open_side_the_radius_costs_nothing():
    p = Predictive(np.array([0.3, 0.0]), np.diag([0.01, 0.01]), 0.0, 10.0, open_side=1)
    d = p.squared_distance(np.array([[0.3, 0.0, 0.0], [0.9, 0.0, 0.0], [0.2, 0.0, 0.0]]))
    assert d == pytest.approx([0.0, 0.0, 1.0])


def test_a_shifted_ranking_prefers_the_safe_side_without_moving_the_region():
    plain = Predictive(np.array([0.3, 0.0]), np.diag([0.01, 0.01]), 0.0, 10.0, open_side=-1)
    shifted = replace(plain, shift=2.0)
    coords = np.array([[0.3, 0.0, 0.0], [0.1, 0.0, 0.0]])
    assert shifted.logpdf(coords)[1] > shifted.logpdf(coords)[0]
    np.testing.assert_array_equal(shifted.squared_distance(coords), plain.squared_distance(coords))


def test_on_the_closed_side_the_region_ends_sooner_by_the_closed_scale():
    p = Predictive(np.array([0.3, 0.0]), np.diag([0.01, 0.01]), 0.0, 10.0, open_side=1, closed_scale=1.5)
    assert p.squared_distance(np.array([[0.2, 0.0, 0.0]])) == pytest.approx([2.25])


def test_the_closed_scale_does_not_move_the_ranking():
    plain = Predictive(np.array([0.3, 0.0]), np.diag([0.01, 0.01]), 0.0, 10.0, open_side=1)
    scaled = replace(plain, closed_scale=1.5)
    coords = np.array([[0.2, 0.0, 0.0], [0.35, 0.0, 0.0]])
    np.testing.assert_allclose(scaled.logpdf(coords), plain.logpdf(coords))


def test_a_closed_scale_below_one_is_refused():
    with pytest.raises(ValueError, match="one_sided_closed must be >= 1"):
        replace(LEARNERS["default"], one_sided_closed=0.5)
