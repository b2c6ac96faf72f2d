"""Correct and claimed by the size of the target and of the references (issue 25, item 6).

Joins an evaluation report (formats.md "Evaluation report") with the demonstration file it was
made from, and counts every task's outcome after the last interaction by the size class of its
target and of its references: tiny (longest horizontal side < 3 cm), catalogue, large (> 25 cm).
"claimed" is solved (the robot placed and said so), "correct" solved and judged correct.

    .venv/bin/python benchmarks/bench_sizes.py --demos FILE --report DIR/report.json [--report ...]
    .venv/bin/python benchmarks/bench_sizes.py --demos FILE --report A/report.json --report B/report.json --ceiling
    .venv/bin/python benchmarks/bench_sizes.py --demos FILE --run VARIANT [VARIANT ...] --out DIR

Several reports are printed side by side (one column pair each). --ceiling adds the grid
ceiling per class (agent.evaluation.ceiling: a feasible and correct 1 cm cell exists; a minute
or two of pybullet). --run evaluates the default learner with a frame variant (`VARIANTS`:
"ray_gap" is the frame before issue 25, "far_half" today's default, "far_quarter" etc. other
shares of the contact distance for far_from, "footprint" the shortest gap) in this process,
writes DIR/VARIANT/report.json and prints its breakdown with the others. --why lists the
first report's wrong placements of tiny and large objects by the judge's condition they miss.
Figures: docs/model.md, "Sizes far from the demonstrated ones".
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from agent.core.formats import read_demonstrations
from agent.core.world import Demonstration, SceneObject

TINY = 0.03
"""Metres: an object whose longest horizontal side is below this is tiny (a marble, a bead)."""
LARGE = 0.25
"""Metres: above this, large (a tray, a chopping board)."""
CLASSES = ("tiny", "catalogue", "large")


def size_class(obj: SceneObject) -> str:
    """tiny, catalogue or large, by the longest side of the object's own footprint."""
    longest = max(obj.size[0], obj.size[1])
    return "tiny" if longest < TINY else "large" if longest > LARGE else "catalogue"


def reference_class(demo: Demonstration) -> str:
    """The references' class: large if any is large, else tiny if any is tiny."""
    classes = {size_class(demo.scene.get(r)) for r in demo.references}
    return "large" if "large" in classes else "tiny" if "tiny" in classes else "catalogue"


@dataclass
class Tally:
    placements: int = 0
    claimed: int = 0
    correct: int = 0

    def add(self, outcome: dict[str, Any]) -> None:
        self.placements += 1
        self.claimed += bool(outcome["solved"])
        self.correct += bool(outcome["solved"] and outcome.get("correct"))

    def cell(self) -> str:
        if not self.placements:
            return f"{'-':>15s}"
        return f"{100 * self.claimed / self.placements:6.1f} / {100 * self.correct / self.placements:5.1f}"


Key = Callable[[Demonstration], str]
GROUPS: dict[str, Key] = {
    "target": lambda d: size_class(d.scene.get(d.target)),
    "reference": reference_class,
}


def breakdown(report: dict[str, Any], demos: dict[str, Demonstration]) -> dict[tuple[str, str, str], Tally]:
    """(group, class, relation or "all") -> Tally of the last interaction's outcomes."""
    out: dict[tuple[str, str, str], Tally] = defaultdict(Tally)
    for relation, r in report["relations"].items():
        for repetition in r["repetitions"]:
            for task_id, outcome in repetition["interactions"][-1]["tasks"].items():
                demo = demos.get(task_id)
                if demo is None:
                    raise SystemExit(f"the report's task {task_id!r} is not in the demonstration file")
                for group, key in GROUPS.items():
                    c = key(demo)
                    out[(group, c, "all")].add(outcome)
                    out[(group, c, relation)].add(outcome)
                out[("all", "all", "all")].add(outcome)
    return out


def why_wrong(task: Any, position: list[float]) -> str:
    """Which of the judge's conditions a wrong placement misses (sim/person.py), in a few words."""
    import math

    import numpy as np

    from sim import geometry
    from sim.person import DIRECTIONS, RULES, SimulatedPerson, _angle

    person = SimulatedPerson()
    p = np.asarray(position, float)
    if not person._on_table(task, p) and RULES.get(task.relation) != "on_top_of":
        return "not on the table"
    ref = task.scene.get(task.references[0])
    gap = geometry.footprint_distance(task.scene.get(task.target).moved(tuple(p)), ref)
    rule = RULES.get(task.relation)
    if rule == "directional":
        u = np.array([math.cos(DIRECTIONS[task.relation]), math.sin(DIRECTIONS[task.relation])])
        d = p[:2] - np.asarray(ref.position[:2])
        angle = math.degrees(_angle(d, u))
        if angle > math.degrees(person.config.direction_tolerance):
            return f"{angle // 15 * 15:.0f}-{angle // 15 * 15 + 15:.0f} deg off the direction"
        if float(d @ u) <= float(np.abs(u) @ geometry.shape_half_extents(ref)[:2]):
            return "not beyond the reference's box"
        return f"gap {gap * 100 // 5 * 5:.0f}-{gap * 100 // 5 * 5 + 5:.0f} cm"
    if rule in ("close_to", "far_from"):
        distance = float(np.hypot(*(p[:2] - np.asarray(ref.position[:2]))))
        return f"gap {gap * 100 // 2 * 2:.0f}-{gap * 100 // 2 * 2 + 2:.0f} cm, centre distance {distance * 100:.0f} cm" \
            if rule == "far_from" else f"gap {gap * 100 // 2 * 2:.0f}-{gap * 100 // 2 * 2 + 2:.0f} cm"
    return "wrong"


def print_why(report: dict[str, Any], demos: dict[str, Demonstration]) -> None:
    """The wrong placements of tiny and large targets and references, by relation and reason."""
    from collections import Counter

    counts: Counter[tuple[str, str, str, str]] = Counter()
    for relation, r in report["relations"].items():
        for repetition in r["repetitions"]:
            for task_id, outcome in repetition["interactions"][-1]["tasks"].items():
                if not outcome["solved"] or outcome.get("correct"):
                    continue
                demo = demos[task_id]
                classes = [(g, key(demo)) for g, key in GROUPS.items() if key(demo) != "catalogue"]
                if classes:
                    reason = why_wrong(demo.task, outcome["position"])
                    for g, c in classes:
                        counts[(g, c, relation, reason)] += 1
    print("\nclaimed but wrong, tiny and large objects: placements by the judge's condition missed")
    for (g, c, relation, reason), n in sorted(counts.items()):
        print(f"  {g} {c:5s} {relation:12s} {n:4d}  {reason}")


def ceilings(demos: dict[str, Demonstration]) -> dict[tuple[str, str], tuple[int, int]]:
    """(group, class) -> (tasks with a feasible and correct 1 cm cell, tasks)."""
    from agent.evaluation.ceiling import attainable
    from app.commands.evaluate import make_sim_parts

    parts = make_sim_parts()
    counts: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    try:
        for demo in demos.values():
            ok = attainable(demo.task, parts.checker, parts.judge)
            for group, key in GROUPS.items():
                counts[(group, key(demo))][0] += ok
                counts[(group, key(demo))][1] += 1
            counts[("all", "all")][0] += ok
            counts[("all", "all")][1] += 1
    finally:
        parts.close()
    return {k: (v[0], v[1]) for k, v in counts.items()}


def print_table(labels: list[str], tables: list[dict[tuple[str, str, str], Tally]],
                ceiling: dict[tuple[str, str], tuple[int, int]] | None, per_relation: bool) -> None:
    head = f"{'':22s} {'placements':>10s} " + " ".join(f"{label[:15]:>15s}" for label in labels)
    print("claimed / correct after the last interaction, % of placements (tasks x repetitions)")
    print(head + ("   ceiling" if ceiling else ""))
    rows = [("all", "all")] + [(g, c) for g in GROUPS for c in CLASSES]
    for group, c in rows:
        first = tables[0].get((group, c, "all"))
        if first is None:
            continue
        line = f"{group + ' ' + c:22s} {first.placements:10d} " + " ".join(
            t.get((group, c, "all"), Tally()).cell() for t in tables)
        if ceiling and (group, c) in ceiling:
            good, total = ceiling[(group, c)]
            line += f"   {good}/{total} = {100 * good / total:.1f}"
        print(line)
    if not per_relation:
        return
    relations = sorted({k[2] for t in tables for k in t if k[2] != "all"})
    for group in GROUPS:
        for c in ("tiny", "large"):
            present = [r for r in relations if (group, c, r) in tables[0]]
            if not present:
                continue
            print(f"\n{group} {c}, by relation")
            for r in present:
                n = tables[0][(group, c, r)].placements
                print(f"  {r:20s} {n:6d} " + " ".join(t.get((group, c, r), Tally()).cell() for t in tables))


def run_variant(name: str, demos: list[Demonstration], out: Path) -> Path:
    """Evaluate the default learner with frame variant `name` in this process (a learner
    registered here only, so one worker); the report's path."""
    from agent.core.outputs import check_output, write_atomically
    from agent.evaluation.scenarios import EvaluationConfig, evaluate
    from agent.model.learning import LEARNERS, default_candidates
    from app.commands.evaluate import make_sim_parts

    config = VARIANTS[name]()
    LEARNERS[f"sizes:{name}"] = config
    eval_config = EvaluationConfig(repetitions=10, candidates=default_candidates(config),
                                   learner=f"sizes:{name}", workers=1)
    report = evaluate(demos, eval_config, make_sim_parts).to_dict()
    (out / name).mkdir(parents=True, exist_ok=True)
    path = check_output(out / name / "report.json", "json")
    write_atomically(path, lambda f: json.dump(report, f))
    o = report["summary"]["overall"]
    print(f"{name}: all after 10 {100 * o['all']['mean'][-1]:.1f} %, correct {100 * o['all_correct']['mean'][-1]:.1f} %, "
          f"demonstrations {o['demonstrations']['mean'][-1]:.2f} ({report['run']['total_seconds']:.0f} s)")
    return path


def _default(**frame: Any) -> Callable[[], Any]:
    """The default learner with these FrameConfig fields changed."""
    def make() -> Any:
        from dataclasses import replace

        from agent.model.learning import LEARNERS

        full = LEARNERS["default"]
        return replace(full, frame=replace(full.frame, **frame))
    return make


VARIANTS: dict[str, Callable[[], Any]] = {
    "default": _default(),
    "ray_gap": _default(contact_shares=()),
    "footprint": _default(gap="footprint", contact_shares=()),
    "far_half": _default(contact_shares=(("far_from", 0.5),)),
    "far_centre": _default(contact_shares=(("far_from", 0.0),)),
    "far_quarter": _default(contact_shares=(("far_from", 0.25),)),
    "far_three_quarters": _default(contact_shares=(("far_from", 0.75),)),
    "footprint_far_half": _default(gap="footprint", contact_shares=(("far_from", 0.5),)),
    "footprint_far_quarter": _default(gap="footprint", contact_shares=(("far_from", 0.25),)),
}
"""Frame variants of the default learner that --run can evaluate (docs/model.md, "Sizes far
from the demonstrated ones")."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demos", type=Path, required=True, help="the demonstration file the reports were made from")
    ap.add_argument("--report", type=Path, action="append", default=[], help="an evaluation report (repeatable)")
    ap.add_argument("--label", action="append", default=[], help="a column label per --report (default: its folder)")
    ap.add_argument("--run", nargs="+", choices=tuple(VARIANTS), default=[], help="evaluate these frame variants first")
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_sizes"), help="with --run: where their reports go")
    ap.add_argument("--ceiling", action="store_true", help="add the grid ceiling per class (pybullet, minutes)")
    ap.add_argument("--relations", action="store_true", help="also break the tiny and large classes down by relation")
    ap.add_argument("--why", action="store_true", help="the first report's wrong placements of tiny and large objects "
                    "by the judge's condition they miss")
    args = ap.parse_args()
    demo_list = read_demonstrations(args.demos)
    demos = {d.id: d for d in demo_list}
    reports = list(args.report)
    labels = list(args.label) + [p.parent.name for p in reports[len(args.label):]]
    for name in args.run:
        reports.append(run_variant(name, demo_list, args.out))
        labels.append(name)
    if not reports:
        ap.error("give at least one --report or --run")
    tables = [breakdown(json.loads(p.read_text()), demos) for p in reports]
    print_table(labels, tables, ceilings(demos) if args.ceiling else None, args.relations)
    if args.why:
        print_why(json.loads(reports[0].read_text()), demos)


if __name__ == "__main__":
    main()
