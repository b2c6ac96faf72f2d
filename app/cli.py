"""The composition root: `spatial-teach SUBCOMMAND ...`.

Each subcommand lives in `app/commands/<name>.py` with `add_arguments(parser)` and
`run(args) -> int`; they import heavy libraries inside `run`, so `--help` stays fast.
Errors raised anywhere are rendered here, and only here.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys

from agent import __version__
from agent.core.errors import RobotError

SUBCOMMANDS: dict[str, str] = {
    "demo": "a short self-running teaching session (the main job)",
    "chat": "talk to the robot (typed, or piped transcripts)",
    "run": "run a scripted conversation with expectations",
    "parse": "ground an utterance, or a JSON Lines batch, to a command, cue or error",
    "nlu": "build the language pipeline from templates/",
    "demos": "generate demonstrations with the simulated person",
    "evaluate": "reproduce the paper's quantitative evaluation",
    "sweep": "many evaluations (learners x data x seeds) from one spec, locally or on Ray",
    "memory": "inspect, export or reset the robot's long-term memory",
    "diagram": "write the dialogue state machine as a mermaid diagram",
    "view": "serve a recording in rerun's web viewer on localhost",
    "transcribe": "what the robot hears in a WAV recording (speech extra)",
    "say": "the robot's voice: speak a sentence or write it to a WAV file",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spatial-teach",
        description="A robot you talk to that learns spatial relations from a few demonstrations. "
        "Start with `spatial-teach demo`, then `spatial-teach chat`.",
    )
    parser.add_argument("--version", action="version", version=f"spatial-teach {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="developer logging to stderr")
    sub = parser.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND")
    for name, help_text in SUBCOMMANDS.items():
        module = importlib.import_module(f"app.commands.{name}")
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that every `finally` runs (memory, recording, workers)."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated()


def tolerant_streams() -> None:
    """Text that the terminal's encoding cannot show is escaped, not fatal (PYTHONIOENCODING=ascii);
    bytes on stdin that are not text become U+FFFD, so every line still gets an answer."""
    for stream, errors in ((sys.stdout, "backslashreplace"), (sys.stderr, "backslashreplace"), (sys.stdin, "replace")):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors=errors)


def main(argv: list[str] | None = None) -> int:
    tolerant_streams()
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING, format="%(name)s: %(message)s")
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return int(args._run(args) or 0)
    except RobotError as e:
        print(f"spatial-teach: {e}", file=sys.stderr)
        return e.exit_code
    except BrokenPipeError:
        return 0
    except OSError as e:
        # A file a person named could not be read or written: one sentence, no traceback.
        where = f" '{e.filename}'" if getattr(e, "filename", None) else ""
        print(f"spatial-teach: cannot use{where}: {e.strerror or e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        terminated = isinstance(e, Terminated)
        print(f"spatial-teach: {'terminated' if terminated else 'interrupted'}; what was learned so far is kept",
              file=sys.stderr)
        return 143 if terminated else 130
    finally:
        signal.signal(signal.SIGTERM, previous)
