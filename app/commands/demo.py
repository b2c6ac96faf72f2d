"""`spatial-teach demo`: a short self-running teaching session on the shipped breakfast table.

The robot starts knowing nothing (a fresh memory, unless --memory is given). It is asked to
put the cup to the right of the plate, asks to be shown, the simulated person demonstrates,
the robot thanks; then, with the table rearranged, it performs the task itself. The same
again for "between", a relation with two references. Every line is printed as it is said,
and the session is recorded for the rerun viewer. With --no-cue the person gives no cue: the
robot sees each demonstration end (issue 26).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# The person's side of the demo: (kind, arguments). "teach" says the utterance and, whenever
# the robot then waits for a demonstration, lets the simulated person demonstrate and give the
# cue. "move" is the person rearranging the table by hand.
ACTS: tuple[tuple[str, ...], ...] = (
    ("say", "What do you know?"),
    ("teach", "Put the cup to the right of the plate."),
    ("move", "cup", "-0.10", "0.10"),
    ("move", "plate", "0.05", "0.0"),
    ("teach", "Put the cup to the right of the plate."),
    ("move", "bowl", "-0.40", "0.0"),
    ("teach", "Put the milk between the plate and the bowl."),
    ("move", "milk", "0.12", "0.20"),
    ("move", "spoon", "0.30", "-0.22"),
    ("move", "plate", "0.05", "-0.10"),
    ("move", "bowl", "-0.40", "-0.10"),
    ("teach", "Put the milk between the plate and the bowl."),
    ("say", "What does 'between' mean?"),
    ("say", "What do you know?"),
)
CUE = "Put it here."
END_WAIT = 5.0
"""--no-cue: sim seconds the person waits after a demonstration for the robot to see it end."""
MAX_DEMONSTRATIONS = 3
"""Per command: if the robot still cannot do it after this many demonstrations, the demo moves on."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from app.commands._options import add_session_arguments

    add_session_arguments(parser, scene=False, memory_help="long-term memory file (default: a fresh one in logs/)")


def run(args: argparse.Namespace) -> int:
    from app.commands._options import has_display, program, session_options, viewer_command
    from app.compose import open_session
    from app.session import default_recording_path, rounded_mm, world_action
    from agent.dialogue.replies import render

    stamp_path = default_recording_path("demo-")
    stamp_path.parent.mkdir(parents=True, exist_ok=True)  # logs/: the default home of both files
    memory = args.memory or str(stamp_path.with_suffix(".sqlite"))
    record = None if args.no_record else (args.record or str(stamp_path))
    options = session_options(args, scene="breakfast", memory=memory, record=record)

    def speak(text: str) -> None:
        print(f"robot: {text}", flush=True)

    def person(text: str) -> None:
        print(f"person: {text}", flush=True)

    session = open_session(options, on_say=speak)
    refused = session.world.gui_message
    if refused:
        print(render("chat_gui_refused", reason=refused), file=sys.stderr)
    try:
        for kind, *rest in ACTS:
            if kind == "say":
                person(rest[0])
                session.say(rest[0])
            elif kind == "move":
                for line in world_action(session, " ".join(["/move", *rest])):
                    print(line, flush=True)
            elif kind == "teach":
                person(rest[0])
                session.say(rest[0])
                for _ in range(MAX_DEMONSTRATIONS):
                    task = session.dialogue.pending_task()
                    if task is None:
                        break
                    shown = session.demonstrate()
                    if shown is None:
                        print(render("chat_demo_failed", name=task.target), flush=True)
                        break
                    name, (x, y, _) = shown
                    print(render("chat_demonstrated", name=name, x=rounded_mm(x), y=rounded_mm(y)), flush=True)
                    if options.no_cue:
                        print(render("chat_waited", seconds=END_WAIT), flush=True)
                        session.wait(END_WAIT, until_reply=True)  # the robot's reply is printed as it is said
                    else:
                        person(CUE)
                        session.say(CUE)
    finally:
        session.close()
    print(file=sys.stderr)
    if session.recording_path is not None:
        print(render("demo_recording" if has_display() else "demo_recording_web"))
        print(viewer_command(session.recording_path))
    if not args.memory:
        print(render("demo_memory", path=Path(memory), program=program("spatial-teach")), file=sys.stderr)
    return 0
