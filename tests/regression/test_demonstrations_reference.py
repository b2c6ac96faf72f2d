"""Regenerating every relation's demonstrations gives the committed data/demos.jsonl exactly:
a change to the person's habits, its judge or the scenes shows here. Re-pin on purpose with
`.venv/bin/spatial-teach demos generate --out data/demos.jsonl` in the same commit."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.core.formats import read_demonstrations
from agent.core.relations import RelationRegistry
from sim.demos import generate

DATA = Path(__file__).resolve().parents[2] / "data" / "demos.jsonl"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def committed():
    return read_demonstrations(DATA)


@pytest.fixture(scope="module")
def regenerated(world):
    return generate(per_relation=10, seed=0, relations=list(RelationRegistry()), world=world)


def test_every_relation_is_regenerated(committed, regenerated):
    assert [d.id for d in regenerated] == [d.id for d in committed]


@pytest.mark.parametrize("relation", [s.id for s in RelationRegistry()])
def test_regenerated_demonstrations_equal_the_committed_ones(committed, regenerated, relation):
    assert [d for d in regenerated if d.relation == relation] == [d for d in committed if d.relation == relation]
