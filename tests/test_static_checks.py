"""The type checker and the linter pass on the source, with the settings in pyproject.toml.

They run in the test suite so that the README's one test command is also the CI's static check.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_ruff_finds_no_defects() -> None:
    done = run("ruff", "check", "--no-fix", ".")
    assert done.returncode == 0, f"ruff check . failed:\n{done.stdout}{done.stderr}"


@pytest.mark.slow
def test_mypy_passes_strict_on_agent_and_checked_elsewhere() -> None:
    done = run("mypy")
    assert done.returncode == 0, f"mypy (config: pyproject.toml) failed:\n{done.stdout}{done.stderr}"
