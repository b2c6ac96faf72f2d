"""How long one plan and one feasibility check take (paper §4.4 step 2 at evaluation scale).

A plan = the learner's candidates from a learned model (fitted to the committed
demonstrations), checked at 8 rotations against a 10-object cluttered scene, then ranked. Tasks
cycle through scenes, so scene switching (the evaluation's pattern) is included. The default
learner draws 1,000 candidates but checks them in density order, the 16 densest first and then
all the rest, and stops at the first chunk with an acceptable one (targets: median <= 2 ms, p95 <= 6 ms); the paper learner checks its 50 at once.
Upright targets are checked by the compiled pass (sim/_native.c); --numpy checks them with its
numpy reference instead, --exact with pybullet for every pair.

    .venv/bin/python benchmarks/bench_plan.py [--learner default|paper] [--plans 600] [--candidates N] [--numpy | --exact]
    .venv/bin/python benchmarks/bench_plan.py --demos data/teachers/imperfect-s100.jsonl --densest 20 [--fit-first 1]

With --demos FILE the tasks are the file's own (its demonstrations' initial scenes; --densest K:
the K with the most objects, ties by id) and each relation's model is fitted to all of the file's
demonstrations of it (--fit-first N: to its first N, as early in a learning scenario), so the plan
time is measured where the clutter is greatest.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np

from agent.core.formats import read_demonstrations
from agent.evaluation.scenarios import relation_spec
from agent.model.learning import LearnedModel, ModelConfig, default_candidates, fit_demonstrations, learner_config
from agent.model.placement import plan
from agent.core.relations import RelationRegistry
from agent.core.world import Demonstration, Task
from sim import PybulletWorld, SimConfig, random_scene

DATA = Path(__file__).resolve().parents[1] / "data" / "demos.jsonl"
RELATIONS = ("right_of", "close_to", "between", "among", "on_top_of", "other_side")


def tasks_in_cluttered_scenes(n_scenes: int, rng: np.random.Generator) -> list[Task]:
    registry = RelationRegistry()
    tasks = []
    while len(tasks) < n_scenes:
        scene = random_scene(rng, (10, 10))
        active = [o.name for o in scene.objects if o.active]
        names = active if len(active) >= 4 else scene.names
        rid = RELATIONS[len(tasks) % len(RELATIONS)]
        k = registry[rid].min_references
        pick = [names[i] for i in rng.permutation(len(names))[: k + 1]]
        tasks.append(Task(scene, rid, pick[0], tuple(pick[1:])))
    return tasks


def densest_tasks(demos: list[Demonstration], k: int | None) -> list[Task]:
    """The tasks of the k demonstrations whose scenes hold the most objects (all, densest first, if k is None)."""
    ranked = sorted(demos, key=lambda d: (-len(d.scene.objects), d.id))
    return [d.task for d in ranked[:k]]


def fitted_models(demos: list[Demonstration], relations: list[str], config: ModelConfig,
                  first: int | None = None) -> dict[str, LearnedModel]:
    """Each relation's model, fitted to every demonstration of it (or to its first `first`: a
    model early in a learning scenario, whose plans more often search long)."""
    registry = RelationRegistry()
    models = {}
    for rid in relations:
        of_it = [d for d in demos if d.relation == rid][:first]
        spec = registry[rid] if rid in registry else relation_spec(rid, of_it)
        models[rid] = LearnedModel(fit_demonstrations(of_it, spec, config), spec, config)
    return models


def percentiles(ts: list[float]) -> str:
    a = np.asarray(ts) * 1e3
    return f"median {np.median(a):.2f} ms, p95 {np.percentile(a, 95):.2f} ms, max {a.max():.2f} ms (n={len(a)})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=600)
    ap.add_argument("--candidates", type=int, default=None, help="default: the learner's (1000 or the paper's 50)")
    ap.add_argument("--learner", choices=("default", "paper"), default="default")
    ap.add_argument("--scenes", type=int, default=60)
    ap.add_argument("--demos", type=Path, help="take the tasks (and fit the models) from this demonstration file")
    ap.add_argument("--densest", type=int, metavar="K", help="with --demos: only the K scenes with the most objects")
    ap.add_argument("--fit-first", type=int, metavar="N",
                    help="with --demos: fit each relation's model to its first N demonstrations only (default: all)")
    path = ap.add_mutually_exclusive_group()
    path.add_argument("--numpy", action="store_true", help="the numpy path instead of the compiled pass (its reference)")
    path.add_argument("--exact", action="store_true", help="no broad phase: pybullet for every pair (reference)")
    args = ap.parse_args()
    config = learner_config(args.learner)
    args.candidates = args.candidates or default_candidates(config)

    if args.densest is not None and (args.demos is None or args.densest < 1):
        ap.error("--densest takes a positive number and goes with --demos")
    if args.fit_first is not None and (args.demos is None or args.fit_first < 1):
        ap.error("--fit-first takes a positive number and goes with --demos")
    rng = np.random.default_rng(0)
    if args.demos:
        demos = read_demonstrations(args.demos)
        tasks = densest_tasks(demos, args.densest)
        models = fitted_models(demos, sorted({t.relation for t in tasks}), config, args.fit_first)
        sizes = [len(t.scene.objects) for t in tasks]
        where = (f"{len(tasks)} scenes of {args.demos} with {min(sizes)}-{max(sizes)} objects (median {np.median(sizes):g}); "
                 f"models fitted to {'all' if args.fit_first is None else f'the first {args.fit_first}'} of each relation's demonstrations")
    else:
        models = fitted_models(read_demonstrations(DATA), list(RELATIONS), config)
        tasks = tasks_in_cluttered_scenes(args.scenes, rng)
        where = f"10-object scenes; {len(tasks)} scenes cycled"
    t0 = time.perf_counter()
    world = PybulletWorld(SimConfig(broad_phase=not args.exact, native=not args.numpy))
    world.setup()
    print(f"world setup (incl. reachability map): {time.perf_counter() - t0:.2f} s")

    for task in tasks:  # warm the per-scene caches once, as the evaluation's first pass does
        world.check(task, np.zeros((1, 3)))

    plan_times, check_times, statuses, reasons = [], [], Counter(), Counter()
    for i in range(args.plans):
        task = tasks[i % len(tasks)]
        model = models[task.relation]
        t = time.perf_counter()
        result = plan(task, model, world, args.candidates, rng)
        plan_times.append(time.perf_counter() - t)
        statuses[result.status] += 1
        reasons.update(r.value for r in result.reasons)
        candidates = model.propose(task, args.candidates, rng)
        t = time.perf_counter()
        world.check(task, candidates)
        check_times.append(time.perf_counter() - t)

    single = []
    for i in range(args.plans):
        task = tasks[i % len(tasks)]
        one = models[task.relation].propose(task, 1, rng)
        t = time.perf_counter()
        world.check(task, one)
        single.append(time.perf_counter() - t)

    mode = ("exact (pybullet for every pair)" if args.exact else
            "numpy broad phase + pybullet" if args.numpy else "compiled broad phase + pybullet")
    print(f"learner {args.learner}; mode: {mode}; {args.candidates} candidates x 8 rotations; {where}")
    print(f"one plan:                      {percentiles(plan_times)}")
    print(f"one check of {args.candidates} candidates:     {percentiles(check_times)}")
    print(f"one check of a single candidate: {percentiles(single)}")
    print(f"plan outcomes: {dict(statuses)}")
    total = sum(reasons.values())
    print("candidate verdicts: " + ", ".join(f"{k} {v / total:.0%}" for k, v in reasons.most_common()))
    world.shutdown()


if __name__ == "__main__":
    main()
