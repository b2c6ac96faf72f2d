"""Which object words a transcript names, and whether those objects are on the table (pure).

A recogniser told the scene (agent.core.ports.HearsScene) weighs its hypotheses with this: in
noise whisper hears "coke" or "can" for "cup" and "bottle" or "kettle" for "bowl", catalogue
objects that are often not there. An object is named by a noun phrase, so a catalogue name
(or alias) counts as a mention only after a determiner, perhaps with one adjective between
("the cup", "the red mug"): the modal in "can you move the milk" is not the can.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Iterable

from agent.core.catalogue import CATALOGUE, CatalogueEntry, lookup
from agent.core.paths import templates_dir
from agent.core.template_files import normalise
from agent.core.template_files import read_lines as _lines

DETERMINERS = frozenset({"the", "a", "an", "this", "that"})


@lru_cache(maxsize=1)
def _adjectives() -> frozenset[str]:
    return frozenset(normalise(a) for a in _lines(templates_dir() / "adjectives.txt"))


def entry_of(name: str) -> CatalogueEntry | None:
    """The catalogue entry a scene object's name refers to: the name itself, or its head ("red cup" -> cup)."""
    words = normalise(name).split()
    for i in range(len(words)):
        e = lookup(" ".join(words[i:]))
        if e is not None:
            return e
    return None


def _phrases(e: CatalogueEntry) -> tuple[str, ...]:
    return tuple(normalise(p) for p in (e.name, *e.aliases))


@dataclass(frozen=True)
class SceneWords:
    """The object phrases of one scene: the present objects' (names, their catalogue names and aliases) and the rest's."""

    present: frozenset[str]
    absent: frozenset[str]
    adjectives: frozenset[str]

    @classmethod
    def of(cls, names: Iterable[str]) -> SceneWords:
        names = [n for n in names if normalise(n)]
        entries = {e.name for e in (entry_of(n) for n in names) if e is not None}
        present = {normalise(n) for n in names} | {p for k in entries for p in _phrases(CATALOGUE[k])}
        absent = {p for k, e in CATALOGUE.items() if k not in entries for p in _phrases(e)} - present
        return cls(frozenset(present), frozenset(absent), _adjectives())

    @cached_property
    def _every_phrase(self) -> frozenset[str]:
        return self.present | self.absent

    @cached_property
    def _longest(self) -> int:
        return max((len(p.split()) for p in self._every_phrase), default=0)

    def mentions(self, words: list[str]) -> list[tuple[str, bool]]:
        """(phrase, present) for each object phrase the words name after a determiner, longest phrase first."""
        phrases, longest = self._every_phrase, self._longest
        out: list[tuple[str, bool]] = []
        i = 0
        while i < len(words):
            after = i > 0 and (words[i - 1] in DETERMINERS or
                               (i > 1 and words[i - 1] in self.adjectives and words[i - 2] in DETERMINERS))
            match = next((" ".join(words[i:i + n]) for n in range(min(longest, len(words) - i), 0, -1)
                          if " ".join(words[i:i + n]) in phrases), None) if after else None
            if match is None:
                i += 1
                continue
            out.append((match, match in self.present))
            i += len(match.split())
        return out

    def score(self, words: list[str], absent_penalty: float, present_bonus: float = 0.0) -> float:
        """The log-score a hypothesis gains from its object words: + bonus per present, - penalty per absent object named."""
        return sum(present_bonus if here else -absent_penalty for _, here in self.mentions(words))
