"""`spatial-teach demos generate|check`: demonstration data made (or re-judged) by the simulated person."""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="demos_command", required=True, metavar="ACTION")
    gen = sub.add_parser("generate", help="the simulated person demonstrates tasks in random cluttered scenes "
                         "(a careful teacher, or an imperfect one: --mistakes, --noise, --sizes)")
    gen.add_argument("--out", required=True, help="Demonstration JSON Lines file to write (formats.md)")
    gen.add_argument("--per-relation", type=int, default=10, help="demonstrations per relation (default 10)")
    gen.add_argument("--seed", type=int, default=0, help="the same seed gives the same file (default 0)")
    gen.add_argument("--relations", nargs="+", metavar="ID", help="relation ids (default: all twelve)")
    gen.add_argument("--mistakes", type=_share, default=0.0, metavar="RATE",
                     help="share of demonstrations (0 to 1) that are genuine mistakes: physically sound, judged wrong "
                          "(default 0); their ids and kinds go to OUT.mistakes.json, never into the file")
    gen.add_argument("--noise", choices=("careful", "sloppy"), default="careful",
                     help="careful (default): the person of data/demos.jsonl (direction errors 17° median, 33° p90); "
                          "sloppy: about 20° median, 40° p90, still judged correct")
    gen.add_argument("--sizes", choices=("catalogue", "extreme"), default="catalogue",
                     help="catalogue (default): 4-10 catalogue objects a table; extreme: 11-14 objects from a 1.6 cm "
                          "marble to a 56 cm tray, some references near the arm's reach limit")
    chk = sub.add_parser("check", help="re-judge a demonstration file with the simulated person and the world "
                         "(FILE.mistakes.json, if there, says which were intended mistakes)")
    chk.add_argument("file", help="Demonstration JSON Lines file")


def _share(text: str) -> float:
    """--mistakes: a number from 0 to 1, or argparse says in a sentence what is wrong."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; give a share from 0 to 1, e.g. 0.1") from None
    if not 0.0 <= value <= 1.0:  # also NaN
        raise argparse.ArgumentTypeError(f"{text} is not a share from 0 to 1 (e.g. 0.1 for one in ten)")
    return value


def sidecar_path(out: str | Path) -> Path:
    """Where the mistaken ids of demonstration file `out` are recorded: OUT.mistakes.json."""
    return Path(f"{out}.mistakes.json")


def _imperfect(args: argparse.Namespace) -> bool:
    return args.mistakes > 0 or args.noise != "careful" or args.sizes != "catalogue"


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
    from agent.core.outputs import check_output, write_atomically
    from agent.core.paths import default_memory_path
    from sim.demos import teach
    from sim.person import NOISE, SimulatedPerson

    if args.per_relation < 1:
        print("spatial-teach demos: --per-relation must be at least 1", file=sys.stderr)
        return 2
    if args.seed < 0:
        print("spatial-teach demos: --seed must be a non-negative integer", file=sys.stderr)
        return 2
    # Say so before generating for a while, not after; never over the robot's memory.
    out = check_output(args.out, "jsonl", protect=[default_memory_path()])
    # An imperfect teacher's file gets a sidecar naming its mistakes (none for a careful default run).
    sidecar = check_output(sidecar_path(out), "json", protect=[default_memory_path()]) if _imperfect(args) else None
    start = time.perf_counter()
    taught = teach(per_relation=args.per_relation, seed=args.seed, relations=_relations(args.relations),
                   person=SimulatedPerson(NOISE[args.noise]), mistakes=args.mistakes, sizes=args.sizes)
    demos = taught.demos
    write_demonstrations(out, demos)
    if sidecar is not None:
        record = {
            "file": out.name,
            "sha256": hashlib.sha256(out.read_bytes()).hexdigest(),
            "options": {"mistakes": args.mistakes, "noise": args.noise, "sizes": args.sizes, "seed": args.seed,
                        "per_relation": args.per_relation},
            "mistakes": taught.mistakes,
        }
        write_atomically(sidecar, lambda fh: fh.write(json.dumps(record, indent=1) + "\n"))
    counts = Counter(d.relation for d in demos)
    print(
        f"wrote {len(demos)} demonstration{'' if len(demos) == 1 else 's'} ({', '.join(f'{k} {v}' for k, v in counts.items())}) "
        f"to {args.out} in {time.perf_counter() - start:.1f} s"
    )
    if sidecar is not None:
        n = len(taught.mistakes)
        print(f"{n} of them {'is a mistake' if n == 1 else 'are mistakes'}, recorded in {sidecar}")
    return 0


def _intended_mistakes(path: str) -> dict[str, str] | None:
    """The sidecar's mistaken ids and kinds, or None (with a note why) if there is none for this file."""
    sidecar = sidecar_path(path)
    if not sidecar.exists():
        return None
    try:
        record = json.loads(sidecar.read_text(encoding="utf-8"))
        mistakes = record["mistakes"]
        current = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        if record.get("sha256") != current:
            print(f"note: {sidecar} was written for another version of {path}; its mistakes are not used")
            return None
        if not isinstance(mistakes, dict) or not all(isinstance(v, str) for v in mistakes.values()):
            raise TypeError("mistakes is not an object of id: kind")
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"note: {sidecar} cannot be read ({e}); its mistakes are not used")
        return None
    return {str(k): v for k, v in mistakes.items()}


PROGRESS_EVERY = 10_000
"""demos check says how far it got on stderr after this many demonstrations (a 100k-line file takes minutes)."""


def _check(args: argparse.Namespace) -> int:
    from agent.core.errors import FormatError
    from agent.core.formats import iter_demonstrations
    from sim.demos import JUDGE_REJECTS, DemoValidator
    from sim.person import SimulatedPerson

    intended = _intended_mistakes(args.file)
    validator = DemoValidator.create(SimulatedPerson())
    bad = expected = n = 0
    try:
        for n, demo in enumerate(iter_demonstrations(args.file), 1):  # streamed: a large file is never held whole
            if n % PROGRESS_EVERY == 0:
                print(f"checked {n:,} demonstrations ...", file=sys.stderr, flush=True)
            if not validator.person.knows(demo.relation):
                print(f"{demo.id}: no ground truth for relation '{demo.relation}' (not judged)")
                continue
            problem = validator.problem(demo)
            kind = intended.get(demo.id) if intended else None
            if kind is not None and problem == JUDGE_REJECTS and validator.unsound(demo) is None:
                expected += 1
                print(f"{demo.id}: {problem} (an intended mistake: {kind}; physically sound)")
            elif kind is not None:
                bad += 1
                why = validator.unsound(demo) if problem == JUDGE_REJECTS else problem or "the judge accepts it"
                print(f"{demo.id}: an intended mistake ({kind}), but {why}")
            elif problem is not None:
                bad += 1
                print(f"{demo.id}: {problem}")
    finally:
        validator.close()
    if n == 0:
        raise FormatError("contains no demonstrations", args.file)
    print(f"{n - bad - expected} of {n} demonstrations are judged correct and feasible")
    if intended:
        print(f"{expected} of the {len(intended)} intended mistakes (sidecar) are judged wrong and physically sound")
    elif intended is not None:
        print("the sidecar records no intended mistakes")
    return 1 if bad else 0
