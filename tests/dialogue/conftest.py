"""Shared fixtures: one loaded NLU pipeline for the whole test session (loading it takes ~1 s)."""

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
