"""A learned model is turned into centimetres and degrees in the frame of its newest demonstration."""

from __future__ import annotations

import pytest

from agent.core.world import Demonstration, Scene
from agent.dialogue.meta import learned_in_units
from agent.memory.long_term import LongTermMemory
from agent.model.describe import in_units
from agent.model.learning import LEARNERS
from tests.agent.helpers import box, demo, table_scene


def learned(learner: str, *demos):
    memory = LongTermMemory(":memory:", config=LEARNERS[learner])
    for d in demos:
        memory.add_demonstration(d)
    return learned_in_units(memory, demos[0].relation)


def test_the_paper_learner_measures_from_the_middle_of_the_references() -> None:
    # The cup ends 20 cm right of the plate's centre; the paper's radius is in half-diagonals.
    m = learned("paper", demo("right_of", (0.05, 0.10)))
    assert not m.gap and m.distance_cm == pytest.approx(20.0, abs=0.1)
    assert m.direction_deg == pytest.approx(0.0, abs=0.5) and m.where == ("plate",)


def test_the_paper_learners_height_is_the_targets_bottom_above_the_references_base() -> None:
    m = learned("paper", demo("right_of", (0.05, 0.10)))  # the cup stands on the table
    assert m.bottom_cm == pytest.approx(0.0, abs=0.01) and not m.on_top


def test_the_default_learner_measures_the_gap_between_the_objects_in_metres() -> None:
    # Plate 24 cm wide, cup 8 cm: centres 20 cm apart leave a 4 cm gap.
    m = learned("default", demo("right_of", (0.05, 0.10)))
    assert m.gap and m.distance_cm == pytest.approx(4.0, abs=0.01)
    assert m.scaled_radius is None


def test_the_default_learner_measures_several_references_from_their_centres_middle() -> None:
    # Plate at (-0.15, 0.10) and milk at (0.30, 0.20): their middle is (0.075, 0.15).
    m = learned("default", demo("between", (0.075, 0.12), references=("plate", "milk")))
    assert not m.gap and m.distance_cm == pytest.approx(3.0, abs=0.01)
    assert m.scaled_radius == pytest.approx(0.03 / 0.2305, abs=0.01)


def test_a_target_resting_on_its_reference_is_on_top() -> None:
    on_plate = Demonstration("on_top_of-001", "on_top_of", "cup", ("plate",), table_scene(),
                             {"cup": ((-0.15, 0.10, 0.02 + 0.05), (0.0, 0.0, 0.0, 1.0))})
    for learner in ("paper", "default"):
        m = learned(learner, on_plate)
        assert m.on_top and m.bottom_cm == pytest.approx(2.0, abs=0.01), learner


def test_the_newest_demonstration_gives_the_units() -> None:
    # Taught 20 cm from a 24 cm plate, then 40 cm from a 48 cm one: the same scaled radius,
    # shown in centimetres for the newest (the bigger plate).
    big = Scene((box("cup", 0.10, -0.10), box("plate", -0.15, 0.10, size=(0.48, 0.48, 0.02))))
    m = learned("paper", demo("right_of", (0.05, 0.10), "d1"), demo("right_of", (0.25, 0.10), "d2", scene=big))
    assert m.demonstrations == 2 and m.distance_cm == pytest.approx(40.0, abs=0.1)


def test_nothing_learned_has_no_numbers() -> None:
    from agent.core.relations import RelationRegistry
    from agent.model.cylindrical import CylindricalDistribution

    spec = RelationRegistry()["right_of"]
    assert in_units(spec, CylindricalDistribution.empty(), [demo("right_of", (0.05, 0.10))], LEARNERS["paper"]) is None
