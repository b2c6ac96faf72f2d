"""Several instructions in one utterance, and corrections inside one (pure).

People say "Slide the spoon to the left. Place it in front of the cup.", "on second thought,
put it far from the bowl" and "to the right - I mean left - of the tray". Sentence ends and
restart phrases split an utterance into clauses (nlu/tasks.py decides which are tasks of their
own and which replace an earlier one); a correction phrase before a relation word replaces the relation word
said just before it. The phrases live in templates/clauses.txt.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence


_SENTENCE_END = re.compile(r"(?<=[.!?;])\s+")


def _alternation(phrases: Iterable[str]) -> str:
    return "|".join(re.escape(p).replace(r"\ ", r"\s+") for p in sorted(set(phrases), key=len, reverse=True))


_TOKEN = re.compile(r"[\w']+|[^\w\s]")
_WORD = re.compile(r"[^\W\d_]+")
_REPAIR_DETERMINERS = frozenset({"the", "a", "an", "my", "your", "this"})
_PRONOUNS = frozenset({"it", "them"})
_PREPOSITIONS = frozenset({"to", "of", "from", "on", "at", "by", "with"})
_JOINERS = frozenset({"and", "then", "or", "but", "after", "next", "first", "also", "too"})
"""Words that end a noun phrase and join another task ("... the plate and then ...")."""


@dataclass(frozen=True)
class _Token:
    word: str
    start: int
    end: int


def _tokens(text: str) -> list[_Token]:
    return [_Token(m.group(0).lower(), m.start(), m.end()) for m in _TOKEN.finditer(text)]


@dataclass(frozen=True)
class Clauses:
    restart: re.Pattern[str]
    correct: re.Pattern[str] | None
    markers: frozenset[tuple[str, ...]] = frozenset()
    """Self-repair markers ("sorry", "I mean", "er", "make that"): what follows replaces what was said."""
    phrases: frozenset[tuple[str, ...]] = frozenset()
    """Every relation phrasing, as words: what a repair of the relation starts with."""
    marker_starts: frozenset[str] = frozenset()
    phrase_starts: frozenset[str] = frozenset()
    """The first words of the markers and phrasings (most words start none)."""
    keywords: frozenset[str] = frozenset()
    """Relation words ("right", "behind"): a repair may say the relation without its preposition."""
    spoken: dict[str, str] = field(default_factory=dict)
    """Homophones of relation words ("rite" -> right): the NER and the ruler read the word meant."""

    @classmethod
    def build(cls, path: Path, relation_words: Iterable[str], phrases: Iterable[Sequence[str]] = (),
              homophones: dict[str, str] | None = None) -> Clauses:
        """Compile templates/clauses.txt; `relation_words` are the words a correction may replace,
        `phrases` the relation phrasings (as words) a self-repair may replace."""
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.startswith("#")]
        restart = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("restart:")]
        correct = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("correct:")]
        repair = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("repair:")]
        markers = frozenset(tuple(m.lower().split()) for m in restart + correct + repair)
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
            rf"(?P<new>{words})\b(?(mid)(?=\s*(?:[-,.;!?]|$)))\s*(?:-\s*|,\s*)?", re.IGNORECASE) \
            if words and correct else None
        # (After words between, the correction is the word alone: "left of the bowl - no, right";
        # "left of the apple er right of the apple" is a self-repair of the whole phrase, `repaired`.)
        said = frozenset(tuple(p) for p in phrases if p)
        if homophones is None and path.with_name("homophones.txt").is_file():  # templates/homophones.txt
            homophones = {k.strip().lower(): v.strip().lower() for k, v in (
                ln.split(":", 1) for ln in path.with_name("homophones.txt").read_text(encoding="utf-8").splitlines()
                if ":" in ln and not ln.startswith("#"))}
        vocabulary = {w for p in said for w in p}
        spoken = {k: v for k, v in (homophones or {}).items() if not k.startswith("^") and v in vocabulary
                  and v not in ("to", "of") and k.isalpha()}
        return cls(restart_re, correct_re, markers, said, frozenset(m[0] for m in markers if m),
                   frozenset(p[0] for p in said), frozenset(w.lower() for w in relation_words), spoken)

    def corrected(self, text: str) -> str:
        """ "to the right - I mean left - of the tray" -> "to the left of the tray"; then self-repairs
        of a relation with its reference or of an object (`repaired`)."""
        if self.spoken:  # "on the rite of the juice": the ruler and the NER read "right"
            text = _WORD.sub(lambda m: self.spoken.get(m.group(0).lower(), m.group(0)), text)
        if self.correct is not None:
            text = self.correct.sub(lambda m: f"{m['new']}{m['mid'] or ''} ", text).strip()
        return self.repaired(text)

    def repaired(self, text: str) -> str:
        """Self-repairs as people speak: the later relation, object or reference after a repair
        marker stands, in place of the one said just before it.

        "move the cup left of the plate, sorry, right of it" -> "move the cup right of the plate";
        "put the fork, no wait, the spoon behind the bowl" -> "put the spoon behind the bowl";
        "put the cup behind the bowl er no the plate" -> "put the cup behind the plate".
        A repair that starts with a verb ("..., no wait, put it on the plate") is a restart, left
        to `split`; words after a marker that are no relation or object phrase are left as said.
        """
        for _ in range(4):  # each repair shortens the text; a few per utterance at most
            toks = _tokens(text)
            for i in range(2, len(toks)):
                run = self._marker_run(toks, i)
                if run is None:
                    continue
                new = self._repair(text, toks[:i], toks[run:])
                if new is not None:
                    text = new
                    break
            else:
                return text
        return text

    def _marker_run(self, toks: Sequence[_Token], i: int) -> int | None:
        """The index after the repair markers starting at toks[i] (with the commas and dashes between
        them), or None if no marker starts there."""
        j, found = i, False
        while j < len(toks):
            if not toks[j].word[0].isalnum():
                if toks[j].word in ",-—–.;:!":
                    j += 1
                    continue
                break
            n = self._marker_at(toks, j)
            if not n:
                break
            j, found = j + n, True
        return j if found and toks[i].word[0].isalnum() else None

    def _marker_at(self, toks: Sequence[_Token], j: int) -> int:
        if toks[j].word not in self.marker_starts:
            return 0
        if toks[j].word == "know" and j > 0 and toks[j - 1].word in ("you", "i", "don't", "y'"):
            return 0  # "you know" is a filler; "know" alone is what a recogniser writes for "no"
        words = tuple(t.word for t in toks[j:j + 4])
        return max((len(m) for m in self.markers if words[:len(m)] == m), default=0)


    def _phrase_at(self, words: Sequence[str], i: int) -> int:
        """The length of the longest relation phrasing starting at words[i] (0 if none)."""
        if i >= len(words) or words[i] not in self.phrase_starts:
            return 0
        return max((len(p) for p in self.phrases if tuple(words[i:i + len(p)]) == p), default=0)

    def _repair(self, text: str, before: Sequence[_Token], after: Sequence[_Token]) -> str | None:
        said = [t for t in before if t.word[0].isalnum()]
        new = [t for t in after]
        while new and not new[0].word[0].isalnum():
            new = new[1:]
        if len(said) < 2 or not new:
            return None
        words = [t.word for t in said]
        later = [t.word for t in new]
        rest = text[new[0].start:]
        # The object said just before the marker: "the bowl" in "behind the bowl, sorry, ...".
        np_at = self._last_noun_phrase(words)
        n = self._phrase_at(later, 0) or self._keyword_phrase(later)
        if n:  # a relation said again: "..., sorry, right of it", "..., make that to the right"
            at = max((i for i in range(len(words)) if self._phrase_at(words, i)), default=None)
            if at is None or np_at is not None and np_at < at:
                return None
            reference = text[said[np_at].start:said[-1].end] if np_at is not None else ""
            if reference and not any(w.isalnum() for w in later[n:]):
                # "to the left of the kettle, ..., to the right": the preposition said before, then the reference
                old = words[at:at + self._phrase_at(words, at)]
                prep = old[-1] if old and old[-1] in _PREPOSITIONS and later[n - 1] != old[-1] else ""
                rest = text[new[0].start:new[n - 1].end] + (f" {prep} " if prep else " ") + reference \
                    + text[new[n - 1].end:]
            elif reference:
                pronoun = next((t for t in new[n:] if t.word in _PRONOUNS), None)
                if pronoun is not None:
                    rest = text[new[0].start:pronoun.start] + reference + text[pronoun.end:]
            return text[:said[at].start] + rest
        k = 1 if later[0] in _PREPOSITIONS and len(later) > 1 else 0
        if later[k] in _REPAIR_DETERMINERS and np_at is not None:  # "..., no, the plate"
            if k and (np_at == 0 or words[np_at - 1] != later[0]):
                return None  # "near the bowl, sorry, to the plate" names another relation
            first = next((i for i, w in enumerate(words) if w in _REPAIR_DETERMINERS), np_at)
            if not k and any(self._phrase_at(later, i) for i in range(1, len(later))) and first < np_at:
                np_at = first  # "the fork next to the plate, sorry, the knife next to the plate": all again
            return text[:said[np_at].start] + text[new[k].start:]
        return None

    def _keyword_phrase(self, words: Sequence[str]) -> int:
        """The length of a relation said without its preposition at the start of `words` ("to the
        right", "the left"): up to a relation word within the first three words, else 0."""
        for i, w in enumerate(words[:3]):
            if w in self.keywords:
                return i + 1
            if w not in ("to", "on", "the", "at", "in", "its"):
                return 0
        return 0

    def _last_noun_phrase(self, words: Sequence[str]) -> int | None:
        """Where the noun phrase that ends `words` starts ("the cereal box"), if they end in one."""
        for d in range(len(words) - 1, max(-1, len(words) - 6), -1):
            if words[d] in _REPAIR_DETERMINERS:
                tail = words[d + 1:]
                if tail and all(w.isalnum() and w not in _JOINERS and not self._phrase_at(words, d + 1 + k)
                                for k, w in enumerate(tail)):
                    return d
                return None
        return None

    def split(self, text: str) -> list[tuple[str, bool]]:
        """The clauses of an utterance, in order, without empty ones, each with whether a restart
        phrase opened it (nlu.tasks: a restart replaces the instruction before it)."""
        out: list[tuple[str, bool]] = []
        for sentence in _SENTENCE_END.split(text):
            out += [(part.strip(" ,;:-"), k > 0) for k, part in enumerate(self.restart.split(" " + sentence))]
        return [(c, r) for c, r in out if any(ch.isalnum() for ch in c)]
