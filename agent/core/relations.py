"""The relations the robot can be taught: prior knowledge of names, phrases and frames.

The robot knows the *names* of relations a priori (paper §3.2), never their geometry.
Each entry also says how its cylindrical frame is anchored (`FrameMode`), because some
relations ("closer", "on the other side of") only mean something relative to where the
target started.
"""

from __future__ import annotations

import hashlib
import re
import unicodedata
from dataclasses import dataclass
from enum import Enum
from typing import Iterator


class FrameMode(str, Enum):
    ABSOLUTE = "absolute"
    """Azimuth 0 along world +x; radius scaled by the references' box."""
    TOWARD_TARGET = "toward_target"
    """Azimuth 0 along reference centre -> target's initial position; radius scaled by the box."""
    RELATIVE = "relative"
    """As TOWARD_TARGET, and radius divided by the target's initial horizontal distance."""


@dataclass(frozen=True)
class RelationSpec:
    id: str
    phrase: str
    min_references: int = 1
    max_references: int | None = 1
    """None means "any number from min_references on"."""
    frame_mode: FrameMode = FrameMode.ABSOLUTE

    def accepts(self, n_references: int) -> bool:
        if n_references < self.min_references:
            return False
        return self.max_references is None or n_references <= self.max_references

    @property
    def word(self) -> str:
        """The short word the robot uses when it talks about the relation ("right", "between")."""
        words = [w for w in self.phrase.split() if w not in {"of", "to", "from", "on", "the", "in"}]
        return " ".join(words) or self.phrase

    def to_dict(self) -> dict[str, object]:
        return {
            "id": self.id,
            "phrase": self.phrase,
            "min_references": self.min_references,
            "max_references": self.max_references,
            "frame_mode": self.frame_mode.value,
        }

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> RelationSpec:
        return cls(
            id=str(d["id"]),
            phrase=str(d["phrase"]),
            min_references=int(d.get("min_references", 1)),  # type: ignore[arg-type]
            max_references=None if d.get("max_references") is None else int(d["max_references"]),  # type: ignore[arg-type]
            frame_mode=FrameMode(d.get("frame_mode", "absolute")),
        )


_A, _T, _R = FrameMode.ABSOLUTE, FrameMode.TOWARD_TARGET, FrameMode.RELATIVE

DEFAULT_RELATIONS: tuple[RelationSpec, ...] = (
    RelationSpec("right_of", "right of", 1, 1, _A),
    RelationSpec("left_of", "left of", 1, 1, _A),
    RelationSpec("behind", "behind", 1, 1, _A),
    RelationSpec("in_front_of", "in front of", 1, 1, _A),
    RelationSpec("on_top_of", "on top of", 1, 1, _A),
    RelationSpec("close_to", "close to", 1, 1, _T),
    RelationSpec("far_from", "far from", 1, 1, _T),
    RelationSpec("between", "between", 2, 2, _A),
    RelationSpec("among", "among", 2, None, _T),
    RelationSpec("closer", "closer to", 1, 1, _R),
    RelationSpec("farther", "farther from", 1, 1, _R),
    RelationSpec("other_side", "on the other side of", 1, 1, _R),
)

RELATION_ID = re.compile(r"^[a-z][a-z0-9_]*$")


class RelationRegistry:
    """Relation specs keyed by id: the twelve of formats.md plus any learned under a new name."""

    def __init__(self, specs: tuple[RelationSpec, ...] | list[RelationSpec] = DEFAULT_RELATIONS) -> None:
        self._specs: dict[str, RelationSpec] = {}
        for s in specs:
            self.add(s)

    def add(self, spec: RelationSpec) -> RelationSpec:
        if not RELATION_ID.match(spec.id):
            raise ValueError(f"relation id must be lower_snake_case: {spec.id!r}")
        self._specs[spec.id] = spec
        return spec

    def reset(self, specs: tuple[RelationSpec, ...] | list[RelationSpec]) -> None:
        """Replace every spec in place (whoever shares this registry sees the change)."""
        checked = RelationRegistry(specs)
        self._specs = checked._specs

    def __contains__(self, rid: object) -> bool:
        return rid in self._specs

    def __getitem__(self, rid: str) -> RelationSpec:
        return self._specs[rid]

    def get(self, rid: str) -> RelationSpec | None:
        return self._specs.get(rid)

    def __iter__(self) -> Iterator[RelationSpec]:
        return iter(self._specs.values())

    def __len__(self) -> int:
        return len(self._specs)

    @property
    def ids(self) -> list[str]:
        return list(self._specs)

    def by_phrase(self, phrase: str) -> RelationSpec | None:
        p = " ".join(phrase.lower().split())
        for s in self._specs.values():
            if s.phrase == p:
                return s
        return None


def slug(phrase: str) -> str:
    """A relation id for a phrase taught at run time: "next to" -> "next_to", "près de" -> "pres_de".

    Letters without an ASCII spelling ("旁边") cannot make an id, so the id then ends in a
    digest of the phrase: different phrases never share an id.
    """
    ascii_text = unicodedata.normalize("NFKD", phrase.lower()).encode("ascii", "ignore").decode("ascii")
    s = re.sub(r"[^a-z0-9]+", "_", ascii_text).strip("_")
    if sum(ch.isalnum() for ch in phrase) > sum(ch.isalnum() for ch in ascii_text):
        digest = hashlib.sha256(" ".join(phrase.lower().split()).encode("utf-8", "surrogatepass")).hexdigest()[:8]
        s = f"{s}_{digest}" if s else digest
    return s if s and s[0].isalpha() else f"r_{s}"
