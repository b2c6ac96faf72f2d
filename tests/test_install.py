"""The wheel carries everything the main job needs: built and installed (not editable) into a
directory of its own, `spatial-teach demo` runs from another cwd on the shipped templates, NLU
model, scenes and data. (.ci/run does the same in a fresh venv with its dependencies.)"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The project's wheel installed (without dependencies: this venv has them) into a fresh directory."""
    work = tmp_path_factory.mktemp("install")
    wheels, site, source = work / "wheels", work / "site", work / "source"
    # Built from a copy without the checkout's build artefacts: setuptools would reuse a stale
    # build/lib, and the wheel could carry packages that setup.py no longer lists.
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".mypy_cache", ".ruff_cache", ".pytest_cache",
        ".hypothesis", "logs", "*.so"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                    str(source)], check=True, cwd=work)
    wheel = next(wheels.glob("spatial_teach-*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, cwd=work)
    return site


def _run(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SPATIAL_TEACH_")}
    env["PYTHONPATH"] = str(site)
    return subprocess.run([sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())", *args],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("module", ["agent.core.paths", "app.cli", "recorder.recording", "nlu.understander", "sim.world",
                                    "voice"])
def test_the_installed_package_is_the_one_that_runs(installed, tmp_path, module):
    """Each top-level package comes from the wheel, not from the checkout (this venv's editable
    install would otherwise supply a package the wheel lacks)."""
    out = subprocess.run([sys.executable, "-c", f"import {module} as m; print(m.__file__)"],
                         cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(installed)}, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).is_relative_to(installed), out.stdout


def test_the_installed_templates_are_the_shipped_ones(installed, tmp_path):
    out = subprocess.run([sys.executable, "-c", "import agent.core.paths as p; print(p.templates_dir())"],
                         cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(installed)}, capture_output=True, text=True)
    assert Path(out.stdout.strip()) == installed / "agent" / "templates"


def test_the_wheel_ships_templates_model_scenes_and_data(installed):
    for part in ("agent/templates/relations.toml", "agent/templates/commands/right_of.txt", "agent/templates/responses.toml",
                 "agent/data/demos.jsonl", "nlu/model/meta.json", "sim/scenes/breakfast.json"):
        assert (installed / part).is_file(), part


def test_the_demo_runs_from_another_directory_on_the_installed_package(installed, tmp_path):
    recording = tmp_path / "demo.rrd"
    result = _run(installed, tmp_path, "demo", "--record", str(recording))
    assert result.returncode == 0, result.stderr[-2000:]
    assert "robot:" in result.stdout and recording.stat().st_size > 0  # the recorder came with the wheel
