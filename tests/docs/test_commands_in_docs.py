"""Every command in README.md and docs/*.md runs as written, or the doc says why a test cannot run it.

The commands are read from the markdown (tests/docs/commands.py), so editing a doc changes what
is tested. Each runs with bash in a sandbox (tests/docs/sandbox.py): the commands of one ```bash
block in order in one directory, an inline command in its own. It must exit 0, and print the
output the doc shows after it (`# ...` lines). Two commands run at a time; identical inline
commands run once.
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Iterator

import pytest

from tests.docs import sandbox
from tests.docs.commands import Command, find_commands

ROOT = sandbox.ROOT
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FOUND = {doc: find_commands(doc, ROOT) for doc in DOCS}
COMMANDS = [c for found in FOUND.values() for c in found.commands]
RUNNABLE = [c for c in COMMANDS if c.skip is None]
WORKERS = 2


def unit_of(command: Command) -> tuple[str, ...]:
    """What runs together: a block's commands (in order), or one inline command's text."""
    if command.inline:
        return ("inline", command.text)
    return ("block", command.doc, str(command.block))


def _run_unit(commands: list[Command], into: Path) -> dict[Command, sandbox.Ran]:
    box = sandbox.make(into)
    if commands[0].inline:  # the same text wherever it stands: run once
        ran = sandbox.run(commands[0].text, box)
        return {c: ran for c in commands}
    return {c: sandbox.run(c.text, box) for c in commands}


@pytest.fixture(scope="session")
def runs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[tuple[str, ...], Future[dict[Command, sandbox.Ran]]]]:
    """Every selected command's run, started at once on `WORKERS` threads."""
    selected = [item.callspec.params["command"] for item in request.session.items
                if getattr(item, "originalname", None) == "test_a_command_in_the_docs_runs_as_written"]
    units: dict[tuple[str, ...], list[Command]] = {}
    for c in RUNNABLE:
        if c in selected or any(unit_of(s) == unit_of(c) for s in selected):
            units.setdefault(unit_of(c), []).append(c)
    with ThreadPoolExecutor(WORKERS) as pool:
        futures = {key: pool.submit(_run_unit, cs, tmp_path_factory.mktemp("doc-command"))
                   for key, cs in units.items()}
        yield futures
        for f in futures.values():
            f.cancel()
    if os.environ.get("DOC_COMMAND_TIMES"):
        with open(os.environ["DOC_COMMAND_TIMES"], "w") as out:
            for f in futures.values():
                if f.done() and not f.cancelled():
                    for c, r in f.result().items():
                        print(f"{r.seconds:6.1f} s  rc={r.returncode}  {c.where}", file=out)


def _tail(text: str, lines: int = 15) -> str:
    return "\n".join(text.rstrip().splitlines()[-lines:])


@pytest.mark.parametrize("command", RUNNABLE, ids=[c.where for c in RUNNABLE])
def test_a_command_in_the_docs_runs_as_written(command: Command, runs: dict[tuple[str, ...], Future[dict[Command, sandbox.Ran]]]) -> None:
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
