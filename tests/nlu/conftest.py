"""One trained pipeline per test session: loading it is the slow part (about half a second)."""

from __future__ import annotations

import pytest

from nlu.understander import SpacyUnderstander

SCENE = ("cup", "plate", "milk", "bowl", "fork", "spoon", "cereal box")


@pytest.fixture(scope="session")
def understander() -> SpacyUnderstander:
    u = SpacyUnderstander()
    u.setup()
    return u
