"""The sentences people say to this robot, made from templates/ (what the domain language model learns).

A recogniser is far better when it expects this domain's ~200 words in this domain's word
orders: commands from templates/frames.txt with every relation phrasing, verb, politeness and
catalogue object (not objects.txt's extra training nouns: every word the recogniser may
choose is one it can confuse); cues; and the answers and questions of templates/speech.txt. Reading plain
files only (voice/ may import agent.core but not nlu/), the files read are hashed so a shipped
model built from older templates is known to be stale.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from agent.core.catalogue import CATALOGUE
from agent.core.paths import templates_dir
from agent.core.relations import DEFAULT_RELATIONS
from agent.core.template_files import files_sha256, normalise
from agent.core.template_files import read_lines as _lines
from agent.core.template_files import tagged as _tagged

FILES = ("frames.txt", "verbs.txt", "polite.txt", "adjectives.txt", "novel_relations.txt",
         "cues.txt", "speech.txt")
"""Besides commands/*.txt: the template files the corpus is made of (their hash marks staleness)."""


def _untagged(lines: list[str]) -> list[str]:
    return [line for line in lines if not re.match(r"^[a-z_]+:", line)]


def source_files(directory: Path | None = None) -> list[Path]:
    d = Path(directory) if directory is not None else templates_dir()
    return sorted((d / "commands").glob("*.txt")) + [d / f for f in FILES]


def corpus_hash(directory: Path | None = None) -> str:
    """sha256 over the template files the corpus is made of, the catalogue's names and each relation's
    number of references (relations.toml's `references`, which `sentences` samples from: the rest of
    that file does not change the corpus, so it does not make the model stale)."""
    d = Path(directory) if directory is not None else templates_dir()
    names = "".join("|".join((e.name, *e.aliases)) + "\n" for e in CATALOGUE.values())
    refs = "".join(f"{s.id} {s.min_references} {s.max_references}\n" for s in DEFAULT_RELATIONS)
    return files_sha256(d, source_files(d), (names + refs).encode())


@dataclass(frozen=True)
class Answers:
    """The spoken answers to a confirmation question, normalised."""

    yes: tuple[str, ...]
    no: tuple[str, ...]


def answers(directory: Path | None = None) -> Answers:
    d = Path(directory) if directory is not None else templates_dir()
    lines = _lines(d / "speech.txt")
    return Answers(tuple(normalise(x) for x in _tagged(lines, "yes")), tuple(normalise(x) for x in _tagged(lines, "no")))


@dataclass(frozen=True)
class _Parts:
    frames: tuple[str, ...]
    verbs: tuple[str, ...]
    before: tuple[str, ...]
    after: tuple[str, ...]
    objects: tuple[str, ...]
    adjectives: tuple[str, ...]
    relations: dict[str, tuple[str, ...]]
    novel: tuple[str, ...]
    fixed: tuple[str, ...]


_PLAIN_SLOTS = {"verb", "target", "relation", "refs"}


def _parts(d: Path) -> _Parts:
    relations = {f.stem: tuple(x.lower() for x in _untagged(_lines(f))) for f in sorted((d / "commands").glob("*.txt"))}
    polite = _lines(d / "polite.txt")
    cues = _lines(d / "cues.txt")
    speech = _lines(d / "speech.txt")
    names = [n for e in CATALOGUE.values() for n in (e.name, *e.aliases)]
    fixed = (_tagged(cues, "example") + [w for w in _tagged(cues, "correction") if re.fullmatch(r"[a-z ']+", w)]
             + _tagged(speech, "yes") + _tagged(speech, "no") + _untagged(speech))
    # Only the plain command frames: the NLU's richer frames (places, sides, negations) need
    # role fillers of their own that this corpus does not make.
    frames = tuple(f for f in _lines(d / "frames.txt") if set(re.findall(r"{(\w+)}", f)) <= _PLAIN_SLOTS)
    return _Parts(frames, tuple(_lines(d / "verbs.txt")), tuple(_tagged(polite, "before")),
                  tuple(_tagged(polite, "after")), tuple(dict.fromkeys(names)),
                  tuple(_lines(d / "adjectives.txt")), relations, tuple(_lines(d / "novel_relations.txt")),
                  tuple(normalise(x) for x in fixed))


FIXED_WEIGHT = 100
"""Copies of each cue, answer and question: in a teaching session they are about as frequent as
commands, so a model of 20,000 commands and one copy of "what do you know" would hardly expect it."""


def sentences(n: int = 20_000, seed: int = 0, directory: Path | None = None,
              objects: Sequence[str] | None = None) -> list[str]:
    """`n` sampled command sentences (every relation equally often) plus FIXED_WEIGHT copies of each fixed one.

    `objects`: the object names the commands use (default: the catalogue's names and aliases).
    """
    d = Path(directory) if directory is not None else templates_dir()
    p = _parts(d)
    if objects:
        p = replace(p, objects=tuple(dict.fromkeys(normalise(o) for o in objects)))
    rng = np.random.default_rng(seed)
    refs_of = {s.id: (s.min_references, s.max_references or s.min_references + 2) for s in DEFAULT_RELATIONS}
    rel_ids = sorted(p.relations)

    def pick(seq: tuple[str, ...]) -> str:
        return seq[int(rng.integers(len(seq)))]

    def np_(name: str | None = None) -> str:
        adj = pick(p.adjectives) + " " if rng.random() < 0.1 else ""
        return f"the {adj}{name or pick(p.objects)}"

    out: list[str] = []
    for i in range(n):
        rid = rel_ids[i % len(rel_ids)]
        lo, hi = refs_of.get(rid, (1, 1))
        k = int(rng.integers(lo, hi + 1))
        refs = [np_() for _ in range(k)]
        refs_text = refs[0] if k == 1 else ", ".join(refs[:-1]) + " and " + refs[-1]
        phrase = pick(p.novel) if rng.random() < 0.03 else pick(p.relations[rid])
        target = "it" if rng.random() < 0.1 else np_()
        s = pick(p.frames).format(verb=pick(p.verbs), target=target, relation=phrase, refs=refs_text)
        if rng.random() < 0.25:
            s = f"{pick(p.before)} {s}"
        if rng.random() < 0.1:
            s = f"{s} {pick(p.after)}"
        out.append(normalise(s))
    return out + list(p.fixed) * FIXED_WEIGHT


def prompt(directory: Path | None = None, seed: int = 0, objects: Sequence[str] | None = None) -> str:
    """A short text in the domain's words: what a whisper recogniser is primed with (its initial prompt).

    `objects`: the names of the objects on the table; the sentences then name only them, and so
    does the closing list (default: the whole catalogue).
    """
    d = Path(directory) if directory is not None else templates_dir()
    names = list(dict.fromkeys(normalise(o) for o in objects)) if objects else sorted({e.name for e in CATALOGUE.values()})
    lines = sentences(12, seed, d, objects=objects)[:12]
    return ". ".join(s.capitalize() for s in lines) + ". Objects: " + ", ".join(names) + "."
