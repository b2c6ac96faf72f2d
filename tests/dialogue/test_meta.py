"""What the robot knows is answered in plain words."""

from __future__ import annotations

import math

import pytest

from dataclasses import replace

from agent.core.relations import FrameMode
from agent.dialogue.meta import describe, direction_words, model_lines, model_rows
from agent.model.describe import ModelInUnits, angular_spread_degrees


@pytest.mark.parametrize("mu, words", [(0.0, "to its right"), (math.pi / 2, "behind it"), (-math.pi, "to its left"),
                                       (-math.pi / 2, "in front of it"), (math.pi / 4, "behind it, to the right")])
def test_world_directions_are_named(mu: float, words: str) -> None:
    assert direction_words(mu, 50.0, FrameMode.ABSOLUTE) == words


def test_a_flat_direction_distribution_has_no_direction() -> None:
    assert direction_words(0.0, 0.1, FrameMode.ABSOLUTE) == "in no particular direction"


def test_target_relative_directions_are_named_from_the_start() -> None:
    assert "opposite" in direction_words(math.pi, 20.0, FrameMode.RELATIVE)
    assert "started" in direction_words(0.1, 20.0, FrameMode.TOWARD_TARGET)


def test_angular_spread_shrinks_with_concentration() -> None:
    assert angular_spread_degrees(1e6) < 0.1
    assert 10 < angular_spread_degrees(10.0) < 25
    assert angular_spread_degrees(0.0) == 180.0


RIGHT_OF = ModelInUnits(relation="right_of", demonstrations=2, where=("plate",), gap=False, distance_cm=21.0,
                        distance_spread_cm=1.0, bottom_cm=0.0, bottom_spread_cm=0.0, on_top=False, direction_deg=0.0,
                        angular_spread_deg=5.7, mu_phi=0.0, kappa=100.0, frame_mode=FrameMode.ABSOLUTE, scaled_radius=1.5)


def test_a_summary_gives_distance_spread_and_direction() -> None:
    text = describe(RIGHT_OF)
    assert text == ("I usually put the object about 21 cm from the middle of the reference object (give or take 1 cm), "
                    "to its right (within about 6°).")


def test_no_direction_is_named_for_a_target_in_the_middle_of_its_references() -> None:
    text = describe(replace(RIGHT_OF, distance_cm=3.0, distance_spread_cm=0.0, scaled_radius=0.2))
    assert text == "I usually put the object about 3 cm from the middle of the reference object."


def test_a_gap_model_is_described_as_the_gap_between_the_objects() -> None:
    text = describe(replace(RIGHT_OF, gap=True, distance_cm=4.7, distance_spread_cm=0.2, scaled_radius=None))
    assert text.startswith("I usually leave a gap of about 5 cm between the object and the reference object, to its right")


def test_one_demonstration_has_no_spread_to_speak_of() -> None:
    one = replace(RIGHT_OF, demonstrations=1, distance_spread_cm=1.4, angular_spread_deg=0.06, kappa=1e6)
    assert describe(one) == "I usually put the object about 21 cm from the middle of the reference object, to its right."
    rows = dict(model_rows(one))
    assert rows["angular spread"] == "none yet (one demonstration)"
    assert rows["distance from the middle of the reference object"] == "21.0 cm"


def test_the_rows_give_centimetres_and_degrees_with_their_spreads() -> None:
    rows = dict(model_rows(RIGHT_OF))
    assert rows["distance from the middle of the reference object"] == "21.0 ± 1.0 cm"
    assert rows["direction (0° = the robot's right, 90° = away from it)"] == "0°"
    assert rows["angular spread"] == "± 5.7°"


def test_a_height_a_hair_below_the_table_reads_as_zero_not_minus_zero() -> None:
    rows = dict(model_rows(replace(RIGHT_OF, bottom_cm=-0.04, bottom_spread_cm=0.0, direction_deg=-0.2)))
    assert rows["height of its bottom above the references' base"] == "0.0 ± 0.0 cm"
    assert rows["direction (0° = the robot's right, 90° = away from it)"] == "0°"


def test_a_relative_direction_is_measured_from_where_the_object_started() -> None:
    rows = dict(model_rows(replace(RIGHT_OF, frame_mode=FrameMode.TOWARD_TARGET, direction_deg=180.0)))
    assert rows["direction (0° = towards where the object started)"] == "180°"


def test_a_model_with_no_preferred_direction_names_none() -> None:
    rows = dict(model_rows(replace(RIGHT_OF, kappa=0.1, angular_spread_deg=130.0)))
    assert rows["direction (0° = the robot's right, 90° = away from it)"] == "none in particular"


def test_the_text_lines_say_where_the_numbers_were_measured() -> None:
    lines = model_lines(replace(RIGHT_OF, where=("plate", "bowl")))
    assert lines[0] == "    as taught for plate + bowl"
    assert lines[1] == "    distance from the middle of the reference objects: 21.0 ± 1.0 cm"
