"""Reading templates/: relation phrasings, sentence frames, cue phrases and error sentences.

The same files serve training (nlu.synthesis makes NER sentences from them) and understanding
(grounding matches recognised phrases against them), so a phrasing added to
templates/commands/<relation>.txt is learned *and* grounded. The relations are those of
templates/relations.toml. Only plain files are read here;
nothing imports spaCy.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from agent.core.template_files import read_toml
from agent.core.paths import templates_dir
from agent.core.relations import load_definitions
from agent.core.template_files import files_sha256
from agent.core.template_files import read_lines as _lines
from agent.core.template_files import tagged as _tagged

TRAINING_FILES: tuple[str, ...] = (
    "frames.txt",
    "verbs.txt",
    "polite.txt",
    "fillers.txt",
    "objects.txt",
    "adjectives.txt",
    "novel_relations.txt",
    "cues.txt",
    "sides.txt",
    "places.txt",
    "modifiers.txt",
    "requests.toml",
    "kinds.toml",
)
"""Files (besides commands/*.txt) the trained NER and kind classifier depend on; their hash marks a
stale model (requests.toml and kinds.toml: the kind classifier's request, command and small-talk
sentences)."""

_TAG = re.compile(r"^[a-z_]+:")
"""A tagged line ("keywords: ..."), not a phrasing."""


@dataclass(frozen=True)
class RelationPhrases:
    """How people say one relation: phrasings (longest first) and identifying keywords."""

    id: str
    phrases: tuple[str, ...]
    keywords: tuple[str, ...] = ()
    gap_phrases: tuple[str, ...] = ()
    """"reduce the distance between": the target and the reference follow, joined by "and"."""
    gap_words: tuple[str, ...] = ()
    """Words that say the gap changes this relation's way ("smaller" for closer)."""
    gap_nouns: tuple[str, ...] = ()
    more_references: str | None = None
    """The relation meant when more references are named than this one takes (between -> among)."""
    moved: tuple[str, ...] = ()
    """Phrasings of other relations that mean this one after a verb of moving ("move it away from")."""
    moving_verbs: tuple[str, ...] = ()
    references: tuple[int, int | None] = (1, 1)
    """How many references it is said with, [min, max] of its record (max None: any number from min on)."""


@dataclass(frozen=True)
class Modifiers:
    """templates/modifiers.txt: words and phrases that fill no role (issue 30)."""

    small: tuple[str, ...] = ()
    """Degree words of a small change ("a bit", "slightly")."""
    manner: tuple[str, ...] = ()
    """Adverbs said before the relation ("squarely", "neatly")."""
    trailing: tuple[str, ...] = ()
    """Phrases after the references, with {slot}s filled from `slots`."""
    preambles: tuple[str, ...] = ()
    """Openings with a noun ("would you be {noun} and")."""
    slots: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """Slot name -> fillers ("part" -> handle, label, ...; "noun" -> a star, a bother, ...)."""
    comparatives: tuple[tuple[str, str, str], ...] = ()
    """(word, relation said, relation meant): ("more", "close_to", "closer"), ("less", "far_from", "closer")."""
    negated: tuple[tuple[str, str], ...] = ()
    """(relation said, relation meant) when only a negated one is said: ("close_to", "far_from")."""

    @classmethod
    def read(cls, lines: list[str]) -> Modifiers:
        return cls(tuple(_tagged(lines, "small")), tuple(_tagged(lines, "manner")), tuple(_tagged(lines, "trailing")),
                   tuple(_tagged(lines, "preamble")),
                   {k: tuple(_tagged(lines, k)) for k in ("part", "way", "pose", "touch", "place", "noun")},
                   tuple((w, said, meant) for w, said, meant in (ln.split() for ln in _tagged(lines, "comparative"))),
                   tuple((said, meant) for said, meant in (ln.split() for ln in _tagged(lines, "negated"))))

    @property
    def comparative_words(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(w for w, _, _ in self.comparatives))

    def all_words(self) -> frozenset[str]:
        """Every word said in a modifier or trailing phrase ("upright", "facing"): words that are
        never a misspelt relation word, though "upright" is two letters from "right"."""
        phrases = (self.small + self.manner + self.comparative_words + self.preambles + self.trailing
                   + tuple(p for v in self.slots.values() for p in v))
        return frozenset(w for p in phrases for w in re.findall(r"[^\W_{}]+", p.lower()))

    def words(self) -> frozenset[str]:
        """The words of degree words, manner adverbs and preambles with their nouns ("star", "bother"):
        none of them names an object, wherever the NER puts it."""
        phrases = self.small + self.manner + self.comparative_words + self.preambles + self.slots.get("noun", ())
        return frozenset(w for p in phrases for w in re.findall(r"[^\W_]+", p.lower()) if w not in ("a", "an", "the"))


@dataclass(frozen=True)
class Templates:
    relations: dict[str, RelationPhrases]
    frames: tuple[str, ...]
    verbs: tuple[str, ...]
    polite_before: tuple[str, ...]
    polite_after: tuple[str, ...]
    fillers: tuple[str, ...]
    objects: tuple[str, ...]
    adjectives: tuple[str, ...]
    novel_relations: tuple[str, ...]
    cue_patterns: tuple[str, ...]
    correction_patterns: tuple[str, ...]
    cue_examples: tuple[str, ...]
    messages: dict[str, str]
    homophones: dict[str, str]
    """What a speech recogniser writes -> the word meant ("rite" -> right)."""
    sides: tuple[tuple[str, str], ...] = ()
    """(relation id, side words): "on the plate's *left side*"."""
    refined_by_sides: tuple[str, ...] = ()
    """Vaguer relations a side word makes precise ("next to the bowl, behind it" -> behind)."""
    places: tuple[str, ...] = ()
    """Phrases that fill no role ("on the counter", "in about an hour")."""
    surfaces: frozenset[str] = frozenset()
    """Words for the support surface ("table", "counter"): never an object unless the scene has one."""
    modifiers: Modifiers = field(default_factory=Modifiers)
    """Degree words, manner adverbs, trailing phrases and preambles (templates/modifiers.txt)."""

    @classmethod
    def load(cls, directory: Path | None = None) -> Templates:
        d = Path(directory) if directory is not None else templates_dir()
        relations: dict[str, RelationPhrases] = {}
        records = {r.id: r.spec for r in load_definitions(d)}
        for f in command_files(d):
            spec = records[f.stem]
            lines = _lines(f)
            keywords = tuple(w for line in _tagged(lines, "keywords") for w in line.split())
            phrases = tuple(line.lower() for line in lines if not _TAG.match(line))
            more = _tagged(lines, "more_references")
            relations[f.stem] = RelationPhrases(
                f.stem, phrases, keywords, tuple(_tagged(lines, "gap")),
                tuple(w for line in _tagged(lines, "gap_words") for w in line.split()),
                tuple(w for line in _tagged(lines, "gap_nouns") for w in line.split()), more[0] if more else None,
                tuple(line.lower() for line in _tagged(lines, "moved")),
                tuple(w for line in _tagged(lines, "moving_verbs") for w in line.split()),
                (spec.min_references, spec.max_references))
        polite = _lines(d / "polite.txt")
        cues = _lines(d / "cues.txt")
        places = _lines(d / "places.txt")
        messages = {str(k): str(v) for k, v in read_toml(d / "nlu_errors.toml").items()}
        return cls(
            relations=relations,
            frames=tuple(_lines(d / "frames.txt")),
            verbs=tuple(_lines(d / "verbs.txt")),
            polite_before=tuple(_tagged(polite, "before")),
            polite_after=tuple(_tagged(polite, "after")),
            fillers=tuple(_lines(d / "fillers.txt")),
            objects=tuple(_lines(d / "objects.txt")),
            adjectives=tuple(_lines(d / "adjectives.txt")),
            novel_relations=tuple(_lines(d / "novel_relations.txt")),
            cue_patterns=tuple(_tagged(cues, "cue")),
            correction_patterns=tuple(_tagged(cues, "correction")),
            cue_examples=tuple(_tagged(cues, "example")),
            messages=messages,
            homophones=dict(tuple(w.strip().lower() for w in line.split(":", 1))  # type: ignore[misc]  # two parts: the line has a ":"
                            for line in _lines(d / "homophones.txt") if ":" in line),
            sides=tuple((rid.strip(), words.strip()) for rid, words in
                        (line.split(":", 1) for line in _lines(d / "sides.txt") if ":" in line)
                        if rid.strip() != "refines"),
            refined_by_sides=tuple(w for line in _tagged(_lines(d / "sides.txt"), "refines") for w in line.split()),
            places=tuple(line for line in places if not _TAG.match(line)),
            surfaces=frozenset(w for line in _tagged(places, "surface") for w in line.split()),
            modifiers=Modifiers.read(_lines(d / "modifiers.txt")) if (d / "modifiers.txt").is_file() else Modifiers(),
        )


def command_files(directory: Path) -> list[Path]:
    """commands/<id>.txt of every relation relations.toml defines, sorted by id."""
    return sorted(directory / "commands" / f"{r.id}.txt" for r in load_definitions(directory))


def training_files(directory: Path | None = None) -> list[Path]:
    """Every template file the NER's training sentences are made from, in a fixed order."""
    d = Path(directory) if directory is not None else templates_dir()
    return command_files(d) + [d / name for name in TRAINING_FILES]


def templates_hash(directory: Path | None = None) -> str:
    """sha256 over the training template files (names and contents): identifies a trained model's input."""
    d = Path(directory) if directory is not None else templates_dir()
    return files_sha256(d, training_files(d))
