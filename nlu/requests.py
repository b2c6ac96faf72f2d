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
_COPULA = re.compile(r" (?:is sitting|is standing|is now|really is|is|are|'s|s|sits|stands) ")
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
                return _read(request, m)
        for request, pattern in self.stacked:
            if pattern.fullmatch(norm):
                return RequestMatch(request)
        return None

    def frames(self, request: str, text: str) -> bool:
        """Does a pattern of `request` match the whole of `text` (a frame of nlu.kinds.FRAMED, which
        finds its words anywhere itself; a part of the utterance would find them where they are not)?"""
        norm = normalise(text)
        return any(p.fullmatch(said) for said in dict.fromkeys((norm, self._strip_polite(norm)))
                   for r, p in self.patterns if r == request)

    def arguments(self, request: str, text: str) -> RequestMatch | None:
        """The arguments of `request`, which the kind classifier heard in `text`, read by that
        request's patterns: on the whole utterance, else on its end (extra clauses said before it:
        "brilliant, what does 'left of' mean"), else on its start (said after it). None if no
        pattern of the request matches any of them (the caller may read the NER's roles instead)."""
        norm = normalise(text)
        patterns = [p for r, p in self.patterns if r == request]
        words = norm.split()
        spans = [norm] + [" ".join(words[i:]) for i in range(1, len(words))] \
            + [" ".join(words[:j]) for j in range(len(words) - 1, 0, -1)]
        for span in spans:
            span = span.strip(_EDGE)
            found = [m for said in dict.fromkeys((span, self._strip_polite(span))) for p in patterns
                     if (m := p.fullmatch(said))]
            if found:  # the pattern that explains the most words: "is it true that X" is about X
                return _read(request, min(found, key=_argument_length))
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


def _argument_length(m: re.Match[str]) -> int:
    return sum(len(v) for v in m.groupdict().values() if v)


def _read(request: str, m: re.Match[str]) -> RequestMatch:
    """A pattern's match as the request's arguments."""
    g = m.groupdict()
    phrase = g.get("phrase") or g.get("term")
    claim = g.get("claim")  # "the fork is left of the knife": the placement, read as "the fork left of the knife"
    statement = g.get("statement") or (_COPULA.sub(" ", claim, count=1) if claim is not None else None)
    return RequestMatch(request, _unquote(phrase), statement, g.get("object"),
                        g.get("count") is not None, _is_quoted(phrase), _is_one_word(g.get("term")),
                        _number(g.get("number"), g.get("one")), _unquote(g.get("like")))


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
