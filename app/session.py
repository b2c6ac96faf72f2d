"""A teaching session: the world, the person, the memory, the recorder and the dialogue, stepped together.

`Session` is what `chat`, `run` and `demo` drive: each utterance or world action is one
dialogue step (the recording's "step" timeline), after which the scene and a small camera
image are logged. It talks to its parts through the ports only; `app.compose` builds the real adapters.
"""

from __future__ import annotations

import difflib
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, cast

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
    from agent.dialogue.manager import DialogueManager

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
    _imaged_key: tuple[float, ...] | None = None
    _image: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._log_models()
        self._log_step()

    # --- steps ---------------------------------------------------------------------------------

    def say(self, text: str, heard: Heard | None = None) -> list[str]:
        """The person says `text`; the robot's replies (also passed to the dialogue's on_say as spoken).

        `heard`: the text was transcribed from this audio (recorded; a command is read back first).
        """
        self._next_step()
        if heard is not None:
            self.recorder.log_audio("person", heard.text, heard.audio)
        replies = self.dialogue.respond(text, heard=heard is not None)
        self._log_step()
        return replies

    def move(self, name: str, x: float, y: float) -> Scene:
        """The person moves an object by hand (it comes to rest on whatever is below)."""
        if name not in self.world.observe():
            raise KeyError(name)
        self._next_step()
        scene = self.world.move(name, x, y)
        self._log_step()
        return scene

    def demonstrate(self) -> tuple[str, tuple[float, float, float]] | None:
        """The simulated person performs the pending task; (target, where it went), or None if none/impossible."""
        task = self.dialogue.pending_task()
        if task is None or self.person is None:
            return None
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
        self.recorder.close()
        for close in reversed(self.closers):
            close()
        self.closers.clear()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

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
    """A chat/script world action (/move, /demo, /scene, /models, /help) -> the lines to show.

    What the person did to the world is also written to the recording's dialogue log ("world: ...").
    """
    lines = _world_action(session, line)
    if line.split()[0] in ("/move", "/demo", "/drag"):
        for out in lines:
            session.recorder.log_utterance("world", out)
    return lines


def _world_action(session: Session, line: str) -> list[str]:
    word, *args = line.split()
    if word == "/move":
        return _move(session, args)
    if word == "/demo":
        return _demo(session)
    if word == "/drag":
        return _drag(session, args)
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
    p = session.move(name, *spot).get(name).position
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
    found = object_named(name, session.world.observe().names) if name else None
    if found is None or not all(math.isfinite(v) for v in (x, y, z)):
        return [render("chat_usage_drag")] if found is None and not name else [render("chat_no_object", name=name)]
    session._next_step()
    p = session.world.move(found, x, y, z).get(found).position
    session._log_step()
    return [render("chat_dragged", name=found, x=rounded_mm(p[0]), y=rounded_mm(p[1]), z=rounded_mm(p[2]))]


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
