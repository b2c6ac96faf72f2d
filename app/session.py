"""A teaching session: the world, the person, the memory, the recorder and the dialogue, stepped together.

`Session` is what `chat`, `run` and `demo` drive: each utterance or world action is one
dialogue step (the recording's "step" timeline), after which the scene and a small camera
image are logged. It talks to its parts through the ports only; `app.compose` builds the real adapters.
"""

from __future__ import annotations

import difflib
import logging
import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Protocol, cast

import numpy as np

from agent.core.defaults import PAPER_CANDIDATES, PAPER_LEARNER
from agent.core.paths import logs_dir
from agent.core.ports import Heard, NullRecorder, Person, Recorder, Simulator
from agent.dialogue.free_spot import free_spot
from agent.dialogue.meta import demonstration_lines, learned_in_units, model_lines
from agent.dialogue.replies import counted, render, spoken_phrase
from agent.dialogue.views import model_view
from agent.core.world import Scene, Vec3

if TYPE_CHECKING:  # the manager (and scipy under it) loads while the NLU does: see app.compose
    from agent.dialogue.demo_end import End
    from agent.dialogue.manager import DialogueManager
    from app.watch import DemoWatch

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SessionOptions:
    """How to set up a session (the chat/run/demo command-line options)."""

    scene: str = "breakfast"
    """A named scene (sim.SCENE_NAMES) or a scene file (formats.md)."""
    memory: str | None = None
    """The long-term memory file; None: the user's default (agent.core.paths.default_memory_path)."""
    record: str | None = None
    """The .rrd file; None: logs/<timestamp>.rrd."""
    no_record: bool = False
    gui: bool = False
    no_cue: bool = False
    """The cue is optional (issue 26): the robot watches for the end of a demonstration and learns when it sees it."""
    seed: int = 0
    candidates: int = PAPER_CANDIDATES
    learner: str = PAPER_LEARNER
    """The library's default learner, with its candidates (agent.core.defaults says why the command line's differs);
    give both together: `candidates` is not derived from `learner`."""
    transfer: bool = False
    """A relation not yet shown is planned with a model borrowed from a related one it knows, and the
    robot says so (agent.model.transfer; `chat --transfer`). The library's default is off, as the paper."""
    image_size: tuple[int, int] = (480, 360)
    """Width and height of the camera image logged at each step (rendered on the CPU, stored as JPEG)."""
    stream_to: str | None = None
    """Also stream the recording to this rerun server (chat --serve: app.viewer.WebViewer.grpc_url)."""
    execution_frames: float = 0.1
    """Sim seconds between arm poses logged during a pick-and-place (0: only before and after)."""
    confirmations: bool = False
    """Where unsure, place and ask "Like this?" (agent.dialogue.manager.DialogueConfig); chat's command line turns it on."""


def rounded_mm(v: float) -> float:
    """A coordinate rounded to the millimetre, without printing "-0.000"."""
    return round(float(v), 3) + 0.0


class Hands(Protocol):
    """A world with physics, as the person's hands and the passing of time need it (sim.PybulletWorld)."""

    def carry(self, name: str, x: float, y: float, z: float | None = None, pause: float = 0.0) -> Scene:
        """As Simulator.move, over time: lift, carry (stopping `pause` seconds half-way), put down (or let go at z)."""
        ...

    def advance(self, seconds: float) -> None:
        """Let `seconds` of simulated time pass (physics runs)."""
        ...


class Clock(Protocol):
    """The tracker's clock and lifetime (sim.tracker.PoseTracker)."""

    def now(self) -> float: ...
    def stop(self) -> None: ...


WAIT_CHUNK = 1.0 / 30.0
"""Sim seconds a /wait runs between looks at the watch: a decided end is answered within this."""
MAX_WAIT = 60.0


def default_recording_path(prefix: str = "") -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path, k = logs_dir() / f"{prefix}{stamp}.rrd", 1
    while path.exists() or path.with_suffix(".sqlite").exists():  # two sessions in one second
        k += 1
        path = logs_dir() / f"{prefix}{stamp}-{k}.rrd"
    return path


@dataclass
class Session:
    """One conversation in one world; each say, move and demonstrate is one step on the recording's timeline."""

    dialogue: DialogueManager
    world: Simulator
    person: Person | None = None
    recorder: Recorder = field(default_factory=NullRecorder)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(1))
    """The simulated person's randomness (the dialogue has its own)."""
    image_size: tuple[int, int] | None = (480, 360)
    step: int = 0
    closers: list[Callable[[], None]] = field(default_factory=list)
    recording_path: Path | None = None
    hands: Hands | None = None
    """Moves over time (/move, /drag, /wait); None: a world without physics, where /move teleports."""
    watch: DemoWatch | None = None
    """The cue is optional (issue 26): watches for the end of a demonstration; None: the cue is required."""
    clock: Clock | None = None
    lock: threading.RLock = field(default_factory=threading.RLock)
    """Held for each step, so a typed line and an end seen by the tracker's thread never interleave."""
    ends: list[tuple[End, float, list[str]]] = field(default_factory=list)
    """Every end the watch decided: (the end, the clock when the robot replied, the replies)."""
    _imaged_key: tuple[float, ...] | None = None
    _image: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._log_models()
        self._log_step()
        if self.watch is not None:
            self.watch.on_end = self._seen_live

    def wait(self, seconds: float, *, until_reply: bool = False) -> list[str]:
        """Time passes: physics runs `seconds` while the tracker watches; the robot's replies to an end it saw.

        `until_reply`: stop as soon as the robot has replied.
        """
        with self.lock:
            self._next_step()
            replies: list[str] = []
            left = seconds
            while left > 1e-9 and not (until_reply and replies):
                dt = min(WAIT_CHUNK, left)
                if self.hands is not None:
                    self.hands.advance(dt)
                left -= dt
                replies += self._seen_end()
            self._log_step()
            return replies

    # --- steps ---------------------------------------------------------------------------------

    def say(self, text: str, heard: Heard | None = None) -> list[str]:
        """The person says `text`; the robot's replies (also passed to the dialogue's on_say as spoken).

        `heard`: the text was transcribed from this audio (recorded; a command is read back first).
        """
        with self.lock:
            self._next_step()
            if heard is not None:
                self.recorder.log_audio("person", heard.text, heard.audio)
            replies = self.dialogue.respond(text, heard=heard is not None)
            self._log_step()
            self._arm(again=self.dialogue.last_grounding()[0] == "cue", robot_moved=self.dialogue.moved_by_robot())
            return replies

    def move(self, name: str, x: float, y: float) -> Scene:
        """The person moves an object by hand (it comes to rest on whatever is below)."""
        if name not in self.world.observe():
            raise KeyError(name)
        with self.lock:
            self._next_step()
            scene = self.world.move(name, x, y)
            self._log_step()
            return scene

    def carry(self, name: str, x: float, y: float, z: float | None = None, pause: float = 0.0) -> Scene:
        """The person carries an object there over time, as a hand would (a world without physics: `move`)."""
        if name not in self.world.observe():
            raise KeyError(name)
        with self.lock:
            self._next_step()
            scene = self.hands.carry(name, x, y, z, pause) if self.hands is not None else self.world.move(name, x, y, z)
            self._log_step()
            return scene

    def demonstrate(self) -> tuple[str, tuple[float, float, float]] | None:
        """The simulated person performs the pending task; (target, where it went), or None if none/impossible."""
        task = self.dialogue.pending_task()
        if task is None or self.person is None:
            return None
        with self.lock:
            self._next_step()
            scene = self.person.demonstrate(self.world, task, self.rng)
            self._log_step()
        if scene is None:
            return None
        return task.target, cast(Vec3, tuple(float(v) for v in scene.get(task.target).position))

    # --- views ---------------------------------------------------------------------------------

    def scene_lines(self) -> list[str]:
        return [render("chat_object", name=o.name, shape=o.shape, x=rounded_mm(o.position[0]), y=rounded_mm(o.position[1]),
                       z=rounded_mm(o.position[2]))
                for o in self.world.observe()]

    def model_lines(self) -> list[str]:
        """/models: each learned relation in cm and degrees, worded as in `memory show` and the recording."""
        memory = self.dialogue.memory
        lines = []
        for e in memory.entries():
            m = learned_in_units(memory, e.spec.id) if e.n_demonstrations else None
            if m is None:
                continue
            lines += [render("chat_model", phrase=e.spec.phrase, demonstrations=counted(e.n_demonstrations, "demonstration")),
                      *model_lines(m), *demonstration_lines(memory.stored(e.spec.id))]
        return lines or [render("knows_nothing")]

    # --- lifetime ------------------------------------------------------------------------------

    def close(self) -> None:
        if self.clock is not None:  # first, and not under the lock: its thread may be waiting for it
            self.clock.stop()
        self.recorder.close()
        for close in reversed(self.closers):
            close()
        self.closers.clear()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the end of a demonstration without a cue (issue 26) ---------------------------------------

    def _arm(self, again: bool = False, robot_moved: list[str] | None = None) -> None:
        """Watch the pending target while the dialogue waits for a demonstration, or for the answer to
        "Like this?" (`DialogueManager.watching`; `again`: after an attempt). `robot_moved`: what the
        robot itself moved in the turn (`DialogueManager.moved_by_robot`; with the task unchanged, "put it
        back"): the target is then watched afresh from where it stands, the others counted as never moved,
        so the robot's own motion is never learned or questioned."""
        watch, dialogue = self.watch, self.dialogue
        if watch is None or self.clock is None:
            return
        if not dialogue.watching():
            if watch.armed:
                watch.disarm()
            return
        assert dialogue.pending is not None
        target = dialogue.pending.command.target
        if watch.armed and watch.pending is dialogue.pending and not again:
            if not robot_moved:
                return
            if target not in robot_moved:
                watch.moved_by_robot(self.world.observe(), robot_moved)
                return
        watch.arm(target, self.clock.now(), self.world.observe(), dialogue.pending)

    def _seen_end(self, generation: int | None = None) -> list[str]:
        """If the watch decided an end, hand it to the dialogue (call with the lock held); the replies."""
        end = self.watch.take(generation) if self.watch is not None else None
        if end is None:
            return []
        replies = self.dialogue.demonstration_ended(end.doubt, end.others)
        self.ends.append((end, self.clock.now() if self.clock is not None else end.t, replies))
        self._arm()
        return replies

    def _seen_live(self, generation: int) -> None:
        """An end decided on the tracker's own thread (the wall clock): reply at once, as its own step."""
        with self.lock:
            if self.watch is None or self.watch.generation != generation:
                return  # a step came first and re-armed the watch
            self._next_step()
            self._seen_end(generation)
            self._log_step()

    # --- recording -----------------------------------------------------------------------------

    def _log_models(self) -> None:
        """Every model the memory already holds, so the recording shows them from its first step."""
        if isinstance(self.recorder, NullRecorder):
            return
        for e in self.dialogue.memory.entries():
            if e.n_demonstrations:
                self.recorder.log_model(model_view(self.dialogue.memory, e.spec.id))

    def _next_step(self) -> None:
        self.step += 1
        self.recorder.set_step(self.step)

    def _log_step(self) -> None:
        """The scene (with the arm) and a camera image after each step.

        Rendering costs ~25 ms (CPU renderer), so the image is rendered again only when an
        object or the arm moved; otherwise the last one, still exact, is logged again.
        """
        if isinstance(self.recorder, NullRecorder):
            return
        scene, arm = self.world.observe(), self.world.arm_links()
        self.recorder.log_scene(scene, arm, self.world.sim_time)
        if self.image_size:
            key = tuple(round(v, 4) for o in scene for v in (*o.position, *o.orientation)) + tuple(
                round(v, 4) for link in arm for v in link.position)
            if key != self._imaged_key or self._image is None:
                self._image = self.world.camera_image(*self.image_size)
                self._imaged_key = key
            if self._image is not None:
                self.recorder.log_image(self._image)


def world_action(session: Session, line: str) -> list[str]:
    """A chat/script world action (/move, /demo, /drag, /wait, /scene, /models, /help) -> the lines to show.

    What the person did to the world is also written to the recording's dialogue log ("world: ...").
    With the cue optional, the robot may reply to a demonstration it saw end meanwhile: as any
    reply, through the dialogue's on_say, and in `session.ends`.
    """
    with session.lock:
        lines = _world_action(session, line)
        if line.split()[0] in ("/move", "/demo", "/drag", "/wait"):
            for out in lines:
                session.recorder.log_utterance("world", out)
            session._arm()
            session._seen_end()  # an end the watch saw while the world stepped (replies: on_say and session.ends)
        return lines


def _world_action(session: Session, line: str) -> list[str]:
    word, *args = line.split()
    if word == "/move":
        return _move(session, args)
    if word == "/demo":
        return _demo(session)
    if word == "/drag":
        return _drag(session, args)
    if word == "/wait":
        return _wait(session, args)
    if word == "/scene":
        return session.scene_lines()
    if word == "/models":
        return session.model_lines()
    if word == "/help":
        return [render("chat_help")]
    return [render("chat_bad_action", action=word)]


def _move(session: Session, args: list[str]) -> list[str]:
    """/move OBJECT X Y: the person puts the object down upright, at (X, Y) or the nearest free spot, and says so."""
    if len(args) < 3:
        return [render("chat_usage_move")]
    typed = " ".join(args[:-2])
    try:
        x, y = float(args[-2]), float(args[-1])
    except ValueError:
        return [render("chat_usage_move")]
    scene = session.world.observe()
    sx, sy = scene.table_size
    if not (math.isfinite(x) and math.isfinite(y) and abs(x) <= sx / 2 and abs(y) <= sy / 2):
        return [render("chat_move_off_table", x=args[-2], y=args[-1], half_x=sx / 2, half_y=sy / 2)]
    name = object_named(typed, scene.names)
    if name is None:
        return [render("chat_no_object", name=typed)]
    lines = [] if name == typed else [render("chat_object_guess", name=typed, guess=name)]
    spot = free_spot(scene, name, x, y)
    if spot is None:
        return lines + [render("chat_move_no_room", name=name, x=args[-2], y=args[-1])]
    p = session.carry(name, *spot).get(name).position
    if math.hypot(p[0] - x, p[1] - y) > MOVE_TOLERANCE:
        return lines + [render("chat_moved_elsewhere", name=name, x=args[-2], y=args[-1], fx=rounded_mm(p[0]), fy=rounded_mm(p[1]))]
    return lines + [render("chat_moved", name=name, x=rounded_mm(p[0]), y=rounded_mm(p[1]))]


def _drag(session: Session, args: list[str]) -> list[str]:
    """/drag OBJECT X Y Z: the object is let go with its centre at (X, Y, Z), anywhere, as a mouse drag in
    the GUI would (it may fall off the table or onto another object); physics decides where it rests."""
    try:
        name, (x, y, z) = " ".join(args[:-3]), (float(v) for v in args[-3:])
    except ValueError:
        return [render("chat_usage_drag")]
    if not name:
        return [render("chat_usage_drag")]
    if not (all(math.isfinite(v) for v in (x, y, z)) and max(abs(x), abs(y)) <= DRAG_REACH and 0 < z <= DRAG_HEIGHT):
        return [render("chat_drag_out_of_reach", x=args[-3], y=args[-2], z=args[-1], reach=DRAG_REACH, height=DRAG_HEIGHT)]
    found = object_named(name, session.world.observe().names)
    if found is None:
        return [render("chat_no_object", name=name)]
    p = session.carry(found, x, y, z).get(found).position
    return [render("chat_dragged", name=found, x=rounded_mm(p[0]), y=rounded_mm(p[1]), z=rounded_mm(p[2]))]


def _wait(session: Session, args: list[str]) -> list[str]:
    """/wait SECONDS: time passes; the robot may reply to a demonstration it saw end (issue 26)."""
    try:
        (seconds,) = (float(a) for a in args)
    except ValueError:
        return [render("chat_usage_wait")]
    if not (math.isfinite(seconds) and 0 <= seconds <= MAX_WAIT):
        return [render("chat_usage_wait")]
    session.wait(seconds)  # the robot's replies, if any, are said (on_say) and kept in session.ends
    return [render("chat_waited", seconds=seconds)]


def _demo(session: Session) -> list[str]:
    task = session.dialogue.pending_task()
    if task is None or session.person is None:
        return [render("chat_no_demo")]
    if not session.person.knows(task.relation):
        return [render("chat_demo_unknown_relation", phrase=spoken_phrase(session.dialogue.memory.relations[task.relation]))]
    done = session.demonstrate()
    if done is None:
        return [render("chat_demo_failed", name=task.target)]
    name, (x, y, _) = done
    return [render("chat_demonstrated", name=name, x=rounded_mm(x), y=rounded_mm(y))]


DRAG_REACH, DRAG_HEIGHT = 2.0, 2.0
"""Metres from the table's centre (x and y) and above the floor (z) a person's hand can let go of an
object: beyond them a /drag is refused, so no demonstration can hold a pose at 1e308 m."""
MOVE_TOLERANCE = 0.005
"""Metres between typed and resting position beyond which /move says where the object really went."""


def object_named(typed: str, names: list[str]) -> str | None:
    """The object a person means by a typed name: exact (any case), else the closest spelling ("cupp" -> "cup")."""
    by_lower = {n.lower(): n for n in names}
    if typed.lower() in by_lower:
        return by_lower[typed.lower()]
    close = difflib.get_close_matches(typed.lower(), list(by_lower), n=1, cutoff=0.75)
    return by_lower[close[0]] if close else None


def stream_execution(world: Simulator, recorder: Recorder, every: float) -> None:
    """Log the arm and objects every `every` sim seconds while physics runs (e.g. during a pick-and-place).

    A world without physics steps never calls back: it is recorded before and after each dialogue step only.
    """
    if every <= 0:
        return
    last = [world.sim_time]

    def on_step() -> None:
        now = world.sim_time
        if now - last[0] >= every:
            last[0] = now
            recorder.log_scene(world.observe(), world.arm_links(), now)

    world.add_step_listener(on_step)
