"""benchmarks/bench_confirmations.py, issue 27's figures: with and without "Like this?", from the evaluation."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from agent.core.paths import ROOT

SCRIPT = ROOT / "benchmarks" / "bench_confirmations.py"


def test_the_benchmark_compares_confirmations_off_and_on_and_accounts_for_every_demonstration(tmp_path: Path) -> None:
    out = tmp_path / "figures.json"
    run = subprocess.run([sys.executable, str(SCRIPT), "--relations", "left_of", "--repetitions", "2", "--workers", "1",
                          "--weights", "0.2", "0.5", "--json", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr
    off, on = json.loads(out.read_text())["rows"]
    assert (off["confirmations_on"], on["confirmations_on"]) == (False, True)
    assert off["confirmations"] == 0 and on["confirmations"] > 0 and on["yes"] <= on["confirmations"]
    for row in (off, on):
        assert abs(sum(row["sources"].values()) - row["demonstrations"]) < 1e-9
        assert abs(row["cost"]["0.5"] - (row["demonstrations"] + 0.5 * row["confirmations"])) < 1e-9
    assert abs(on["sources"]["after_no"] - (on["confirmations"] - on["yes"])) < 1e-6
    assert "data/demos.jsonl  all relations  on" in run.stdout


def test_a_weight_outside_0_to_1_is_refused() -> None:
    run = subprocess.run([sys.executable, str(SCRIPT), "--weights", "3"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert run.returncode == 2 and "--weights" in run.stderr
