"""Shared fixtures: one loaded NLU pipeline for the whole test session (loading it takes ~1 s), and the
in-memory world, memory and recorder the dialogue's unit tests drive (a test file may define its own)."""

from __future__ import annotations

from pathlib import Path

import pytest

SCRIPTS = Path(__file__).parent / "scripts"


@pytest.fixture(scope="session")
def understander():
    from nlu import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    return u


@pytest.fixture
def world():
    from tests.dialogue.doubles import TableWorld

    return TableWorld()


@pytest.fixture
def memory():
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(":memory:") as m:
        yield m


@pytest.fixture
def recorder():
    from tests.dialogue.doubles import ListRecorder

    return ListRecorder()
