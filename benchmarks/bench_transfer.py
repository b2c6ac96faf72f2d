"""Transfer between relations (issue 27): the goals' figures, by the real evaluation.

    .venv/bin/python benchmarks/bench_transfer.py                                  # data/demos.jsonl
    .venv/bin/python benchmarks/bench_transfer.py --demos s7=/tmp/demos7.jsonl --demos s11=/tmp/demos11.jsonl

Per data set (default learner, seed 0, 10 repetitions, the learner's candidates):
- mirrored: for each mirrored pair, either way round, the partner is given its first two
  demonstrations (in each repetition's seeded task order) and the other relation, never shown,
  plans every one of its tasks with the borrowed model: the share the simulated person judges
  correct (goal: >= 80 %), and with a yes counted where the robot was unsure and would ask "Like
  this?" (an "untypical" plan, placed at its densest free candidate: confirmations on); beside it,
  the same relation taught its own first two instead, and
  the relation's grid ceiling (agent/evaluation/ceiling.py): how many of its tasks have any place
  the robot can reach that the judge calls correct, and the share correct of those (docs/evaluation.md,
  "Reading the goals": where two of ten tasks have none, 80 % of all would need every other one right).
- order: `evaluate --order` (the relations in file order, one memory) with transfer off and on,
  under both teachers' protocols: demonstrations over all twelve relations and correct after 10
  (goal: >= 30 % fewer at equal or better correct), and per relation the share correct before
  its own first demonstration.
- off: `--order` with transfer off gives per relation the very results of the plain evaluation
  (each relation from nothing): "identical" (no regression with transfer off).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts, transfer_rows
from agent.core.defaults import DEFAULT_LEARNER, PROTOCOLS
from agent.core.formats import read_demonstrations
from agent.core.relations import DEFAULT_RELATIONS, load_transfer
from agent.core.world import Demonstration
from agent.evaluation.ceiling import attainable
from agent.evaluation.report import Report, claimed_rows, confirmation_rows
from agent.evaluation.scenarios import EvaluationConfig, evaluate, group_by_relation, plan_rng, task_order
from agent.memory.long_term import LongTermMemory
from agent.model.learning import default_candidates, learner_config
from agent.model.placement import plan, tentative_position


def mirrored_shares(demos: list[Demonstration], repetitions: int,
                    seed: int = 0) -> dict[str, tuple[float, float, float, int, int]]:
    """"partner -> relation": the share of the relation's tasks correct with the model borrowed from two
    demonstrations of its mirrored partner, the same with a yes to an unsure placement counted, and
    with its own from two of its own (means over repetitions); then how many of its tasks can be
    placed correctly at all (the grid ceiling), of how many."""
    config = learner_config(DEFAULT_LEARNER)
    candidates = default_candidates(config)
    groups = group_by_relation(demos, None)
    parts = make_sim_parts()

    def share(relation: str, taught: str, rep: int) -> tuple[float, float]:
        """(placed correctly, placed correctly or asked about and confirmed), shares of the tasks."""
        memory = LongTermMemory(":memory:", config=config, transfer=True)
        by_id = {d.id: d for d in groups[taught]}
        for task_id in task_order(seed, taught, rep, list(by_id))[:2]:
            memory.add_demonstration(by_id[task_id])
        model = memory.model(relation)
        n = 2 if taught == relation else 0
        correct = confirmed = 0
        for d in groups[relation]:
            p = plan(d.task, model, parts.checker, candidates, plan_rng(seed, relation, rep, n, d.id))
            correct += bool(p.ok and p.position is not None and parts.judge(d.task, [float(v) for v in p.position]))
            asked = None if p.ok else tentative_position(p)
            confirmed += bool(asked is not None and parts.judge(d.task, [float(v) for v in asked]))
        memory.close()
        return correct / len(groups[relation]), (correct + confirmed) / len(groups[relation])

    out = {}
    try:
        for link in (lnk for lnk in load_transfer() if lnk.kind == "mirrored"):
            borrowed, or_yes = np.mean([share(link.relation, link.source, rep) for rep in range(repetitions)], axis=0)
            own = np.mean([share(link.relation, link.relation, rep)[0] for rep in range(repetitions)])
            reachable = sum(attainable(d.task, parts.checker, parts.judge) for d in groups[link.relation])
            out[f"{link.source} -> {link.relation}"] = (float(borrowed), float(or_yes), float(own), reachable,
                                                        len(groups[link.relation]))
    finally:
        parts.close()
    return out


def run(demos: list[Demonstration], protocol: str, transfer: bool, order: bool, repetitions: int,
        workers: int, confirmations: bool = False) -> Report:
    config = learner_config(DEFAULT_LEARNER)
    relations = tuple(s.id for s in DEFAULT_RELATIONS)
    return evaluate(demos, EvaluationConfig(repetitions=repetitions, candidates=default_candidates(config),
                                            mode="incremental", workers=workers, learner=DEFAULT_LEARNER,
                                            protocol=protocol, order=relations if order else None,
                                            relations=None if order else relations, transfer=transfer,
                                            confirmations=confirmations),
                    make_sim_parts)


def figures(report: Report) -> tuple[float, float]:
    """(demonstrations over all relations, correct after 10 over all)."""
    rows = transfer_rows(report.summary)
    correct = claimed_rows(report)[0][2]
    return sum(taken for _, _, taken in rows), float(correct or 0.0)


def per_relation(report: Report) -> dict[str, Any]:
    return {rel: entry.to_dict() for rel, entry in report.relations.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--demos", action="append", metavar="LABEL=FILE",
                        help="a data set (repeatable); default data/demos.jsonl")
    parser.add_argument("--repetitions", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--protocols", nargs="+", choices=PROTOCOLS, default=list(PROTOCOLS))
    parser.add_argument("--confirmations", action="store_true",
                        help='also the four combinations of transfer and "Like this?" (paper protocol): '
                             "demonstrations per relation, confirmations and correct after 10")
    args = parser.parse_args(argv)
    sets = [s.split("=", 1) for s in (args.demos or [f"data/demos.jsonl={DEFAULT_DEMOS}"])]
    for label, path in sets:
        demos = read_demonstrations(Path(path))
        start = time.perf_counter()
        print(f"== {label}")
        for pair, (borrowed, or_yes, own, reachable, tasks) in mirrored_shares(demos, args.repetitions).items():
            of_reachable = f"{100 * borrowed * tasks / reachable:5.1f} %" if reachable else "-"
            print(f"  mirrored, partner shown twice: {pair:26s} correct before its own first {100 * borrowed:5.1f} % "
                  f"({100 * or_yes:5.1f} % with a yes where unsure; from two of its own: {100 * own:5.1f} %); "
                  f"{reachable} of its {tasks} tasks can be placed correctly at all, {of_reachable} of those")
        for protocol in args.protocols:
            off, on = (run(demos, protocol, t, True, args.repetitions, args.workers) for t in (False, True))
            (d_off, c_off), (d_on, c_on) = figures(off), figures(on)
            print(f"  order, protocol {protocol:11s}: demonstrations {d_off:6.2f} -> {d_on:6.2f} "
                  f"({100 * (d_on - d_off) / d_off:+.1f} %), correct after 10 {100 * c_off:.1f} -> {100 * c_on:.1f} %")
            zero = ", ".join(f"{rel} {100 * z:.0f}" for rel, z, _ in transfer_rows(on.summary) if z > 0)
            print(f"    correct before the own first demonstration (%, transfer on): {zero}")
            plain = run(demos, protocol, False, False, args.repetitions, args.workers)
            same = per_relation(plain) == per_relation(off)
            print(f"    transfer off, --order vs each relation from nothing: {'identical' if same else 'DIFFERENT'}")
        if args.confirmations:
            for transfer, confirm in ((False, False), (True, False), (False, True), (True, True)):
                report = run(demos, "paper", transfer, True, args.repetitions, args.workers, confirm)
                _, claimed, right, _, _ = claimed_rows(report)[0]
                asked = confirmation_rows(report)[:1]
                n, questions, yes = (asked[0][1], asked[0][2], asked[0][3]) if asked else (
                    report.summary["overall"]["demonstrations"]["mean"][-1], 0.0, 0.0)
                print(f"  transfer {'on ' if transfer else 'off'} confirmations {'on ' if confirm else 'off'}: "
                      f"demonstrations after 10 {n:.2f} a relation, confirmations {questions:.2f} ({yes:.2f} yes), "
                      f"claimed {100 * (claimed or 0):.1f} %, correct {100 * (right or 0):.1f} %")
        print(f"  ({time.perf_counter() - start:.0f} s)")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
