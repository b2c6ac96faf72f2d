"""spatial-teach: a robot that learns spatial relations from a few human demonstrations.

This package stays light: it re-exports value types only, so `nlu` and `sim` can import it,
and imports them when first asked for, so `import agent` costs nothing: `spatial-teach chat`
starts its NLU worker process before numpy and the rest are imported (docs/architecture.md).
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Cue": "agent.core.outcomes", "GroundedCommand": "agent.core.outcomes", "NluError": "agent.core.outcomes",
    "Outcome": "agent.core.outcomes", "Request": "agent.core.outcomes",
    "FrameMode": "agent.core.relations", "RelationRegistry": "agent.core.relations", "RelationSpec": "agent.core.relations",
    "Demonstration": "agent.core.world", "Scene": "agent.core.world", "SceneObject": "agent.core.world",
    "Task": "agent.core.world",
}
__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'agent' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
