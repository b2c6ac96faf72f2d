"""The kind of a whole utterance: a command, a cue, a request (with its code) or no instruction at all.

A spaCy `textcat` (bag of words and word pairs, exclusive classes; nlu/kind.cfg) decides it over
the whole utterance, so a request keeps its kind with extra clauses around it ("brilliant, thank
you so much", "wait, stop that") and a question about a placement is told from a polite command
("would you agree the fork is left of the knife?" is `holds`, "do you reckon you could put the jar
behind the can?" a command) by the words it is made of, not by the first regular expression that
matches. It is trained, like the role NER, on sentences synthesised from templates/ (seeded):
commands from the NER's frames, cues from cues.txt, requests sampled from the patterns of
requests.toml, polite command and small-talk patterns and extra clauses from kinds.toml.

Sampling a pattern reads it as a regular expression (Python's own parser) and picks one
alternative of every branch, an optional part half the time, and fills every `.+` with words of
the kind its named group asks for (`object`: a noun phrase, `phrase`: a relation phrasing,
`statement`: "the cup left of the plate", `claim`: "the cup is left of the plate", `command`: a
synthesised command, `gerund`: "moving the cup left of the plate"). Pure: all randomness comes from
the numpy Generator passed in.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from agent.core.outcomes import REQUESTS
from agent.core.template_files import read_toml
from nlu.synthesis import Synthesiser
from nlu.templates import Templates
from nlu.text import plain

sre: Any = importlib.import_module("re._parser")
"""The standard library's regular-expression parser (public as sre_parse, deprecated since 3.11; no stubs)."""

COMMAND, CUE, OTHER = "command", "cue", "other"
FRAMED: tuple[str, ...] = ("where_would",)
"""Requests found by their frame around a command, not by the classifier: "where would you put <a
command's object and relation>?" (nlu.understander: the frame overrides the where_is or command the
classifier hears inside it). A 19th class was tried and cost three held-out lines, one of them a
question then acted on (docs/nlu.md, "Where would you put ...?")."""
CLASSIFIED: tuple[str, ...] = tuple(r for r in REQUESTS if r not in FRAMED)
"""The requests the kind classifier tells apart."""
KINDS: tuple[str, ...] = (COMMAND, CUE, OTHER) + CLASSIFIED
"""The classifier's classes: `other` is no instruction ("tell me a joke"), the rest formats.md's kinds."""

_WORD = re.compile(r"[a-z0-9]+|\?")


_POLITE = frozenset({"please", "pls", "plz"})
"""Said with every kind alike, so never a clue to one; the classifier does not see them."""


def kind_text(text: str) -> str:
    """The utterance as the classifier reads it: lower-case words, apostrophes dropped ("that's" =
    "thats"), "please" dropped, "?" kept as a word, between a start and an end word (so "is the ..."
    at the start and "..., right?" at the end are features of their own)."""
    words = [w for w in _WORD.findall(plain(text).lower().replace("'", "")) if w not in _POLITE]
    return " ".join(["xxbos", *words, "xxeos"])


@dataclass(frozen=True)
class KindTemplates:
    """kinds.toml and the request patterns of requests.toml, as lists of patterns per kind."""

    patterns: dict[str, tuple[str, ...]]
    before: tuple[str, ...]
    after: tuple[str, ...]
    gerunds: tuple[str, ...]
    copulas: tuple[str, ...]
    words: tuple[str, ...]
    own_before: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """Extra clauses said with one kind of request ("thanks, bye"; "no, undo that move, put it back")."""
    own_after: dict[str, tuple[str, ...]] = field(default_factory=dict)
    frames: tuple[str, ...] = ()
    """Question frames around a command that fill no role ("why don't you ...", "..., could you?")."""

    @classmethod
    def load(cls, directory: Path) -> KindTemplates:
        kinds, requests = read_toml(directory / "kinds.toml"), read_toml(directory / "requests.toml")
        patterns: dict[str, list[str]] = {k: [] for k in KINDS}
        for name, body in requests["requests"].items():
            if name not in FRAMED:
                patterns[name] += list(body["patterns"])
        for name, body in kinds["kinds"].items():
            if name not in patterns:
                raise ValueError(f"{directory / 'kinds.toml'}: unknown kind {name!r}; expected one of {KINDS}")
            patterns[name] += list(body["patterns"])
        extra, slots = kinds["extra"], kinds["slots"]
        own = {k: v for k, v in extra.items() if isinstance(v, dict)}
        for name in own:
            if name not in patterns:
                raise ValueError(f"{directory / 'kinds.toml'}: unknown kind {name!r} in [extra]; expected one of {KINDS}")
        return cls({k: tuple(v) for k, v in patterns.items()}, tuple(extra["before"]), tuple(extra["after"]),
                   tuple(slots["gerunds"]), tuple(slots["copulas"]), tuple(slots["words"]),
                   {k: tuple(v.get("before", ())) for k, v in own.items()},
                   {k: tuple(v.get("after", ())) for k, v in own.items()},
                   tuple(kinds.get("command_frames", {}).get("strip", ())))


class KindSynthesiser:
    """Samples (utterance, kind) pairs: a training sentence of the kind classifier."""

    def __init__(self, templates: Templates, kinds: KindTemplates, rng: np.random.Generator) -> None:
        self.t = templates
        self.k = kinds
        self.rng = rng
        self.s = Synthesiser(templates, rng)
        self.compiled = {k: [sre.parse(p) for p in ps] for k, ps in kinds.patterns.items()}
        requests = [re.compile(p) for r in CLASSIFIED for p in kinds.patterns[r]]
        self.hesitations = tuple(f for f in templates.fillers if not any(p.fullmatch(f) for p in requests))

    def _pick(self, seq: Sequence[Any]) -> Any:
        return seq[int(self.rng.integers(len(seq)))]

    def _chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    # --- the words a named group stands for --------------------------------------------------------

    def _np(self) -> str:
        det, words = self.s.noun_phrase()
        return f"{det} {words}".strip()

    def _relation_and_refs(self) -> str:
        phrase, n = self.s._relation()
        refs = " and ".join(self._np() for _ in range(max(n, 1)))
        return f"{phrase} {refs}"

    def _command(self) -> str:
        return self.s.command().text.rstrip(".?!")

    def _fill(self, group: str | None) -> str:
        if group in ("object",):
            return self._pick(("it", "that", "this")) if self._chance(0.15) else self._np()
        if group in ("phrase", "like", "term"):
            if self._chance(0.5 if group == "term" else 0.15):  # a term asked about is often a new word
                return self.s._made_up_word()
            return self._pick(self.t.novel_relations) if self._chance(0.1) else self.s._relation()[0]
        if group == "statement":
            return f"{self._target()} {self._relation_and_refs()}"
        if group == "claim":
            return f"{self._target()} {self._pick(self.k.copulas)} {self._relation_and_refs()}"
        if group == "command":
            return self._command()
        if group == "gerund":
            return f"{self._pick(self.k.gerunds)} {self._target()} {self._relation_and_refs()}"
        return self._pick(self.k.words) if self._chance(0.7) else self._np()

    def _target(self) -> str:
        return "it" if self._chance(0.1) else self._np()

    # --- a pattern, sampled -----------------------------------------------------------------------

    def _sample(self, items: Any, group: str | None, names: dict[int, str]) -> str:
        out: list[str] = []
        for op, av in items:
            if op is sre.LITERAL:
                out.append(chr(av))
            elif op is sre.IN:
                literals = [chr(v) for o, v in av if o is sre.LITERAL]
                out.append(self._pick(literals) if literals and av[0][0] is not sre.NEGATE else "a")
            elif op is sre.BRANCH:
                out.append(self._sample(self._pick(av[1]), group, names))
            elif op is sre.SUBPATTERN:
                gid, _, _, sub = av
                out.append(self._sample(sub, names.get(gid, group) if gid else group, names))
            elif op in (sre.MAX_REPEAT, sre.MIN_REPEAT):
                low, high, sub = av
                if any(o is sre.ANY for o, _ in sub):
                    out.append(self._fill(group))  # `.+?`: the words the group stands for
                elif sub and sub[0][0] is sre.IN and low >= 1 and high > 1:
                    out.append(self.s.object_name())  # `\w+`: a word, an object's name where it stands
                else:
                    times = low if high == low else low + int(self._chance(0.5))
                    out.extend(self._sample(sub, group, names) for _ in range(max(times, 0)))
            elif op is sre.ANY:
                out.append(self._fill(group))
            # AT (anchors), ASSERT_NOT (lookaheads), CATEGORY: no text
        return "".join(out)

    def sample(self, kind: str) -> str:
        """One sentence of `kind`, from one of its patterns, sometimes with extra clauses around it."""
        parsed = self._pick(self.compiled[kind])
        names = {v: k for k, v in parsed.state.groupdict.items()}
        text = " ".join(self._sample(list(parsed), None, names).split())
        if kind in REQUESTS or kind == OTHER:
            before, after = self.k.own_before.get(kind, ()), self.k.own_after.get(kind, ())
            if before and self._chance(0.3):  # the clauses said with this request in particular
                text = f"{self._pick(before)} {text}"
            elif self._chance(0.35):
                text = f"{self._pick(self.k.before)} {text}"
            if after and self._chance(0.2):
                text = f"{text} {self._pick(after)}"
            elif self._chance(0.25):
                text = f"{text} {self._pick(self.k.after)}"
        return self._ending(text, question=kind in _QUESTIONS)

    def _ending(self, text: str, question: bool) -> str:
        """A question mark (half of the questions, a tenth of the rest, as for commands), else none."""
        return text + "?" if self._chance(0.5 if question else 0.1) else text

    def cue(self) -> str:
        """A cue: an example of cues.txt, or one of its cue patterns sampled, now and then after "no"."""
        if self._chance(0.3):
            return self._pick(self.t.cue_examples)
        text = " ".join(self._sample(list(sre.parse(self._pick(self.t.cue_patterns))), None, {}).split())
        if self._chance(0.25):
            text = f"{self._pick(('put it', 'leave it', 'set it down', 'it goes', 'okay'))} {text}"
        if self._chance(0.25):
            text = f"{self._pick(('no', 'nope', 'no no', 'not there', 'actually'))} {text}"
        if self._chance(0.2):  # "done, thank you": a cue said with thanks is a cue
            text = f"{text} {self._pick(self.t.polite_after)}"
        return text + "?" if self._chance(0.03) else text

    def filler(self) -> str:
        """No instruction at all: hesitations only ("uh", "um, well"); not those that are a request
        said alone ("yeah" is a yes, "okay" too)."""
        return " ".join(self._pick(self.hesitations) for _ in range(int(self.rng.integers(1, 3))))


_QUESTIONS = frozenset({"holds", "where_is", "what_means", "what_known", "help"})
"""Requests that are questions: said with a question mark as often as not."""

_SHARES = ((COMMAND, 0.30), (CUE, 0.08), (OTHER, 0.07))
"""The kinds' shares of the training sentences; the requests share the rest equally."""


def synthesise_kinds(templates: Templates, kinds: KindTemplates, n: int,
                     rng: np.random.Generator) -> list[tuple[str, str]]:
    """n (utterance, kind) pairs, the utterance surfaced as kind_text reads it."""
    s = KindSynthesiser(templates, kinds, rng)
    requests = [r for r in CLASSIFIED if kinds.patterns[r]]
    rest = (1.0 - sum(p for _, p in _SHARES)) / len(requests)
    names = [k for k, _ in _SHARES] + requests
    weights = np.array([p for _, p in _SHARES] + [rest] * len(requests))
    out = []
    for _ in range(n):
        kind = names[int(rng.choice(len(names), p=weights / weights.sum()))]
        if kind == COMMAND and not kinds.patterns[COMMAND] or kind == COMMAND and s._chance(0.8):
            text = (s.s.incomplete() if s._chance(0.06) else s.s.command()).text
        elif kind == CUE:
            text = s.cue()
        elif kind == OTHER and s._chance(0.25):
            text = s.filler()
        else:
            text = s.sample(kind)
        out.append((kind_text(text), kind))
    return out


def without_question_frame(text: str, frames: Sequence[re.Pattern[str]]) -> str:
    """A command said as a question, without the question's frame ("why don't you put the spoon next
    to the cup?" -> "put the spoon next to the cup?"; "..., could you?"): the frame fills no role, and
    its "don't" negates no relation."""
    for frame in frames:
        stripped = frame.sub("", text).strip(" ,")
        if stripped and stripped != text:
            text = stripped
    return text
