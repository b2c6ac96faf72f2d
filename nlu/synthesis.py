"""Templates -> annotated training sentences for the role NER (TARGET, RELATION, REFERENCE).

A sentence is assembled piece by piece from a frame of templates/frames.txt, so every labelled
span's character offsets are known exactly (no searching the text afterwards, which breaks on
repeated words). Variety the NER must not depend on is sampled on purpose: object words (the
catalogue, templates/objects.txt and made-up words, so that roles are learned from the sentence
rather than the noun), adjectives, plurals, typos, politeness, ASR-style fillers, case and
punctuation. Pure: all randomness comes from the numpy Generator passed in.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence, TypeVar

import numpy as np

from agent.core.catalogue import CATALOGUE
from nlu.templates import Templates

T = TypeVar("T")

TARGET, RELATION, REFERENCE = "TARGET", "RELATION", "REFERENCE"
LABELS = (TARGET, RELATION, REFERENCE)
SYNTHESIS_VERSION = 3
"""Bump when the sampling below changes, so a model trained by an older version is seen as stale."""


@dataclass(frozen=True)
class Annotated:
    """A training sentence and its labelled spans as (start_char, end_char, label)."""

    text: str
    spans: tuple[tuple[int, int, str], ...]


_SLOT = re.compile(r"\{(\w+)\}")
_MORE_REFERENCES = (0, 1, 1, 1, 2)
"""References beyond the least a relation with a range of counts is said with ("among": 2-4, mostly 3)."""
_SYLLABLES = ("ba", "ko", "mi", "lu", "te", "za", "ro", "pi", "nu", "ve", "do", "sha", "gri", "fen", "tor", "wim",
              "qua", "bel", "dax", "zor", "pim", "lok", "sni", "bru", "tal", "mek")


class _Builder:
    """Concatenates text pieces, remembering the character span of labelled ones."""

    def __init__(self) -> None:
        self.parts: list[str] = []
        self.spans: list[tuple[int, int, str]] = []
        self.length = 0

    def add(self, text: str, label: str | None = None) -> None:
        if not text:
            return
        if self.parts and not self.parts[-1].endswith(" ") and not text.startswith((",", " ", "'s")):
            self._raw(" ")
        if label is not None:
            self.spans.append((self.length, self.length + len(text), label))
        self._raw(text)

    def _raw(self, text: str) -> None:
        self.parts.append(text)
        self.length += len(text)

    def build(self) -> Annotated:
        return Annotated("".join(self.parts), tuple(self.spans))


def pluralise(word: str) -> str:
    """English plural of a noun's last word, for the few rules object names need."""
    if re.search(r"(s|x|z|ch|sh)$", word):
        return word + "es"
    if re.search(r"[^aeiou]y$", word):
        return word[:-1] + "ies"
    if word.endswith("fe"):
        return word[:-2] + "ves"
    if word.endswith("f"):
        return word[:-1] + "ves"
    return word + "s"


def typo(word: str, rng: np.random.Generator) -> str:
    """One keyboard-style slip: drop, double, swap or replace a letter (words of 4+ letters)."""
    if len(word) < 4:
        return word
    i = int(rng.integers(1, len(word) - 1))
    kind = int(rng.integers(4))
    if kind == 0:
        return word[:i] + word[i + 1:]
    if kind == 1:
        return word[:i] + word[i] + word[i:]
    if kind == 2:
        return word[:i] + word[i + 1] + word[i] + word[i + 2:]
    return word[:i] + "aeiourstnl"[int(rng.integers(10))] + word[i + 1:]


def object_vocabulary(templates: Templates) -> list[str]:
    """Catalogue names and aliases plus templates/objects.txt (made-up words are added when sampling)."""
    words = {e.name for e in CATALOGUE.values()} | {a for e in CATALOGUE.values() for a in e.aliases}
    return sorted(words | set(templates.objects))


class Synthesiser:
    """Samples annotated command sentences from a Templates set."""

    def __init__(self, templates: Templates, rng: np.random.Generator) -> None:
        self.t = templates
        self.rng = rng
        self.vocabulary = object_vocabulary(templates)

    def _pick(self, seq: Sequence[T]) -> T:
        return seq[int(self.rng.integers(len(seq)))]

    def _chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def _made_up_word(self) -> str:
        n = int(self.rng.integers(2, 4))
        return "".join(self._pick(_SYLLABLES) for _ in range(n))

    def object_name(self) -> str:
        name = self._made_up_word() if self._chance(0.25) else self._pick(self.vocabulary)
        words = name.split()
        if self._chance(0.06):
            words[-1] = pluralise(words[-1])
        if self._chance(0.08):
            j = int(self.rng.integers(len(words)))
            words[j] = typo(words[j], self.rng)
        return " ".join(words)

    def _misspelt(self, phrase: str, p: float) -> str:
        """Now and then one typo in one longer word of a phrase ("to the rigth of")."""
        words = phrase.split()
        long = [i for i, w in enumerate(words) if len(w) >= 4]
        if long and self._chance(p):
            j = long[int(self.rng.integers(len(long)))]
            words[j] = typo(words[j], self.rng)
        return " ".join(words)

    def _verb(self) -> str:
        """A verb from verbs.txt, or a made-up one: the verb's place, not the word, says it is a verb."""
        return self._made_up_word() if self._chance(0.1) else self._pick(self.t.verbs)

    def noun_phrase(self) -> tuple[str, str]:
        """(determiner, labelled words): 'the' + 'small red cup'."""
        r = self.rng.random()
        det = "the" if r < 0.78 else "a" if r < 0.83 else "that" if r < 0.86 else "this" if r < 0.89 \
            else "my" if r < 0.91 else ""
        adjectives = [self._pick(self.t.adjectives) for _ in range(int(self.rng.choice([0, 0, 0, 0, 1, 1, 2])))]
        return det, " ".join(adjectives + [self.object_name()])

    def _add_np(self, b: _Builder, label: str) -> None:
        det, words = self.noun_phrase()
        b.add(det)
        b.add(words, label)

    def _add_refs(self, b: _Builder, n: int) -> None:
        if n == 1 and self._chance(0.08):  # "put the cup next to it"
            b.add("it", REFERENCE)
            return
        if n == 2 and self._chance(0.1):
            b.add("both")
        for k in range(n):
            if k > 0:
                last = k == n - 1
                if not last:
                    b.add(",")
                elif n > 2 and self._chance(0.3):
                    b.add(", and")
                else:
                    b.add("and")
            self._add_np(b, REFERENCE)

    def _relation(self) -> tuple[str, int]:
        """(phrase, number of references) of a known relation, or now and then of a novel one."""
        if self._chance(0.08):
            return self._pick(self.t.novel_relations), 1
        rid = self._pick(sorted(self.t.relations))
        phrase = self._pick(self.t.relations[rid].phrases)
        return phrase, self._reference_count(*self.t.relations[rid].references)

    def _reference_count(self, least: int, most: int | None) -> int:
        """A fixed count as it is; else mostly one more than the least, now and then the least or two more."""
        if most == least:
            return least
        return least + int(self.rng.choice([k for k in _MORE_REFERENCES if most is None or least + k <= most]))

    def _phrase_of(self, rid: str) -> str:
        return self._pick(self.t.relations[rid].phrases)

    def command(self) -> Annotated:
        frame = self._pick(self.t.frames)
        phrase, n_refs = self._relation()
        negated, n_negated = self._relation()
        gaps = [p for r in self.t.relations.values() for p in r.gap_phrases]
        target_is_it = "{target} and" not in frame and "it is" not in frame and "it's" not in frame \
            and self._chance(0.12)
        b = _Builder()
        if frame.startswith("{verb}") and self._chance(0.45):
            b.add(self._preamble())
        pieces = [p for p in _SLOT.split(frame) if p.strip()]
        slots = set(_SLOT.findall(frame))
        previous = ""
        for piece in pieces:
            if piece == "relation" and previous == "target" and self._chance(0.15):
                b.add(self._modifier())  # "put the mug squarely behind the kettle": no role
            previous = piece
            if piece in slots:
                if piece == "verb":
                    b.add(self._verb())
                elif piece == "target":
                    if target_is_it:
                        b.add("it", TARGET)
                    else:
                        self._add_np(b, TARGET)
                elif piece == "relation":
                    b.add(self._misspelt(phrase, 0.07), RELATION)
                elif piece == "refs":
                    self._add_refs(b, n_refs)
                elif piece == "ref":
                    self._add_refs(b, 1)
                elif piece == "neg_relation":
                    b.add(self._misspelt(negated, 0.05), RELATION)
                elif piece == "neg_refs":
                    self._add_refs(b, n_negated)
                elif piece == "side":
                    b.add(self._pick(self.t.sides)[1], RELATION)
                elif piece == "near":
                    b.add(self._phrase_of("close_to"), RELATION)
                elif piece == "gap":
                    b.add(self._pick(gaps), RELATION)
                elif piece == "place":
                    b.add(self._pick(self.t.places))
                if self._chance(0.05):
                    b.add(self._pick(self.t.fillers))
            else:
                for chunk in piece.strip().split(" "):
                    b.add(chunk)
        if pieces and pieces[-1] in ("refs", "ref") and self._chance(0.1):
            if self._chance(0.5):
                b.add(",")
            b.add(self._trailing())  # "..., handle facing me"
        if self._chance(0.2):
            b.add(self._pick(self.t.polite_after))
        return self._surface(b.build())

    def _preamble(self) -> str:
        """An opening: mostly politeness ("could you"), now and then one with a noun ("be a star and")."""
        m = self.t.modifiers
        if m.preambles and self._chance(0.2):
            return self._filled(self._pick(m.preambles))
        return self._pick(self.t.polite_before)

    def _modifier(self) -> str:
        """A degree word, manner adverb or comparative word said before the relation ("slightly")."""
        m = self.t.modifiers
        pool = m.small + m.manner + m.comparative_words
        return self._pick(pool) if pool else ""

    def _trailing(self) -> str:
        m = self.t.modifiers
        return self._filled(self._pick(m.trailing)) if m.trailing else ""

    def _filled(self, template: str) -> str:
        """A modifier template with its {slot}s filled from modifiers.txt's lines of that name."""
        fillers = self.t.modifiers.slots
        return _SLOT.sub(lambda s: self._pick(fillers[s.group(1)]) if fillers.get(s.group(1)) else "", template)

    def incomplete(self) -> Annotated:
        """A command missing its relation, target or references: the NER must not invent them."""
        b = _Builder()
        kind = int(self.rng.integers(3))
        b.add(self._verb())
        if kind != 1:
            self._add_np(b, TARGET)
        if kind != 0:
            phrase, n = self._relation()
            b.add(phrase, RELATION)
            if kind == 2 and n >= 2:
                self._add_np(b, REFERENCE)
        return self._surface(b.build())

    def cue(self) -> Annotated:
        text = self._pick(self.t.cue_examples)
        return self._surface(Annotated(text, ()))

    def _surface(self, a: Annotated) -> Annotated:
        """Case, punctuation and ASR variants that keep every span's offsets valid."""
        text, spans = a.text, list(a.spans)
        if self._chance(0.3):  # ASR: no commas; removing one shifts later offsets
            while "," in text:
                i = text.index(",")
                text = text[:i] + text[i + 1:]
                spans = [(s - 1 if s > i else s, e - 1 if e > i else e, lab) for s, e, lab in spans]
        r = self.rng.random()
        if r < 0.5 and text:
            text = text[0].upper() + text[1:]
        elif r < 0.55:
            text = text.upper()
        end = self.rng.random()
        if end < 0.4:
            text += "."
        elif end < 0.5:
            text += "?"
        elif end < 0.53:
            text += "!"
        return Annotated(text, tuple(spans))


def synthesise(templates: Templates, n: int, rng: np.random.Generator) -> list[Annotated]:
    """n annotated sentences: about 90 % complete commands, 5 % incomplete ones, 5 % cues."""
    s = Synthesiser(templates, rng)
    out = []
    for _ in range(n):
        r = rng.random()
        out.append(s.cue() if r < 0.05 else s.incomplete() if r < 0.10 else s.command())
    return out
