"""The default learner: size-aware frame, prior at prediction time, presets, and its memory."""

import math

import numpy as np
import pytest

from agent.core.relations import RelationRegistry
from agent.memory.long_term import LongTermMemory
from agent.model.cylindrical import CylindricalDistribution
from agent.model.frame import FrameConfig, frame_case, frame_for
from agent.model.learning import LEARNERS, LearnedModel, demonstration_coords, learner_config
from agent.model.predictive import Predictive, PriorConfig, chi2_3
from tests.agent.helpers import box, demo, table_scene, task

REL = RelationRegistry()
DEFAULT = LEARNERS["default"]
SIZE_AWARE = FrameConfig(kind="size_aware")


def test_the_paper_preset_is_the_plain_model_config():
    assert learner_config("paper") == type(DEFAULT)()


def test_an_unknown_learner_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="paper, default"):
        learner_config("clever")


def test_each_relation_gets_the_frame_of_the_units_a_person_means():
    cases = {r: frame_case(REL[r], SIZE_AWARE) for r in ("right_of", "close_to", "far_from", "between", "among",
                                                         "closer", "on_top_of")}
    assert cases == {"right_of": "gap", "close_to": "gap", "far_from": "gap", "between": "several",
                     "among": "several", "closer": "relative", "on_top_of": "stacked"}


def test_the_gap_radius_is_metres_between_the_footprints():
    # the cup (8 cm box) 6 cm right of the plate's (24 cm box) edge: centre 0.16 + 0.06 away
    x = demonstration_coords(demo("right_of", (-0.15 + 0.22, 0.10)), REL["right_of"], DEFAULT)
    assert x == pytest.approx((0.06, 0.0, 0.0), abs=1e-9)


def test_the_same_gap_transfers_to_a_reference_of_another_size():
    small = table_scene().with_object(box("plate", -0.15, 0.10, size=(0.06, 0.06, 0.02)))
    frame = frame_for(task("right_of", small), REL["right_of"], SIZE_AWARE)
    world = frame.to_world(np.array([[0.06, 0.0, 0.0]]))[0]
    assert world[0] == pytest.approx(-0.15 + 0.03 + 0.04 + 0.06)


def test_height_is_the_targets_bottom_zero_on_the_table_one_on_top():
    frame = frame_for(task("on_top_of"), REL["on_top_of"], SIZE_AWARE)
    on_table, on_plate = frame.to_cylindrical(np.array([[0.4, 0.0, 0.05], [-0.15, 0.10, 0.07]]))[:, 2]
    assert (on_table, on_plate) == pytest.approx((0.0, 1.0))


def test_several_references_measure_from_the_mean_of_their_centres():
    frame = frame_for(task("among", references=("plate", "milk")), REL["among"], SIZE_AWARE)
    np.testing.assert_allclose(frame.origin[:2], [0.075, 0.15])
    assert frame.radius_scale == pytest.approx(math.hypot(0.225, 0.05))


def test_size_aware_frames_round_trip():
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.35, 0.35, 50), rng.uniform(0, 0.2, 50)])
    for relation in ("right_of", "far_from", "between", "closer", "on_top_of"):
        refs = ("plate", "milk") if REL[relation].min_references == 2 else ("plate",)
        frame = frame_for(task(relation, references=refs), REL[relation], SIZE_AWARE)
        np.testing.assert_allclose(frame.to_world(frame.to_cylindrical(points)), points, atol=1e-12)


def test_a_footprint_gap_frame_round_trips_and_measures_the_shortest_gap():
    from sim import geometry

    frame = frame_for(task("right_of"), REL["right_of"], FrameConfig(kind="size_aware", gap="footprint"))
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.35, 0.35, 50), rng.uniform(0, 0.2, 50)])
    np.testing.assert_allclose(frame.to_world(frame.to_cylindrical(points)), points, atol=1e-12)
    t = task("right_of")
    cup = t.scene.get(t.target)
    far = np.array([[0.45, 0.3, cup.position[2]]])
    moved = cup.moved(tuple(far[0]))
    assert frame.to_cylindrical(far)[0, 0] == pytest.approx(geometry.footprint_distance(moved, t.scene.get("plate")))


def one_sample(x=(0.06, 0.0, 0.0)) -> CylindricalDistribution:
    return CylindricalDistribution.fit(np.array([x]))


def test_one_demonstration_predicts_the_priors_spread():
    p = Predictive.of(one_sample(), PriorConfig(), "gap")
    assert math.sqrt(p.cov[0, 0]) == pytest.approx(0.02, rel=1e-6)
    assert 1 / math.sqrt(p.kappa) == pytest.approx(0.25, rel=1e-3)


def test_with_several_references_one_demonstration_leaves_the_azimuth_almost_free():
    """Around the references' centroid a small offset swings the azimuth anywhere."""
    assert Predictive.of(one_sample((0.1, 0.0, 0.0)), PriorConfig(), "several").kappa < 0.5


def test_with_several_references_the_gate_accepts_the_far_side_of_the_centroid():
    opposite = np.array([[0.1, math.pi, 0.0]])
    assert Predictive.of(one_sample((0.1, 0.0, 0.0)), PriorConfig(), "several").typical(opposite, 0.995)[0]
    assert not Predictive.of(one_sample((0.1, 0.0, 0.0)), PriorConfig(), "gap").typical(opposite, 0.995)[0]


def test_the_prior_fades_as_demonstrations_agree():
    xs = np.tile([0.06, 0.0, 0.0], (20, 1))
    assert Predictive.of(CylindricalDistribution.fit(xs), PriorConfig(), "gap").cov[0, 0] < 0.02**2 / 15


def test_the_typical_region_holds_99_percent_of_the_predictives_samples():
    p = Predictive.of(one_sample(), PriorConfig(), "gap")
    inside = p.typical(p.sample(20000, np.random.default_rng(1)), 0.99)
    assert inside.mean() == pytest.approx(0.99, abs=0.005)


def test_a_redraw_within_the_typical_region_stays_inside_it():
    p = Predictive.of(one_sample(), PriorConfig(), "gap")
    draws = p.sample_within(5000, np.random.default_rng(3), 0.995)
    assert draws.shape == (5000, 3) and p.typical(draws, 0.995).all()


def test_a_redraw_within_the_typical_region_reaches_its_edge_as_often_as_its_middle():
    """Evenly over the region, most of it lies in its outer part; the predictive's own draws seldom go there."""
    p = Predictive.of(one_sample(), PriorConfig(), "gap")
    edge = chi2_3(0.995) / 2
    within = p.squared_distance(p.sample_within(5000, np.random.default_rng(4), 0.995))
    own = p.squared_distance(p.sample(5000, np.random.default_rng(4)))
    assert (within > edge).mean() > 0.5 > 0.1 > (own > edge).mean()


def test_a_redraw_within_the_typical_region_is_the_same_for_the_same_seed():
    p = Predictive.of(one_sample(), PriorConfig(), "gap")
    a, b = (p.sample_within(100, np.random.default_rng(5), 0.995) for _ in range(2))
    assert np.array_equal(a, b)


def test_one_demonstration_proposes_around_it_not_on_it():
    d = demo("right_of", (0.07, 0.10))
    model = LearnedModel(one_sample(demonstration_coords(d, REL["right_of"], DEFAULT)), REL["right_of"], DEFAULT)
    xy = model.propose(d.task, 500, np.random.default_rng(2))[:, :2]
    assert np.std(xy[:, 0]) == pytest.approx(0.02, rel=0.15)
    assert np.abs(np.median(xy, axis=0) - [0.07, 0.10]).max() < 0.01


def test_a_memory_written_by_one_learner_opens_with_the_other(tmp_path):
    path = tmp_path / "memory.sqlite"
    demos = [demo("right_of", (0.07, 0.10), "a"), demo("right_of", (0.09, 0.12), "b")]
    with LongTermMemory(path, config=learner_config("paper")) as paper:
        for d in demos:
            paper.add_demonstration(d)
        written = paper.distribution("right_of").to_dict()
    with LongTermMemory(path, config=learner_config("default")) as default:
        expected = CylindricalDistribution.fit(np.array([demonstration_coords(d, REL["right_of"], DEFAULT) for d in demos]))
        np.testing.assert_allclose(default.distribution("right_of").mean, expected.mean, atol=1e-9)
        assert default.entry("right_of").n_demonstrations == 2
    with LongTermMemory(path, config=learner_config("paper")) as again:
        np.testing.assert_allclose(again.distribution("right_of").to_dict()["mean"], written["mean"], atol=1e-12)


def test_a_gap_radius_is_never_in_the_middle_of_the_references():
    from agent.model.learning import scaled_radius

    assert scaled_radius(0.1, REL["right_of"], DEFAULT) is None
    assert scaled_radius(0.1, REL["among"], DEFAULT) == 0.1
    assert scaled_radius(0.1, REL["right_of"], learner_config("paper")) == 0.1


def test_a_tasks_frame_is_built_once_for_every_model_of_its_relation():
    d = demo("right_of", (0.07, 0.10))
    x = demonstration_coords(d, REL["right_of"], DEFAULT)
    first = LearnedModel(one_sample(x), REL["right_of"], DEFAULT)
    second = LearnedModel(one_sample(x).update(np.array(x) + 0.01), REL["right_of"], DEFAULT)
    t = d.task
    assert first.frame(t) is second.frame(t)
    assert LearnedModel(one_sample(x), REL["right_of"], LEARNERS["paper"]).frame(t) is not first.frame(t)
