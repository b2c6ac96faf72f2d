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
    "too_long",
    "too_many_objects",
    "ambiguous_relation",
)


@dataclass(frozen=True)
class GroundedCommand:
    """A placing command. `degree` "small" is a dynamic relation said with a small-degree word ("a bit
    closer"); `then` holds the further tasks of the same utterance, in the order they are to be done
    ("put the cup left of the plate and the fork behind it"): formats.md lets a reader ignore both."""

    target: str
    relation: str
    references: tuple[str, ...]
    degree: str | None = None
    then: tuple["GroundedCommand", ...] = ()
    kind = "command"

    @property
    def tasks(self) -> tuple["GroundedCommand", ...]:
        """Every task of the utterance, this one first, each without further tasks of its own."""
        first = GroundedCommand(self.target, self.relation, self.references, self.degree)
        return (first,) + tuple(t.tasks[0] for t in self.then)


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


REQUESTS = (
    "greeting", "thanks", "help", "cancel", "yes", "no", "what_known", "what_means", "holds",
    "where_is", "undo", "forget", "new_relation", "put_back", "goodbye", "where_would",
)
"""formats.md's requests: what a person may ask the robot that is not a placing command, and three
more it allows: put_back (undo the robot's own last placement in the world), goodbye (end the chat)
and where_would ("where would you put the cup left of the plate?": the plan said, nothing moved;
+ `target`, `relation`, `references`, as holds)."""


@dataclass(frozen=True)
class Request:
    """Anything the person says that is not a command or a cue (formats.md, kind "request").

    Arguments are filled as the request needs them: `relation` for what_means, holds, where_would
    and forget (None = the last demonstration); `target` and `references` for holds, where_would
    and where_is (where_is: `target` only); `phrase`
    for new_relation (the words to be learned as a relation's name), with `reference_count` 2 when
    the person says it takes two objects ("'amid' is a new relation with two objects"; formats.md
    allows further fields). `count` for forget: the newest `count` demonstrations (of `relation`,
    or with none the newest taught in this conversation: "that one was wrong") rather than the
    whole relation ("forget the last two demonstrations of left of").
    """

    request: str
    relation: str | None = None
    target: str | None = None
    references: tuple[str, ...] = ()
    phrase: str | None = None
    reference_count: int | None = None
    count: int | None = None
    degree: str | None = None
    """where_would: "small" as a command's ("where would you put the cup a bit closer to the plate?"),
    so the place said is the one that command would take."""
    kind = "request"


Outcome = Union[GroundedCommand, Cue, Request, NluError]


def outcome_to_dict(outcome: Outcome, id: str | None = None) -> dict[str, object]:
    head: dict[str, object] = {} if id is None else {"id": id}
    match outcome:
        case GroundedCommand(target=t, relation=r, references=refs, degree=d, then=more):
            command: dict[str, object] = head | {"kind": "command", "target": t, "relation": r, "references": list(refs)}
            if d is not None:
                command["degree"] = d
            if more:
                command["then"] = [_task_dict(task) for task in more]
            return command
        case Cue(correction=c):
            return head | {"kind": "cue", "correction": c}
        case Request(request=q, relation=r, target=t, references=refs, phrase=ph, reference_count=n, count=k, degree=d):
            out: dict[str, object] = head | {"kind": "request", "request": q}
            if r is not None:
                out["relation"] = r
            if t is not None:
                out["target"] = t
            if refs:
                out["references"] = list(refs)
            if ph is not None:
                out["phrase"] = ph
            if n is not None:
                out["reference_count"] = n
            if k is not None:
                out["count"] = k
            if d is not None:
                out["degree"] = d
            return out
        case NluError(error=e, message=m):
            return head | {"kind": "error", "error": e, "message": m}
    raise TypeError(f"not an outcome: {outcome!r}")


def _task_dict(task: GroundedCommand) -> dict[str, object]:
    out: dict[str, object] = {"target": task.target, "relation": task.relation, "references": list(task.references)}
    if task.degree is not None:
        out["degree"] = task.degree
    return out
