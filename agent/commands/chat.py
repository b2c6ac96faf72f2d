"""`spatial-teach chat`: a typed dialogue with the robot.

Each line is said to the robot, except world actions starting with "/" (see /help). When
stdin is not a terminal (a transcript piped in), lines are read one at a time and every
robot utterance is printed as its own "robot: ..." line, so sessions can be scripted and diffed.
"""

from __future__ import annotations

import argparse
import sys
from typing import Iterator

from agent.commands._options import add_session_arguments, program, session_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_session_arguments(parser)
    # --- voice (issue 13) ---
    from agent.commands._voice_chat import add_voice_arguments

    add_voice_arguments(parser)
    # --- end voice ---


def run(args: argparse.Namespace) -> int:
    from agent import __version__
    from agent.compose import open_session
    from agent.dialogue.session import world_action
    from agent.dialogue.replies import render

    interactive = sys.stdin.isatty()
    # --- voice (issue 13): ears and mouth, both optional ---
    from agent.commands._voice_chat import Voice, merged

    voice = Voice(args)
    voice.setup()
    # --- end voice ---

    def speak(text: str) -> None:
        print(f"robot: {text}", flush=True)
        voice.reply(text)  # voice (issue 13)

    session = open_session(session_options(args), on_say=speak)
    voice.recorder = session.recorder  # voice (issue 13)
    try:
        if getattr(session.world, "gui_message", None):
            print(render("chat_gui_refused", reason=session.world.gui_message), file=sys.stderr)  # type: ignore[attr-defined]
        if interactive:
            print(render("chat_welcome", version=__version__))
            if session.recording_path is not None:
                print(render("chat_recording", path=session.recording_path, rerun=program("rerun")), file=sys.stderr)
        for line in merged(_lines(interactive), voice.heard() if voice.transcriber else None):
            # --- voice (issue 13): a heard utterance is shown, then handled as if typed ---
            if not isinstance(line, str):
                print(f"you (heard): {line.text or '(nothing I could make out)'}", flush=True)
                if line.text:
                    session.say(line.text, heard=line)
                continue
            # --- end voice ---
            text = line.strip()
            if not text:
                continue
            if text in ("/quit", "/exit"):
                break
            if text.startswith("/"):
                for out in world_action(session, text):
                    print(out, flush=True)
            else:
                session.say(text)  # replies are printed by `speak` as they are said
    finally:
        session.close()
    if session.recording_path is not None:
        print(render("chat_recording", path=session.recording_path, rerun=program("rerun")), file=sys.stderr)
    return 0


def _lines(interactive: bool) -> Iterator[str]:
    """Prompted input on a terminal; otherwise one line at a time, as it arrives."""
    if interactive:
        while True:
            try:
                yield input("you> ")
            except EOFError:
                print()
                return
    else:
        yield from iter(sys.stdin.readline, "")
