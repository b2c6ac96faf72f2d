"""The conversation scripts under scripts/, run through the real NLU, pybullet world and SQLite memory.

Each script is one flow of the dialogue (its first comment says which); a failing
expectation shows the script line and a diff of what the robot really said or did.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from agent.model.learning import default_candidates, learner_config
from app.commands.run import resolve_scene
from app.script import read_script, run_script
from app.compose import SessionDriver
from app.session import SessionOptions
from tests.dialogue.conftest import SCRIPTS

ALL = sorted(SCRIPTS.glob("*.txt"))


def play(path: Path, memory: Path, understander, *, no_cue: bool | None = None, **options) -> None:
    """Run the script on a real session; `no_cue`: override its @cue (None: as the script says)."""
    script = read_script(path)
    scene = resolve_scene(script.scene, path.parent) or "breakfast"
    if script.learner is not None:  # the script's @learner, with its candidates (SessionOptions: give both)
        config = learner_config(script.learner)
        options = {"learner": script.learner, "candidates": default_candidates(config)} | options
    if script.confirmations is not None:
        options = {"confirmations": script.confirmations} | options
    if script.transfer:
        options = {"transfer": True} | options
    driver = SessionDriver(SessionOptions(scene=scene, memory=str(memory), seed=script.seed or 0, no_record=True,
                                          no_cue=script.cue_optional if no_cue is None else no_cue, **options),
                           understander=understander)
    try:
        result = run_script(script, driver)
    finally:
        driver.close()
    assert result.ok, result.failure + "\ntranscript:\n  " + "\n  ".join(result.transcript)


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_conversation(path: Path, tmp_path: Path, understander) -> None:
    play(path, tmp_path / "memory.sqlite", understander)


WITH_A_CUE = [p for p in ALL if "put it here" in p.read_text().lower() and "@cue optional" not in p.read_text()]


@pytest.mark.slow
@pytest.mark.parametrize("path", WITH_A_CUE, ids=[p.stem for p in WITH_A_CUE])
def test_with_the_cue_optional_a_script_written_for_the_cue_means_the_same(path: Path, tmp_path: Path, understander) -> None:
    """--no-cue (issue 26): the cue still works and means the same; the watch never speaks first in these flows."""
    play(path, tmp_path / "memory.sqlite", understander, no_cue=True)


def test_a_restarted_robot_performs_what_it_was_taught(tmp_path: Path) -> None:
    """Two processes, one memory file: taught in the first, performed without asking in the second."""
    memory = tmp_path / "memory.sqlite"
    for name in ("1_teach.txt", "2_perform.txt"):
        done = subprocess.run([sys.executable, "-m", "app", "run", str(SCRIPTS / "two_sessions" / name),
                               "--memory", str(memory), "--no-record"], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, f"{name}:\n{done.stdout}\n{done.stderr}"
