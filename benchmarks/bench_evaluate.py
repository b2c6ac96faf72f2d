"""Runtime of the paper's evaluation, and where the time goes.

    .venv/bin/python benchmarks/bench_evaluate.py                      # full: 12 relations x 10 repetitions, 1 and 2 workers
    .venv/bin/python benchmarks/bench_evaluate.py --repetitions 2 --workers 2
    .venv/bin/python benchmarks/bench_evaluate.py --profile            # in-process breakdown: feasibility, model, memory, judge
    .venv/bin/python benchmarks/bench_evaluate.py --radius-scale none  # ablation: the paper frame's radius in metres
    .venv/bin/python benchmarks/bench_evaluate.py --ablate no_gate     # ablation: the default learner less one mechanism
    .venv/bin/python benchmarks/bench_evaluate.py --ceiling            # grid ceiling of "feasible and correct"
    .venv/bin/python benchmarks/bench_evaluate.py --ceiling --areas 4 9 25  # ... counting only tasks with that many cm2 correct

Prints the total wall time per worker count, the number of plans and the median and 95th
percentile time of one plan; with --profile, the time spent in each part. --learner picks the
learner (default: the default one). Add --demos FILE for another data set.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.evaluation.scenarios import EvaluationConfig, Parts, evaluate, results_part
from agent.core.formats import read_demonstrations

SPENT: dict[str, list[float]] = defaultdict(list)


def _timed(name: str, fn: Any) -> Any:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            SPENT[name].append(time.perf_counter() - start)
    return wrapper


class _TimedChecker:
    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.check = _timed("feasibility check", inner.check)


class _TimedMemory:
    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.relations = inner.relations
        self.add_relation = inner.add_relation
        self.add_demonstration = _timed("memory: add_demonstration", inner.add_demonstration)
        self.model = _timed("memory: model()", inner.model)
        self.close = inner.close


def profiled_parts() -> Parts:
    parts = make_sim_parts()
    new_memory = parts.new_memory
    return Parts(checker=_TimedChecker(parts.checker), judge=_timed("judge", parts.judge),
                 new_memory=lambda mode, learner: _TimedMemory(new_memory(mode, learner)),
                 plan=_timed("plan (all)", parts.plan),
                 baseline=parts.baseline, close=parts.close)


def ablation(demos: list[Any], config: EvaluationConfig, radius_scale: str) -> None:
    from agent.model.frame import FrameConfig
    from agent.model.learning import ModelConfig
    from agent.memory.long_term import LongTermMemory

    model_config = ModelConfig(frame=FrameConfig(radius_scale=radius_scale))

    def parts() -> Parts:
        p = make_sim_parts()
        p.new_memory = lambda mode, learner: LongTermMemory(":memory:", mode=mode, config=model_config)
        return p

    report = evaluate(demos, config, parts).to_dict()
    print(f"radius_scale={radius_scale}: {report['run']['total_seconds']:.1f} s")
    print_figures(report)


def ablations() -> dict[str, Any]:
    """The default learner less one mechanism each (docs/model.md, ablation table)."""
    from dataclasses import replace

    from agent.model.frame import FrameConfig
    from agent.model.learning import LEARNERS
    from agent.model.predictive import PriorConfig

    full = LEARNERS["default"]
    assert full.planning is not None
    return {
        "full": full,
        "no_size_aware": replace(full, frame=FrameConfig()),
        "no_prior": replace(full, prior=PriorConfig(weight=0.0), augment_copies=2),
        "no_retry": replace(full, planning=replace(full.planning, retries=0)),
        "typical_redraw": replace(full, planning=replace(full.planning, redraw="typical", retries=2)),
        "no_gate": replace(full, planning=replace(full.planning, gate=None)),
        "candidates_50": replace(full, planning=replace(full.planning, candidates=50)),
        "candidates_200": replace(full, planning=replace(full.planning, candidates=200)),
        "chunks_x4": replace(full, planning=replace(full.planning, chunk_growth=4)),
        "no_retry_untypical": replace(full, planning=replace(full.planning, retry_untypical=False)),
        "gate_99": replace(full, planning=replace(full.planning, gate=0.99)),
        "footprint_gap": replace(full, frame=replace(full.frame, gap="footprint")),
        "budget_1000": replace(full, planning=replace(full.planning, budget=1000)),
        "no_robust": replace(full, robust=None),
    }


def ablate(demos: list[Any], config: EvaluationConfig, name: str) -> None:
    """One in-process run of an ablation (registered as a learner of this process only)."""
    from dataclasses import replace

    from agent.model.learning import LEARNERS, default_candidates

    model_config = ablations()[name]
    LEARNERS[f"ablation:{name}"] = model_config
    config = replace(config, learner=f"ablation:{name}", candidates=default_candidates(model_config))
    report = evaluate(demos, config, make_sim_parts).to_dict()
    print(f"ablation {name}: {report['run']['total_seconds']:.1f} s")
    print_figures(report)


def final_correct(report_path: Path) -> tuple[dict[str, int], int]:
    """(per task, how many repetitions' last interaction placed it correctly; repetitions) of an
    evaluation report."""
    import json

    counts: dict[str, int] = defaultdict(int)
    report = json.loads(report_path.read_text())
    for relation in report["relations"].values():
        for repetition in relation["repetitions"]:
            for task_id, outcome in repetition["interactions"][-1]["tasks"].items():
                counts[task_id] += bool(outcome.get("correct"))
    return counts, int(report["config"]["repetitions"])


def ceiling(demos: list[Any], step: float, areas_cm2: list[float] | None = None,
            report_path: Path | None = None) -> None:
    from agent.evaluation.ceiling import ceilings_by_area, correct_area, grid_ceiling, reaches

    parts = make_sim_parts()
    try:
        start = time.perf_counter()
        if areas_cm2:
            areas = {d.id: correct_area(d.task, parts.checker, parts.judge, step) for d in demos}
        else:
            per_relation = grid_ceiling(demos, parts.checker, parts.judge, step)
    finally:
        parts.close()
    seconds = time.perf_counter() - start
    if areas_cm2:
        total = len(areas)
        print(f"grid ceiling ({step * 100:g} cm) by the area where a placement is feasible and correct ({seconds:.1f} s):")
        correct, repetitions = final_correct(report_path) if report_path else (None, 0)
        if correct is not None and set(correct) != set(areas):
            raise SystemExit(f"{report_path}: its tasks are not those of {len(areas)} demonstrations given")
        for t, good in ceilings_by_area(list(areas.values()), [a * 1e-4 for a in [0.0, *areas_cm2]]):
            label = "any cell" if t == 0 else f">= {t * 1e4:g} cm2"
            line = f"  {label:12s} {good}/{total} tasks = {100 * good / total:.1f} %"
            if correct is not None:
                placed = sum(correct[i] for i, a in areas.items() if reaches(a, t))
                line += f"; the report's correct placements in these tasks: {placed}/{total * repetitions} = {100 * placed / (total * repetitions):.1f} %"
            print(line)
        largest = max(areas_cm2)
        small = sorted((a, i) for i, a in areas.items() if a > 0.0 and not reaches(a, largest * 1e-4))
        print(f"  tasks with some but less than {largest:g} cm2 of room: "
              + (", ".join(f"{i} {a * 1e4:.0f} cm2" for a, i in small) or "none"))
        return
    good = sum(g for g, _ in per_relation.values())
    total = sum(t for _, t in per_relation.values())
    print(f"grid ceiling ({step * 100:g} cm): {good}/{total} tasks = {100 * good / total:.1f} % ({seconds:.1f} s)")
    for rel, (g, t) in per_relation.items():
        print(f"  {rel:12s} {g}/{t}")


def print_figures(report: dict[str, Any]) -> None:
    from app.summary import comparison_rows

    s = report["summary"]
    o = s["overall"]
    print(f"  headline: seen/unseen after 1 {100 * o['seen']['mean'][1]:.1f} / {100 * o['unseen']['mean'][1]:.1f} %, "
          f"all after 10 {100 * o['all']['mean'][-1]:.1f} %, demonstrations after 10 {o['demonstrations']['mean'][-1]:.2f}, "
          f"feasible and correct {100 * o['all_correct']['mean'][-1]:.1f} %")
    for figure, paper, here, correct in comparison_rows(report["summary"]):
        print(f"  {figure:40s} paper {paper:16s} here {here:16s} correct {correct}")
    for rel, r in report["summary"]["relations"].items():
        print(f"  {rel:12s} all at end {100 * r['all']['mean'][-1]:5.1f} %  correct {100 * r['all_correct']['mean'][-1]:5.1f} %"
              f"  demonstrations {r['demonstrations']['mean'][-1]:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demos", type=Path, default=DEFAULT_DEMOS)
    ap.add_argument("--relations", nargs="+")
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--candidates", type=int, default=None, help="default: the learner's")
    ap.add_argument("--learner", default="default", help="a preset of agent.model.learning.LEARNERS")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--profile", action="store_true", help="one in-process run with a breakdown per part")
    ap.add_argument("--radius-scale", choices=("half_diagonal", "max_half_extent", "none"),
                    help="ablation: one in-process run with this FrameConfig.radius_scale; prints the comparison")
    ap.add_argument("--ablate", choices=tuple(ablations()), help="ablation of the default learner, in-process")
    ap.add_argument("--ceiling", action="store_true", help="the grid ceiling of feasible and correct")
    ap.add_argument("--step", type=float, default=0.01, help="grid step of --ceiling, metres")
    ap.add_argument("--areas", type=float, nargs="+", metavar="CM2",
                    help="with --ceiling: instead of the per-relation listing, the ceiling counting only the tasks "
                         "whose feasible and correct area reaches each of these (positive, cm2)")
    ap.add_argument("--report", type=Path, help="with --ceiling --areas: an evaluation report of the same demonstrations, "
                    "whose correct placements are counted in the same tasks as each ceiling")
    args = ap.parse_args()
    if args.areas is not None and (not args.ceiling or min(args.areas) <= 0):
        ap.error("--areas takes positive areas in cm2, and goes with --ceiling")
    demos = read_demonstrations(args.demos)
    from agent.model.learning import default_candidates, learner_config

    candidates = args.candidates or default_candidates(learner_config(args.learner))
    base = dict(repetitions=args.repetitions, candidates=candidates, learner=args.learner,
                relations=tuple(args.relations) if args.relations else None)
    if args.ceiling:
        ceiling(demos, args.step, args.areas, args.report)
        return
    if args.ablate:
        ablate(demos, EvaluationConfig(**base, workers=1), args.ablate)
        return
    if args.radius_scale:
        base |= {"learner": "paper", "candidates": args.candidates or 50}
        ablation(demos, EvaluationConfig(**base, workers=1), args.radius_scale)
        return
    if args.profile:
        start = time.perf_counter()
        report = evaluate(demos, EvaluationConfig(**base, workers=1), profiled_parts).to_dict()
        total = time.perf_counter() - start
        print(f"profile, 1 worker: {total:.2f} s total")
        for name, times in sorted(SPENT.items(), key=lambda kv: -sum(kv[1])):
            a = np.asarray(times) * 1e3
            print(f"  {name:28s} {a.sum() / 1e3:7.2f} s  {a.size:6d} calls  median {np.median(a):7.3f} ms  "
                  f"p95 {np.percentile(a, 95):7.3f} ms")
        return
    reports = []
    for workers in args.workers:
        report = evaluate(demos, EvaluationConfig(**base, workers=workers), make_sim_parts).to_dict()
        run = report["run"]
        print(f"workers {workers}: {run['total_seconds']:.2f} s total, {run['plans']['count']} plans, "
              f"plan median {run['plans']['median_ms']} ms, p95 {run['plans']['p95_ms']} ms")
        print_figures(report)
        reports.append(results_part(report))
    if len(reports) > 1:
        print("identical reports across worker counts:", all(r == reports[0] for r in reports))


if __name__ == "__main__":
    main()
