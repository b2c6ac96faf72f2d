"""One real pybullet world per test module: worlds are cheap to reset, costly to build (reach map)."""

import pytest

from sim import PybulletWorld


@pytest.fixture(scope="module")
def world():
    w = PybulletWorld()
    w.setup()
    yield w
    w.shutdown()
