"""The simulated world: pybullet physics, the Panda, feasibility, scenes and the simulated person.

pybullet stays inside this package (architecture.md); the rest of the project sees the
`Simulator` and `Person` ports of agent.core.ports.
"""

from sim import client as _client  # noqa: F401  # first: it imports pybullet quietly
from sim.config import SimConfig
from sim.person import PersonConfig, SimulatedPerson
from sim.scenes import SCENE_NAMES, load_scene, random_scene, validate_scene
from sim.world import PybulletWorld

__all__ = [
    "SCENE_NAMES", "PersonConfig", "PybulletWorld", "SimConfig", "SimulatedPerson",
    "load_scene", "random_scene", "validate_scene",
]
