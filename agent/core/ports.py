"""The small interfaces the dialogue and the evaluation depend on.

.. tip:: Adapters (``sim.*``, ``nlu.*``, ``recorder.recording``) satisfy these structurally;
   they need not import this module. Constructing an adapter only stores its configuration;
   ``setup()`` connects to physics, loads a pipeline or opens a file, ``shutdown()`` releases
   it. So adapters can be built and handed around (tests, configuration) for free.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from enum import Enum
from typing import Callable, Iterable, Iterator, Protocol, Sequence, runtime_checkable

import numpy as np

from agent.core.outcomes import Outcome
from agent.core.planning import PlanningConfig
from agent.core.relations import RelationSpec
from agent.core.world import Quat, Scene, Task, Vec3


class Reason(str, Enum):
    """Why a placing candidate is (in)feasible (paper §4.4 step 2)."""

    OK = "ok"
    COLLISION = "collision"
    OFF_TABLE = "off_table"
    UNREACHABLE = "unreachable"
    UNSTABLE = "unstable"


@dataclass(frozen=True)
class CandidateCheck:
    """The feasibility verdict on N candidates for one target.

    `positions` are the candidates as they would really rest (bounding-box centre, world
    frame, metres; z lowered or raised onto the support below), (N, 3) float.
    """

    positions: np.ndarray
    reasons: list[Reason]

    @cached_property
    def feasible(self) -> np.ndarray:
        ok = Reason.OK
        return np.array([r is ok for r in self.reasons], bool)


class PlanLike(Protocol):
    """What the dialogue and the evaluation read of a plan (agent.model.placement.Plan)."""

    # Read-only (properties): a plan is a frozen dataclass.
    @property
    def status(self) -> str: ...
    @property
    def position(self) -> np.ndarray | None: ...
    @property
    def candidates(self) -> np.ndarray:
        """(N, 3) the positions checked; the dialogue says from them why none was feasible."""
        ...
    @property
    def scores(self) -> np.ndarray:
        """(N,) each candidate's log density (NaN where the search never ranked it)."""
        ...
    @property
    def reasons(self) -> Sequence[Reason]:
        """The feasibility verdict per candidate."""
        ...
    @property
    def ok(self) -> bool: ...


class FeasibilityChecker(Protocol):
    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck:
        """Judge (N, 3) world positions for `task.target`, in the scene `task.scene`."""
        ...


class PlacementModel(Protocol):
    """Anything that can propose placing positions for a task: learned or baseline.

    `planning` tells the planner (agent.model.placement.plan) how to plan with it: None, the
    paper's one round (propose, check, rank the feasible by `log_density`); a PlanningConfig, the
    search, and then the model is a SearchedModel as well.
    """

    @property
    def planning(self) -> PlanningConfig | None: ...

    def propose(self, task: Task, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, 3) world positions (a baseline may return fewer, e.g. its one fixed offset)."""
        ...

    def log_density(self, task: Task, positions: np.ndarray) -> np.ndarray:
        """(N,) ranking scores of world positions; higher is better."""
        ...

    def accepts(self, task: Task, positions: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
        """(N,) bool: is each world position an acceptable instance of the relation for this task?

        The one test (docs/model.md "One criterion"): a searched model's planner places only
        what it accepts (SearchedModel.assess's verdict at its gate is this test), and "is the
        milk right of the bowl?", the recording's verdicts and the evaluation's "claimed" all
        read it. `tolerance` (metres): also accept a position within that distance of an
        accepted one (where an object settled after the arm placed it).
        """
        ...


class SearchedModel(PlacementModel, Protocol):
    """A PlacementModel with a PlanningConfig: what the planner's search needs besides propose and log_density."""

    @property
    def planning(self) -> PlanningConfig: ...

    def propose_scored(self, task: Task, n: int, rng: np.random.Generator, spread: float = 1.0,
                       within: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) world positions with their (n,) log densities; `spread` scales the spread (widen), `within`
        a level: drawn evenly over that region of the model instead (the "typical" redraw)."""
        ...

    def assess(self, task: Task, positions: np.ndarray, level: float | None) -> tuple[np.ndarray, np.ndarray]:
        """(N,) log densities and (N,) bool "inside the `level` region" of world positions (level None: all
        inside), from one pass: at `planning.gate` the verdict is `accepts` with no tolerance."""
        ...

    def agrees(self, task: Task) -> bool:
        """Do the demonstrations the model believes agree? False: it cannot tell where to place, and
        with a gate the planner asks without searching (status "untypical", no candidates)."""
        ...


Planner = Callable[[Task, "PlacementModel | None", FeasibilityChecker, int, np.random.Generator], PlanLike]
"""agent.model.placement.plan, or a stand-in for it."""


@dataclass(frozen=True)
class ExecutionResult:
    ok: bool
    reason: str
    """"ok", "unreachable", "dropped", "off_target", "unknown_object"."""
    position: Vec3 | None = None
    """Where the object ended up (bounding-box centre)."""
    error: float | None = None
    """Distance from the planned position, metres."""


@dataclass(frozen=True)
class LinkPose:
    name: str
    position: Vec3
    orientation: Quat


class Simulator(Protocol):
    """The world the robot acts in and the person demonstrates in."""

    sim_time: float
    """Simulated seconds since setup (the recording's "sim_time" timeline)."""
    gui_message: str | None
    """Why a window that was asked for could not open (no display), said to the person once; else None."""

    def setup(self) -> None: ...
    def shutdown(self) -> None: ...
    def reset(self, scene: Scene) -> None: ...
    def observe(self) -> Scene: ...
    def move(self, name: str, x: float, y: float, z: float | None = None) -> Scene:
        """The person moves an object; it comes to rest on whatever is below (x, y)."""
        ...
    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck: ...
    def pick_and_place(self, target: str, position: Sequence[float]) -> ExecutionResult: ...
    def arm_links(self) -> list[LinkPose]: ...
    def camera_image(self, width: int = 320, height: int = 240) -> np.ndarray | None: ...
    def add_step_listener(self, listener: Callable[[], None]) -> None:
        """Call `listener` after every physics step (a world without physics never calls it)."""
        ...


class Person(Protocol):
    """The simulated person: an oracle with its own sense of every relation."""

    def demonstrate(self, sim: Simulator, task: Task, rng: np.random.Generator) -> Scene | None:
        """Move `task.target` in `sim` so the relation holds; the new scene, or None if impossible."""
        ...

    def judge(self, task: Task, position: Sequence[float]) -> bool:
        """Does putting the target at `position` satisfy the relation (in `task.scene`)?"""
        ...

    def knows(self, relation: str) -> bool:
        """Has the person a sense of this relation (one taught at run time under a new name has none)?"""
        ...


class Understander(Protocol):
    def setup(self) -> None: ...
    def set_relations(self, relations: Iterable[RelationSpec]) -> None:
        """The relations the robot knows now; called when the set changes (a relation taught at run time)."""
        ...
    def understand(self, text: str, objects: Sequence[str], context_target: str | None = None) -> Outcome: ...


@dataclass(frozen=True)
class Heard:
    """One utterance a recogniser heard: the transcript and how sure it is of it."""

    text: str
    confidence: float
    """0..1; below a recogniser's own threshold the dialogue asks back before acting."""
    audio: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int16), repr=False, compare=False)
    """The utterance's samples (16 kHz mono int16), for the recording."""
    start: float = 0.0
    """Seconds into the stream where it began (0 for a single utterance)."""

    @property
    def unsure(self) -> bool:
        return self.confidence < LOW_CONFIDENCE


LOW_CONFIDENCE = 0.5
"""A transcript heard with less confidence than this is read back before anything is done."""


class Transcriber(Protocol):
    """Speech to text: 16 kHz mono 16-bit PCM in, transcripts out (implemented in voice/)."""

    name: str

    def setup(self) -> None: ...
    def transcribe(self, pcm: np.ndarray) -> Heard:
        """One utterance's samples (int16) -> what was said."""
        ...
    def utterances(self, frames: Iterable[np.ndarray]) -> Iterator[Heard]:
        """A stream of frames (int16, any length) -> each utterance as its end is heard."""
        ...


@runtime_checkable
class HearsScene(Protocol):
    """A Transcriber that can be told which objects are on the table (optional: others ignore the scene).

    A person names the objects in front of them far more often than the rest of the catalogue,
    so a recogniser that knows them can prefer them ("cup" over "coke" in noise). An object that
    is not on the table may still be heard; it is only less likely.
    """

    def hear_scene(self, names: Sequence[str]) -> None:
        """The names of the objects on the table now; used for every utterance transcribed until the next call."""
        ...


def tell_scene(transcriber: object, names: Sequence[str]) -> None:
    """Tell a transcriber the scene's object names, if it listens to them (HearsScene); otherwise nothing."""
    if isinstance(transcriber, HearsScene):
        transcriber.hear_scene(list(names))


class Speaker(Protocol):
    """Text to speech (implemented in voice/ with espeak-ng)."""

    def setup(self) -> None: ...
    def synthesise(self, text: str) -> np.ndarray:
        """The spoken text as 16 kHz mono int16 samples."""
        ...
    def speak(self, text: str) -> np.ndarray:
        """Say `text` aloud (or to wherever this speaker writes); the samples said."""
        ...


@dataclass(frozen=True, eq=False)
class PlanView:
    """One plan as the recording shows it, computed by the dialogue (agent.dialogue.views): the
    recorder draws these arrays as given and computes nothing about the task or the model."""

    target: str
    relation: str
    references: tuple[str, ...]
    status: str
    """The plan's status ("ok", "no_model", "insufficient_model", "untypical")."""
    candidates: np.ndarray
    """(N, 3) world positions, metres; (0, 3) when nothing was sampled (no model)."""
    scores: np.ndarray
    """(N,) log densities (NaN: not ranked)."""
    reasons: tuple[Reason, ...]
    """(N,) feasibility verdicts."""
    chosen: np.ndarray | None
    """(3,) the chosen resting position, or None."""
    references_box: tuple[np.ndarray, np.ndarray]
    """(lo, hi) the references' axis-aligned box, world frame: the model's frame anchor."""
    distribution: np.ndarray
    """(M, 3) world points drawn from the relation's model around the references; (0, 3) without a model."""
    densities: np.ndarray
    """(M,) the model's log density at each drawn point."""
    accepted: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    """(N,) bool: the candidate is feasible and the model accepts it (PlacementModel.accepts, the
    test the robot places by and answers "is it ...?" by); (0,) when not computed."""
    borrowed: str | None = None
    """The model was borrowed from a related relation (issue 27): "right_of, mirrored"; None: its own."""
    hypothetical: bool = False
    """Planned to answer "where would you put ...?": said, not carried out."""


@dataclass(frozen=True)
class ModelView:
    """One relation's learned model as the recording shows it, in a person's units (agent.dialogue.views).

    `rows` are the words and numbers every output shows (agent.dialogue.meta.model_rows); the
    plotted values are the same numbers unrounded. None: not known (nothing learned).
    """

    relation: str
    demonstrations: int
    rows: tuple[tuple[str, str], ...]
    """(what, value) rows, e.g. ("gap between the objects", "4.7 ± 0.3 cm")."""
    where: str | None = None
    """Where the numbers were measured ("as taught for plate + bowl"); None if nothing is learned."""
    distance_cm: float | None = None
    height_cm: float | None = None
    direction_deg: float | None = None
    angular_spread_deg: float | None = None


class Recorder(Protocol):
    """Structured logging of a session (implemented by recorder.recording with rerun).

    It is given views (PlanView, ModelView) that the domain computed, and only logs them.
    """

    def set_step(self, step: int) -> None: ...
    def log_state(self, source: str, dest: str, trigger: str) -> None: ...
    def log_utterance(self, speaker: str, text: str) -> None: ...
    def log_outcome(self, outcome: Outcome) -> None: ...
    def log_scene(self, scene: Scene, arm: list[LinkPose] | None = None, sim_time: float | None = None) -> None: ...
    def log_plan(self, plan: PlanView) -> None: ...
    def log_model(self, model: ModelView) -> None:
        """The relation's model, now (at the start, every model loaded from memory; then after each change)."""
        ...
    def log_image(self, image: np.ndarray) -> None: ...
    def log_audio(self, speaker: str, text: str, pcm: np.ndarray) -> None:
        """What was heard or said aloud (16 kHz mono int16), with its transcript."""
        ...
    def log_demo_watch(self, t: float, moved: float, resting: float, carried: bool) -> None:
        """The watch for a demonstration's end (issue 26) at tracker time `t`: the target's distance from
        its start (m), how long everything has rested (s), whether a hand carries something."""
        ...
    def log_demo_end(self, t: float, text: str) -> None:
        """The watch's decision (or that it started watching), in words."""
        ...
    def close(self) -> None: ...


@dataclass
class NullRecorder:
    """Recording turned off (--no-record): every call is a no-op."""

    calls: list[str] = field(default_factory=list)

    def set_step(self, step: int) -> None: pass
    def log_state(self, source: str, dest: str, trigger: str) -> None: pass
    def log_utterance(self, speaker: str, text: str) -> None: pass
    def log_outcome(self, outcome: Outcome) -> None: pass
    def log_scene(self, scene: Scene, arm: list[LinkPose] | None = None, sim_time: float | None = None) -> None: pass
    def log_plan(self, plan: PlanView) -> None: pass
    def log_model(self, model: ModelView) -> None: pass
    def log_image(self, image: np.ndarray) -> None: pass
    def log_audio(self, speaker: str, text: str, pcm: np.ndarray) -> None: pass
    def log_demo_watch(self, t: float, moved: float, resting: float, carried: bool) -> None: pass
    def log_demo_end(self, t: float, text: str) -> None: pass
    def close(self) -> None: pass
