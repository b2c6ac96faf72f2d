"""The NLU build is reproducible: `spatial-teach nlu train` gives the shipped model bit for bit.

Training is deterministic for one machine (tested here across processes and hash seeds); across
machines blis's CPU-dependent kernels round differently (nlu/fingerprint.py), so the full rebuild
is compared with the shipped model only where the environment recorded with it is this one.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from nlu.fingerprint import differing_files, environment_differences, input_differences, training_environment
from nlu.train import DEFAULT_MODEL_DIR, read_record

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["--n-train", "400", "--n-dev", "50", "--max-steps", "60"]


def _train_in_a_new_process(output: Path, hash_seed: str, *args: str) -> None:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    cmd = [sys.executable, "-m", "app", "nlu", "train", "--output", str(output), *args]
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.slow
def test_two_trainings_in_processes_with_different_hash_seeds_give_identical_files(tmp_path: Path):
    _train_in_a_new_process(tmp_path / "a", "0", *SMALL)
    _train_in_a_new_process(tmp_path / "b", "1", *SMALL)
    assert differing_files(tmp_path / "a", tmp_path / "b") == []


def test_a_model_trained_elsewhere_is_told_apart_by_its_environment():
    here = {"environment": training_environment()}
    elsewhere = {"environment": {**here["environment"], "blis_kernel": "made-up"}}
    assert environment_differences(elsewhere, here) == [f"blis_kernel made-up -> {here['environment']['blis_kernel']}"]
    assert environment_differences(here, here) == []
    assert environment_differences({}, here) == ["no environment recorded (trained before training.json kept one)"]


@pytest.mark.slow
def test_nlu_train_rebuilds_the_shipped_model_bit_for_bit(tmp_path: Path):
    """The full 1600-step training (one to two minutes on 2 cores), as `spatial-teach nlu train` runs it."""
    shipped = read_record(DEFAULT_MODEL_DIR)
    assert shipped is not None
    elsewhere = environment_differences(shipped, {"environment": training_environment()})
    if elsewhere:
        reason = "the shipped model was trained in another environment: " + "; ".join(elsewhere)
        if os.environ.get("CI"):  # CI is the project's machine: there the goal must hold, not skip
            pytest.fail(reason + " (CI runs on the project's machine: rebuild it there with "
                        "`spatial-teach nlu train --replace` and commit nlu/model)")
        pytest.skip(reason)
    _train_in_a_new_process(tmp_path / "model", "0")
    rebuilt = read_record(tmp_path / "model")
    assert rebuilt is not None and input_differences(shipped, rebuilt) == []
    assert differing_files(tmp_path / "model", DEFAULT_MODEL_DIR) == []
