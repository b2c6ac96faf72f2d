"""The fixed-offset baselines of Table 1 (the formulas, with distances as parameters)."""

import numpy as np
import pytest

from agent.model.baselines import BASELINES, FixedOffset, ScaledOffset, TowardTarget, baseline_model, horizontal_direction
from agent.core.relations import DEFAULT_RELATIONS
from tests.agent.helpers import table_scene, task

# Helpers' scene: cup (target) at (0.10, -0.10, 0.05), plate at (-0.15, 0.10, 0.01), milk at (0.30, 0.20, 0.10).
PLATE = np.array([-0.15, 0.10, 0.01])
CUP = np.array([0.10, -0.10, 0.05])
TOWARD_CUP = np.array([0.25, -0.20, 0.0]) / np.hypot(0.25, 0.20)
EXPECTED = {
    "right_of": PLATE + [0.20, 0, 0],
    "left_of": PLATE - [0.20, 0, 0],
    "behind": PLATE + [0, 0.20, 0],
    "in_front_of": PLATE - [0, 0.20, 0],
    "on_top_of": PLATE + [0, 0, 0.10],
    "close_to": PLATE + 0.10 * TOWARD_CUP,
    "far_from": PLATE + 0.50 * TOWARD_CUP,
    "closer": PLATE + 0.5 * (CUP - PLATE),
    "farther": PLATE + 2.0 * (CUP - PLATE),
    "other_side": PLATE - (CUP - PLATE),
}


@pytest.mark.parametrize("relation", sorted(EXPECTED))
def test_single_reference_baselines_follow_table_1s_formulas(relation):
    model = baseline_model(relation)
    np.testing.assert_allclose(model.propose(task(relation), 50, np.random.default_rng(0)), [EXPECTED[relation]], atol=1e-12)


def test_between_is_the_mid_point_of_the_references():
    t = task("between", references=("plate", "milk"))
    np.testing.assert_allclose(baseline_model("between").propose(t, 1, np.random.default_rng(0))[0], [0.075, 0.15, 0.055])


def test_among_steps_10_cm_from_the_references_mean_towards_the_target():
    t = task("among", references=("plate", "milk"))
    mean = np.array([0.075, 0.15, 0.055])
    expected = mean + 0.10 * horizontal_direction(CUP - mean)
    np.testing.assert_allclose(baseline_model("among").propose(t, 1, np.random.default_rng(0))[0], expected)


def test_every_one_of_the_twelve_relations_has_a_baseline_and_taught_ones_have_none():
    assert sorted(BASELINES) == sorted(s.id for s in DEFAULT_RELATIONS)
    assert baseline_model("next_to") is None


def test_a_baseline_ranks_every_position_equally():
    scores = baseline_model("right_of").log_density(task("right_of"), np.zeros((4, 3)))
    assert scores.tolist() == [0.0, 0.0, 0.0, 0.0]


def test_direction_uses_the_horizontal_part_and_falls_back_to_plus_x():
    np.testing.assert_allclose(horizontal_direction(np.array([0.0, 2.0, 5.0])), [0, 1, 0])
    np.testing.assert_allclose(horizontal_direction(np.array([0.0, 0.0, 1.0])), [1, 0, 0])


def test_a_target_on_top_of_the_reference_goes_close_to_it_along_plus_x():
    t = task("close_to", table_scene(cup=(-0.15, 0.10)))
    np.testing.assert_allclose(baseline_model("close_to").propose(t, 1, np.random.default_rng(0))[0], PLATE + [0.10, 0, 0])


def test_distances_are_parameters():
    t = task("right_of")
    np.testing.assert_allclose(FixedOffset("right_of", (1, 0, 0), 0.3).propose(t, 1, None)[0], PLATE + [0.3, 0, 0])
    np.testing.assert_allclose(TowardTarget("close_to", 0.2).propose(t, 1, None)[0], PLATE + 0.2 * TOWARD_CUP)
    np.testing.assert_allclose(ScaledOffset("closer", 0.25).propose(t, 1, None)[0], PLATE + 0.25 * (CUP - PLATE))
