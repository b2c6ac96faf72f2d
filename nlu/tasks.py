"""Several tasks in one utterance (pure): which clauses are tasks of their own, and the outcome they make.

People say "put the cup left of the plate and the fork behind it", "first put the apple on the
plate, then the banana next to it", "Put the tea right of the cup. Then put the milk left of the
cup." Those are a queue of tasks (GroundedCommand.then), done in the order said. A later
instruction for the same target replaces the earlier one ("Put the cup near the kettle. Hmm. Put
the cup on the tray." is one task), as a restart does ("no wait, ..."), unless the person
sequences them explicitly ("first ... then ..."). A task that fails to ground makes the whole
utterance that error, saying which part: never a queue with a task silently left out.
The connecting phrases live in templates/tasks.txt.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Protocol, Sequence

from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome, Request

PRONOUNS = frozenset({"it", "this", "that", "them", "one", "the", "same", "thing"})
"""Words that name no object of their own as a task's target ("and put it ...")."""
_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")


def _alternation(phrases: Iterable[str]) -> str:
    return "|".join(re.escape(p).replace(r"\ ", r"\s+") for p in sorted(set(phrases), key=len, reverse=True))


@dataclass(frozen=True)
class Piece:
    """One clause of an utterance, and how it was joined to the one before."""

    text: str
    restart: bool = False
    """It follows a restart phrase ("no wait, ..."): it replaces the instruction before it."""
    sequenced: bool = False
    """It follows "then", "after that", ...: a task of its own, even for the same target."""


@dataclass(frozen=True)
class Said:
    """A piece's outcome, and whether the piece was an instruction (a command, or one gone wrong)."""

    outcome: Outcome
    is_instruction: bool
    piece: Piece
    target: str | None = None
    """The object it is about: a command's target, or the one an instruction gone wrong names."""


class Reader(Protocol):
    """What the splitter asks of the pipeline about a stretch of an utterance (nlu.understander)."""

    def mentions_in(self, text: str) -> list[tuple[str, int, int]] | None:
        """The pipeline's role phrases in it, (label, start, end) in characters, in order; None if that
        cannot be said in the text's own characters (it was read with run-together words split)."""
        ...

    def says_task(self, text: str) -> bool:
        """Does it say where something goes (a relation phrase and an object after it)?"""
        ...

    def names_target(self, text: str, pronoun: bool) -> bool:
        """Does it name an object to move (with `pronoun`, "it" counts)?"""
        ...


@dataclass(frozen=True)
class TaskSplitter:
    then: re.Pattern[str]
    """A connector between two tasks anywhere in a clause ("..., then ...", "... and after that ...")."""
    opening_then: re.Pattern[str]
    """The same connectors opening a sentence ("Then put the milk ...")."""
    first: re.Pattern[str]
    """What opens the first of several tasks ("first", "to begin with"), dropped."""

    @classmethod
    def build(cls, path: Path) -> TaskSplitter:
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.startswith("#")]
        tagged: dict[str, list[str]] = {"then": [], "and": [], "first": []}
        for ln in lines:
            tag, _, phrase = ln.partition(":")
            if tag in tagged and phrase.strip():
                tagged[tag].append(phrase.strip())
        # "next to" is a relation, not "next"; "then" at the very end joins nothing. A comma alone
        # joins like "and" ("put the knife right of the plate, the fork left of it and ...").
        edge = r"(?:^|(?<=[\s,;:-]))"
        joined = (rf"{edge}(?P<then>{_alternation(tagged['then'])})\b|{edge}(?P<and>{_alternation(tagged['and'])})\b"
                  r"|(?P<list>,)")
        then = re.compile(rf"[\s,;:-]*(?:{joined})(?!\s+to\b)[\s,:]*(?=\S)", re.IGNORECASE)
        opening = re.compile(rf"^\s*(?:{_alternation(tagged['then'])})\b(?!\s+to\b)[\s,:]*(?=\S)", re.IGNORECASE)
        first = re.compile(rf"^\s*(?:{_alternation(tagged['first'])})\b(?!\s+(?:one|task|thing)\b)[\s,:]*(?=\S)",
                           re.IGNORECASE)
        return cls(then, opening, first)

    def pieces(self, sentences_and_restarts: Sequence[tuple[str, bool]], reader: Reader) -> list[Piece]:
        """The clauses of an utterance split further where one task ends and the next begins.

        `sentences_and_restarts` are the clauses the sentence ends and restart phrases give, each
        with whether it follows a restart. A connector splits only where both sides say a task of
        their own; a bare "and" or a comma only where both name an object to move, the later one
        not just "it" ("On the counter, put the milk ..." is one task). A clause is looked at only
        if the reader finds two relation phrases in it.
        """
        out: list[Piece] = []
        for text, restart in sentences_and_restarts:
            opened = self.opening_then.match(text)
            sequenced = opened is not None and not restart and bool(out)
            if opened is not None and reader.says_task(text[opened.end():]):
                text = text[opened.end():]
            mentions = reader.mentions_in(text) if self.then.search(text) else []
            if mentions is not None and sum(label == "RELATION" for label, _, _ in mentions) < 2:
                out.append(Piece(text, restart, sequenced))
            else:
                out += self._split(text, restart, sequenced, reader, mentions)
        if len(out) > 1:
            out = [Piece(self._without_first(p.text), p.restart, p.sequenced) for p in out]
        return out

    def _split(self, text: str, restart: bool, sequenced: bool, reader: Reader,
               mentions: list[tuple[str, int, int]] | None) -> list[Piece]:
        matches = list(self.then.finditer(text))
        if not matches:
            return [Piece(text, restart, sequenced)]
        pieces: list[Piece] = []
        start, flags = 0, (restart, sequenced)
        for i, m in enumerate(matches):
            end = matches[i + 1].start() if i + 1 < len(matches) else len(text)
            if mentions is not None and not _may_join(text, mentions, (start, m.start()), (m.end(), end),
                                                      m.group("then") is not None):
                continue  # told by the whole clause's reading, without reading the pieces again
            # The texts the pieces will have, so the pipeline's reading of them is read once.
            left = self._without_first(text[start:m.start()].strip(" ,;:-"))
            right = text[m.end():end].strip(" ,;:-")
            if _ALTERNATIVE.match(right):  # "in front of the juice, or maybe behind it": a choice offered, no task
                continue
            if not left.strip() or not reader.says_task(left) or not reader.says_task(right):
                continue
            if m.group("then") is None and not (reader.names_target(left, True) and reader.names_target(right, False)):
                continue
            pieces.append(Piece(text[start:m.start()].strip(" ,;:-"), *flags))
            start, flags = m.end(), (False, m.group("then") is not None)
        pieces.append(Piece(text[start:].strip(" ,;:-"), *flags))
        return pieces

    def _without_first(self, text: str) -> str:
        m = self.first.match(text)
        return text[m.end():] if m is not None else text


def _may_join(text: str, mentions: Sequence[tuple[str, int, int]], left: tuple[int, int], right: tuple[int, int],
              then: bool) -> bool:
    """Can a connector between `left` and `right` (character ranges) join two tasks, by the whole
    clause's reading? Both sides need a relation phrase; joined by "and" or a comma, both need words
    before their relation phrase that can name an object to move, not a pronoun ("..., behind it")."""
    firsts = [next((a for label, a, b in mentions if label == "RELATION" and lo <= a and b <= hi), None)
              for lo, hi in (left, right)]
    if firsts[0] is None or firsts[1] is None:
        return False
    return then or all(set(_WORD.findall(text[lo:a].lower())) - PRONOUNS - _JOINING
                       for (lo, _), a in zip((left, right), firsts))


_WORD = re.compile(r"[^\W\d_]+")
_ALTERNATIVE = re.compile(r"(?:or|either)\b", re.IGNORECASE)
_JOINING = frozenset({"a", "an", "and", "plus", "also", "then", "uh", "um", "er", "erm"})


def same_target(earlier: Said, later: Said) -> bool:
    """Both are about the same object ("Don't put the fork near the knife. Put it far from the knife.")."""
    return earlier.target is not None and earlier.target == later.target


def tasks_of(said: Sequence[Said], in_task: Callable[[str, str, NluError], NluError]) -> Outcome:
    """The outcome of an utterance of several clauses.

    Instructions make tasks, in order: a restart replaces the instruction before it, and so does
    a later instruction for the same target, unless sequenced ("then"). One task: its outcome;
    several: the first with the others as `then`, or, if one failed to ground, that error as
    `in_task(ordinal, the part's text, error)` words it. No instruction at all: the last cue, else
    the last request, else the last answer (as before several tasks were understood).
    """
    tasks: list[Said] = []
    for s in said:
        if not (s.is_instruction or isinstance(s.outcome, GroundedCommand)):
            continue
        if tasks and (s.piece.restart or (not s.piece.sequenced and same_target(tasks[-1], s))):
            tasks[-1] = s
        else:
            tasks.append(s)
    if not tasks:
        for kind in (Cue, Request):
            found = [s.outcome for s in said if isinstance(s.outcome, kind)]
            if found:
                return found[-1]
        return said[-1].outcome if said else NluError("empty_input", "")
    if len(tasks) == 1:
        return tasks[0].outcome
    for k, s in enumerate(tasks):
        if isinstance(s.outcome, NluError):
            return in_task(_ORDINALS[min(k, len(_ORDINALS) - 1)], s.piece.text, s.outcome)
    commands = [s.outcome for s in tasks if isinstance(s.outcome, GroundedCommand)]
    first, *rest = commands
    return GroundedCommand(first.target, first.relation, first.references, first.degree, tuple(rest))
