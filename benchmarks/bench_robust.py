"""The default learner's robustness to mistaken demonstrations: variants side by side (issue 25).

    .venv/bin/python benchmarks/bench_robust.py --demos FILE [FILE ...] --variants today loo huber
    .venv/bin/python benchmarks/bench_robust.py --demos FILE --variants loo --out DIR   # keep each report.json
    .venv/bin/python benchmarks/bench_robust.py --cost      # what one robust fit costs, per method and samples

Each (file, variant) is one full evaluation (12 relations x 10 repetitions, seed 0), run as its
own process with one worker, `--jobs` of them at once. Prints, per file and variant, after ten
interactions: claimed (the paper's "all", feasible and typical), feasible and correct, claimed −
correct, demonstrations, and the evaluation's plan times (noisy: the jobs share the cores). A variant is the default learner with one of agent.model.robust's
mechanisms and settings, or "today" (no robust fit): see `variant`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def variant(name: str) -> Any:
    """The ModelConfig a variant names: "today" (no robust fit), "default" (the learner as it is), or
    a method of agent.model.robust with settings, e.g. "loo,level=6,az=8,rh=16" (levels as
    1 − 10^−k), "huber,noconflict", "student,nu=5", "default,gate=0.99"."""
    from agent.model.learning import LEARNERS
    from agent.model.robust import RobustConfig

    full = LEARNERS["default"]
    assert full.planning is not None
    head, *settings = name.split(",")
    if head == "today":
        config = replace(full, robust=None)
    elif head == "default":
        config = full
    else:
        config = replace(full, robust=RobustConfig(method=head))
    for setting in settings:
        key, _, value = setting.partition("=")
        if key == "gate":
            config = replace(config, planning=replace(full.planning, gate=float(value)))
        elif key == "yardstick":
            config = replace(config, robust=replace(config.robust, yardstick=True))
        elif key == "union":
            config = replace(config, robust=replace(config.robust, ties="union"))
        elif key == "noconflict":
            config = replace(config, robust=replace(config.robust, conflict=False))
        elif key in ("level", "az", "rh"):
            field = {"level": "level", "az": "conflict_azimuth", "rh": "conflict_rh"}[key]
            config = replace(config, robust=replace(config.robust, **{field: 1.0 - 10.0 ** -float(value)}))
        elif key in ("nu", "min"):
            field = "nu" if key == "nu" else "min_samples"
            config = replace(config, robust=replace(config.robust, **{field: type(getattr(config.robust, field))(value)}))
        else:
            raise ValueError(f"unknown setting {setting!r} in variant {name!r}")
    return config


def run_one(demos: str, name: str, out: Path) -> dict[str, Any]:
    """One evaluation of a variant, in this process (registered as a learner of this process only)."""
    from agent.core.formats import read_demonstrations
    from agent.evaluation.scenarios import EvaluationConfig, evaluate
    from agent.model.learning import LEARNERS, default_candidates
    from app.commands.evaluate import make_sim_parts
    from agent.core.outputs import check_output, write_atomically

    config = variant(name)
    LEARNERS[f"variant:{name}"] = config
    ev = EvaluationConfig(learner=f"variant:{name}", candidates=default_candidates(config), workers=1)
    report = evaluate(read_demonstrations(demos), ev, make_sim_parts).to_dict()
    out.mkdir(parents=True, exist_ok=True)
    write_atomically(check_output(out / "report.json", "json"), lambda fh: fh.write(json.dumps(report, separators=(",", ":")) + "\n"))
    return report


def figures(report: dict[str, Any]) -> tuple[float, float, float, float, float, float]:
    """(claimed, correct, claimed − correct, demonstrations, plan median ms, plan p95 ms) after ten."""
    o = report["summary"]["overall"]
    claimed, correct = 100 * o["all"]["mean"][-1], 100 * o["all_correct"]["mean"][-1]
    plans = report["run"]["plans"]
    return claimed, correct, claimed - correct, o["demonstrations"]["mean"][-1], plans["median_ms"], plans["p95_ms"]


def fit_cost(repeats: int = 30) -> None:
    """Median time of one robust fit (agent.model.robust.consensus), per method and number of samples:
    what building a model after a change adds, once, to its first plan."""
    import time

    import numpy as np

    from agent.model.learning import LEARNERS
    from agent.model.robust import ROBUST_METHODS, RobustConfig, consensus

    full = LEARNERS["default"]
    assert full.prior is not None
    rng = np.random.default_rng(0)
    print("robust fit, median of", repeats, "(ms)")
    print("samples | " + " | ".join(f"{m:>8s}" for m in ROBUST_METHODS))
    for n in (2, 3, 5, 8, 12):
        row = []
        for method in ROBUST_METHODS:
            times = []
            for _ in range(repeats):
                x = np.column_stack([rng.normal(0.06, 0.01, n), rng.normal(0.0, 0.3, n), rng.normal(0.0, 0.02, n)])
                x[0, 1] += np.pi  # one mirrored
                start = time.perf_counter()
                consensus(x, full.prior, "gap", full.kappa_max, RobustConfig(method=method))
                times.append(time.perf_counter() - start)
            row.append(f"{1e3 * float(np.median(times)):8.3f}")
        print(f"{n:7d} | " + " | ".join(row))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--demos", nargs="+", default=[str(ROOT / "data" / "demos.jsonl")])
    ap.add_argument("--variants", nargs="+", default=["today", "default"])
    ap.add_argument("--jobs", type=int, default=2, help="evaluations at once (one process each)")
    ap.add_argument("--out", type=Path, help="keep each report.json under DIR/<file stem>/<variant>/")
    ap.add_argument("--cost", action="store_true", help="time one robust fit per method and number of samples")
    ap.add_argument("--one", nargs=3, metavar=("DEMOS", "VARIANT", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.cost:
        fit_cost()
        return
    if args.one:
        run_one(args.one[0], args.one[1], Path(args.one[2]))
        return
    for name in args.variants:
        try:
            variant(name)
        except (ValueError, TypeError) as e:
            ap.error(str(e))
    base = args.out or Path(tempfile.mkdtemp(prefix="bench_robust-"))
    jobs = [(d, v, base / Path(d).stem / v) for d in args.demos for v in args.variants]

    def run(job: tuple[str, str, Path]) -> tuple[str, str, Path, int]:
        d, v, out = job
        done = subprocess.run([sys.executable, __file__, "--one", d, v, str(out)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode:
            print(done.stderr[-2000:], file=sys.stderr)
        return d, v, out, done.returncode

    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(run, jobs))
    print(f"{'data':24s} {'variant':24s} {'claimed':>8s} {'correct':>8s} {'cl-co':>6s} {'demos':>6s} "
          f"{'plan ms median':>15s} {'p95':>6s}")
    for d, v, out, rc in results:
        if rc:
            print(f"{Path(d).stem:24s} {v:24s} failed (exit {rc})")
            continue
        claimed, correct, diff, demos, median, p95 = figures(json.loads((out / "report.json").read_text()))
        print(f"{Path(d).stem:24s} {v:24s} {claimed:8.1f} {correct:8.1f} {diff:6.1f} {demos:6.2f} "
              f"{median:15.2f} {p95:6.1f}")


if __name__ == "__main__":
    main()
