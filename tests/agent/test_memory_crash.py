"""Crash safety: a writer killed at any point leaves the old model or the new one, never a mix."""

import subprocess
import sys
import time

import numpy as np
import pytest

from agent.model.learning import fit_demonstrations
from agent.memory.long_term import LongTermMemory
from agent.core.paths import ROOT
from agent.core.relations import RelationRegistry

SPEC = RelationRegistry()["right_of"]


def start_writer(path, *extra):
    return subprocess.Popen([sys.executable, "-m", "tests.agent.memory_writer", str(path), *map(str, extra)],
                            cwd=ROOT, stdout=subprocess.PIPE, text=True)


def wait_for(proc, prefix, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith(prefix):
            return line
        if not line and proc.poll() is not None:
            break
    proc.kill()
    pytest.fail(f"writer never printed {prefix!r}")


def assert_consistent(path):
    """The stored model is exactly the batch fit of the stored demonstrations."""
    with LongTermMemory(path) as m:
        demos = m.demonstrations("right_of")
        entry = m.entry("right_of")
        assert entry.n_demonstrations == len(demos) and entry.last_demo_id == demos[-1].id
        batch = fit_demonstrations(demos, SPEC)
        np.testing.assert_allclose(entry.params.mean, batch.mean, rtol=1e-9)
        np.testing.assert_allclose(entry.params.cov, batch.cov, rtol=1e-9, atol=1e-15)
        assert entry.params.n == batch.n and entry.params.kappa == pytest.approx(batch.kappa, rel=1e-9)
        return len(demos)


def test_a_writer_killed_inside_an_update_leaves_the_previous_model(tmp_path):
    path = tmp_path / "memory.sqlite"
    proc = start_writer(path, 4)
    wait_for(proc, "mid-update")
    assert (tmp_path / "memory.sqlite-journal").exists()  # the 4th update is half-written on disk
    proc.kill()
    proc.wait()
    assert assert_consistent(path) == 3


def test_writers_killed_at_arbitrary_moments_never_leave_a_mix(tmp_path):
    path = tmp_path / "memory.sqlite"
    rng = np.random.default_rng(0)
    seen = 0
    for delay in rng.uniform(0.0, 0.15, 3):
        proc = start_writer(path)
        wait_for(proc, "committed")
        time.sleep(delay)
        proc.kill()
        last = [int(line.split()[1]) for line in proc.stdout.read().splitlines() if line.startswith("committed")]
        proc.wait()
        n = assert_consistent(path)
        # Everything reported committed survived; at most one more commit landed before its report.
        assert n > seen and (not last or n in (last[-1] + 1, last[-1] + 2))
        seen = n
