"""Language understanding: a spaCy role NER trained from templates/, grounding and cue spotting.

spaCy stays inside this package; callers get agent.core.outcomes values from SpacyUnderstander,
or from nlu.worker.NluWorker, the same understander in a worker process. The package itself
imports nothing, so the worker (`python -m nlu.worker`) and its client start light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nlu.understander import SpacyUnderstander

__all__ = ["SpacyUnderstander"]


def __getattr__(name: str) -> Any:
    if name == "SpacyUnderstander":
        from nlu.understander import SpacyUnderstander

        return SpacyUnderstander
    raise AttributeError(f"module 'nlu' has no attribute {name!r}")
