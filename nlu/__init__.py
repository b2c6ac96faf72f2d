"""Language understanding: a spaCy role NER trained from templates/, grounding and cue spotting.

spaCy stays inside this package; callers get agent.core.outcomes values from SpacyUnderstander.
"""

from nlu.understander import SpacyUnderstander

__all__ = ["SpacyUnderstander"]
