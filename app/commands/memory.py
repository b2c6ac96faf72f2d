"""`spatial-teach memory [--memory PATH] show | export FILE | forget ID | undo | reset [--yes]`: the robot's long-term memory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

if TYPE_CHECKING:
    from agent.memory.long_term import LongTermMemory, RelationEntry
    from agent.model.learning import ModelConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", metavar="PATH", type=Path, default=None,
                        help="the memory file (default: $SPATIAL_TEACH_MEMORY, else the user's data directory)")
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    show = sub.add_parser("show", help="what the robot has learned, relation by relation")
    export = sub.add_parser("export", help="write every demonstration as JSON Lines (formats.md)")
    export.add_argument("file", metavar="FILE", type=Path)
    forget = sub.add_parser("forget", help="forget one demonstration (its id as `show` lists it); its relation is refitted from the rest")
    forget.add_argument("id", metavar="ID")
    undo = sub.add_parser("undo", help="put back what the last `memory forget` took away")
    reset = sub.add_parser("reset", help="forget everything learned")
    reset.add_argument("--yes", action="store_true", help="do not ask for confirmation")
    for action in (show, export, forget, undo, reset):
        # Accept --memory after the action too ("memory show --memory PATH"), as people type it.
        action.add_argument("--memory", metavar="PATH", type=Path, default=argparse.SUPPRESS,
                            help="long-term memory file (as before the action)")


def run(args: argparse.Namespace) -> int:
    from agent.core.outputs import check_output
    from agent.core.paths import default_memory_path
    from agent.memory.long_term import LongTermMemory

    path: Path = args.memory or default_memory_path()
    if args.action == "export":
        check_output(args.file, "jsonl", protect=[path])  # before anything is read
    if not path.exists() and args.action in ("forget", "undo"):
        what = f"no demonstration '{args.id}' to forget" if args.action == "forget" else "nothing to undo"
        print(f"spatial-teach: no memory at {path}, so {what}", file=sys.stderr)
        return 1
    if not path.exists():
        # Inspecting must not create a memory as a side effect.
        print(f"no memory at {path} yet: the robot has learned nothing")
        if args.action == "export":
            _export(args.file, [])
        return 0
    if args.action in ("forget", "undo"):
        return _forget(path, args.id) if args.action == "forget" else _undo(path)
    if args.action == "reset":
        return _reset(path, args.yes)
    with LongTermMemory(path, read_only=True) as memory:
        if args.action == "show":
            print(f"memory: {path} ({len(memory)} demonstration{'' if len(memory) == 1 else 's'})")
            for line in describe(memory):
                print(line)
        elif args.action == "export":
            _export(args.file, memory.demonstrations())
    return 0


def _reset(path: Path, yes: bool) -> int:
    """Forget everything, having asked first: the question is put before the file is opened for writing,
    and it is opened under the settings it was fitted with, so a declined reset changes no byte."""
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(path, read_only=True) as looked:
        n, config = len(looked), looked.config
    if not yes and not _confirm(f"Forget all {n} demonstrations and every learned model in {path}? [y/N] "):
        print("nothing changed")
        return 1
    with LongTermMemory(path, config=config) as memory:
        n = len(memory)
        memory.reset()
    print(f"forgot {n} demonstrations; {path} is empty now")
    return 0


def _forget(path: Path, demo_id: str) -> int:
    """Forget one demonstration by id, in one transaction; an unknown id changes nothing (exit 1).

    The memory is opened under the learner settings it was fitted with, so that nothing but
    the one relation is refitted (opened under other settings, every relation would be).
    """
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(path, read_only=True) as looked:
        stored = [d.id for d in looked.demonstrations()]
    if demo_id not in stored:
        hint = f"; stored: {', '.join(stored[:12])}{', ...' if len(stored) > 12 else ''}" if stored else "; it holds none"
        print(f"spatial-teach: no demonstration with id '{demo_id}' in {path}{hint}", file=sys.stderr)
        return 1
    config = _fitted_config(path)
    if config is None:
        return 1
    with LongTermMemory(path, config=config) as memory:
        try:
            forgotten = memory.forget_demonstrations([demo_id], keep=True)
        except ValueError as e:  # another process took it away meanwhile
            print(f"spatial-teach: {e} ({path}); nothing changed", file=sys.stderr)
            return 1
        entry = memory.entry(forgotten.relation)
    n = entry.n_demonstrations if entry else 0
    print(f"forgot {demo_id}; {forgotten.relation} now has {n} demonstration{'' if n == 1 else 's'}"
          + ("" if n else " (no model)") + "; `memory undo` puts it back")
    return 0


def _undo(path: Path) -> int:
    """Put back what the newest `memory forget` deleted (kept in the file), in one transaction."""
    config = _fitted_config(path)
    if config is None:
        return 1
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(path, config=config) as memory:
        try:
            restored = memory.restore_kept()
        except ValueError as e:
            print(f"spatial-teach: {e} ({path}); nothing changed", file=sys.stderr)
            return 1
        if restored is None:
            print(f"nothing to undo: no `memory forget` to take back in {path}")
            return 0
        entry = memory.entry(restored.relation)
    n = entry.n_demonstrations if entry else 0
    ids = ", ".join(d.id for d in restored.demonstrations)
    print(f"put back {ids}; {restored.relation} now has {n} demonstration{'' if n == 1 else 's'}")
    return 0


def _fitted_config(path: Path) -> ModelConfig | None:
    """The learner settings the file's models were fitted with; None, having said so, if it does not say."""
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(path, read_only=True) as looked:
        if looked.config_known:
            return looked.config
    print(f"spatial-teach: {path} does not say, in a form this version reads, which learner fitted its models; "
          "refusing to refit from it (nothing changed)", file=sys.stderr)
    return None


def _export(file: Path, demos: list) -> None:
    """Write the JSON Lines export atomically: a failed write leaves the old file as it was."""
    from agent.core.formats import write_demonstrations

    write_demonstrations(file, demos)
    print(f"wrote {len(demos)} demonstrations to {file}")


def _confirm(question: str) -> bool:
    if not sys.stdin.isatty():
        print("refusing to reset without --yes (stdin is not a terminal)", file=sys.stderr)
        return False
    return input(question).strip().lower() in {"y", "yes"}


def describe(memory: LongTermMemory) -> Iterator[str]:
    """Each learned relation in plain words, then the ones not learned yet."""
    entries = memory.entries()
    if not memory.config_known and any(e.params is not None for e in entries):
        yield ("note: this file does not say, in a form this version reads, which learner fitted its models; "
               "the sizes below are read as the default settings' units and may be wrong")
    for e in entries:
        if e.params is not None:
            yield from _describe_entry(memory, e)
    unlearned = [e.spec.id for e in entries if e.params is None]
    if unlearned:
        yield f"not learned yet: {', '.join(unlearned)}"


def _describe_entry(memory: LongTermMemory, e: RelationEntry) -> Iterator[str]:
    """The relation's header line, then its model in cm and degrees, worded as the robot and the recording word it."""
    from agent.dialogue.meta import demonstration_lines, learned_in_units, model_lines

    plural = "" if e.n_demonstrations == 1 else "s"
    yield f"{e.spec.id} ({e.spec.phrase}): {e.n_demonstrations} demonstration{plural}, last updated {e.updated_at} from '{e.last_demo_id}'"
    m = learned_in_units(memory, e.spec.id)
    if m is not None:
        yield from model_lines(m)
    yield from demonstration_lines(memory.stored(e.spec.id))
