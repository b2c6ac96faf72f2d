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
    """Read "put it hear" as "put it here"; a key "^know" applies to the first word only."""
    fillers: frozenset[str] = frozenset()
    """Hesitations ("uh", "like", "yeah"): a cue said among them is still a cue ("um... there")."""

    @classmethod
    def from_patterns(cls, cues: tuple[str, ...], corrections: tuple[str, ...],
                      homophones: dict[str, str] | None = None, fillers: tuple[str, ...] = ()) -> CueSpotter:
        def whole(patterns: tuple[str, ...]) -> re.Pattern[str]:
            return re.compile(r"(?<![\w'])(?:" + "|".join(f"(?:{p})" for p in patterns) + r")(?![\w'])")

        return cls(whole(cues), whole(corrections), dict(homophones or {}),
                   frozenset(f for f in fillers if " " not in f))

    def spot(self, text: str) -> Cue | None:
        """The cue the utterance gives, if it contains a cue phrase; None otherwise. Fillers and an
        opening correction word are dropped only if the words as said hold no cue ("like this" is a
        cue, "um... there" and "nope, there" too: the latter a correction)."""
        words = normalise(text).split()
        said = [self.homophones.get(w, w) for w in words]
        first = next((i for i, w in enumerate(words) if w not in self.fillers), None)
        if first is not None and "^" + words[first] in self.homophones:  # "know, put it here", "uh know, here"
            said[first] = self.homophones["^" + words[first]]
        whole = " ".join(said).replace("'", "")
        heard = [w for w in said if w not in self.fillers]
        while heard and self.correction.fullmatch(heard[0]):  # "nope, there": the cue after the "no"
            heard = heard[1:]
        for t in (whole, " ".join(heard).replace("'", "")):
            if t and self.cue.search(t):
                return Cue(correction=bool(self.correction.search(whole)))
        return None
