"""The real adapters the contract suites run against, built once (loading spaCy or pybullet takes a second)."""

from __future__ import annotations

from typing import Iterator

import pytest

from agent.core.ports import Simulator, Understander


@pytest.fixture(scope="session")
def spacy_understander() -> Understander:
    from nlu import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    return u


@pytest.fixture(scope="module")
def pybullet_world() -> Iterator[Simulator]:
    from sim import PybulletWorld

    with PybulletWorld() as w:
        yield w
