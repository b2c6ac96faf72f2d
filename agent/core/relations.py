"""The relations the robot can be taught: prior knowledge of names, phrases and frames.

The robot knows the *names* of relations a priori (paper §3.2), never their geometry.
Each entry also says how its cylindrical frame is anchored (`FrameMode`), because some
relations ("closer", "on the other side of") only mean something relative to where the
target started.

The twelve relations of formats.md are defined once, in templates/relations.toml: one record
per relation (`RelationDefinition`), read here and only here. Every other part asks this module:
the registry, the NLU's templates, the Table 1 baselines, the frames and the validity check
(`stacks`), the simulator's feasibility check and the simulated person. A thirteenth relation is
one more record plus its templates/commands/<id>.txt.
"""

from __future__ import annotations

import hashlib
import re
import unicodedata
from dataclasses import dataclass, field
from enum import Enum
from functools import cache
from pathlib import Path
from typing import Any, Iterator

from agent.core.errors import FormatError
from agent.core.paths import templates_dir
from agent.core.template_files import read_toml


class FrameMode(str, Enum):
    ABSOLUTE = "absolute"
    """Azimuth 0 along world +x; radius scaled by the references' box."""
    TOWARD_TARGET = "toward_target"
    """Azimuth 0 along reference centre -> target's initial position; radius scaled by the box."""
    RELATIVE = "relative"
    """As TOWARD_TARGET, and radius divided by the target's initial horizontal distance."""


FUNCTION_WORDS = frozenset({"of", "to", "from", "on", "the", "in", "a", "an"})
"""Words of a relation phrase that do not say which relation it is ("to the right of" -> right)."""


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
        words = [w for w in self.phrase.split() if w not in FUNCTION_WORDS]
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
    def from_dict(cls, d: dict[str, Any]) -> RelationSpec:
        return cls(
            id=str(d["id"]),
            phrase=str(d["phrase"]),
            min_references=int(d.get("min_references", 1)),
            max_references=None if d.get("max_references") is None else int(d["max_references"]),
            frame_mode=FrameMode(d.get("frame_mode", "absolute")),
        )


RELATION_ID = re.compile(r"^[a-z][a-z0-9_]*$")


DEFINITIONS_FILE = "relations.toml"
RECORD_KEYS = frozenset({"phrase", "command", "references", "frame", "stacks", "radius", "baseline", "judge", "task"})
"""The keys a record may have (a misspelt one is an error, not silently a default)."""


@dataclass(frozen=True)
class RelationDefinition:
    """One record of templates/relations.toml: everything the parts know of a relation a priori."""

    spec: RelationSpec
    command: str
    """How a command says it after "put the X" ("to the right of"); the phrase unless it reads badly."""
    baseline: dict[str, Any] = field(default_factory=dict)
    """Table 1's fixed-offset model: {"rule": offset|toward_target|scaled|midpoint, parameters...}."""
    judge: dict[str, Any] = field(default_factory=dict)
    """The simulated person's ground truth: {"rule": test name, PersonConfig thresholds...}."""
    stacks: bool = False
    """The target rests on its (first) reference, not on the table ("on top of")."""
    task: dict[str, Any] = field(default_factory=dict)
    """Which random tasks are worth demonstrating (sim/demos.py): {condition: threshold}."""
    radius: str = "exact"
    """Which way more of the radius is still the relation: "at_least" (far from), "at_most"
    (close to), or "exact" (either way is less of it)."""

    @property
    def id(self) -> str:
        return self.spec.id


def parse_definitions(data: dict[str, Any], source: str = DEFINITIONS_FILE) -> tuple[RelationDefinition, ...]:
    """The records of a parsed relations.toml, in file order; ValueError names the record and key."""
    out = []
    for rid, rec in data.items():
        try:
            refs = list(rec["references"])
            if not 1 <= len(refs) <= 2:
                raise ValueError("references must be [min] or [min, max]")
            spec = RelationSpec(rid, str(rec["phrase"]), int(refs[0]), int(refs[1]) if len(refs) == 2 else None,
                                FrameMode(rec["frame"]))
            baseline, judge, task = dict(rec.get("baseline", {})), dict(rec["judge"]), dict(rec.get("task", {}))
            if "rule" not in judge or (baseline and "rule" not in baseline):
                raise ValueError("judge and baseline need a rule")
            unknown = sorted(set(rec) - RECORD_KEYS)
            if unknown:
                raise ValueError(f"unknown key {unknown[0]!r} (a record has {', '.join(sorted(RECORD_KEYS))})")
            stacks = rec.get("stacks", False)
            if not isinstance(stacks, bool):
                raise ValueError(f"stacks must be true or false, got {stacks!r}")
            radius = rec.get("radius", "exact")
            if radius not in RADIUS_SIDES:
                raise ValueError(f"radius must be one of {', '.join(RADIUS_SIDES)}, got {radius!r}")
        except KeyError as e:
            raise ValueError(f"{source}: relation {rid!r}: missing key {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ValueError(f"{source}: relation {rid!r}: {e}") from None
        if not RELATION_ID.match(rid):
            raise ValueError(f"{source}: relation id must be lower_snake_case: {rid!r}")
        out.append(RelationDefinition(spec, str(rec.get("command", spec.phrase)), baseline, judge, stacks, task, radius))
    return tuple(out)


@cache
def load_definitions(directory: Path | None = None) -> tuple[RelationDefinition, ...]:
    """The relation records of `directory`/relations.toml (default: the templates directory)."""
    path = Path(directory or templates_dir()) / DEFINITIONS_FILE
    try:
        return parse_definitions(read_toml(path), str(path))
    except ValueError as e:  # a record the rules do not allow: its message names the record and the key
        raise FormatError(str(e).removeprefix(f"{path}: "), str(path)) from None


def definition(relation_id: str) -> RelationDefinition | None:
    """The record of one of the twelve relations, or None for one taught at run time."""
    return _records_by_id().get(relation_id)


@cache
def _records_by_id() -> dict[str, RelationDefinition]:
    return {d.id: d for d in load_definitions()}


def stacks(relation_id: str) -> bool:
    """Does the relation's target rest on its first reference rather than on the table?

    The record says so (`stacks = true`); a relation taught at run time never stacks.
    """
    record = definition(relation_id)
    return record is not None and record.stacks


RADIUS_SIDES = {"exact": 0, "at_least": 1, "at_most": -1}
"""A record's `radius` and the side (+1 larger, -1 smaller) on which more radius is still fine."""


def radius_side(relation_id: str) -> int:
    """+1 if a larger radius than demonstrated is still the relation ("far from"), -1 if a smaller
    one is ("closer"), 0 otherwise; a relation taught at run time is exact."""
    record = definition(relation_id)
    return 0 if record is None else RADIUS_SIDES[record.radius]


def command_phrase(spec: RelationSpec) -> str:
    """How a command says the relation after "put the X" ("to the right of"): the record's, else the phrase."""
    record = definition(spec.id)
    return record.command if record is not None else spec.phrase


DEFAULT_RELATIONS: tuple[RelationSpec, ...] = tuple(d.spec for d in load_definitions())
"""The twelve relations of formats.md, as templates/relations.toml defines them."""
STACKING: tuple[str, ...] = tuple(d.id for d in load_definitions() if d.stacks)
"""The relations whose target rests on its reference (`stacks = true`), in record order."""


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


# --- transfer between relations (templates/transfer.toml, issue 27) ----------------------------------

TRANSFER_FILE = "transfer.toml"
TRANSFER_KINDS = {"mirrored": "both", "rotated": "both", "complement": "both", "widened": "one"}
"""The tables of transfer.toml and whether a pair [a, b] lends both ways or only a -> b."""
LIKE = "like"
"""The kind of a pair taught in conversation ("'next to' is like 'close to'"), kept in the memory."""


@dataclass(frozen=True)
class TransferLink:
    """`relation` may start from `source`'s demonstrations, changed by the rule `kind` (agent.model.transfer).

    `inverse` is the pair read backwards (for "rotated": a quarter turn clockwise, not counter-)."""

    relation: str
    source: str
    kind: str
    inverse: bool = False


def parse_transfer(data: dict[str, Any], known: set[str], source: str = TRANSFER_FILE) -> tuple[TransferLink, ...]:
    """The links of a parsed transfer.toml, in file order; ValueError names the table and pair."""
    links: list[TransferLink] = []
    for kind, table in data.items():
        if kind not in TRANSFER_KINDS:
            raise ValueError(f"{source}: unknown table [{kind}] (the rules are {', '.join(TRANSFER_KINDS)})")
        if not isinstance(table, dict) or set(table) != {"pairs"} or not isinstance(table["pairs"], list):
            raise ValueError(f"{source}: [{kind}] must have exactly one key, pairs = [[a, b], ...]")
        for pair in table["pairs"]:
            if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)):
                raise ValueError(f"{source}: [{kind}] pair {pair!r} is not two relation ids")
            a, b = pair
            unknown = [p for p in pair if p not in known]
            if unknown or a == b:
                raise ValueError(f"{source}: [{kind}] pair {pair!r}: "
                                 + (f"no relation {unknown[0]!r} in relations.toml" if unknown else "a relation and itself"))
            links.append(TransferLink(b, a, kind))
            if TRANSFER_KINDS[kind] == "both":
                links.append(TransferLink(a, b, kind, inverse=True))
    return tuple(links)


@cache
def load_transfer(directory: Path | None = None) -> tuple[TransferLink, ...]:
    """The transfer links of `directory`/transfer.toml (default: the templates directory); none if it is absent."""
    path = Path(directory or templates_dir()) / TRANSFER_FILE
    if not path.exists():
        return ()
    data = read_toml(path)
    known = {d.id for d in load_definitions(directory)}
    try:
        return parse_transfer(data, known, str(path))
    except ValueError as e:  # a pair its rules do not allow: its message names the table and the pair
        raise FormatError(str(e).removeprefix(f"{path}: "), str(path)) from None


def transfer_sources(relation_id: str, taught: dict[str, str] | None = None) -> list[TransferLink]:
    """The relations `relation_id` may borrow from, in order of preference: one taught as "like"
    in conversation (`taught`: relation -> source, from the memory) first, then transfer.toml's."""
    out = [TransferLink(relation_id, taught[relation_id], LIKE)] if taught and relation_id in taught else []
    return out + [link for link in load_transfer() if link.relation == relation_id]
