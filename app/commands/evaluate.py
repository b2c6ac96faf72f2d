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

from agent.core.defaults import DEFAULT_LEARNER, LEARNER_NAMES, MAX_CANDIDATES, PAPER_CANDIDATES, PAPER_PROTOCOL, PROTOCOLS
from agent.core.planning import PlanningConfig
from agent.core.paths import ROOT, data_dir

DEFAULT_DEMOS = data_dir() / "demos.jsonl"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--demos", type=Path, default=DEFAULT_DEMOS, metavar="FILE",
                        help="Demonstration JSON Lines file (formats.md); default: the committed data/demos.jsonl")
    parser.add_argument("--relations", nargs="+", metavar="ID", help="relation ids to evaluate (default: all in the file)")
    parser.add_argument("--repetitions", type=int, default=10, help="shuffled repetitions per relation (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    parser.add_argument("--learner", choices=LEARNER_NAMES, default=DEFAULT_LEARNER,
                        help="default: size-aware frame, prior, widen-and-retry, typicality gate (docs/model.md); "
                             "paper: Kartmann & Asfour 2023 as published")
    parser.add_argument("--protocol", choices=PROTOCOLS, default=PAPER_PROTOCOL,
                        help="paper: a demonstration only when the robot finds no feasible place (default); "
                             "corrections: also when the person judges its placement wrong (docs/evaluation.md)")
    parser.add_argument("--confirmations", choices=("on", "off"), default="off",
                        help="on: where unsure the robot places and asks 'Like this?', the person's judge answers "
                             "(yes: learned, no confirmation is a demonstration; docs/evaluation.md); default off")
    parser.add_argument("--confirmation-weight", type=float, default=None, metavar="W",
                        help="a confirmation's cost in demonstrations, in [0, 1] (default 0.2; needs --confirmations on)")
    parser.add_argument("--transfer", choices=("on", "off"), default="off",
                        help="on: a relation not yet shown plans with a model borrowed from a related one "
                             "(templates/transfer.toml; needs --order to have one to borrow from); default off")
    parser.add_argument("--order", type=_relation_list, default=None, metavar="ID,ID,...",
                        help="teach these relations one after another in one memory (each its scenario as "
                             "without; the memory keeps what the earlier ones taught); default: each from nothing")
    parser.add_argument("--candidates", type=int, default=None,
                        help=f"placing candidates sampled per plan (default: the learner's, {PlanningConfig().candidates} drawn and "
                             f"checked densest first, or the paper's {PAPER_CANDIDATES})")
    parser.add_argument("--mode", choices=("incremental", "batch"), default="incremental",
                        help="how the memory updates a model (both give the same report)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="processes (default: the number of CPUs; 1 = in this process)")
    parser.add_argument("--out", type=Path, default=Path("evaluation"), metavar="DIR",
                        help="output directory (default ./evaluation)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")


def _relation_list(text: str) -> tuple[str, ...]:
    ids = tuple(p.strip() for p in text.split(","))
    if not all(ids) or len(set(ids)) != len(ids):
        raise argparse.ArgumentTypeError(f"expected distinct relation ids separated by commas, got {text!r}")
    return ids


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
    """tqdm's bar on stderr: redrawn in place on a terminal, a line per 10 % otherwise (logs, CI)."""

    def __init__(self, stream: Any = None, desc: str = "evaluating", unit: str = "run") -> None:
        self.stream = stream or sys.stderr
        self.desc, self.unit = desc, unit
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.bar: Any = None
        self.start = time.perf_counter()
        self.last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        from tqdm import tqdm

        if self.tty:
            if self.bar is None:
                self.bar = tqdm(total=total, desc=self.desc, unit=self.unit, file=self.stream, mininterval=0.1)
            self.bar.update(done - self.bar.n)
            if done >= total:
                self.bar.close()
            return
        decile = int(10 * done / total) if total else 10
        if decile > self.last_decile:  # tqdm redraws with \r, which a log file would keep: one line per tenth
            self.last_decile = decile
            elapsed = time.perf_counter() - self.start
            meter = tqdm.format_meter(done, total, elapsed, ncols=80, prefix=self.desc, ascii=True, unit=self.unit)
            self.stream.write(meter + "\n")
            self.stream.flush()


def display_path(path: Path) -> str:
    """The file's path relative to the project when inside it, so reports do not depend on the cwd
    (nor on whether the package is installed: the shipped data is "data/..." either way)."""
    resolved = path.resolve()
    for base in (data_dir().parent, ROOT):
        try:
            return resolved.relative_to(base).as_posix()
        except ValueError:
            continue
    return str(path)


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_outputs(report: Any, out: Path, plots: bool = True) -> list[Path]:
    """report.json (formats.md, from the typed records), summary.md and the figures."""
    from app.summary import markdown_summary

    from agent.core.outputs import check_output, write_atomically
    from agent.core.paths import default_memory_path

    out.mkdir(exist_ok=True)
    paths = [out / "report.json", out / "summary.md"]
    protect = [default_memory_path()]
    write_atomically(check_output(paths[0], "json", protect),
                     lambda fh: fh.write(json.dumps(report.to_dict(), separators=(",", ":")) + "\n"))
    write_atomically(check_output(paths[1], "text", protect), lambda fh: fh.write(markdown_summary(report)))
    if plots:
        from app.plots import plot_summary

        paths += plot_summary(report.summary, out)
    return paths


MAX_TASKS_PER_RELATION = 200
"""The most demonstrations of one relation evaluated: the paper's scenario plans every task after each
of n interactions (n² plans a repetition), so 200 is about 13 minutes a relation and 8,000 would be weeks."""


def _read_bounded(args: argparse.Namespace) -> list:
    """The file's demonstrations; a file too large for the scenario is refused as soon as one relation
    passes the bound, with the reason, not read whole and then run for days."""
    from collections import Counter

    from agent.core.errors import FormatError
    from agent.core.formats import iter_demonstrations

    demos, counts = [], Counter[str]()
    for demo in iter_demonstrations(args.demos):
        demos.append(demo)
        if args.relations and demo.relation not in args.relations:
            continue
        counts[demo.relation] += 1
        if counts[demo.relation] > MAX_TASKS_PER_RELATION:
            raise FormatError(
                f"has more than {MAX_TASKS_PER_RELATION} demonstrations of '{demo.relation}'; the learning scenario "
                f"plans every one of a relation's n tasks after each of its n interactions (n² plans a repetition), "
                f"so at most {MAX_TASKS_PER_RELATION} of a relation are evaluated: take a part of the file",
                str(args.demos))
    return demos


def run(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.core.outputs import check_output, check_output_dir
    from agent.evaluation.scenarios import CONFIRMATION_WEIGHT, EvaluationConfig, evaluate
    from agent.evaluation.report import CLAIM_AFTER, claimed_rows, confirmation_rows
    from app.summary import comparison_rows
    from agent.model.learning import default_candidates, learner_config

    if args.candidates is None:
        args.candidates = default_candidates(learner_config(args.learner))
    if not args.demos.exists():
        raise FormatError("no such demonstration file (make one with `spatial-teach demos generate`)", str(args.demos))
    for name in ("repetitions", "candidates", "workers"):
        if getattr(args, name) < 1:
            raise FormatError(f"--{name} must be at least 1")
    if args.candidates > MAX_CANDIDATES:
        raise FormatError(f"--candidates must be at most {MAX_CANDIDATES}")
    if args.seed < 0:
        raise FormatError("--seed must be zero or positive")
    if args.confirmation_weight is not None and args.confirmations != "on":
        raise FormatError("--confirmation-weight weighs confirmations: give it with --confirmations on")
    weight = CONFIRMATION_WEIGHT if args.confirmation_weight is None else args.confirmation_weight
    if not 0.0 <= weight <= 1.0:
        raise FormatError("--confirmation-weight must be between 0 and 1 (a share of a demonstration)")
    if args.order and args.relations:
        raise FormatError("give --order or --relations, not both (--order names the relations too)")
    # The outputs are checked before the evaluation runs for minutes, not after.
    if check_output_dir(args.out).exists():
        from agent.core.paths import default_memory_path
        from app.plots import FIGURES

        kinds = {"report.json": "json", "summary.md": "text"} | ({} if args.no_plots else dict.fromkeys(FIGURES, "png"))
        for name, kind in kinds.items():
            check_output(args.out / name, kind, protect=[default_memory_path()])
    demos = _read_bounded(args)
    if not demos:
        raise FormatError("contains no demonstrations", str(args.demos))
    config = EvaluationConfig(seed=args.seed, repetitions=args.repetitions, candidates=args.candidates,
                              relations=tuple(args.relations) if args.relations else None, mode=args.mode,
                              workers=args.workers, learner=args.learner, protocol=args.protocol,
                              confirmations=args.confirmations == "on", confirmation_weight=weight,
                              order=args.order, transfer=args.transfer == "on")
    source = {"path": display_path(args.demos), "sha256": file_sha256(args.demos)}
    try:
        report = evaluate(demos, config, make_sim_parts, progress=ProgressBar(), source=source)
    except ValueError as e:  # e.g. a relation the file has no demonstrations of
        raise FormatError(str(e), str(args.demos)) from None
    paths = write_outputs(report, args.out, plots=not args.no_plots)
    run_info = report.run
    assert run_info is not None  # evaluate() times every run
    print(f"wrote {', '.join(str(p) for p in paths)}")
    print(f"{report.summary['overall']['scenarios']} learning scenarios in {run_info['total_seconds']:.1f} s "
          f"with {run_info['workers']} worker(s); {run_info['plans']['count']} plans, "
          f"median {run_info['plans']['median_ms']} ms, 95th percentile {run_info['plans']['p95_ms']} ms")
    for figure, paper, here, correct in comparison_rows(report.summary):
        print(f"  {figure:40s} paper {paper:16s} here {here:16s} correct {correct}")
    _, claimed, right, _, fixed = claimed_rows(report)[0]
    if claimed is not None and right is not None:
        print(f"  after {CLAIM_AFTER}: claimed {100 * claimed:.1f} %, correct {100 * right:.1f} %, "
              f"claimed − correct {100 * (claimed - right):.1f} points"
              + (f", {fixed:.2f} corrections" if args.protocol != PAPER_PROTOCOL and fixed is not None else ""))
    for _, demonstrations, asked, accepted, cost in confirmation_rows(report)[:1]:
        print(f"  after {CLAIM_AFTER}: {demonstrations:.2f} demonstrations, {asked:.2f} confirmations ({accepted:.2f} yes), "
              f"cost {cost:.2f} (a confirmation = {weight:g} demonstration)")
    if args.order:
        print(f"  taught in one memory, in this order (transfer {args.transfer}):")
        rows = transfer_rows(report.summary)
        for rel, zero, taken in rows:
            print(f"    {rel:14s} correct before its own first demonstration {100 * zero:5.1f} %, "
                  f"demonstrations after all {taken:.2f}")
        total = sum(taken for _, _, taken in rows)
        print(f"  demonstrations over all {len(report.relations)} relations: {total:.2f}")
    return 0


def transfer_rows(summary: dict[str, Any]) -> list[tuple[str, float, float]]:
    """Per relation: the share of its tasks solved correctly before its own first demonstration, and the
    demonstrations it took (means over the repetitions), from the report's summary."""
    rows = []
    for rel, entry in summary["relations"].items():
        rows.append((rel, float(entry["all_correct"]["mean"][0] or 0.0), float(entry["demonstrations"]["mean"][-1] or 0.0)))
    return rows
