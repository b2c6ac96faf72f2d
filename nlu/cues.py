"""Keyword spotting for the demonstration-complete cue (paper §4.4 step 5) and its correction form.

"Put it here" ends a demonstration; "no, put it here" ends one that corrects the robot. The
phrases are regular expressions in templates/cues.txt, matched as whole words in the lower-cased
utterance with punctuation removed. Pure.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from agent.core.outcomes import Cue

_PUNCT = re.compile(r"[^\w\s']+")


def normalise(text: str) -> str:
    """Lower-case, punctuation to spaces (apostrophes kept: "i'm"), single spaces."""
    return " ".join(_PUNCT.sub(" ", text.lower()).split())


@dataclass(frozen=True)
class CueSpotter:
    cue: re.Pattern[str]
    correction: re.Pattern[str]
    homophones: dict[str, str] = field(default_factory=dict)
    """Read "put it hear" as "put it here"."""

    @classmethod
    def from_patterns(cls, cues: tuple[str, ...], corrections: tuple[str, ...],
                      homophones: dict[str, str] | None = None) -> CueSpotter:
        def whole(patterns: tuple[str, ...]) -> re.Pattern[str]:
            return re.compile(r"(?<![\w'])(?:" + "|".join(f"(?:{p})" for p in patterns) + r")(?![\w'])")

        return cls(whole(cues), whole(corrections), dict(homophones or {}))

    def spot(self, text: str) -> Cue | None:
        """The cue the utterance gives, if it contains a cue phrase; None otherwise."""
        t = " ".join(self.homophones.get(w, w) for w in normalise(text).split()).replace("'", "")
        if not self.cue.search(t):
            return None
        return Cue(correction=bool(self.correction.search(t)))
