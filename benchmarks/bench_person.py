"""What a demonstration file's teacher was like: aim, mistakes, sizes, clutter.

    .venv/bin/python benchmarks/bench_person.py data/demos.jsonl
    .venv/bin/python benchmarks/bench_person.py /tmp/imperfect-s100.jsonl /tmp/clean-s100.jsonl
    .venv/bin/python benchmarks/bench_person.py --time 3     # generation time, imperfect teacher, a subset

For each file prints: the direction error of its correct directional and other-side
demonstrations (median, p90, max: the angle between the asked direction and the one shown, seen
from the reference's centre), the share of each mistake kind (from FILE.mistakes.json, if there),
the range of object sizes (largest footprint side), objects per table, and how many tasks have a
reference near the arm's reach limit (farther than 0.68 m from the robot base). With --time N:
the median of N timings of generating 3 demonstrations each of right_of, close_to, among and
farther with `--mistakes 0.1 --noise sloppy --sizes extreme --seed 100`, in one world.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from agent.core.formats import read_demonstrations
from agent.core.world import Demonstration
from sim.person import DIRECTIONS, RULES
from sim.scenes import ACTIVE_REACH


def direction_error(demo: Demonstration) -> float | None:
    """Degrees between the asked direction and the shown one, or None for a relation without one."""
    ref = demo.scene.get(demo.references[0])
    c = np.asarray(ref.position[:2])
    shown = np.asarray(demo.target_final_position[:2]) - c
    if RULES.get(demo.relation) == "directional":
        az = DIRECTIONS[demo.relation]
        asked = np.array([math.cos(az), math.sin(az)])
    elif RULES.get(demo.relation) == "other_side":
        asked = c - np.asarray(demo.scene.get(demo.target).position[:2])
    else:
        return None
    cos = float(shown @ asked) / (float(np.linalg.norm(shown)) * float(np.linalg.norm(asked)))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def describe(path: Path) -> None:
    demos = read_demonstrations(path)
    sidecar = Path(f"{path}.mistakes.json")
    mistakes: dict[str, str] = json.loads(sidecar.read_text())["mistakes"] if sidecar.exists() else {}
    print(f"{path}: {len(demos)} demonstrations, {len(mistakes)} recorded mistakes")
    for rule in ("directional", "other_side"):
        errors = [e for d in demos if d.id not in mistakes and RULES.get(d.relation) == rule
                  if (e := direction_error(d)) is not None]
        if errors:
            print(f"  direction error, {rule} ({len(errors)}): median {np.median(errors):.1f}°, "
                  f"p90 {np.percentile(errors, 90):.1f}°, max {max(errors):.1f}°")
    if mistakes:
        kinds = Counter(mistakes.values())
        print("  mistakes: " + ", ".join(f"{k} {n} ({n / len(demos):.1%})" for k, n in kinds.most_common()))
    sides = [max(o.size[:2]) for d in demos for o in d.scene.objects]
    counts = [len(d.scene.objects) for d in demos]
    print(f"  object size (largest footprint side): {min(sides) * 100:.1f} to {max(sides) * 100:.1f} cm; "
          f"targets {min(max(d.scene.get(d.target).size[:2]) for d in demos) * 100:.1f} to "
          f"{max(max(d.scene.get(d.target).size[:2]) for d in demos) * 100:.1f} cm")
    print(f"  objects per table: {min(counts)} to {max(counts)}, median {np.median(counts):.0f}")
    far = 0
    for d in demos:
        base = np.asarray(d.scene.robot_base[:2])
        if any(float(np.hypot(*(np.asarray(d.scene.get(r).position[:2]) - base))) > ACTIVE_REACH[1]
               for r in d.references):
            far += 1
    print(f"  tasks with a reference beyond {ACTIVE_REACH[1]} m of the base (near the reach limit): {far}")


def time_generation(runs: int) -> None:
    import time

    from agent.core.relations import RelationRegistry
    from sim.demos import teach
    from sim.person import SLOPPY, SimulatedPerson
    from sim.world import PybulletWorld

    registry = RelationRegistry()
    specs = [registry[r] for r in ("right_of", "close_to", "among", "farther")]
    seconds = []
    with PybulletWorld() as world:
        for _ in range(runs):
            start = time.perf_counter()
            teach(3, 100, specs, world, SimulatedPerson(SLOPPY), mistakes=0.1, sizes="extreme")
            seconds.append(time.perf_counter() - start)
    print(f"12 imperfect demonstrations (4 relations x 3, extreme, sloppy, mistakes 0.1): median {np.median(seconds):.1f} s "
          f"of {runs} runs ({', '.join(f'{s:.1f}' for s in seconds)})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", type=Path)
    parser.add_argument("--time", type=int, metavar="N", help="time generation N times instead")
    args = parser.parse_args()
    if args.time:
        time_generation(args.time)
    for path in args.files:
        describe(path)


if __name__ == "__main__":
    main()
