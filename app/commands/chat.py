"""`spatial-teach chat`: a typed dialogue with the robot.

Each line is said to the robot, except world actions starting with "/" (see /help). When
stdin is not a terminal (a transcript piped in), lines are read one at a time and every
robot utterance is printed as its own "robot: ..." line, so sessions can be scripted and diffed.

--gui opens pybullet's window, seen from behind the robot: drag an object with the mouse and
say "put it here" to demonstrate. With --no-cue the cue is optional: let go and leave the object,
and the robot sees the demonstration end (issue 26); in the window and at a terminal it watches
on the wall clock, in a piped chat time passes only as the world steps (/move, /drag, /wait). --serve streams the session to rerun's web viewer on
localhost and prints its URL (on stderr, so transcripts stay clean); on a terminal it keeps
serving after /quit until Ctrl-C, so the finished session can still be looked at.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Iterator

from app.commands._options import add_session_arguments, add_viewer_arguments, program, session_options, viewer_command
from agent.core.errors import RobotError

if TYPE_CHECKING:
    from app.commands._voice_chat import Voice
    from app.viewer import WebViewer
    from nlu.worker import NluWorker


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from app.commands._options import add_confirmations_argument

    add_session_arguments(parser)
    # On: a person at the table gives a yes or no far more easily than a demonstration, and the
    # robot asks only where it has a free place it doubts, saying why (docs/dialogue.md).
    add_confirmations_argument(parser, "on")
    parser.add_argument("--transfer", choices=("on", "off"), default="on",
                        help="on (default): a relation not yet shown borrows a related one's model, and the robot "
                             "says so, so a correction can follow at once (docs/model.md, \"Transfer\"); off: it asks to be shown")
    parser.add_argument("--serve", action="store_true",
                        help="show the session live in rerun's web viewer on localhost (prints the URL)")
    add_viewer_arguments(parser)
    # --- voice (issue 13) ---
    from app.commands._voice_chat import add_voice_arguments

    add_voice_arguments(parser)
    # --- end voice ---


def run(args: argparse.Namespace) -> int:
    from app.commands._voice_chat import Voice
    from nlu.worker import NluWorker

    worker = NluWorker()
    worker.start()  # first: spaCy loads in its own process while the rest starts; open_session waits
    voice = Voice(args)  # voice (issue 13)
    try:
        return _run(args, worker, voice)
    finally:
        voice.close()  # voice (issue 13): the microphone's stream stops, whatever ended the chat
        worker.close()  # the session has closed it already, unless opening it failed


def _run(args: argparse.Namespace, worker: NluWorker, voice: Voice) -> int:
    from agent import __version__
    from app.compose import open_session
    from app.session import world_action
    from agent.dialogue.replies import render

    interactive = sys.stdin.isatty()
    # --- voice (issue 13): ears and mouth, both optional ---
    from app.commands._voice_chat import merged

    voice.setup()
    # --- end voice ---

    def speak(text: str) -> None:
        print(f"robot: {text}", flush=True)
        voice.reply(text)  # voice (issue 13)

    viewer = None
    options = session_options(args)
    if args.serve:
        from dataclasses import replace

        from app.viewer import WebViewer, stop_on_sigterm

        if args.no_record:
            raise RobotError("--serve shows the session's recording; it cannot be combined with --no-record")
        stop_on_sigterm()
        viewer = WebViewer(web_port=args.web_port, grpc_port=args.grpc_port, rerun=program("rerun")).start()
        options = replace(options, stream_to=viewer.grpc_url)
        print(render("chat_serving", url=viewer.url), file=sys.stderr, flush=True)
    try:
        # The tracker's clock (--no-cue): real time where a person acts in real time, else the world's own.
        clock = "wall" if interactive or options.gui else "sim"
        session = open_session(options, on_say=speak, worker=worker, clock=clock)
    except BaseException:
        if viewer is not None:
            viewer.close()
        raise
    voice.recorder = session.recorder  # voice (issue 13)
    try:
        refused = session.world.gui_message
        if refused:
            print(render("chat_gui_refused", reason=refused), file=sys.stderr)
        if interactive:
            print(render("chat_welcome", version=__version__))
            if session.recording_path is not None:
                print(render("chat_recording", path=session.recording_path, command=viewer_command(session.recording_path)), file=sys.stderr)
        if voice.microphone is not None:  # voice (issue 13)
            print(render("chat_listening", device=voice.microphone.description), file=sys.stderr, flush=True)
        voice.hear_scene(session.world)  # voice (issue 13): the recogniser knows the objects on the table
        from app.cli import raise_if_signalled

        try:
            # voice (issue 13): a microphone never ends; on a terminal, Ctrl-D ends the chat all the same
            for line in merged(_lines(interactive), voice.heard() if voice.transcriber else None,
                               typing_ends=interactive and voice.microphone is not None):
                # --- voice (issue 13): a heard utterance is shown, then handled as if typed ---
                if not isinstance(line, str):
                    print(f"you (heard): {line.text or '(nothing I could make out)'}", flush=True)
                    if line.text:
                        session.say(line.text, heard=line)
                        voice.hear_scene(session.world)
                    if session.dialogue.ended:  # "bye" (issue 30): as /quit
                        break
                    raise_if_signalled()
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
                    if session.dialogue.ended:  # "bye", "quit", "goodbye" (issue 30): as /quit, the robot said goodbye
                        break
                voice.hear_scene(session.world)  # voice (issue 13): the scene as this turn left it
                raise_if_signalled()  # a SIGTERM swallowed inside the turn still ends the chat here
        except KeyboardInterrupt as e:  # Ctrl-C: a turn is one memory transaction, so the memory is intact
            from app.cli import Terminated

            if isinstance(e, Terminated):  # SIGTERM or SIGHUP ends the program (exit 143 / 129) once the session is closed
                raise
            print()
        if interactive and not session.dialogue.ended:
            speak(render("chat_goodbye"))
    finally:
        session.close()
    if session.recording_path is not None:
        print(render("chat_recording", path=session.recording_path, command=viewer_command(session.recording_path)), file=sys.stderr)
    if viewer is not None:
        _keep_serving(viewer, interactive)
    return 0


def _keep_serving(viewer: WebViewer, interactive: bool) -> None:
    """On a terminal, serve the finished session until Ctrl-C; a piped chat stops with its input."""
    from agent.dialogue.replies import render

    try:
        if interactive:
            print(render("chat_still_serving", url=viewer.url), file=sys.stderr, flush=True)
            viewer.wait()
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()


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
