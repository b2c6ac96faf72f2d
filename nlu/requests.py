"""Recognising requests: what a person says to the robot that is not a placing command.

"hello", "never mind", "what does left of mean?", "is the milk behind the bowl?", "undo",
"'next to' is a new relation" (formats.md, kind "request"). The phrases live in
templates/requests.toml; this module only compiles and applies them (pure). Arguments come back
as the words said: the understander grounds them (a relation phrase against the registry, an
object against the scene, a statement as a command).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from agent.core.template_files import read_toml
from agent.core.outcomes import REQUESTS

_QUOTES = "'\"`"
_EDGE = " ?!.,;:-"


@dataclass(frozen=True)
class RequestMatch:
    """A recognised request with its arguments as said (None where the request takes none)."""

    request: str
    phrase: str | None = None
    statement: str | None = None
    object: str | None = None
    two_references: bool = False
    quoted: bool = False
    """The phrase was said in quotes ("what does 'zorp' mean?"): a term asked about, whatever it is."""
    term: bool = False
    """One word said where a word is asked about ("what does zorp mean?", "forget zorp"; a pattern's
    `term` group): a term too, whatever it is. "what is the meaning of life" names no term."""
    number: int | None = None
    """forget: how many of the newest demonstrations (a pattern's `number` group, "two" or "2"; a
    `one` group says one): "forget the last two demonstrations of left of", "that one was wrong"."""
    like: str | None = None
    """new_relation: the relation the new one is like, as said (a pattern's `like` group)."""


@dataclass(frozen=True)
class RequestGrammar:
    patterns: tuple[tuple[str, re.Pattern[str]], ...]
    before: tuple[str, ...]
    after: tuple[str, ...]
    stacked: tuple[tuple[str, re.Pattern[str]], ...] = ()
    """Requests without arguments said several times over: "stop stop stop", "never mind, cancel it"."""

    @classmethod
    def load(cls, path: Path) -> RequestGrammar:
        return _load(Path(path))

    def match(self, text: str) -> RequestMatch | None:
        """The request `text` makes, or None if it is something else (a command, a cue, ...)."""
        norm = self._strip_polite(normalise(text))
        if not norm:
            return None
        for request, pattern in self.patterns:
            m = pattern.fullmatch(norm)
            if m:
                g = m.groupdict()
                phrase = g.get("phrase") or g.get("term")
                return RequestMatch(request, _unquote(phrase), g.get("statement"), g.get("object"),
                                    g.get("count") is not None, _is_quoted(phrase), _is_one_word(g.get("term")),
                                    _number(g.get("number"), g.get("one")), _unquote(g.get("like")))
        for request, pattern in self.stacked:
            if pattern.fullmatch(norm):
                return RequestMatch(request)
        return None

    def _strip_polite(self, norm: str) -> str:
        """Drop openings and closings ("could you please", "thanks"), never the whole utterance."""
        changed = True
        while changed:
            changed = False
            for w in self.before:
                if norm.startswith(w + " "):
                    norm, changed = norm[len(w) + 1:].strip(_EDGE), True
            for w in self.after:
                if norm.endswith(" " + w):
                    norm, changed = norm[: -len(w) - 1].strip(_EDGE), True
        return norm


def normalise(text: str) -> str:
    """Lower case, commas dropped, punctuation trimmed from the ends, whitespace collapsed."""
    t = text.lower().replace(",", " ")
    return " ".join(t.split()).strip(_EDGE)


_NUMBERS = ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def _number(said: str | None, one: str | None) -> int | None:
    """A count as said ("two", "2"); 1 where the pattern's `one` group matched; None where neither did."""
    if said is not None:
        return _NUMBERS.index(said) + 1 if said in _NUMBERS else int(said)
    return 1 if one is not None else None


def _unquote(phrase: str | None) -> str | None:
    if phrase is None:
        return None
    p = " ".join(phrase.split()).strip(_QUOTES + _EDGE).strip()
    return p or None


_NOT_TERMS = frozenset({"it", "that", "this", "these", "those", "them", "what", "which"})
"""Words that point at something said before ("what does that mean?"), not a term asked about."""


def _is_one_word(term: str | None) -> bool:
    words = (_unquote(term) or "").split()
    return len(words) == 1 and words[0] not in _NOT_TERMS


def _is_quoted(phrase: str | None) -> bool:
    return phrase is not None and phrase.strip(_EDGE).strip()[:1] in _QUOTES


@lru_cache(maxsize=4)
def _load(path: Path) -> RequestGrammar:
    data = read_toml(path)
    patterns, stacked = [], []
    for name, body in data["requests"].items():
        if name not in REQUESTS:
            raise ValueError(f"{path}: unknown request {name!r}; expected one of {REQUESTS}")
        patterns += [(name, re.compile(p)) for p in body["patterns"]]
        if not any(re.compile(p).groupindex for p in body["patterns"]):
            one = "|".join(f"(?:{p})" for p in body["patterns"])
            stacked.append((name, re.compile(rf"(?:{one})(?:\s+(?:{one}))+")))
    polite = data.get("polite", {})
    longest_first = lambda ws: tuple(sorted(ws, key=len, reverse=True))  # noqa: E731
    return RequestGrammar(tuple(patterns), longest_first(polite.get("before", [])),
                          longest_first(polite.get("after", [])), tuple(stacked))
