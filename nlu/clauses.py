"""Several instructions in one utterance, and corrections inside one (pure).

People say "Slide the spoon to the left. Place it in front of the cup.", "on second thought,
put it far from the bowl" and "to the right - I mean left - of the tray". Sentence ends and
restart phrases split an utterance into clauses, of which the last complete instruction stands
(`last_instruction`); a correction phrase before a relation word replaces the relation word
said just before it. The phrases live in templates/clauses.txt.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome, Request

_SENTENCE_END = re.compile(r"(?<=[.!?;])\s+")


def _alternation(phrases: Iterable[str]) -> str:
    return "|".join(re.escape(p).replace(r"\ ", r"\s+") for p in sorted(set(phrases), key=len, reverse=True))


@dataclass(frozen=True)
class Clauses:
    restart: re.Pattern[str]
    correct: re.Pattern[str] | None

    @classmethod
    def build(cls, path: Path, relation_words: Iterable[str]) -> Clauses:
        """Compile templates/clauses.txt; `relation_words` are the words a correction may replace."""
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.startswith("#")]
        restart = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("restart:")]
        correct = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("correct:")]
        words = _alternation(w for w in relation_words if w.isalpha())
        edge = r"(?:^|[,;:.!?]|\s-)\s*"
        marker = rf"\b(?:{_alternation(restart)})\b"
        restart_re = re.compile(rf"{edge}{marker}(?:,?\s+{marker})*[,:!]?\s+(?=\S)", re.IGNORECASE)
        # Either words may stand between the relation word and the correction ("left of the bowl - no,
        # right"), or the correction follows the word at once and may say its preposition again
        # ("to the left, I mean to the right, of the cup").
        said_again = r"(?:(?:to|on|at|in)\s+)?(?:the\s+)?"
        correction = rf"\s*[-,]*\s*\b(?:{_alternation(correct)})\b[\s,]*"
        correct_re = re.compile(
            rf"\b(?P<old>{words})\b(?:(?P<mid>(?:\s+[\w']+){{0,4}}?){correction}|{correction}{said_again})"
            rf"(?P<new>{words})\b\s*(?:-\s*|,\s*)?", re.IGNORECASE) if words and correct else None
        return cls(restart_re, correct_re)

    def corrected(self, text: str) -> str:
        """ "to the right - I mean left - of the tray" -> "to the left of the tray"."""
        if self.correct is None:
            return text
        return self.correct.sub(lambda m: f"{m['new']}{m['mid'] or ''} ", text).strip()

    def split(self, text: str) -> list[str]:
        """The clauses of an utterance, in order, without empty ones."""
        out: list[str] = []
        for sentence in _SENTENCE_END.split(text):
            out += [p.strip(" ,;:-") for p in self.restart.split(" " + sentence)]
        return [c for c in out if any(ch.isalnum() for ch in c)]


def last_instruction(outcomes: Sequence[tuple[Outcome, bool]]) -> Outcome:
    """The outcome an utterance of several clauses stands for: the last instruction (a command or
    a command gone wrong) if there is one, else the last cue, else the last request, else the last
    answer. `outcomes` pairs each clause's outcome with whether the clause was an instruction."""
    instructions = [o for o, is_instruction in outcomes if is_instruction or isinstance(o, GroundedCommand)]
    for kind in (None, Cue, Request):
        found = instructions if kind is None else [o for o, _ in outcomes if isinstance(o, kind)]
        if found:
            return found[-1]
    return outcomes[-1][0] if outcomes else NluError("empty_input", "")
