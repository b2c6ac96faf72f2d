"""The composition root: `spatial-teach SUBCOMMAND ...`.

Each subcommand lives in `app/commands/<name>.py` with `add_arguments(parser)` and
`run(args) -> int`; they import heavy libraries inside `run`, so `--help` stays fast.
Errors raised anywhere are rendered here, and only here.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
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
    """SIGTERM or SIGHUP, raised where the program is, so that every `finally` runs (memory, recording, workers)."""

    def __init__(self, signum: int = signal.SIGTERM) -> None:
        super().__init__()
        self.signum = signum


_received: list[int] = []
"""The ending signals received, so that one swallowed on its way up still ends with its exit status."""


def not_an_ending_signal(record: logging.LogRecord) -> bool:
    """Drops transitions' error line for a signal that arrived inside its finalize callbacks: it
    catches BaseException there and only logs it ("While executing finalize callbacks a Terminated
    occurred"), and `raise_if_signalled` still ends the run with the signal's status and its one line."""
    args = record.args if isinstance(record.args, tuple) else ()
    return not ("finalize callbacks" in str(record.msg)
                and any(a in (Terminated.__name__, KeyboardInterrupt.__name__) for a in args))


def raise_if_signalled() -> None:
    """Raise the ending signal now if one arrived and was swallowed on its way up (transitions catches
    BaseException in its finalize callbacks): a loop calls it after each turn, so the run ends there."""
    if _received:
        raise Terminated(_received[0])


def _on_signal(signum: int, frame: object) -> None:
    _received.append(signum)
    raise Terminated(signum)


ENDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)
"""Signals that end the program cleanly: killed politely, or its terminal closed (the recording still gets its footer)."""


def tolerant_streams() -> None:
    """Text that the terminal's encoding cannot show is escaped, not fatal (PYTHONIOENCODING=ascii);
    bytes on stdin that are not text become U+FFFD, so every line still gets an answer."""
    for stream, errors in ((sys.stdout, "backslashreplace"), (sys.stderr, "backslashreplace"), (sys.stdin, "replace")):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors=errors)


def working_folder_gone() -> bool:
    """Was the folder the program was started in deleted? Then every relative path is unusable."""
    try:
        os.getcwd()
    except FileNotFoundError:
        return True
    return False


def main(argv: list[str] | None = None) -> int:
    return _exit_past_a_lost_window(_main(argv))


def _exit_past_a_lost_window(code: int) -> int:
    """After a pybullet window lost its display (sim.client.DISPLAY_LOST), end the process at once:
    pybullet's own exit function would wait for the window thread, which waits for good. Everything
    the session owns has been closed by now (the recording's footer written, the memory committed)."""
    window = sys.modules.get("sim.client")
    if window is not None and window.DISPLAY_LOST.is_set():
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except OSError:
                pass
        os._exit(code)
    return code


def _main(argv: list[str] | None) -> int:
    tolerant_streams()
    args = build_parser().parse_args(argv)
    if working_folder_gone():
        print("spatial-teach: the folder you are in no longer exists (it was deleted); "
              "change to a folder that exists and run it again", file=sys.stderr)
        return 1
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING, format="%(name)s: %(message)s")
    logging.getLogger("transitions.core").addFilter(not_an_ending_signal)
    previous = {sig: signal.signal(sig, _on_signal) for sig in ENDING_SIGNALS}
    try:
        code = int(args._run(args) or 0)
        if _received:  # raised where something caught it, or arrived as the run ended: still an ending signal
            raise Terminated(_received[0])
        return code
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
        signum = int(e.signum if isinstance(e, Terminated) else signal.SIGINT)
        how = {int(signal.SIGTERM): "terminated", int(signal.SIGHUP): "its terminal was closed"}.get(signum, "interrupted")
        try:  # after SIGHUP there may be nowhere left to say it
            print(f"spatial-teach: {how}; what was learned so far is kept", file=sys.stderr)
        except OSError:
            pass
        return 128 + signum
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
