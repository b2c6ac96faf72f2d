"""The regression tests run on one real pybullet world, as the simulation tests do."""

from tests.sim.conftest import world  # noqa: F401
