"""The NLU build is reproducible: `spatial-teach nlu train` gives the shipped model bit for bit.

Training is deterministic for one machine (tested here across processes and hash seeds); across
machines blis's CPU-dependent kernels round differently (nlu/fingerprint.py), so the full rebuild
is compared with the shipped model only where the environment recorded with it is this one.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

from nlu.fingerprint import differing_files, environment_differences, input_differences, training_environment
from nlu.train import DEFAULT_MODEL_DIR, read_record
from tests.nlu.background import Training, Trainings

SMALL = ("--n-train", "400", "--n-dev", "50", "--max-steps", "60")
SMALL_HASH_SEED_0 = Training("small-hash-seed-0", "0", SMALL)
SMALL_HASH_SEED_1 = Training("small-hash-seed-1", "1", SMALL)
FULL = Training("full", "0")
"""Each `spatial-teach nlu train` in a new process (tests/nlu/background.py starts them when these tests are collected)."""


def _shipped_elsewhere() -> tuple[dict[str, Any] | None, list[str]]:
    """The shipped model's record, and how the environment it was trained in differs from this one."""
    shipped = read_record(DEFAULT_MODEL_DIR)
    return shipped, [] if shipped is None else environment_differences(shipped, {"environment": training_environment()})


def trainings_of(test: str) -> list[Training]:
    """The trainings the test named `test` compares (none for a rebuild that will not be compared here)."""
    if test == "test_two_trainings_in_processes_with_different_hash_seeds_give_identical_files":
        return [SMALL_HASH_SEED_0, SMALL_HASH_SEED_1]
    if test == "test_nlu_train_rebuilds_the_shipped_model_bit_for_bit":
        shipped, elsewhere = _shipped_elsewhere()
        return [FULL] if shipped is not None and not elsewhere else []
    return []


def _trained_in_a_new_process(trainings: Trainings, training: Training) -> Path:
    done = trainings.wait(training)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.output


@pytest.mark.slow
def test_two_trainings_in_processes_with_different_hash_seeds_give_identical_files(trainings: Trainings):
    a = _trained_in_a_new_process(trainings, SMALL_HASH_SEED_0)
    b = _trained_in_a_new_process(trainings, SMALL_HASH_SEED_1)
    assert differing_files(a, b) == []


def test_a_model_trained_elsewhere_is_told_apart_by_its_environment():
    here = {"environment": training_environment()}
    elsewhere = {"environment": {**here["environment"], "blis_kernel": "made-up"}}
    assert environment_differences(elsewhere, here) == [f"blis_kernel made-up -> {here['environment']['blis_kernel']}"]
    assert environment_differences(here, here) == []
    assert environment_differences({}, here) == ["no environment recorded (trained before training.json kept one)"]


@pytest.mark.slow
def test_nlu_train_rebuilds_the_shipped_model_bit_for_bit(trainings: Trainings):
    """The full 1600-step training (about 80 CPU seconds, started in the background at collection), as
    `spatial-teach nlu train` runs it."""
    shipped, elsewhere = _shipped_elsewhere()
    assert shipped is not None
    if elsewhere:
        reason = "the shipped model was trained in another environment: " + "; ".join(elsewhere)
        if os.environ.get("CI"):  # CI is the project's machine: there the goal must hold, not skip
            pytest.fail(reason + " (CI runs on the project's machine: rebuild it there with "
                        "`spatial-teach nlu train --replace` and commit nlu/model)")
        pytest.skip(reason)
    model = _trained_in_a_new_process(trainings, FULL)
    rebuilt = read_record(model)
    assert rebuilt is not None and input_differences(shipped, rebuilt) == []
    assert differing_files(model, DEFAULT_MODEL_DIR) == []
