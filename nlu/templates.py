"""Reading templates/: relation phrasings, sentence frames, cue phrases and error sentences.

The same files serve training (nlu.synthesis makes NER sentences from them) and understanding
(grounding matches recognised phrases against them), so a phrasing added to
templates/commands/<relation>.txt is learned *and* grounded. Only plain files are read here;
nothing imports spaCy.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from agent.core.paths import templates_dir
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
)
"""Files (besides commands/*.txt) the trained NER depends on; their hash marks a stale model."""


@dataclass(frozen=True)
class RelationPhrases:
    """How people say one relation: phrasings (longest first) and identifying keywords."""

    id: str
    phrases: tuple[str, ...]
    keywords: tuple[str, ...] = ()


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

    @classmethod
    def load(cls, directory: Path | None = None) -> Templates:
        d = Path(directory) if directory is not None else templates_dir()
        relations: dict[str, RelationPhrases] = {}
        for f in sorted((d / "commands").glob("*.txt")):
            lines = _lines(f)
            keywords = tuple(w for line in _tagged(lines, "keywords") for w in line.split())
            phrases = tuple(line.lower() for line in lines if not line.startswith("keywords:"))
            relations[f.stem] = RelationPhrases(f.stem, phrases, keywords)
        polite = _lines(d / "polite.txt")
        cues = _lines(d / "cues.txt")
        with open(d / "nlu_errors.toml", "rb") as fh:
            messages = {str(k): str(v) for k, v in tomllib.load(fh).items()}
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
            homophones=dict(tuple(w.strip().lower() for w in line.split(":", 1))  # type: ignore[misc]
                            for line in _lines(d / "homophones.txt") if ":" in line),
        )


def training_files(directory: Path | None = None) -> list[Path]:
    """Every template file the NER's training sentences are made from, in a fixed order."""
    d = Path(directory) if directory is not None else templates_dir()
    return sorted((d / "commands").glob("*.txt")) + [d / name for name in TRAINING_FILES]


def templates_hash(directory: Path | None = None) -> str:
    """sha256 over the training template files (names and contents): identifies a trained model's input."""
    d = Path(directory) if directory is not None else templates_dir()
    return files_sha256(d, training_files(d))
