"""The learner table's figures: every data set x learner x teacher's protocol, by the real evaluation.

    .venv/bin/python benchmarks/bench_teachers.py                                  # data/demos.jsonl; paper, default; paper, corrections
    .venv/bin/python benchmarks/bench_teachers.py --demos imperfect-s100=data/teachers/imperfect-s100.jsonl --markdown
    .venv/bin/python benchmarks/bench_teachers.py --learners default --set planning.gate=0.99 --json /tmp/gate.json
    .venv/bin/python benchmarks/bench_teachers.py --no-default-demos --demos s7=/tmp/demos7.jsonl --protocols corrections

Each row is one `spatial-teach evaluate` (12 relations x 10 repetitions, seed 0, the learner's own
candidates, `--workers 2`) run through agent.evaluation.scenarios.evaluate with the parts the
command builds: claimed (a placement was made, the paper's "feasible") and correct (the simulated
person also accepts it) after 10 interactions, their difference in points, the demonstrations
and, under "corrections", how many of them corrected a wrong placement, seen / unseen after 1,
and one plan's median / 95th percentile time. `--set FIELD=VALUE` changes a field of the
learner's ModelConfig (`augment_copies=0`) or of its parts (`planning.gate=0.99`,
`prior.weight=0`, `frame.gap=footprint`; app/overrides.py), so variants are compared by
the same figures. `--json OUT` writes them (fractions, not percent).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.commands.evaluate import DEFAULT_DEMOS, display_path, file_sha256, make_sim_parts
from agent.core.defaults import LEARNER_NAMES, PROTOCOLS
from agent.core.formats import read_demonstrations
from agent.evaluation.report import CLAIM_AFTER, Report, claimed_rows
from agent.evaluation.scenarios import EvaluationConfig, Parts, evaluate
from agent.model.learning import ModelConfig, default_candidates, learner_config
from app.overrides import apply_overrides, describe

DEFAULT_LABEL = "data/demos.jsonl"


@dataclass(frozen=True)
class VariantParts:
    """The command's parts with a memory that learns under `config` (picklable, for the workers)."""

    config: ModelConfig

    def __call__(self) -> Parts:
        from agent.memory.long_term import LongTermMemory

        parts: Parts = make_sim_parts()
        config = self.config
        parts.new_memory = lambda mode, learner: LongTermMemory(":memory:", mode=mode, config=config)
        return parts


def data_set(text: str) -> tuple[str, Path]:
    """LABEL=FILE, or FILE (labelled by its name)."""
    label, sep, path = text.partition("=")
    return (label, Path(path)) if sep else (Path(text).stem, Path(text))


def add_data_arguments(ap: argparse.ArgumentParser) -> None:
    """--demos LABEL=FILE ... and --no-default-demos, shared with bench_confirmations.py."""
    ap.add_argument("--demos", nargs="+", default=[], metavar="LABEL=FILE", type=data_set,
                    help=f"more data sets, after {DEFAULT_LABEL} (FILE alone: labelled by its name)")
    ap.add_argument("--no-default-demos", action="store_true", help=f"leave out {DEFAULT_LABEL}")


def data_sets(ap: argparse.ArgumentParser, args: argparse.Namespace) -> list[tuple[str, Path]]:
    """The data sets asked for, each an existing file (else the parser's usage error)."""
    sets = ([] if args.no_default_demos else [(DEFAULT_LABEL, DEFAULT_DEMOS)]) + args.demos
    if not sets:
        ap.error("no data set: give --demos or drop --no-default-demos")
    for label, path in sets:
        if not path.is_file():
            ap.error(f"{label}: no such demonstration file {path}")
    return sets


def figures(report: Report) -> dict[str, Any]:
    """The row's figures from a report (fractions; the times in milliseconds)."""
    o = report.summary["overall"]
    _, claimed, correct, demonstrations, corrections = claimed_rows(report, CLAIM_AFTER)[0]
    plans = (report.run or {}).get("plans", {})
    return {
        "claimed": claimed, "correct": correct,
        "claimed_minus_correct": None if claimed is None or correct is None else round(claimed - correct, 6),
        "demonstrations": demonstrations, "corrections": corrections,
        "seen_1": o["seen"]["mean"][1], "unseen_1": o["unseen"]["mean"][1],
        "plan_median_ms": plans.get("median_ms"), "plan_p95_ms": plans.get("p95_ms"),
        "seconds": (report.run or {}).get("total_seconds"),
    }


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def _pts(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


HEADER = ("data", "learner", "protocol", f"claimed after {CLAIM_AFTER}", f"correct after {CLAIM_AFTER}",
          "claimed − correct (points)", f"demonstrations after {CLAIM_AFTER}", "of them corrections",
          "seen / unseen after 1", "plan median / p95 ms", "run s")


def cells(row: dict[str, Any]) -> list[str]:
    corrections = row["corrections"] if row["protocol"] != "paper" else None
    return [row["data"], row["learner"], row["protocol"], _pct(row["claimed"]), _pct(row["correct"]),
            _pts(row["claimed_minus_correct"]), f"{row['demonstrations']:.2f}",
            "–" if corrections is None else f"{corrections:.2f}",
            f"{_pct(row['seen_1'])} / {_pct(row['unseen_1'])}",
            f"{row['plan_median_ms']} / {row['plan_p95_ms']}", f"{row['seconds']:.1f}"]


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "|".join(" --- " for _ in HEADER) + "|"]
    return "\n".join(lines + ["| " + " | ".join(cells(r)) + " |" for r in rows]) + "\n"


def plain(rows: list[dict[str, Any]]) -> str:
    table = [list(HEADER)] + [cells(r) for r in rows]
    widths = [max(len(r[i]) for r in table) for i in range(len(HEADER))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in table) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_arguments(ap)
    ap.add_argument("--learners", nargs="+", choices=LEARNER_NAMES, default=["paper", "default"])
    ap.add_argument("--protocols", nargs="+", choices=PROTOCOLS, default=list(PROTOCOLS))
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                    help="change a field of each learner's configuration, e.g. planning.gate=0.99 (repeatable)")
    ap.add_argument("--relations", nargs="+", metavar="ID", help="relation ids (default: all of each file)")
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    ap.add_argument("--json", type=Path, metavar="OUT", help="write the figures as JSON")
    args = ap.parse_args(argv)

    from agent.core.outputs import check_output, write_atomically

    sets = data_sets(ap, args)
    variants = {}
    for name in args.learners:
        try:
            variants[name] = apply_overrides(learner_config(name), args.overrides)
        except ValueError as e:
            ap.error(f"--set, {name} learner: {e}")
    if args.json:
        check_output(args.json, "json")

    rows, start = [], time.perf_counter()
    for label, path in sets:
        demos = read_demonstrations(path)
        source = {"path": display_path(path), "sha256": file_sha256(path)}
        for name in args.learners:
            config = variants[name]
            parts = VariantParts(config) if args.overrides else make_sim_parts
            shown = f"{name} {describe(args.overrides)}".strip()
            for protocol in args.protocols:
                run = EvaluationConfig(seed=args.seed, repetitions=args.repetitions, candidates=default_candidates(config),
                                       workers=args.workers, learner=name, protocol=protocol,
                                       relations=tuple(args.relations) if args.relations else None)
                report = evaluate(demos, run, parts, source=source)
                row = {"data": label, "path": source["path"], "sha256": source["sha256"], "learner": shown,
                       "overrides": list(args.overrides), "protocol": protocol, **figures(report)}
                rows.append(row)
                print(f"  {label} / {shown} / {protocol}: {row['seconds']:.1f} s", file=sys.stderr, flush=True)
    total = time.perf_counter() - start
    print(markdown(rows) if args.markdown else plain(rows), end="")
    print(f"{len(rows)} evaluations ({args.repetitions} repetitions, seed {args.seed}, {args.workers} workers) "
          f"in {total:.1f} s")
    if args.json:
        out = {"rows": rows, "seconds": round(total, 3), "repetitions": args.repetitions, "seed": args.seed,
               "workers": args.workers}
        write_atomically(args.json, lambda fh: fh.write(json.dumps(out, indent=1) + "\n"))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
