"""The language front end's closed set of results (formats.md, "Grounded command")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

ERROR_CODES = (
    "empty_input",
    "unknown_object",
    "unknown_relation",
    "missing_target",
    "missing_reference",
    "target_is_reference",
    "not_understood",
)


@dataclass(frozen=True)
class GroundedCommand:
    target: str
    relation: str
    references: tuple[str, ...]
    kind = "command"


@dataclass(frozen=True)
class Cue:
    """The demonstration-complete cue ("put it here"); a correction is "no, put it here"."""

    correction: bool = False
    kind = "cue"


@dataclass(frozen=True)
class NluError:
    error: str
    message: str
    kind = "error"


Outcome = Union[GroundedCommand, Cue, NluError]


def outcome_to_dict(outcome: Outcome, id: str | None = None) -> dict[str, object]:
    head: dict[str, object] = {} if id is None else {"id": id}
    match outcome:
        case GroundedCommand(target=t, relation=r, references=refs):
            return head | {"kind": "command", "target": t, "relation": r, "references": list(refs)}
        case Cue(correction=c):
            return head | {"kind": "cue", "correction": c}
        case NluError(error=e, message=m):
            return head | {"kind": "error", "error": e, "message": m}
    raise TypeError(f"not an outcome: {outcome!r}")
