"""Demonstrations that end without a cue (issue 26): detected ends, false ends, missed ends, and how fast.

A deterministic set of teaching episodes (generated from --seed) is run through the real
session: the spaCy NLU, the pybullet world, a fresh SQLite memory each, `--no-cue` with the
tracker on the simulation's clock. The person is asked to show where the cup goes and then
does one of:

    plain       carries the cup there and leaves it
    pause       stops half-way, holding the cup still in the air 1-2.5 s, then puts it down
    regrasp     puts it down near the goal, and within 0.2 s picks it up again to put it right
    nudge       puts it down, then nudges the spoon 3-5 cm
    room_first  first moves the spoon out of the way, waits 0.5-3 s, then carries the cup
    drop        lets go of the cup 2-8 cm above its goal (it lands, bounces, wobbles)
    off_table   lets go of it past the table's edge (it falls to the floor)
    onto_rim    lets go of it over the plate's rim (it lands leaning, or falls over, or slides off)
    early_cue   says "put it here" before moving anything, then carries the cup
    cue         carries the cup and says "put it here" (the cue still works; nothing more may come)
    idle        does nothing for the whole wait (no end may be seen)

Then 4 s pass. Ground truth comes from a 240 Hz trace of every object's pose and the hand,
not from the detector: the person is done when the hand last let go; everything is at rest
from the first moment after which no object moves more than 1 mm up to the robot's reply.

    detected   an episode with a demonstration got the robot's reply (thanks, or a question) after the hand let go
    false end  the robot replied while the hand still had work to do, or where nothing was to be seen (cue, idle)
    missed     a demonstration and no reply within 4 s
    latency    sim seconds from rest to the robot's reply (median, p95)

`--gui N` adds N real drags in `chat --gui --no-cue` under Xvfb (xdotool moves the mouse; the
cup is found on the screen by its colour, as in tests/viewer/test_gui_drag.py): each holds the
cup still at its goal for 3 s (no reply may come), lets go, and times the wall seconds from
letting go to the robot's thanks (which include the cup's drop and settling).

    .venv/bin/python benchmarks/bench_demo_end.py [--per-kind 5] [--seed 0] [--rest 0.8] [--gui 0]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from agent.dialogue.demo_end import EndConfig
from app.compose import open_session
from app.session import Session, SessionOptions, world_action

SCENE = Path(__file__).resolve().parents[1] / "tests" / "dialogue" / "scripts" / "scene.json"
KINDS = ("plain", "pause", "regrasp", "nudge", "room_first", "drop", "off_table", "onto_rim", "early_cue", "cue", "idle")
NO_END = ("cue", "idle")
"""Kinds in which the watch must say nothing."""
COMMANDS = {  # the command and where the cup may go for it (x and y ranges, metres)
    "right": ("put the cup to the right of the plate", (0.18, 0.30), (-0.08, 0.10)),
    "front": ("put the cup in front of the plate", (-0.10, 0.08), (-0.28, -0.18)),
    "behind": ("put the cup behind the plate", (-0.12, 0.12), (0.20, 0.28)),
}
AFTER = 4.0
"""Sim seconds the person waits after the episode's last act."""


@dataclass
class Episode:
    kind: str
    command: str
    goal: tuple[float, float]
    rng_values: dict[str, float] = field(default_factory=dict)


@dataclass
class Outcome:
    kind: str
    ends: list[tuple[float, str | None]]
    """(reply time, doubt) of every end the watch handed to the dialogue."""
    let_go: float
    rest: float | None
    replies: list[str]


def episodes(seed: int, per_kind: int) -> list[Episode]:
    rng = np.random.default_rng(seed)
    out = []
    for kind in KINDS:
        for _ in range(per_kind):
            relation = list(COMMANDS)[int(rng.integers(len(COMMANDS)))]
            text, (x0, x1), (y0, y1) = COMMANDS[relation]
            goal = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
            values = {"pause": float(rng.uniform(1.0, 2.5)), "gap": float(rng.uniform(0.0, 0.2)),
                      "nudge": float(rng.uniform(0.03, 0.05)), "wait": float(rng.uniform(0.5, 3.0)),
                      "drop": float(rng.uniform(0.02, 0.08)), "edge": float(rng.uniform(0.1, 0.3)),
                      "side": float(rng.integers(3))}
            out.append(Episode(kind, text, goal, values))
    return out


def act(session: Session, episode: Episode) -> None:
    """The person's part of the episode (after the robot asked to be shown)."""
    x, y = episode.goal
    v = episode.rng_values
    k = episode.kind
    if k in ("plain", "early_cue", "cue"):
        if k == "early_cue":
            session.say("put it here")
        world_action(session, f"/move cup {x:.3f} {y:.3f}")
        if k == "cue":
            session.say("put it here")
    elif k == "pause":
        session.carry("cup", x, y, pause=v["pause"])
        world_action(session, "/wait 0")
    elif k == "regrasp":
        world_action(session, f"/move cup {x - 0.05:.3f} {y + 0.04:.3f}")
        world_action(session, f"/wait {v['gap']:.3f}")
        world_action(session, f"/move cup {x:.3f} {y:.3f}")
    elif k == "nudge":
        world_action(session, f"/move cup {x:.3f} {y:.3f}")
        world_action(session, f"/move spoon {0.15 + v['nudge']:.3f} -0.22")
    elif k == "room_first":
        world_action(session, "/move spoon 0.40 -0.28")
        world_action(session, f"/wait {v['wait']:.3f}")
        world_action(session, f"/move cup {x:.3f} {y:.3f}")
    elif k == "drop":
        world_action(session, f"/drag cup {x:.3f} {y:.3f} {0.05 + v['drop']:.3f}")
    elif k == "off_table":
        side = int(v["side"])
        where = [(0.5 + v["edge"], y), (-0.5 - v["edge"], y), (x, 0.35 + v["edge"])][side]
        world_action(session, f"/drag cup {where[0]:.3f} {where[1]:.3f} 0.15")
    elif k == "onto_rim":  # the plate: centre (0, 0.05), radius 0.12
        angle = np.pi * (0.5 + v["side"] * 0.4 + v["gap"])
        rx, ry = 0.12 * np.cos(angle), 0.05 + 0.12 * np.sin(angle)
        world_action(session, f"/drag cup {rx:.3f} {ry:.3f} {0.09 + v['drop']:.3f}")
    elif k != "idle":
        raise ValueError(k)


def run(episode: Episode, understander: object, config: EndConfig) -> Outcome:
    with tempfile.TemporaryDirectory() as tmp:
        options = SessionOptions(scene=str(SCENE), memory=str(Path(tmp) / "m.sqlite"), no_record=True, no_cue=True)
        session = open_session(options, understander=understander)  # type: ignore[arg-type]  # a loaded SpacyUnderstander
        try:
            assert session.watch is not None
            session.watch.config = config
            world = session.world
            trace: list[tuple[float, np.ndarray, bool]] = []

            def on_step() -> None:
                scene = world.observe()
                trace.append((world.sim_time, np.array([o.position for o in scene]), world.carrying is not None))  # type: ignore[attr-defined]

            world.add_step_listener(on_step)
            replies = session.say(episode.command)
            assert session.dialogue.state == "wait_for_cue", replies
            act(session, episode)
            session.wait(AFTER)
            ends = [(t, end.doubt) for end, t, _ in session.ends]
            said = [r for _, _, rs in session.ends for r in rs]
        finally:
            session.close()
    held = [t for t, _, carrying in trace if carrying]
    let_go = max(held) if held else 0.0
    rest = rest_time(trace, let_go, ends[0][0]) if ends else None
    return Outcome(episode.kind, ends, let_go, rest, said)


def rest_time(trace: list[tuple[float, np.ndarray, bool]], after: float, until: float) -> float | None:
    """The first time after `after` from which no object moves more than 1 mm from where it is at `until`."""
    window = [(t, p) for t, p, _ in trace if after <= t <= until]
    if not window:
        return None
    final = window[-1][1]
    rest = window[-1][0]
    for t, p in reversed(window):
        if np.max(np.linalg.norm(p - final, axis=1)) > 1e-3:
            break
        rest = t
    return rest


def report(outcomes: list[Outcome]) -> None:
    demos = [o for o in outcomes if o.kind not in NO_END]
    false_ends = [o for o in outcomes if (o.kind in NO_END and o.ends) or any(t < o.let_go for t, _ in o.ends)]
    detected = [o for o in demos if o.ends and o.ends[0][0] >= o.let_go]
    missed = [o for o in demos if not o.ends]
    latencies = [o.ends[0][0] - o.rest for o in detected if o.rest is not None]
    print(f"episodes: {len(outcomes)} ({len(demos)} with a demonstration, {len(outcomes) - len(demos)} without: cue, idle)")
    print(f"detected: {len(detected)}/{len(demos)} = {100 * len(detected) / max(1, len(demos)):.1f} %")
    print(f"false ends: {len(false_ends)}   missed ends: {len(missed)}")
    if latencies:
        print(f"rest -> reply (sim s): median {statistics.median(latencies):.2f}, "
              f"p95 {float(np.percentile(latencies, 95)):.2f}, max {max(latencies):.2f}")
    print("\nkind        n  detected  false  missed  decisions")
    for kind in KINDS:
        group = [o for o in outcomes if o.kind == kind]
        decisions: dict[str, int] = {}
        for o in group:
            for _, doubt in o.ends:
                decisions[doubt or "sure"] = decisions.get(doubt or "sure", 0) + 1
        print(f"{kind:<10} {len(group):>2}  {sum(o in detected for o in group):>8}  {sum(o in false_ends for o in group):>5}"
              f"  {sum(o in missed for o in group):>6}  {', '.join(f'{k} {n}' for k, n in sorted(decisions.items())) or '-'}")
    for o in false_ends + missed:
        print(f"  {o.kind}: ends {o.ends}, let go at {o.let_go:.2f}, replies {o.replies}")


GUI_TASKS = (("put the cup to the right of the plate", (150, 0)), ("put the cup in front of the plate", (0, 110)),
             ("put the cup behind the plate", (0, -110)), ("put the cup to the left of the plate", (-150, 0)),
             ("put the cup close to the plate", (120, 70)), ("put the cup far from the plate", (-220, -90)))
"""GUI drags: a command the robot cannot do yet, and the goal's pixel offset from the plate."""


def gui_drags(n: int) -> None:
    """N real mouse drags without a cue in pybullet's window under Xvfb; wall seconds from letting go to the reply."""
    import json
    import queue
    import sys
    import time

    sys.path.insert(0, str(SCENE.parents[3]))  # the checkout: the GUI helpers live with the tests
    from tests.viewer.chat import Chat
    from agent.core.outputs import check_output, write_atomically
    from tests.viewer.desktop import Desktop, missing
    from tests.viewer.test_gui_drag import plate_and_cup

    if missing("Xvfb", "xdotool", "import"):
        print(f"GUI drags skipped: missing {', '.join(missing('Xvfb', 'xdotool', 'import'))}")
        return
    waits, false_ends, missed = [], 0, 0
    with tempfile.TemporaryDirectory() as tmp, Desktop(1280, 900) as desktop:
        scene = Path(tmp) / "scene.json"
        layout = {"table": {"size": [1.0, 0.7]}, "robot": {"base_position": [0.0, -0.45, 0.0]},
                  "objects": [{"name": "plate", "position": [0.0, 0.0, 0.01]},
                              {"name": "cup", "position": [-0.25, -0.1, 0.05]}]}
        write_atomically(check_output(scene, "json"), lambda fh: fh.write(json.dumps(layout)))
        chat = Chat(["--gui", "--no-cue", "--scene", str(scene), "--memory", str(Path(tmp) / "m.sqlite"), "--no-record"],
                    env=desktop.env)
        try:
            chat.say("/scene", first_timeout=900)
            desktop.wait_for_window("Bullet", timeout=120)
            for k in range(n):
                command, offset = GUI_TASKS[k % len(GUI_TASKS)]
                chat.say("/move cup -0.25 -0.1")
                if not any("show me" in line for line in chat.say(command)):
                    continue
                shot = Path(tmp) / f"screen-{k}.png"
                plate, cup = plate_and_cup(desktop.screenshot(shot))
                goal = plate + offset
                desktop.drag(tuple(int(v) for v in cup), tuple(int(v) for v in goal), steps=20, pause=0.2, hold=3.0)
                let_go = time.monotonic()
                early = []
                while True:
                    try:
                        early.append(chat.out.get_nowait())
                    except queue.Empty:
                        break
                false_ends += any(line.startswith("robot:") for line in early)
                try:
                    line = chat.out.get(timeout=20)
                    waits.append(time.monotonic() - let_go)
                    print(f"  GUI drag {k + 1} ({command}): {waits[-1]:.2f} s -> {line}")
                    chat.read(first_timeout=1, quiet=2.0)
                    if "Say yes or no" in line:
                        chat.say("no")
                        chat.say("cancel")
                except queue.Empty:
                    missed += 1
        finally:
            chat.close()
    if waits:
        print(f"GUI drags: {len(waits)} replied of {n}, false ends {false_ends}, missed {missed}; let go -> reply (wall s): "
              f"median {statistics.median(waits):.2f}, max {max(waits):.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-kind", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rest", type=float, default=EndConfig().rest_time, help="the detector's rest time (s)")
    parser.add_argument("--gui", type=int, default=0, metavar="N", help="also N real GUI drags under Xvfb")
    args = parser.parse_args()
    from nlu import SpacyUnderstander

    understander = SpacyUnderstander()
    understander.setup()
    config = replace(EndConfig(), rest_time=args.rest)
    outcomes = [run(e, understander, config) for e in episodes(args.seed, args.per_kind)]
    print(f"bench_demo_end: seed {args.seed}, rest time {config.rest_time} s, tracker 30 Hz on the sim clock")
    report(outcomes)
    if args.gui:
        print()
        gui_drags(args.gui)


if __name__ == "__main__":
    main()
