"""What the dialogue and the session need of the long-term memory (agent.memory.long_term implements it).

The one failure a caller is meant to handle is the store's: a write that could not be made
(disk full, file locked, closed, gone or opened read-only, or changed under it by another
session) raises MemoryFileError (agent.core.errors), and nothing was changed. Any other
exception from the memory is a bug, and is left to propagate as one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, Sequence

from agent.core.relations import RelationRegistry, RelationSpec
from agent.core.world import Demonstration
from agent.model.cylindrical import CylindricalDistribution
from agent.model.learning import LearnedModel, ModelConfig


@dataclass(frozen=True)
class RelationEntry:
    """One entity of the spatial-relation segment."""

    spec: RelationSpec
    params: CylindricalDistribution | None
    """The current model; None before the first demonstration."""
    n_demonstrations: int
    updated_at: str | None
    """ISO 8601 UTC time of the last model update."""
    last_demo_id: str | None
    """The demonstration that update learned from (or, after an undo, the newest one remaining)."""


@dataclass(frozen=True)
class Forgotten:
    """What a forget deleted, exactly as it was stored, so that `restore` can put it back."""

    relation: str
    demonstrations: tuple[Demonstration, ...]
    rows: tuple[tuple[Any, ...], ...]
    """The sample rows (seq, id, relation, demonstration, r, phi, h, added_at)."""
    model: tuple[Any, ...] | None
    """The model row (relation, params, n_demonstrations, updated_at, last_demo_id), if the whole
    relation was forgotten; None when some of its demonstrations remain (restore refits)."""


@dataclass(frozen=True)
class StoredDemonstration:
    """One line of a relation's list of demonstrations, as `/models` and `memory show` print it."""

    id: str
    added_at: str
    """ISO 8601 UTC time it was stored."""
    command: str | None
    """What the person had said ("put the cup to the right of the plate"), if known."""


class Memory(Protocol):
    """The long-term memory as the dialogue uses it: prior knowledge, samples and the models learned from them."""

    relations: RelationRegistry
    """The relations known now (the same object while the memory is open; changed in place)."""
    config: ModelConfig
    """How the models are learned (the learner's preset)."""

    def add_relation(self, spec: RelationSpec) -> None:
        """Learn a new relation name (persisted); re-adding the same spec is a no-op."""
        ...

    def add_like(self, relation_id: str, source_id: str) -> None:
        """Remember that one relation is like another (persisted): it borrows the other's model while it has none."""
        ...

    def distribution(self, relation_id: str) -> CylindricalDistribution | None: ...

    def model(self, relation_id: str) -> LearnedModel | None:
        """The relation's current model; None if it has none (or is unknown)."""
        ...

    def entry(self, relation_id: str) -> RelationEntry | None:
        """Prior knowledge plus the learned state of a relation; None for an unknown relation."""
        ...

    def entries(self) -> list[RelationEntry]: ...

    def demonstrations(self, relation_id: str | None = None) -> list[Demonstration]:
        """The demonstrations (of one relation, or all) in the order they were given."""
        ...

    def newest(self) -> Demonstration | None:
        """What `undo_last()` would remove."""
        ...

    def add_taught(self, demo: Demonstration) -> tuple[Demonstration, RelationEntry]:
        """Store a demonstration taught in conversation under the next free id `<relation>-<NNN>`, and
        update its model, in one transaction; MemoryFileError if it could not be stored (nothing was)."""
        ...

    def add_demonstration(self, demo: Demonstration) -> RelationEntry:
        """Store a demonstration under its own id (undo of a forget puts them back this way)."""
        ...

    def undo_last(self, relation_id: str | None = None) -> Demonstration | None:
        """Remove the newest demonstration (of a relation, or of any) and refit from the rest."""
        ...

    def remove(self, demo_id: str, expected: Demonstration | None = None) -> Demonstration | None:
        """Remove one demonstration by id and refit its relation; None if it is not stored (another
        session may have removed it), or is not `expected`: undo takes back this session's own lesson."""
        ...

    def forget(self, relation_id: str) -> int:
        """Drop a relation's samples and model (its prior knowledge stays); how many were dropped."""
        ...

    def forget_returning(self, relation_id: str) -> Forgotten:
        """As `forget`, returning what was deleted, for `restore`."""
        ...

    def forget_demonstrations(self, ids: Sequence[str]) -> Forgotten:
        """Drop these demonstrations (all of one relation) and refit it from the rest, in one
        transaction; ValueError, nothing changed, for an unknown id or ids of several relations."""
        ...

    def restore(self, forgotten: Forgotten) -> None:
        """Put back what a forget deleted, under the same ids and in the same order; ValueError,
        nothing changed, if that would mix two histories (an id in use again, the relation gone)."""
        ...

    def stored(self, relation_id: str) -> list[StoredDemonstration]:
        """A relation's demonstrations, oldest first: ids, when they were stored, what was said."""
        ...
