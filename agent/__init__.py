"""spatial-teach: a robot that learns spatial relations from a few human demonstrations.

This package stays light: it re-exports value types only, so `nlu` and `sim` can import it.
"""

from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome, Request
from agent.core.relations import FrameMode, RelationRegistry, RelationSpec
from agent.core.world import Demonstration, Scene, SceneObject, Task

__version__ = "0.1.0"

__all__ = [
    "Cue", "Demonstration", "FrameMode", "GroundedCommand", "NluError", "Outcome",
    "RelationRegistry", "RelationSpec", "Request", "Scene", "SceneObject", "Task", "__version__",
]
