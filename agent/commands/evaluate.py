"""`spatial-teach evaluate`: reproduce the paper's quantitative evaluation (§5.1).

Writes DIR/report.json (formats.md "Evaluation report"), DIR/summary.md and the figures
DIR/aggregate.png and DIR/relations.png, with a progress bar on stderr.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from agent.core.paths import ROOT

DEFAULT_DEMOS = ROOT / "data" / "demos.jsonl"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--demos", type=Path, default=DEFAULT_DEMOS, metavar="FILE",
                        help="Demonstration JSON Lines file (formats.md); default: the committed data/demos.jsonl")
    parser.add_argument("--relations", nargs="+", metavar="ID", help="relation ids to evaluate (default: all in the file)")
    parser.add_argument("--repetitions", type=int, default=10, help="shuffled repetitions per relation (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    parser.add_argument("--learner", choices=("default", "paper"), default="default",
                        help="default: size-aware frame, prior, widen-and-retry, typicality gate (docs/model.md); "
                             "paper: Kartmann & Asfour 2023 as published")
    parser.add_argument("--candidates", type=int, default=None,
                        help="placing candidates sampled per plan (default: the learner's, 200 or the paper's 50)")
    parser.add_argument("--mode", choices=("incremental", "batch"), default="incremental",
                        help="how the memory updates a model (both give the same report)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="processes (default: the number of CPUs; 1 = in this process)")
    parser.add_argument("--out", type=Path, default=Path("evaluation"), metavar="DIR",
                        help="output directory (default ./evaluation)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")


def make_sim_parts() -> Any:
    """The worker's parts: its own pybullet world (feasibility) and the simulated person's judge."""
    from agent.evaluation.scenarios import Parts
    from sim import PybulletWorld
    from sim.person import SimulatedPerson

    world = PybulletWorld()
    world.setup()
    person = SimulatedPerson()
    return Parts(checker=world, judge=person.judge, close=world.shutdown)


class ProgressBar:
    """A plain-text progress bar on stderr: redrawn with \\r on a terminal, a line per 10 % otherwise."""

    def __init__(self, stream: Any = None, width: int = 30) -> None:
        self.stream = stream or sys.stderr
        self.width = width
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        fraction = done / total if total else 1.0
        elapsed = time.perf_counter() - self.start
        filled = int(round(self.width * fraction))
        line = f"evaluating [{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} runs  {elapsed:5.1f} s"
        if self.tty:
            self.stream.write("\r" + line + ("\n" if done == total else ""))
        elif int(fraction * 10) > self.last_decile:
            self.last_decile = int(fraction * 10)
            self.stream.write(line + "\n")
        self.stream.flush()


def display_path(path: Path) -> str:
    """The file's path relative to the project when inside it, so reports do not depend on the cwd."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_outputs(report: dict[str, Any], out: Path, plots: bool = True) -> list[Path]:
    from agent.evaluation.report import markdown_summary

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "report.json", out / "summary.md"]
    paths[0].write_text(json.dumps(report, separators=(",", ":")) + "\n", encoding="utf-8")
    paths[1].write_text(markdown_summary(report), encoding="utf-8")
    if plots:
        from agent.evaluation.plots import plot_summary

        paths += plot_summary(report["summary"], out)
    return paths


def run(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.evaluation.scenarios import EvaluationConfig, evaluate
    from agent.core.formats import read_demonstrations
    from agent.evaluation.report import comparison_rows
    from agent.model.learning import default_candidates, learner_config

    if args.candidates is None:
        args.candidates = default_candidates(learner_config(args.learner))
    if not args.demos.exists():
        raise FormatError("no such demonstration file (make one with `spatial-teach demos generate`)", str(args.demos))
    for name in ("repetitions", "candidates", "workers"):
        if getattr(args, name) < 1:
            raise FormatError(f"--{name} must be at least 1")
    if args.seed < 0:
        raise FormatError("--seed must be zero or positive")
    demos = read_demonstrations(args.demos)
    config = EvaluationConfig(seed=args.seed, repetitions=args.repetitions, candidates=args.candidates,
                              relations=tuple(args.relations) if args.relations else None, mode=args.mode,
                              workers=args.workers, learner=args.learner)
    source = {"path": display_path(args.demos), "sha256": file_sha256(args.demos)}
    try:
        report = evaluate(demos, config, make_sim_parts, progress=ProgressBar(), source=source)
    except ValueError as e:  # e.g. a relation the file has no demonstrations of
        raise FormatError(str(e), str(args.demos)) from None
    paths = write_outputs(report, args.out, plots=not args.no_plots)
    run_info = report["run"]
    print(f"wrote {', '.join(str(p) for p in paths)}")
    print(f"{report['summary']['overall']['scenarios']} learning scenarios in {run_info['total_seconds']:.1f} s "
          f"with {run_info['workers']} worker(s); {run_info['plans']['count']} plans, "
          f"median {run_info['plans']['median_ms']} ms, 95th percentile {run_info['plans']['p95_ms']} ms")
    for figure, paper, here, correct in comparison_rows(report["summary"]):
        print(f"  {figure:40s} paper {paper:16s} here {here:16s} correct {correct}")
    return 0
