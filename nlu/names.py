"""Word-level matching of what people say against the scene's object names (pure).

Substring matching as in the paper (§4.4 step 1), made robust: case and determiners do not
matter, plurals are folded ("knives" -> knife), the catalogue's aliases count ("milk carton" ->
milk), part of a multi-word name will do if unambiguous, and small typos are forgiven.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Iterable, Sequence

from agent.core.catalogue import CATALOGUE, lookup

PRONOUNS = frozenset({"it", "this", "that", "them"})
DETERMINERS = frozenset({"the", "a", "an", "this", "that", "these", "those", "my", "your", "our", "some", "both",
                         "one", "its"})
ARTICLES = frozenset({"the", "a", "an", "my", "your", "our"})
"""Determiners that surely introduce an object ("that" may be a pronoun: "that's wrong")."""
SEPARATORS = frozenset({"and", ",", "&", "plus", "or", "as", "well", ";", "with"})
_WORD = re.compile(r"[^\W_]+")


def words_of(text: str) -> tuple[str, ...]:
    """Lower-cased words of a name or phrase, split as the tokenizer splits ("t-shirt" -> t, shirt)."""
    return tuple(_WORD.findall(text.lower()))


def is_word(w: str) -> bool:
    return any(c.isalnum() for c in w)


# --- words: plurals and typos --------------------------------------------------------------------


@lru_cache(maxsize=65536)
def singulars(word: str) -> frozenset[str]:
    """The word and the singulars it might be the plural of ("knives" -> knive, knif, knife)."""
    out = {word}
    if len(word) > 3 and word.endswith("ies"):
        out.add(word[:-3] + "y")
    if len(word) > 3 and word.endswith("ves"):
        out |= {word[:-3] + "f", word[:-3] + "fe"}
    if len(word) > 3 and word.endswith("es"):
        out.add(word[:-2])
    if len(word) > 2 and word.endswith("s") and not word.endswith("ss"):
        out.add(word[:-1])
    return frozenset(out)


def edit_distance(a: str, b: str, limit: int = 3) -> int:
    """Optimal-string-alignment distance (insert, delete, substitute, swap neighbours), capped at limit+1."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        if min(cur) > limit and min(prev) > limit:
            return limit + 1  # no cell of this row or the last can come back under the limit
        prev2, prev = prev, cur
    return min(prev[-1], limit + 1)


def tolerance(word: str) -> int:
    """Typos forgiven in a known word: one in 3-6 letters, two from 7 letters on."""
    return 0 if len(word) <= 2 else 1 if len(word) <= 6 else 2


@lru_cache(maxsize=65536)
def word_distance(said: str, known: str) -> int | None:
    """0 for the same word (up to plural), the typo distance if forgivable, else None.

    In three-letter words only a dropped, doubled or swapped letter counts as a typo
    ("cupp", "cpu" -> cup): a replaced one makes another word (cup/cap/can).
    """
    if known in singulars(said) or said == known:
        return 0
    if len(known) == 3 and len(said) == 3 and sorted(said) != sorted(known):
        return None
    limit = tolerance(known)
    best = min(edit_distance(s, known, limit) for s in singulars(said) | {said})
    return best if best <= limit else None


# --- the scene's names ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Form:
    """One way to say a scene object: its name (priority 0), an alias (1), or its head noun (2)."""

    words: tuple[str, ...]
    name: str
    priority: int
    exact: bool = False
    """Matched without typo tolerance (the name written apart or together: "tea pot", "cerealbox")."""


@dataclass(frozen=True)
class SceneNames:
    names: tuple[str, ...]
    forms: tuple[Form, ...]
    _starting: dict[tuple[str, bool], tuple[tuple[Form, int], ...]] = field(
        default_factory=dict, init=False, compare=False, repr=False)
    """Word said -> the forms whose first word it may be, with the typo distance (a memo)."""

    def starting(self, word: str, fuzzy: bool) -> tuple[tuple[Form, int], ...]:
        """The forms, in order, whose first word `word` may be, each with its typo distance."""
        key = (word, fuzzy)
        hits = self._starting.get(key)
        if hits is None:
            if len(self._starting) >= 8192:
                self._starting.clear()
            hits = self._starting[key] = tuple(
                (f, d) for f in self.forms for d in [_word_at(word, f.words[0], fuzzy and not f.exact)] if d is not None)
        return hits

    @classmethod
    def from_objects(cls, objects: Iterable[str]) -> SceneNames:
        names = tuple(dict.fromkeys(o for o in objects if words_of(o)))
        forms: list[Form] = []
        for n in names:
            forms.append(Form(words_of(n), n, 0))
            entry = CATALOGUE.get(" ".join(words_of(n))) or lookup(n)
            if entry is not None:
                for alias in (entry.name, *entry.aliases):
                    if words_of(alias) != words_of(n):
                        forms.append(Form(words_of(alias), n, 1))
        # Written together or apart: "cerealbox" for the cereal box, "tea pot" for the teapot.
        for n in names:
            w = words_of(n)
            if len(w) > 1:
                forms.append(Form(("".join(w),), n, 1, exact=True))
            elif len(w[0]) >= 6 and w[0].isalpha():
                forms += [Form((w[0][:i], w[0][i:]), n, 1, exact=True) for i in range(3, len(w[0]) - 2)]
        # Part of a multi-word name, if no other object shares it: its head noun ("the box" for the
        # cereal box), then its first word ("the remote" for the remote control).
        taken = {f.words for f in forms}
        for position, priority in ((-1, 2), (0, 3)):
            owners: dict[str, set[str]] = {}
            for n in names:
                for word in words_of(n):
                    owners.setdefault(word, set()).add(n)
            for n in names:
                w = words_of(n)
                part = w[position] if len(w) > 1 else None
                if part and len(owners[part]) == 1 and (part,) not in taken and part not in DETERMINERS:
                    forms.append(Form((part,), n, priority))
                    taken.add((part,))
        return cls(names, tuple(forms))


@dataclass(frozen=True)
class Match:
    name: str
    start: int
    end: int
    cost: int
    """Typos corrected (0 for an exact match) plus the form's priority as a tie-breaker."""
    partial: bool = False
    """Only part of a multi-word name was said ("the box" for the cereal box)."""


def _word_at(said: str, known: str, fuzzy: bool) -> int | None:
    """The typo distance of one word of a form, or None if it is not that word."""
    if fuzzy:
        return word_distance(said, known)
    return 0 if known in singulars(said) else None


def _match_at(words: Sequence[str], i: int, form: Form, fuzzy: bool) -> int | None:
    """Total typo distance if `form` is said at words[i:], else None."""
    if i + len(form.words) > len(words):
        return None
    total = 0
    for said, known in zip(words[i:i + len(form.words)], form.words):
        d = _word_at(said, known, fuzzy and not form.exact)
        if d is None:
            return None
        total += d
    return total


def find_objects(words: Sequence[str], scene: SceneNames, fuzzy: bool) -> list[Match]:
    """Non-overlapping object matches: longest first, then fewest typos, then names before aliases."""
    found: list[tuple[int, int, int, int, Match]] = []
    for i in range(len(words)):
        if not is_word(words[i]) or words[i] in DETERMINERS:
            continue
        for f, first in scene.starting(words[i], fuzzy):
            d = first if len(f.words) == 1 else _match_at(words, i, f, fuzzy)
            if d is not None:
                found.append((-len(f.words), d, f.priority, -i,
                              Match(f.name, i, i + len(f.words), d + f.priority, f.priority >= 2)))
    found.sort(key=lambda t: t[:4])
    chosen: list[Match] = []
    for *_, m in found:
        if all(m.end <= c.start or m.start >= c.end for c in chosen):
            chosen.append(m)
    return sorted(chosen, key=lambda m: m.start)
