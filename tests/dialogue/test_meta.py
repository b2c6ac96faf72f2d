"""What the robot knows is answered in plain words."""

from __future__ import annotations

import math

import pytest

from agent.dialogue.meta import angular_spread_degrees, describe, direction_words
from agent.core.relations import FrameMode, RelationRegistry
from agent.core.world import Demonstration, Scene, SceneObject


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


def _demo(i: int, dx: float, dy: float) -> Demonstration:
    scene = Scene((SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.0, 0.01)),
                   SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.3, 0.2, 0.05))))
    return Demonstration(f"right_of-{i:03d}", "right_of", "cup", ("plate",), scene, {"cup": ((dx, dy, 0.05), (0, 0, 0, 1))})


def test_a_summary_gives_distance_spread_and_direction() -> None:
    spec = RelationRegistry()["right_of"]
    text = describe(spec, [_demo(1, 0.20, 0.0), _demo(2, 0.22, 0.0)], mu_phi=0.0, kappa=100.0)
    assert text.startswith("I usually put the object about 21 cm from the middle of the reference object (give or take 1 cm)")
    assert "to its right" in text and text.endswith(".")


def test_no_direction_is_named_for_a_target_in_the_middle_of_its_references() -> None:
    spec = RelationRegistry()["right_of"]
    text = describe(spec, [_demo(1, 0.03, 0.0)], mu_phi=0.0, kappa=100.0, r_mean=0.2)
    assert text == "I usually put the object about 3 cm from the middle of the reference object."
