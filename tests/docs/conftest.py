"""The docs' commands begin running when the tests are collected (tests/docs/runner.py), ahead of their tests."""

from __future__ import annotations

import pytest


def pytest_collection_finish(session: pytest.Session) -> None:
    from tests.docs.test_commands_in_docs import selected_units, start_runs

    if session.config.option.collectonly:
        return
    if selected_units(session.items):
        start_runs(session.config, session.items)


def pytest_unconfigure(config: pytest.Config) -> None:
    from tests.docs.test_commands_in_docs import stop_runs

    stop_runs(config)
