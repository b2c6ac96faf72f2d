"""benchmarks/bench_teachers.py, the learner table's harness: its figures are the evaluation's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from agent.core.paths import ROOT

SCRIPT = ROOT / "benchmarks" / "bench_teachers.py"


def bench(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_the_harness_writes_the_figures_of_each_learner_and_protocol(tmp_path: Path):
    out = tmp_path / "figures.json"
    run = bench("--relations", "close_to", "--repetitions", "1", "--workers", "1", "--markdown", "--json", str(out))
    assert run.returncode == 0, run.stderr
    rows = json.loads(out.read_text())["rows"]
    assert [(r["learner"], r["protocol"]) for r in rows] == [
        ("paper", "paper"), ("paper", "corrections"), ("default", "paper"), ("default", "corrections")]
    for r in rows:
        assert r["data"] == "data/demos.jsonl"
        assert abs(r["claimed_minus_correct"] - (r["claimed"] - r["correct"])) < 1e-9
        assert r["corrections"] <= r["demonstrations"]
    assert all(r["corrections"] == 0 for r in rows if r["protocol"] == "paper")
    assert "| data/demos.jsonl | default | corrections |" in run.stdout


def test_an_unknown_field_to_set_is_refused_naming_it():
    run = bench("--learners", "default", "--set", "planning.gatee=1")
    assert run.returncode == 2
    assert "unknown field 'planning.gatee'" in run.stderr
