"""benchmarks/bench_transfer.py, issue 27's figures, run small: docs/model.md's 30-repetition run of
it (`--protocols paper --confirmations`) takes three minutes, so the docs' test does not run it;
this runs the same options at one repetition (one worker: the
evaluation's workers are tests/evaluation/test_protocols.py's)."""

from __future__ import annotations

import re
import subprocess
import sys

from agent.core.paths import ROOT

SCRIPT = ROOT / "benchmarks" / "bench_transfer.py"


def test_the_benchmark_prints_mirrored_order_and_confirmation_figures_and_transfer_off_changes_nothing() -> None:
    run = subprocess.run([sys.executable, str(SCRIPT), "--repetitions", "1", "--protocols", "paper", "--confirmations",
                          "--workers", "1"],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert out.startswith("== data/demos.jsonl\n"), out
    assert len(re.findall(r"^  mirrored, partner shown twice: ", out, re.M)) == 4, out  # two mirrored pairs, either way
    assert len(re.findall(r"^  order, protocol paper ", out, re.M)) == 1, out  # only the protocol asked for
    assert "    transfer off, --order vs each relation from nothing: identical\n" in out, out
    combinations = re.findall(r"^  transfer (on |off) confirmations (on |off): .* confirmations ([\d.]+) ", out, re.M)
    assert [(t.strip(), c.strip()) for t, c, _ in combinations] == [("off", "off"), ("on", "off"), ("off", "on"), ("on", "on")]
    assert [float(n) for _, c, n in combinations if c.strip() == "off"] == [0.0, 0.0]  # no question without "Like this?"
