"""Does the robot deny what it placed? The holds-test on the object's final pose after the arm placed it.

The default learner's planner accepts a candidate at its resting position as the feasibility
check computes it; the arm then places it and physics lets it settle (millimetres), and the
references may be nudged. Asked "is the cup right of the plate?" the dialogue judges the
object where it really is, in a frame built from the scene as it is now
(agent.dialogue.checking.holds). This script places many times in the real pybullet world and
counts, among placements the arm reported done, how often the test on the final pose says
no: in the task's own frame with tolerance 0, 2 mm, 5 mm, 1 cm (SETTLING, the choice), and
as the dialogue answers (the scene now, the target's start from before the move, SETTLING).

Two sets of tasks: the committed demonstrations (each relation learned from its first K, the
rest placed; K = 1, 2, 3) and, held out, random 10-object tables (seed 1) with a model learned
from each relation's first 3 demonstrations.

    .venv/bin/python benchmarks/bench_holds.py [--set demos|random|both] [--random-tasks 96] [--learner default|paper]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from agent.core.formats import read_demonstrations
from agent.core.relations import RelationRegistry
from agent.core.world import Demonstration, Task
from agent.dialogue.checking import SETTLING, holds
from agent.model.learning import LearnedModel, default_candidates, fit_demonstrations, learner_config
from agent.model.predictive import region_bound
from agent.model.placement import plan
from sim import PybulletWorld, SimConfig, random_scene

DATA = Path(__file__).resolve().parents[1] / "data" / "demos.jsonl"
TOLERANCES = (0.0, 0.002, 0.005, SETTLING)


def demo_tasks(demos: list[Demonstration]) -> list[tuple[Task, list[Demonstration]]]:
    """(task, the demonstrations its model is learned from): each relation's first K, the rest placed."""
    by_relation: dict[str, list[Demonstration]] = defaultdict(list)
    for d in demos:
        by_relation[d.relation].append(d)
    out = []
    for k in (1, 2, 3):
        for shown in by_relation.values():
            out += [(d.task, shown[:k]) for d in shown[k:]]
    return out


def random_tasks(demos: list[Demonstration], n: int, rng: np.random.Generator) -> list[tuple[Task, list[Demonstration]]]:
    registry = RelationRegistry()
    relations = sorted({d.relation for d in demos})
    out = []
    while len(out) < n:
        scene = random_scene(rng, (10, 10))
        active = [o.name for o in scene.objects if o.active]
        names = active if len(active) >= 4 else scene.names
        rid = relations[len(out) % len(relations)]
        k = registry[rid].min_references
        pick = [names[i] for i in rng.permutation(len(names))[: k + 1]]
        out.append((Task(scene, rid, pick[0], tuple(pick[1:])), [d for d in demos if d.relation == rid][:3]))
    return out


def run(name: str, tasks: list[tuple[Task, list[Demonstration]]], world: PybulletWorld, learner: str) -> None:
    registry = RelationRegistry()
    config = learner_config(learner)
    rng = np.random.default_rng(0)
    statuses: Counter[str] = Counter()
    denied = Counter[str]()
    denied_by: dict[str, Counter[str]] = defaultdict(Counter)
    done_by: Counter[str] = Counter()
    errors: list[float] = []
    margins: list[float] = []
    done = 0
    t0 = time.perf_counter()
    for task, shown in tasks:
        spec = registry[task.relation]
        model = LearnedModel(fit_demonstrations(shown, spec, config), spec, config)
        world.reset(task.scene)
        p = plan(task, model, world, default_candidates(config), rng)
        statuses[p.status] += 1
        if not p.ok or p.position is None:
            continue
        result = world.pick_and_place(task.target, [float(v) for v in p.position])
        if not result.ok:
            statuses["execution " + result.reason] += 1
            continue
        done += 1
        done_by[task.relation] += 1
        now = world.observe()
        final = now.position(task.target)
        errors.append(float(np.linalg.norm(final - p.position)))
        if not model.accepts(task, p.position[None, :])[0]:  # never for a gated learner; the paper's has no gate
            denied["the planner's choice, as planned"] += 1
        for tol in TOLERANCES:
            if not model.accepts(task, final[None, :], tol)[0]:
                denied[f"task frame, tolerance {tol * 1000:.0f} mm"] += 1
        start = task.scene.position(task.target)
        verdict = holds(model, Task(now, task.relation, task.target, task.references), shown, start=start)
        if verdict is False:
            denied["as the dialogue answers"] += 1
            denied_by[task.relation]["as the dialogue answers"] += 1
        as_set = Task(now.with_pose(task.target, (float(start[0]), float(start[1]), float(start[2]))), task.relation,
                      task.target, task.references)
        if not model.accepts(as_set, final[None, :])[0]:
            denied["as the dialogue answers, tolerance 0"] += 1
        bound = region_bound(model.level)
        margins.append(float(model.squared_distance(as_set, final[None, :])[0]) / bound)
    e = np.asarray(errors) * 1000
    print(f"{name}: {len(tasks)} tasks, {done} placed and reported done ({time.perf_counter() - t0:.0f} s); "
          f"plans {dict(statuses)}")
    if done:
        print(f"  final pose - planned resting position: median {np.median(e):.1f} mm, p95 {np.percentile(e, 95):.1f} mm, "
              f"max {e.max():.1f} mm")
    key = "the planner's choice, as planned"
    print(f"  denied, {key:<28} {denied[key]:>4} of {done} ({denied[key] / max(done, 1):.1%})")
    for tol in TOLERANCES:
        key = f"task frame, tolerance {tol * 1000:.0f} mm"
        print(f"  denied, {key:<28} {denied[key]:>4} of {done} ({denied[key] / max(done, 1):.1%})")
    key = "as the dialogue answers, tolerance 0"
    print(f"  denied, {key:<28} {denied[key]:>4} of {done} ({denied[key] / max(done, 1):.1%})")
    key = "as the dialogue answers"
    print(f"  denied, {key + ' (scene now, SETTLING)':<28} {denied[key]:>4} of {done} ({denied[key] / max(done, 1):.1%})")
    if margins:
        m = np.asarray(margins)
        print(f"  final pose's squared distance / the region's bound: median {np.median(m):.2f}, p95 "
              f"{np.percentile(m, 95):.2f}, max {m.max():.2f} (1 = on the edge)")
    for rel, c in sorted(denied_by.items()):
        print(f"    {rel}: {c[key]} of {done_by[rel]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", choices=("demos", "random", "both"), default="both")
    ap.add_argument("--random-tasks", type=int, default=96)
    ap.add_argument("--learner", choices=("default", "paper"), default="default",
                    help="paper: no gate, so its planner may place outside its own region (counted)")
    args = ap.parse_args()
    demos = read_demonstrations(DATA)
    world = PybulletWorld(SimConfig())
    world.setup()
    try:
        if args.set in ("demos", "both"):
            run(f"{args.learner} learner, committed demonstrations (K = 1, 2, 3)", demo_tasks(demos), world, args.learner)
        if args.set in ("random", "both"):
            run(f"{args.learner} learner, held out: random 10-object tables, seed 1",
                random_tasks(demos, args.random_tasks, np.random.default_rng(1)), world, args.learner)
    finally:
        world.shutdown()


if __name__ == "__main__":
    main()
