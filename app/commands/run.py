"""`spatial-teach run SCRIPT`: play a scripted conversation and check its expectations (app.script).

Unless --memory is given, the robot starts from a fresh, empty memory in a temporary
directory, so a script always means the same thing. Exits 1 with a diff at the first
expectation that fails.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from app.commands._options import add_session_arguments

    parser.add_argument("script", metavar="SCRIPT", help="the conversation script (format: docs/dialogue.md)")
    add_session_arguments(parser, memory_help="long-term memory file (default: a fresh, empty one)")
    parser.set_defaults(learner=None)  # None: the script's @learner, else the command line's default
    from app.commands._options import add_confirmations_argument

    add_confirmations_argument(parser, None)  # None: the script's @confirmations, else off (scripts mean one thing)
    parser.add_argument("-q", "--quiet", action="store_true", help="print only the verdict, not the transcript")
    from app.commands._voice_options import add_asr_argument

    add_asr_argument(parser)  # for '~ FILE.wav' lines (issue 13)


def run(args: argparse.Namespace) -> int:
    from app.commands._options import session_options, viewer_command
    from app.script import read_script, run_script
    from app.compose import SessionDriver
    from agent.dialogue.replies import render

    from agent.core.defaults import DEFAULT_LEARNER

    script = read_script(args.script)
    args.learner = args.learner or script.learner or DEFAULT_LEARNER
    if args.confirmations is None:
        args.confirmations = "on" if script.confirmations else "off"
    with tempfile.TemporaryDirectory(prefix="spatial-teach-run-") as tmp:
        memory = args.memory or str(Path(tmp) / "memory.sqlite")
        scene = args.scene or resolve_scene(script.scene, Path(args.script).parent) or "breakfast"
        seed = args.seed if args.seed is not None else (script.seed or 0)
        options = session_options(args, scene=scene, memory=memory, seed=seed, transfer=script.transfer)
        if script.cue_optional:  # @cue optional: the script is written for --no-cue
            options = replace(options, no_cue=True)
        driver = SessionDriver(options, asr=args.asr)
        recording = driver.session.recording_path
        try:
            result = run_script(script, driver, echo=None if args.quiet else print)
        finally:
            driver.close()
    if recording is not None:
        print(render("chat_recording", path=recording, command=viewer_command(recording)), file=sys.stderr)
    if not result.ok:
        print(result.failure, file=sys.stderr, end="")
        return 1
    print(render("run_passed", script=args.script, steps=len(script.steps)))
    return 0


def resolve_scene(scene: str | None, base: Path) -> str | None:
    """A script's @scene: a named scene, or a file relative to the script."""
    if scene is None:
        return None
    candidate = base / scene
    return str(candidate) if candidate.suffix == ".json" and candidate.exists() else scene
