"""The real adapters the contract suites run against, built once (loading spaCy or pybullet takes a second)."""

from __future__ import annotations

from typing import Iterator

import pytest


@pytest.fixture(scope="session")
def spacy_understander():  # type: ignore[no-untyped-def]
    from nlu import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    return u


@pytest.fixture(scope="module")
def pybullet_world() -> Iterator[object]:
    from sim import PybulletWorld

    with PybulletWorld() as w:
        yield w
