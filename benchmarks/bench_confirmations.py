"""Issue 27's figures: "Like this?" against "show me", by the real evaluation (`evaluate --confirmations`).

    .venv/bin/python benchmarks/bench_confirmations.py                            # data/demos.jsonl, default learner
    .venv/bin/python benchmarks/bench_confirmations.py --demos s7=/tmp/demos7.jsonl s11=/tmp/demos11.jsonl \\
        imperfect-s100=data/teachers/imperfect-s100.jsonl --markdown
    .venv/bin/python benchmarks/bench_confirmations.py --per-relation --weights 0.1 0.2 0.5
    .venv/bin/python benchmarks/bench_confirmations.py --protocol corrections

For each data set, one full evaluation with confirmations off and one with them on (12 relations x
10 repetitions, seed 0, the learner's own candidates, `--workers 2`), through
agent.evaluation.scenarios.evaluate with the parts `evaluate` builds. Printed after 10
interactions: claimed and correct, demonstrations, confirmations ("Like this?" asked) and how many
of them the judge answered yes, and the cost, demonstrations + w x confirmations, for each weight
w of `--weights` (the report's own weight is the first). Where the demonstrations that remain come
from: the first (always: nothing is known), after a "no", corrections of a wrong placement (under
`--protocol corrections`), and tasks the robot neither placed nor asked about (no free place to offer).
`--json OUT` writes the figures (fractions, not percent).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from app.commands.evaluate import display_path, file_sha256, make_sim_parts
from agent.core.defaults import LEARNER_NAMES, PAPER_PROTOCOL, PROTOCOLS
from agent.core.formats import read_demonstrations
from agent.evaluation.report import CLAIM_AFTER, Report, Repetition, claimed_rows, confirmation_rows
from agent.evaluation.scenarios import EvaluationConfig, evaluate
from agent.model.learning import default_candidates, learner_config
from bench_teachers import add_data_arguments, data_sets  # a sibling script: benchmarks/ is on sys.path



def sources(repetitions: list[Repetition], k: int) -> dict[str, float]:
    """Where the demonstrations of the first k interactions come from, means over scenarios."""
    first = after_no = corrected = no_place = 0
    for rep in repetitions:
        for it in rep.interactions:
            if not 0 < it.after <= k or not it.demonstrated:
                continue
            if it.demonstrations == 1:
                first += 1
            elif it.confirmation is not None:
                after_no += 1
            elif it.corrected:
                corrected += 1
            else:
                no_place += 1
    n = max(len(repetitions), 1)
    return {"first": first / n, "after_no": after_no / n, "corrected": corrected / n, "no_place": no_place / n}


def rows_of(report: Report, label: str, confirmations: bool, weights: list[float]) -> list[dict[str, Any]]:
    """The overall row and one per relation (fractions; counts are means per scenario after CLAIM_AFTER)."""
    claimed = {name: (c, r) for name, c, r, _, _ in claimed_rows(report)}
    confirmed = {name: (a, y) for name, _, a, y, _ in confirmation_rows(report)}
    out = []
    for name, _, _, demonstrations, _ in claimed_rows(report):
        reps = [rep for e in report.relations.values() for rep in e.repetitions] if name == "all relations" \
            else list(report.relations[name].repetitions)
        asked, yes = confirmed.get(name, (0.0, 0.0))
        k = min(CLAIM_AFTER, len(reps[0].interactions) - 1) if reps else CLAIM_AFTER
        out.append({"data": label, "relation": name, "confirmations_on": confirmations,
                    "claimed": claimed[name][0], "correct": claimed[name][1], "demonstrations": demonstrations,
                    "confirmations": asked, "yes": yes,
                    "cost": {f"{w:g}": (demonstrations or 0.0) + w * asked for w in weights},
                    "sources": sources(reps, k)})
    return out


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def cells(row: dict[str, Any]) -> list[str]:
    s = row["sources"]
    return [row["data"], row["relation"], "on" if row["confirmations_on"] else "off",
            f"{_pct(row['claimed'])} / {_pct(row['correct'])}", f"{row['demonstrations']:.2f}",
            f"{row['confirmations']:.2f} ({row['yes']:.2f})", " / ".join(f"{v:.2f}" for v in row["cost"].values()),
            f"{s['first']:.2f} / {s['after_no']:.2f} / {s['corrected']:.2f} / {s['no_place']:.2f}"]


def header(weights: list[float]) -> list[str]:
    return ["data", "relation", "confirmations", f"claimed / correct after {CLAIM_AFTER} (%)",
            f"demonstrations after {CLAIM_AFTER}", "confirmations (yes)",
            "cost, w = " + " / ".join(f"{w:g}" for w in weights), "demonstrations: first / after a no / corrections / not placed, not asked"]


def table(rows: list[dict[str, Any]], weights: list[float], markdown: bool) -> str:
    head = header(weights)
    body = [cells(r) for r in rows]
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join(" --- " for _ in head) + "|"]
        return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in body]) + "\n"
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [head, *body]) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_arguments(ap)
    ap.add_argument("--learner", choices=LEARNER_NAMES, default="default")
    ap.add_argument("--protocol", choices=PROTOCOLS, default=PAPER_PROTOCOL,
                    help="the teacher's protocol (corrections: a wrong placement is corrected as well)")
    ap.add_argument("--weights", nargs="+", type=float, default=[0.2], metavar="W",
                    help="a confirmation's cost in demonstrations (the first is the report's; default 0.2)")
    ap.add_argument("--per-relation", action="store_true", help="a row per relation as well")
    ap.add_argument("--relations", nargs="+", metavar="ID", help="relation ids (default: all of each file)")
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    ap.add_argument("--json", type=Path, metavar="OUT", help="write the figures as JSON")
    args = ap.parse_args(argv)

    from agent.core.outputs import check_output, write_atomically

    sets = data_sets(ap, args)
    if not all(0.0 <= w <= 1.0 for w in args.weights):
        ap.error("--weights: each must be between 0 and 1 (a share of a demonstration)")
    if args.json:
        check_output(args.json, "json")

    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    candidates = default_candidates(learner_config(args.learner))
    for label, path in sets:
        demos = read_demonstrations(path)
        source = {"path": display_path(path), "sha256": file_sha256(path)}
        for on in (False, True):
            config = EvaluationConfig(seed=args.seed, repetitions=args.repetitions, candidates=candidates,
                                      workers=args.workers, learner=args.learner, protocol=args.protocol, confirmations=on,
                                      confirmation_weight=args.weights[0],
                                      relations=tuple(args.relations) if args.relations else None)
            report = evaluate(demos, config, make_sim_parts, source=source)
            found = rows_of(report, label, on, args.weights)
            rows += found if args.per_relation else found[:1]
            print(f"  {label} / confirmations {'on' if on else 'off'}: {(report.run or {}).get('total_seconds', 0):.1f} s",
                  file=sys.stderr, flush=True)
    total = time.perf_counter() - start
    print(table(rows, args.weights, args.markdown), end="")
    print(f"{2 * len(sets)} evaluations ({args.learner} learner, {args.protocol} protocol, {args.repetitions} repetitions, seed {args.seed}, "
          f"{args.workers} workers) in {total:.1f} s")
    if args.json:
        out = {"rows": rows, "seconds": round(total, 3), "repetitions": args.repetitions, "seed": args.seed,
               "learner": args.learner, "protocol": args.protocol, "weights": args.weights}
        write_atomically(args.json, lambda fh: fh.write(json.dumps(out, indent=1) + "\n"))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
