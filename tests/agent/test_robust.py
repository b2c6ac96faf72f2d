"""The default learner's robust fit (agent.model.robust): a mistaken demonstration does not decide."""

import logging

import numpy as np
import pytest

from agent.core.relations import RelationRegistry
from agent.memory.long_term import LongTermMemory
from agent.model.learning import LEARNERS, demonstration_coords
from agent.model.placement import UNTYPICAL, plan
from agent.model.predictive import Predictive
from agent.model.robust import ROBUST_METHODS, RobustConfig, consensus
from agent.core.ports import CandidateCheck, Reason
from tests.agent.helpers import demo, task

REL = RelationRegistry()
DEFAULT = LEARNERS["default"]
RIGHT = [(0.070, 0.100), (0.078, 0.112), (0.064, 0.093)]  # right of the plate (centre x = -0.15, 24 cm wide)
LEFT = (-0.37, 0.10)  # the same gap on the plate's left: "left shown for right"


def demos(points, prefix="right_of"):
    return [demo("right_of", xy, f"{prefix}-{i:03d}") for i, xy in enumerate(points)]


def memory_of(points, mode="incremental"):
    memory = LongTermMemory(":memory:", mode=mode, config=DEFAULT)
    for d in demos(points):
        memory.add_demonstration(d)
    return memory


def predictive(memory) -> Predictive:
    model = memory.model("right_of")
    return model.predictive(task("right_of"))


def samples(points):
    return np.array([demonstration_coords(d, REL["right_of"], DEFAULT) for d in demos(points)])


class AllFeasible:
    def check(self, task, positions):
        positions = np.asarray(positions, float)
        return CandidateCheck(positions, [Reason.OK] * len(positions))


def test_one_mistaken_demonstration_among_agreeing_ones_does_not_move_the_placement_region():
    clean, mistaken = memory_of(RIGHT), memory_of(RIGHT[:2] + [LEFT] + RIGHT[2:])
    a, b = predictive(clean), predictive(mistaken)
    np.testing.assert_allclose(b.mean, a.mean, atol=1e-9)
    np.testing.assert_allclose(b.cov, a.cov, atol=1e-12)
    assert b.mu_phi == pytest.approx(a.mu_phi, abs=1e-9) and b.kappa == pytest.approx(a.kappa, rel=1e-6)
    left = mistaken.model("right_of").frame(task("right_of")).to_cylindrical(np.array([[*LEFT, 0.05]]))
    assert not b.typical(left, 0.995)[0]


def test_the_stored_statistics_still_count_the_mistaken_demonstration():
    memory = memory_of(RIGHT + [LEFT])
    assert memory.distribution("right_of").n == 4
    assert memory.entry("right_of").n_demonstrations == 4


def test_with_no_outlier_the_robust_model_is_todays_model():
    memory = memory_of(RIGHT)
    model = memory.model("right_of")
    assert model.consensus("gap").unanimous
    today = Predictive.of(memory.distribution("right_of"), DEFAULT.prior, "gap")
    got = predictive(memory)
    assert np.array_equal(got.mean, today.mean) and np.array_equal(got.cov, today.cov)
    assert (got.mu_phi, got.kappa) == (today.mu_phi, today.kappa)


def test_two_contradicting_demonstrations_leave_the_model_undecided_so_the_robot_asks():
    memory = memory_of([RIGHT[0], LEFT])
    model = memory.model("right_of")
    assert not model.agrees(task("right_of"))
    p = plan(task("right_of"), model, AllFeasible(), 1000, np.random.default_rng(0))
    assert p.status == UNTYPICAL and len(p.candidates) == 0


def test_a_third_demonstration_decides_between_two_that_contradict_each_other():
    memory = memory_of([RIGHT[0], LEFT, RIGHT[1]])
    model = memory.model("right_of")
    assert model.agrees(task("right_of"))
    assert model.consensus("gap").weights.tolist() == [1.0, 0.0, 1.0]


def test_two_demonstrations_a_careful_teacher_might_give_agree():
    assert memory_of(RIGHT[:2]).model("right_of").agrees(task("right_of"))


def test_without_the_conflict_rule_two_contradicting_demonstrations_are_both_believed():
    x = samples([RIGHT[0], LEFT])
    c = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(conflict=False))
    assert c.agreed and c.weights.tolist() == [1.0, 1.0]


@pytest.mark.parametrize("method", ROBUST_METHODS)
def test_every_method_gives_the_mistaken_sample_little_weight(method):
    x = samples(RIGHT + [LEFT])
    c = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(method=method))
    assert c.weights[3] < 0.25 * c.weights[:3].min()  # huber and student: never quite 0


def test_leave_one_out_never_sets_aside_a_majority():
    x = samples([RIGHT[0], LEFT, (-0.15, 0.35)])  # right, left, behind: at most one set aside
    c = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(method="loo"))
    assert c.weights.sum() >= 2


def test_the_vote_is_the_default_mechanism():
    assert DEFAULT.robust == RobustConfig() and RobustConfig().method == "vote"


def test_two_against_two_leaves_the_vote_undecided():
    x = samples(RIGHT[:2] + [LEFT, (LEFT[0], LEFT[1] + 0.01)])
    assert not consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig()).agreed


def test_three_that_all_contradict_each_other_leave_the_vote_undecided():
    x = np.array([[0.06, 0.0, 0.0], [0.06, -np.pi, 0.0], [0.5, np.pi / 2, 0.0]])  # right, left, far behind
    assert not consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig()).agreed


def test_when_two_groups_tie_the_vote_believes_the_sample_both_agree_with():
    # a radius in the middle agrees with a near one and a far one, which contradict each other
    x = np.array([[0.02, 0.0, 0.0], [0.15, 0.0, 0.0], [0.28, 0.0, 0.0]])
    c = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig())
    assert c.agreed and c.weights.tolist() == [0.0, 1.0, 0.0]
    union = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(ties="union"))
    assert union.weights.tolist() == [1.0, 1.0, 1.0]


def test_a_careful_spread_of_azimuths_on_top_of_the_reference_is_no_conflict():
    x = np.array([[0.3, -2.5, 1.0], [0.3, 0.5, 1.0]])  # either side of the top: the azimuth is free there
    assert consensus(x, DEFAULT.prior, "stacked", DEFAULT.kappa_max, RobustConfig(), azimuth=False).agreed
    assert not consensus(x, DEFAULT.prior, "stacked", DEFAULT.kappa_max, RobustConfig(), azimuth=True).agreed


@pytest.mark.parametrize("points", [RIGHT + [LEFT], [RIGHT[0], LEFT]])
def test_batch_and_incremental_give_the_same_statistics_and_the_same_robust_model(points):
    inc, batch = memory_of(points), memory_of(points, mode="batch")
    a, b = inc.distribution("right_of"), batch.distribution("right_of")
    np.testing.assert_allclose(a.mean, b.mean, atol=1e-9)
    np.testing.assert_allclose(a.m2, b.m2, atol=1e-9)
    np.testing.assert_allclose(a.resultant, b.resultant, atol=1e-9)
    t = task("right_of")
    assert inc.model("right_of").agrees(t) == batch.model("right_of").agrees(t)
    np.testing.assert_allclose(predictive(inc).cov, predictive(batch).cov, atol=1e-12)


def test_the_robust_fit_is_deterministic():
    x = samples(RIGHT + [LEFT])
    for method in ROBUST_METHODS:
        config = RobustConfig(method=method)
        a = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, config)
        b = consensus(x.copy(), DEFAULT.prior, "gap", DEFAULT.kappa_max, config)
        assert np.array_equal(a.weights, b.weights) and a.agreed == b.agreed


def test_a_memory_of_the_default_learner_reopens_without_refitting(tmp_path, caplog):
    path = tmp_path / "memory.sqlite"
    with LongTermMemory(path, config=DEFAULT) as m:
        m.add_demonstration(demos(RIGHT)[0])
    with caplog.at_level(logging.WARNING), LongTermMemory(path, config=DEFAULT) as again:
        assert again.entry("right_of").n_demonstrations == 1
    assert "configuration changed" not in caplog.text


def test_a_bad_robust_setting_is_refused_with_its_name():
    with pytest.raises(ValueError, match="method"):
        RobustConfig(method="median")
    with pytest.raises(ValueError, match="level"):
        RobustConfig(level=1.0)


def test_with_the_yardstick_three_far_apart_gaps_are_a_spread_not_a_contradiction():
    x = np.array([[0.21, 0.0, 0.0], [0.45, 0.0, 0.0], [0.65, 0.0, 0.0]])  # "far from" at 21, 45 and 65 cm
    assert not consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig()).agreed
    measured = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(yardstick=True))
    assert measured.agreed and measured.weights.tolist() == [1.0, 1.0, 1.0]


def test_with_the_yardstick_a_mirrored_sample_is_still_set_aside():
    x = samples(RIGHT + [LEFT])
    c = consensus(x, DEFAULT.prior, "gap", DEFAULT.kappa_max, RobustConfig(yardstick=True))
    assert c.agreed and c.weights.tolist() == [1.0, 1.0, 1.0, 0.0]
