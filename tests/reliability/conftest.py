"""The reliability suite (issue 11): hostile input, real subprocesses, bounded in count and time.

Every test here carries the `reliability` marker (run apart with `pytest -m reliability`), and
the hypothesis profile below bounds the generated cases, so the suite stays within about a
minute of the default test run.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[2]

settings.register_profile("reliability", max_examples=60, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
BOUNDED = settings.get_profile("reliability")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).parent
    for item in items:
        if Path(str(item.fspath)).is_relative_to(here):
            item.add_marker(pytest.mark.reliability)


def cli_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    """A child environment that cannot touch the user's memory or the checkout's logs/."""
    env = dict(os.environ)
    env.update({"SPATIAL_TEACH_MEMORY": str(tmp_path / "default-memory.sqlite"),
                "SPATIAL_TEACH_LOGS": str(tmp_path / "logs"), "PYTHONPATH": str(ROOT)})
    env.update(extra)
    return env


def spatial_teach(tmp_path: Path, *args: str, input: bytes | None = None, timeout: float = 120,
                  **env: str) -> subprocess.CompletedProcess[bytes]:
    """Run the real CLI in a child process (bytes in and out: nothing is decoded for it)."""
    return subprocess.run([sys.executable, "-m", "app", *args], input=input, capture_output=True,
                          timeout=timeout, cwd=tmp_path, env=cli_env(tmp_path, **env))


def popen(tmp_path: Path, *args: str, **env: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "app", *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=tmp_path, env=cli_env(tmp_path, **env))


def assert_one_readable_line(stderr: bytes) -> str:
    """The error output a person sees: one line, no traceback, no terminal colour codes."""
    text = stderr.decode("utf-8", "replace")
    assert "Traceback" not in text, text
    assert "\x1b[" not in text, text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert len(lines) == 1, text
    return lines[0]
