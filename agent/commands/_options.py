"""Command-line options shared by chat, run and demo (they all open a session)."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from agent.dialogue.session import SessionOptions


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
    parser.add_argument("--candidates", type=at_least(1), default=50, metavar="N", help="placing candidates per plan (default: 50)")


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


def at_least(minimum: int):  # type: ignore[no-untyped-def]
    """An argparse type: an integer >= minimum, so a bad value is a usage error, not a traceback."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value
    return parse


def session_options(args: argparse.Namespace, **overrides: object) -> SessionOptions:
    values: dict[str, object] = {
        "scene": getattr(args, "scene", None) or "breakfast",
        "memory": args.memory, "record": args.record, "no_record": args.no_record,
        "gui": args.gui, "seed": args.seed if args.seed is not None else 0, "candidates": args.candidates,
    }
    values.update(overrides)
    return SessionOptions(**values)  # type: ignore[arg-type]


def program(name: str) -> str:
    """How to call one of this environment's programs (e.g. rerun) from the current shell.

    The README's install puts `rerun` in .venv/bin, which is on PATH only if the venv is
    activated; then the printed command says the full path, so it can be copied as it is.
    """
    if shutil.which(name):
        return name
    beside = Path(sys.executable).parent / name
    return str(beside) if beside.exists() else name
