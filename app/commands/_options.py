"""Command-line options shared by chat, run and demo (they all open a session)."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from agent.core.defaults import DEFAULT_LEARNER, LEARNER_NAMES, MAX_CANDIDATES, PAPER_CANDIDATES
from agent.core.planning import PlanningConfig

if TYPE_CHECKING:
    from app.session import SessionOptions


def add_session_arguments(parser: argparse.ArgumentParser, *, scene: bool = True, memory_help: str | None = None) -> None:
    if scene:
        parser.add_argument("--scene", metavar="NAME|FILE", default=None,
                            help="a named scene (breakfast, simple, ...) or a scene JSON file (default: breakfast)")
    parser.add_argument("--memory", metavar="PATH", default=None,
                        help=memory_help or "long-term memory file (default: $SPATIAL_TEACH_MEMORY or the user's data dir)")
    rec = parser.add_mutually_exclusive_group()
    rec.add_argument("--record", metavar="PATH", default=None, help="rerun recording file (default: logs/<timestamp>.rrd)")
    rec.add_argument("--no-record", action="store_true", help="do not record the session")
    parser.add_argument("--gui", action="store_true", help="open the pybullet window (needs a display)")
    parser.add_argument("--seed", type=at_least(0), default=None, help="seed of every random choice (default: 0)")
    parser.add_argument("--candidates", type=at_least(1, MAX_CANDIDATES), default=None, metavar="N",
                        help=f"placing candidates per plan (default: the learner's, {PlanningConfig().candidates} drawn, checked densest "
                             f"first; the paper's {PAPER_CANDIDATES}; at most {MAX_CANDIDATES})")
    parser.add_argument("--learner", choices=LEARNER_NAMES, default=DEFAULT_LEARNER,
                        help="default: size-aware, asks when unsure (docs/model.md); paper: as published")
    parser.add_argument("--no-cue", action="store_true",
                        help="the cue is optional: the robot watches for the end of a demonstration (the object put "
                             "down and left) and learns without 'put it here' (default: the cue is required)")


def add_confirmations_argument(parser: argparse.ArgumentParser, default: str | None) -> None:
    """--confirmations on|off (issue 27): where unsure, place and ask "Like this?" instead of "show me"."""
    parser.add_argument("--confirmations", choices=("on", "off"), default=default,
                        help="where the robot is unsure (a free place, but none it would call typical), it places "
                             "there and asks 'Like this?': yes is learned as a demonstration, no asks to be shown"
                             + (f" (default: {default})" if default else " (default: the script's @confirmations, else off)"))


def add_viewer_arguments(parser: argparse.ArgumentParser) -> None:
    """The two localhost ports rerun's web viewer is served on (view, chat --serve)."""
    parser.add_argument("--web-port", type=port, default=9090, metavar="PORT",
                        help="port of the web viewer's page (default: 9090)")
    parser.add_argument("--grpc-port", type=port, default=9876, metavar="PORT",
                        help="port of rerun's gRPC server, which holds the recording (default: 9876)")


def port(text: str) -> int:
    """An argparse type: a TCP port number."""
    value = at_least(1)(text)
    if value > 65535:
        raise argparse.ArgumentTypeError(f"a port is at most 65535, got {value}")
    return value


MIN_FREE_BYTES = 20_000_000
"""A recording needs room: below this much free space `--record` is refused before the session starts."""


def at_least(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer >= minimum (and <= maximum), so a bad value is a usage error, not a traceback."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum}, got {value}")
        return value
    return parse


def check_recording(record: str | None, memory: str | None) -> None:
    """Refuse a --record path before the session starts: never the memory file (or its journal), a
    directory, a file that is not a recording, one another session is recording into, or a disk
    without room. No --record: the same for the folder of the default recording (logs/)."""
    from agent.core.outputs import OutputError, check_output
    from agent.core.paths import default_memory_path, logs_dir

    if record is None:
        folder = logs_dir()
        existing = next((p for p in (folder, *folder.parents) if p.exists()), folder)
        if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
            raise OutputError(f"cannot record the session into {folder}: "
                              f"{existing} is {'not a directory' if not existing.is_dir() else 'not writable'}; "
                              "give --record PATH or --no-record")
        path = folder / "session.rrd"
    else:
        path = check_output(record, "rrd", protect=[memory or default_memory_path()])
    free = shutil.disk_usage(next(p for p in (path.parent, *path.parents) if p.exists())).free
    if free < MIN_FREE_BYTES:
        raise OutputError(f"cannot record to {path}: only {free // 1_000_000} MB free on its disk "
                          f"(a session needs {MIN_FREE_BYTES // 1_000_000} MB); free some space or use --no-record")


def session_options(args: argparse.Namespace, **overrides: object) -> SessionOptions:
    from app.session import SessionOptions
    from agent.model.learning import default_candidates, learner_config

    learner = args.learner
    candidates = args.candidates if args.candidates is not None else default_candidates(learner_config(learner))
    values: dict[str, Any] = {
        "scene": getattr(args, "scene", None) or "breakfast",
        "memory": args.memory, "record": args.record, "no_record": args.no_record,
        "gui": args.gui, "seed": args.seed if args.seed is not None else 0, "candidates": candidates,
        "learner": learner, "confirmations": getattr(args, "confirmations", None) == "on",
    }
    if getattr(args, "transfer", None) is not None:
        values["transfer"] = args.transfer == "on"
    values["no_cue"] = bool(getattr(args, "no_cue", False))  # issue 26
    values.update(overrides)
    if not values["no_record"]:
        check_recording(values["record"], values["memory"])
    return SessionOptions(**values)


def program(name: str) -> str:
    """How to call one of this environment's programs (e.g. rerun) from the current shell.

    The README's install puts `rerun` in .venv/bin, which is on PATH only if the venv is
    activated; then the printed command says the full path, so it can be copied as it is.
    """
    if shutil.which(name):
        return name
    beside = Path(sys.executable).parent / name
    return str(beside) if beside.exists() else name


def has_display() -> bool:
    """Whether rerun's desktop viewer can open a window here (an X or Wayland display)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_command(recording: Path | str) -> str:
    """The command that shows a recording: rerun's window with a display, else `spatial-teach
    view`, which serves it in rerun's web viewer for a browser (a headless machine)."""
    if has_display():
        return f"{program('rerun')} {recording}"
    return f"{program('spatial-teach')} view {recording}"
