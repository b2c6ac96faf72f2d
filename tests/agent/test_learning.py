"""Learning from demonstrations: samples, the first-sample augmentation, batch = incremental, LearnedModel."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.model.frame import frame_for
from agent.model.learning import (
    LearnedModel,
    ModelConfig,
    augmented_copies,
    demonstration_coords,
    fit_demonstrations,
    sample_stream,
    update_with_demonstration,
)
from agent.core.relations import DEFAULT_RELATIONS, RelationRegistry
from agent.core.seeds import stable_key
from tests.agent.helpers import demo, table_scene, task
from tests.strategies import demonstrations

REL = RelationRegistry()
HALF_DIAG = 0.5 * math.hypot(0.24, 0.24)

# One plausible demonstration per relation, in the helpers' scene (cup at (0.10, -0.10), plate at (-0.15, 0.10)).
FINAL = {
    "right_of": (0.05, 0.10), "left_of": (-0.35, 0.10), "behind": (-0.15, 0.30), "in_front_of": (-0.15, -0.10),
    "on_top_of": (-0.15, 0.10), "close_to": (-0.05, 0.02), "far_from": (0.35, -0.25), "between": (0.08, 0.15),
    "among": (0.05, 0.05), "closer": (-0.025, 0.0), "farther": (0.35, -0.30), "other_side": (-0.40, 0.30),
}


def refs(relation: str) -> tuple[str, ...]:
    return ("plate", "milk") if REL[relation].min_references == 2 else ("plate",)


def test_a_demonstration_becomes_the_targets_final_position_in_the_initial_frame():
    x = demonstration_coords(demo("right_of", (0.05, 0.10)), REL["right_of"])
    assert x == pytest.approx((0.20 / HALF_DIAG, 0.0, 0.05 / 0.02))


def test_the_stream_is_the_first_sample_its_copies_then_the_rest():
    demos = [demo("right_of", (0.05, 0.10), "a"), demo("right_of", (0.06, 0.12), "b")]
    stream = sample_stream(demos, REL["right_of"])
    assert stream.shape == (4, 3)
    np.testing.assert_array_equal(stream[0], demonstration_coords(demos[0], REL["right_of"]))
    np.testing.assert_array_equal(stream[3], demonstration_coords(demos[1], REL["right_of"]))
    assert np.abs(stream[1:3] - stream[0]).max() < 6e-3  # sigma = 1e-3: copies stay within a few sigma


def test_copies_are_reproducible_from_the_demonstration_id():
    x = np.array([1.0, 0.5, 2.0])
    np.testing.assert_array_equal(augmented_copies(x, "right_of-003"), augmented_copies(x, "right_of-003"))
    assert not np.array_equal(augmented_copies(x, "right_of-003"), augmented_copies(x, "right_of-004"))


def test_the_seed_is_stable_across_processes():
    # sha256, not hash(): PYTHONHASHSEED must not change what the robot learned.
    assert stable_key("abc") == int.from_bytes(bytes.fromhex("ba7816bf8f01cfea"), "little")


def test_augmentation_can_be_switched_off_and_scaled():
    d = demo("right_of", (0.05, 0.10))
    assert sample_stream([d], REL["right_of"], ModelConfig(augment_copies=0)).shape == (1, 3)
    wide = sample_stream([d], REL["right_of"], ModelConfig(augment_copies=5, augment_sigma=0.1))
    assert wide.shape == (6, 3) and np.abs(wide[1:] - wide[0]).max() > 6e-3


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(DEFAULT_RELATIONS).flatmap(
    lambda spec: st.lists(demonstrations(spec), min_size=1, max_size=6, unique_by=lambda d: d.id)))
def test_incremental_learning_equals_batch_learning_demonstration_by_demonstration(demos):
    spec = REL[demos[0].relation]
    d = None
    for demo_ in demos:
        d = update_with_demonstration(d, demo_, spec)
    batch = fit_demonstrations(demos, spec)
    assert d.n == batch.n == len(demos) + 2
    np.testing.assert_allclose(d.mean, batch.mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d.cov, batch.cov, rtol=1e-9, atol=1e-12)
    assert d.kappa == pytest.approx(batch.kappa, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("relation", sorted(FINAL))
def test_fifty_samples_of_a_one_demonstration_model_lie_within_a_few_millimetres_of_it(relation):
    d = demo(relation, FINAL[relation], references=refs(relation))
    spec = REL[relation]
    model = LearnedModel(fit_demonstrations([d], spec), spec)
    proposed = model.propose(d.task, 50, np.random.default_rng(0))
    assert proposed.shape == (50, 3)
    assert np.linalg.norm(proposed - d.target_final_position, axis=1).max() < 3e-3


def test_a_one_demonstration_model_ranks_the_demonstration_above_elsewhere():
    d = demo("right_of", FINAL["right_of"])
    model = LearnedModel(fit_demonstrations([d], REL["right_of"]), REL["right_of"])
    scores = model.log_density(d.task, np.array([d.target_final_position, [0.3, -0.2, 0.05], [-0.4, 0.1, 0.05]]))
    assert scores.shape == (3,) and np.isfinite(scores).all() and scores[0] > scores[1:].max()


def test_a_learned_direction_transfers_to_a_new_scene():
    spec = REL["right_of"]
    model = LearnedModel(fit_demonstrations([demo("right_of", FINAL["right_of"])], spec), spec)
    new = task("right_of", table_scene(cup=(-0.3, -0.2), plate=(0.1, -0.05)))
    p = model.propose(new, 10, np.random.default_rng(1))
    np.testing.assert_allclose(p[:, :2], np.tile([0.30, -0.05], (10, 1)), atol=3e-3)


def test_a_relative_relation_transfers_as_a_fraction_of_the_initial_distance():
    spec = REL["closer"]  # demonstrated: halfway from the plate towards the cup's start
    model = LearnedModel(fit_demonstrations([demo("closer", FINAL["closer"])], spec), spec)
    new = task("closer", table_scene(cup=(0.25, 0.40)))
    p = model.propose(new, 10, np.random.default_rng(2))
    np.testing.assert_allclose(p[:, :2], np.tile([0.05, 0.25], (10, 1)), atol=3e-3)


def test_propose_clips_negative_radii_to_the_axis():
    spec = REL["right_of"]
    d = fit_demonstrations([demo("right_of", (-0.15, 0.10), "a"), demo("right_of", (-0.145, 0.10), "b")], spec)
    proposed = LearnedModel(d, spec).propose(task("right_of"), 400, np.random.default_rng(0))
    r = frame_for(task("right_of"), spec).to_cylindrical(proposed)[:, 0]
    assert r.min() >= 0.0 and (r == 0.0).any()


def test_proposals_are_determined_by_the_generator():
    spec = REL["behind"]
    model = LearnedModel(fit_demonstrations([demo("behind", (-0.15, 0.30), "a"), demo("behind", (-0.1, 0.35), "b")], spec), spec)
    t = task("behind")
    np.testing.assert_array_equal(model.propose(t, 5, np.random.default_rng(9)), model.propose(t, 5, np.random.default_rng(9)))


def test_a_model_needs_at_least_one_sample():
    from agent.model.cylindrical import CylindricalDistribution

    with pytest.raises(ValueError):
        LearnedModel(CylindricalDistribution.empty(), REL["right_of"])
