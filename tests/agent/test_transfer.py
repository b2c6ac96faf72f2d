"""Transfer between relations (issue 27): the rules, the borrowed model as a prior (alone, then blended
with the own samples), the data file."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.core.formats import read_demonstrations
from agent.core.paths import data_dir
from agent.core.relations import DEFAULT_RELATIONS, TransferLink, load_transfer, parse_transfer, transfer_sources
from agent.memory.long_term import LongTermMemory
from agent.model.learning import LearnedModel, demonstration_coords, learner_config
from agent.model.placement import plan
from agent.model.transfer import BlendedModel, TransferredModel, transfer_of, transferred_samples

CONFIG = learner_config("default")
DEMOS = read_demonstrations(data_dir() / "demos.jsonl")
SPECS = {s.id: s for s in DEFAULT_RELATIONS}
KNOWN = set(SPECS)


def demos_of(relation: str, n: int = 10) -> list:
    return [d for d in DEMOS if d.relation == relation][:n]


def angle_between(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def test_a_mirrored_sample_is_the_source_sample_turned_half_a_turn() -> None:
    source = demos_of("right_of", 3)
    own = np.array([demonstration_coords(d, SPECS["right_of"], CONFIG) for d in source])
    borrowed = transferred_samples(TransferLink("left_of", "right_of", "mirrored"), source, SPECS["right_of"],
                                   SPECS["left_of"], CONFIG)
    assert np.allclose(borrowed[:, [0, 2]], own[:, [0, 2]])
    assert all(angle_between(b, o + math.pi) < 1e-9 for b, o in zip(borrowed[:, 1], own[:, 1]))


@pytest.mark.parametrize("inverse, turn", [(False, math.pi / 2), (True, -math.pi / 2)])
def test_a_rotated_sample_is_turned_a_quarter_turn_either_way(inverse: bool, turn: float) -> None:
    source = demos_of("right_of", 2)
    own = np.array([demonstration_coords(d, SPECS["right_of"], CONFIG) for d in source])
    borrowed = transferred_samples(TransferLink("behind", "right_of", "rotated", inverse), source, SPECS["right_of"],
                                   SPECS["behind"], CONFIG)
    assert all(angle_between(b, o + turn) < 1e-9 for b, o in zip(borrowed[:, 1], own[:, 1]))


def test_a_mirrored_model_points_the_other_way() -> None:
    memory = LongTermMemory(":memory:", config=CONFIG, transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    source, mirrored = memory.model("right_of"), memory.model("left_of")
    assert isinstance(mirrored, TransferredModel) and source is not None
    assert angle_between(mirrored.distribution.mu_phi, source.distribution.mu_phi + math.pi) < 1e-9
    assert mirrored.distribution.kappa == pytest.approx(source.distribution.kappa)


def test_the_complement_of_closer_is_as_far_beyond_the_start_as_it_was_inside() -> None:
    source = demos_of("closer", 4)
    own = np.array([demonstration_coords(d, SPECS["closer"], CONFIG) for d in source])
    borrowed = transferred_samples(TransferLink("farther", "closer", "complement"), source, SPECS["closer"],
                                   SPECS["farther"], CONFIG)
    assert np.allclose(borrowed[:, 0], 2.0 - own[:, 0], atol=0.05)  # the relative frame: radius / start distance
    assert (borrowed[:, 0] > 1.0).all()


def test_without_transfer_a_relation_not_shown_has_no_model() -> None:
    memory = LongTermMemory(":memory:", config=CONFIG)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    assert memory.model("left_of") is None


def test_the_borrowed_model_is_never_stored_and_after_the_first_own_demonstration_is_its_prior() -> None:
    memory = LongTermMemory(":memory:", config=CONFIG, transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    assert isinstance(memory.model("left_of"), TransferredModel)
    assert memory.distribution("left_of") is None and memory.entry("left_of").n_demonstrations == 0
    memory.add_demonstration(demos_of("left_of", 1)[0])
    own = memory.model("left_of")
    assert isinstance(own, BlendedModel) and transfer_of(own) is None  # its plans are its own
    assert own.distribution.n == 1 and memory.entry("left_of").n_demonstrations == 1


def blended_mean(n_own: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(the (r, h) mean of left of's predictive after n_own own demonstrations beside two of right of,
    its own samples, the borrowed samples)."""
    memory = LongTermMemory(":memory:", config=CONFIG, transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    for d in demos_of("left_of", n_own):
        memory.add_demonstration(d)
    model = memory.model("left_of")
    assert isinstance(model, BlendedModel) and model.samples is not None
    return model.predictive(demos_of("left_of", 1)[0].task).mean, model.samples, model.borrowed


@pytest.mark.parametrize("n_own", [1, 3])
def test_the_borrowed_prior_counts_as_one_observation_beside_the_own_ones(n_own: int) -> None:
    mean, own, borrowed = blended_mean(n_own)
    expected = (own[:, [0, 2]].sum(axis=0) + borrowed[:, [0, 2]].mean(axis=0)) / (n_own + 1)
    assert np.allclose(mean, expected)
    assert not np.allclose(mean, own[:, [0, 2]].mean(axis=0))


def test_a_borrowed_prior_that_an_own_demonstration_contradicts_is_dropped() -> None:
    from dataclasses import replace

    memory = LongTermMemory(":memory:", config=CONFIG, transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    wrong_side = replace(demos_of("right_of", 3)[2], id="shown-right-for-left", relation="left_of")
    memory.add_demonstration(wrong_side)  # on the right: half a turn from the mirrored prior
    model = memory.model("left_of")
    assert isinstance(model, BlendedModel)
    task = demos_of("left_of", 1)[0].task
    plain = LearnedModel(model.distribution, model.spec, CONFIG, model.samples)
    assert np.allclose(model.predictive(task).mean, plain.predictive(task).mean)
    assert model.predictive(task).kappa == pytest.approx(plain.predictive(task).kappa)


def test_the_paper_learner_drops_the_borrowed_model_at_the_first_own_demonstration() -> None:
    memory = LongTermMemory(":memory:", config=learner_config("paper"), transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    assert isinstance(memory.model("left_of"), TransferredModel)
    memory.add_demonstration(demos_of("left_of", 1)[0])
    assert type(memory.model("left_of")) is LearnedModel


def test_without_transfer_an_own_model_has_no_borrowed_prior() -> None:
    memory = LongTermMemory(":memory:", config=CONFIG)
    for d in demos_of("right_of", 2) + demos_of("left_of", 1):
        memory.add_demonstration(d)
    assert type(memory.model("left_of")) is LearnedModel


@pytest.mark.parametrize("learner", ["default", "paper"])
def test_batch_equals_incremental_for_the_own_statistics_with_transfer_on(learner: str) -> None:
    config = learner_config(learner)
    dists = []
    for mode, transfer in (("batch", True), ("incremental", True), ("incremental", False)):
        memory = LongTermMemory(":memory:", mode=mode, config=config, transfer=transfer)
        for d in demos_of("right_of", 3) + demos_of("left_of", 4):
            memory.model("left_of")  # whatever is borrowed on the way is never part of the stored model
            memory.add_demonstration(d)
        dists.append(memory.distribution("left_of"))
    first = dists[0]
    for other in dists[1:]:
        assert other.n == first.n
        assert np.allclose(other.mean, first.mean) and np.allclose(other.m2, first.m2, atol=1e-12)
        assert np.allclose(other.resultant, first.resultant)


def test_a_plan_from_a_borrowed_model_names_its_source() -> None:
    from sim import PybulletWorld

    memory = LongTermMemory(":memory:", config=CONFIG, transfer=True)
    for d in demos_of("right_of", 2):
        memory.add_demonstration(d)
    task = demos_of("left_of", 1)[0].task
    world = PybulletWorld()
    world.setup()
    try:
        result = plan(task, memory.model("left_of"), world, 50, np.random.default_rng(0))
        own = plan(task, memory.model("right_of"), world, 50, np.random.default_rng(0))
    finally:
        world.shutdown()
    assert result.transfer == TransferLink("left_of", "right_of", "mirrored")
    assert own.transfer is None


def test_the_recorded_plan_names_the_borrowed_model() -> None:
    from agent.dialogue.views import plan_view
    from agent.model.placement import Plan

    task = demos_of("left_of", 1)[0].task
    borrowed = Plan("no_model", None, np.zeros((0, 3)), np.zeros(0), [], None, TransferLink("left_of", "right_of", "mirrored"))
    assert plan_view(task, borrowed, None).borrowed == "right_of, mirrored"
    assert plan_view(task, Plan("no_model", None, np.zeros((0, 3)), np.zeros(0), [], None), None).borrowed is None


def test_a_mirror_is_preferred_to_a_rotation() -> None:
    kinds = [link.kind for link in transfer_sources("left_of")]
    assert kinds[0] == "mirrored" and "rotated" in kinds


def test_a_relation_taught_as_like_another_borrows_from_it_first() -> None:
    assert transfer_sources("far_from", {"far_from": "among"})[0] == TransferLink("far_from", "among", "like")


def test_the_committed_transfer_file_names_only_known_relations() -> None:
    links = load_transfer()
    assert {link.relation for link in links} | {link.source for link in links} <= KNOWN
    assert TransferLink("among", "between", "widened") in links
    assert not any(link.relation == "between" for link in links)  # widened lends one way only


@pytest.mark.parametrize("data, message", [
    ({"flipped": {"pairs": [["left_of", "right_of"]]}}, "unknown table"),
    ({"mirrored": {"pairs": [["left_of", "under"]]}}, "no relation 'under'"),
    ({"mirrored": {"pairs": [["left_of", "left_of"]]}}, "itself"),
    ({"mirrored": {"pairs": [["left_of"]]}}, "is not two relation ids"),
    ({"mirrored": {"pairs": [], "rule": "x"}}, "exactly one key"),
])
def test_a_malformed_transfer_file_is_refused_with_the_table_named(data: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        parse_transfer(data, KNOWN)


def test_a_like_is_kept_in_the_memory_file(tmp_path) -> None:
    path = tmp_path / "memory.sqlite"
    with LongTermMemory(path, config=CONFIG) as memory:
        memory.add_like("far_from", "close_to")
    with LongTermMemory(path, config=CONFIG) as memory:
        assert memory.likes() == {"far_from": "close_to"}
        with pytest.raises(ValueError, match="unknown relation"):
            memory.add_like("under", "close_to")
