"""`spatial-teach demos generate|check`: demonstration data made (or re-judged) by the simulated person."""

from __future__ import annotations

import argparse
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="demos_command", required=True, metavar="ACTION")
    gen = sub.add_parser("generate", help="the simulated person demonstrates tasks in random cluttered scenes")
    gen.add_argument("--out", required=True, help="Demonstration JSON Lines file to write (formats.md)")
    gen.add_argument("--per-relation", type=int, default=10, help="demonstrations per relation (default 10)")
    gen.add_argument("--seed", type=int, default=0, help="the same seed gives the same file (default 0)")
    gen.add_argument("--relations", nargs="+", metavar="ID", help="relation ids (default: all twelve)")
    chk = sub.add_parser("check", help="re-judge a demonstration file with the simulated person and the world")
    chk.add_argument("file", help="Demonstration JSON Lines file")


def _relations(ids: list[str] | None) -> list:
    from agent.core.errors import RobotError
    from agent.core.relations import RelationRegistry

    registry = RelationRegistry()
    if not ids:
        return list(registry)
    unknown = [i for i in ids if i not in registry]
    if unknown:
        raise RobotError(f"unknown relation id(s): {', '.join(unknown)} (known: {', '.join(registry.ids)})")
    return [registry[i] for i in ids]


def run(args: argparse.Namespace) -> int:
    if args.demos_command == "generate":
        return _generate(args)
    return _check(args)


def _generate(args: argparse.Namespace) -> int:
    import time
    from collections import Counter

    from agent.core.formats import write_demonstrations
    from agent.core.outputs import check_output
    from agent.core.paths import default_memory_path
    from sim.demos import generate

    if args.per_relation < 1:
        print("spatial-teach demos: --per-relation must be at least 1", file=sys.stderr)
        return 2
    if args.seed < 0:
        print("spatial-teach demos: --seed must be a non-negative integer", file=sys.stderr)
        return 2
    # Say so before generating for a while, not after; never over the robot's memory.
    out = check_output(args.out, "jsonl", protect=[default_memory_path()])
    start = time.perf_counter()
    demos = generate(per_relation=args.per_relation, seed=args.seed, relations=_relations(args.relations))
    write_demonstrations(out, demos)
    counts = Counter(d.relation for d in demos)
    print(
        f"wrote {len(demos)} demonstration{'' if len(demos) == 1 else 's'} ({', '.join(f'{k} {v}' for k, v in counts.items())}) "
        f"to {args.out} in {time.perf_counter() - start:.1f} s"
    )
    return 0


def _check(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.core.formats import read_demonstrations
    from sim.demos import DemoValidator
    from sim.person import SimulatedPerson

    demos = read_demonstrations(args.file)
    if not demos:
        raise FormatError("contains no demonstrations", args.file)
    validator = DemoValidator.create(SimulatedPerson())
    bad = 0
    try:
        for demo in demos:
            if not validator.person.knows(demo.relation):
                print(f"{demo.id}: no ground truth for relation '{demo.relation}' (not judged)")
                continue
            problem = validator.problem(demo)
            if problem is not None:
                bad += 1
                print(f"{demo.id}: {problem}")
    finally:
        validator.close()
    print(f"{len(demos) - bad} of {len(demos)} demonstrations are judged correct and feasible")
    return 1 if bad else 0
