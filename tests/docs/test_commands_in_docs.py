"""Every command in README.md and docs/*.md runs as written, or the doc says why a test cannot run it.

The commands are read from the markdown (tests/docs/commands.py), so editing a doc changes what
is tested. Each runs with bash in a sandbox (tests/docs/sandbox.py): the commands of one ```bash
block in order in one directory, an inline command in its own. It must exit 0, and print the
output the doc shows after it (`# ...` lines). Two commands run at a time; identical inline
commands run once. They begin as soon as the tests are collected, ahead of their tests
(tests/docs/runner.py).
"""

from __future__ import annotations

import os
from concurrent.futures import Future
from typing import Hashable, Iterable, Iterator

import pytest

from tests.docs import sandbox
from tests.docs.commands import Command, find_commands
from tests.docs.runner import Runs

ROOT = sandbox.ROOT
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FOUND = {doc: find_commands(doc, ROOT) for doc in DOCS}
COMMANDS = [c for found in FOUND.values() for c in found.commands]
RUNNABLE = [c for c in COMMANDS if c.skip is None]
RUNS = pytest.StashKey[Runs]()


def unit_of(command: Command) -> tuple[str, ...]:
    """What runs together: a block's commands (in order), or one inline command's text."""
    if command.inline:
        return ("inline", command.text)
    return ("block", command.doc, str(command.block))


def selected_units(items: Iterable[pytest.Item]) -> dict[Hashable, list[Command]]:
    """The units of the selected tests' commands (a block's other commands come along: they run in order)."""
    selected = [item.callspec.params["command"] for item in items
                if getattr(item, "originalname", None) == "test_a_command_in_the_docs_runs_as_written"]
    units: dict[Hashable, list[Command]] = {}
    for c in RUNNABLE:
        if c in selected or any(unit_of(s) == unit_of(c) for s in selected):
            units.setdefault(unit_of(c), []).append(c)
    return units


def start_runs(config: pytest.Config, items: Iterable[pytest.Item]) -> Runs:
    """The selected commands' runs, begun on one thread (tests/docs/runner.py), once per session."""
    if RUNS not in config.stash:
        config.stash[RUNS] = Runs(selected_units(items))
    runs = config.stash[RUNS]
    runs.add_worker()
    return runs


def stop_runs(config: pytest.Config) -> None:
    if RUNS not in config.stash:
        return
    runs = config.stash[RUNS]
    del config.stash[RUNS]
    runs.close()
    if os.environ.get("DOC_COMMAND_TIMES"):
        with open(os.environ["DOC_COMMAND_TIMES"], "w") as out:
            for f in runs.futures.values():
                if f.done() and not f.cancelled() and f.exception() is None:
                    for c, r in f.result().items():
                        print(f"{r.seconds:6.1f} s  rc={r.returncode}  {c.where}", file=out)


@pytest.fixture(scope="session")
def runs(request: pytest.FixtureRequest) -> Iterator[dict[Hashable, Future[dict[Command, sandbox.Ran]]]]:
    """Every selected command's run: begun at collection (tests/docs/conftest.py), now on two threads."""
    started = start_runs(request.config, request.session.items)
    started.add_worker()
    yield started.futures
    stop_runs(request.config)


def _tail(text: str, lines: int = 15) -> str:
    return "\n".join(text.rstrip().splitlines()[-lines:])


@pytest.mark.parametrize("command", RUNNABLE, ids=[c.where for c in RUNNABLE])
def test_a_command_in_the_docs_runs_as_written(command: Command, runs: dict[Hashable, Future[dict[Command, sandbox.Ran]]]) -> None:
    results = runs[unit_of(command)].result()
    ran = results[command]
    assert ran.returncode == 0, (f"{command.doc}, line {command.line}: `{command.text}` exited {ran.returncode} "
                                 f"after {ran.seconds:.1f} s\n--- stderr:\n{_tail(ran.stderr)}\n--- stdout:\n{_tail(ran.stdout)}")
    printed = ran.stdout.splitlines()
    for shown in command.output:
        assert shown in printed, (f"{command.doc}, line {command.line}: `{command.text}` does not print what the doc "
                                  f"shows:\n  {shown}\n--- it printed:\n{_tail(ran.stdout)}")


def test_every_marker_in_the_docs_marks_a_command() -> None:
    unused = [u for found in FOUND.values() for u in found.unused_markers]
    assert not unused, "\n".join(unused)


def test_every_command_not_run_says_why() -> None:
    assert all(c.skip and c.skip.strip() for c in COMMANDS if c not in RUNNABLE)
    assert RUNNABLE, "no command of the docs is run: the reader of the markdown is broken"
