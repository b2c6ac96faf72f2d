"""Small stand-ins for the neighbouring parts, for the state machine's unit tests only.

The conversation tests (test_conversations.py) run the real NLU, pybullet world and SQLite
memory; these doubles keep the unit tests of the machine's logic fast and independent of them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome, Request
from agent.core.ports import CandidateCheck, ExecutionResult, LinkPose, ModelView, PlanView, Reason
from agent.core.relations import RelationRegistry, RelationSpec
from agent.core.world import Scene, SceneObject, Task

PHRASES = {"right of": "right_of", "left of": "left_of", "between": "between", "behind": "behind"}
WORDS = {"hello": "greeting", "thanks": "thanks", "help": "help", "cancel": "cancel", "never mind": "cancel",
         "yes": "yes", "no": "no", "what do you know": "what_known", "undo": "undo",
         "forget the last demonstration": "undo"}
REQUESTS = [
    (re.compile(r"^what does '(?P<rel>[^']+)' mean$"), "what_means"),
    (re.compile(r"^forget '(?P<rel>[^']+)'$"), "forget"),
    (re.compile(r"^'(?P<phrase>.*)' is a new relation$"), "new_relation"),
    (re.compile(r"^where is the (?P<target>\w+)$"), "where_is"),
    (re.compile(r"^is the (?P<target>\w+) (?P<rel>right of|left of|behind) the (?P<ref1>\w+)$"), "holds"),
]
COMMAND = re.compile(r"^(?:put|move) (?:the (?P<target>\w+)|(?P<it>it)) (?P<rel>[a-z' ]+?) "
                     r"the (?P<ref1>\w+)(?: and the (?P<ref2>\w+))?$")


class RegexUnderstander:
    """Understands "put the X right of the Y", "put it ...", "put it here" and "no, put it here".

    Besides PHRASES, a command may name a relation it was told of (set_relations) by its phrase;
    any other relation in a command is an "unknown_relation", as the real NLU says.
    """

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[str, ...], str | None]] = []
        self.told: dict[str, str] = {}

    def setup(self) -> None:
        pass

    def set_relations(self, relations: Iterable[RelationSpec]) -> None:
        self.told = {spec.phrase.lower(): spec.id for spec in relations}

    def understand(self, text: str, objects: Sequence[str], context_target: str | None = None) -> Outcome:
        self.calls.append((text, tuple(objects), context_target))
        t = text.lower().strip(" .!?")
        if t in ("put it here", "here"):
            return Cue(False)
        if t == "no, put it here":
            return Cue(True)
        if t in WORDS:
            return Request(WORDS[t])
        if t == "that one was wrong":
            return Request("forget", count=1)
        for pattern, request in REQUESTS:
            r = pattern.match(t)
            if r:
                groups = r.groupdict()
                relation = groups.get("rel")
                if relation is not None:
                    relation = PHRASES.get(relation)
                    if relation is None:
                        return NluError("unknown_relation", f"I don't know the relation '{r['rel']}'.")
                refs = (groups["ref1"],) if groups.get("ref1") else ()
                return Request(request, relation=relation, target=groups.get("target"), references=refs,
                               phrase=groups.get("phrase"))
        m = COMMAND.match(t)
        if not m:
            return NluError("not_understood", "Sorry, I did not understand that.")
        relation = PHRASES.get(m["rel"]) or self.told.get(m["rel"])
        if relation is None:
            return NluError("unknown_relation", f"I don't know the relation '{m['rel']}'.")
        target = context_target if m["it"] else m["target"]
        refs = tuple(r for r in (m["ref1"], m["ref2"]) if r)
        for name in (target, *refs):
            if name not in objects:
                return NluError("unknown_object", f"I don't know an object called '{name}'.")
        return GroundedCommand(str(target), relation, refs)


def table_scene() -> Scene:
    return Scene((
        SceneObject("plate", "cylinder", (0.24, 0.24, 0.02), (0.0, 0.05, 0.01)),
        SceneObject("cup", "cylinder", (0.08, 0.08, 0.10), (-0.30, 0.15, 0.05)),
        SceneObject("milk", "box", (0.07, 0.07, 0.20), (0.30, 0.20, 0.10)),
        SceneObject("fork", "box", (0.03, 0.18, 0.015), (-0.25, -0.15, 0.0075)),
    ))


@dataclass
class TableWorld:
    """A Simulator without physics: objects teleport; feasible = on the table and 10 cm from the others."""

    scene: Scene = field(default_factory=table_scene)
    blocked: bool = False
    """Every candidate collides (to provoke "insufficient model")."""
    fail_execution: str | None = None
    """An ExecutionResult.reason to fail the next pick-and-place with."""
    executions: list[tuple[str, tuple[float, ...]]] = field(default_factory=list)

    sim_time: float = 0.0
    gui_message: str | None = None

    def setup(self) -> None: pass
    def shutdown(self) -> None: pass
    def add_step_listener(self, listener: object) -> None: pass

    def reset(self, scene: Scene) -> None:
        self.scene = scene

    def observe(self) -> Scene:
        return self.scene

    def move(self, name: str, x: float, y: float, z: float | None = None) -> Scene:
        obj = self.scene.get(name)
        self.scene = self.scene.with_pose(name, (x, y, obj.size[2] / 2 if z is None else z))
        return self.scene

    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck:
        pos = np.array(positions, float).reshape(-1, 3)
        pos[:, 2] = task.scene.get(task.target).size[2] / 2
        half = np.array(task.scene.table_size) / 2
        reasons = []
        for p in pos:
            others = [o for o in task.scene if o.name != task.target]
            if self.blocked or any(np.hypot(*(p[:2] - o.position[:2])) < 0.10 for o in others):
                reasons.append(Reason.COLLISION)
            elif (np.abs(p[:2]) > half).any():
                reasons.append(Reason.OFF_TABLE)
            else:
                reasons.append(Reason.OK)
        return CandidateCheck(pos, reasons)

    def pick_and_place(self, target: str, position: Sequence[float]) -> ExecutionResult:
        self.executions.append((target, tuple(position)))
        if target not in self.scene:
            return ExecutionResult(False, "unknown_object")
        if self.fail_execution:
            reason, self.fail_execution = self.fail_execution, None
            return ExecutionResult(False, reason)
        x, y, z = (float(v) for v in position)
        self.scene = self.scene.with_pose(target, (x, y, z))
        return ExecutionResult(True, "ok", (x, y, z), 0.0)

    def arm_links(self) -> list[LinkPose]:
        return [LinkPose("base", (0.0, -0.45, 0.0), (0.0, 0.0, 0.0, 1.0))]

    def camera_image(self, width: int = 320, height: int = 240) -> np.ndarray | None:
        return np.zeros((height, width, 3), np.uint8)


@dataclass
class ListRecorder:
    """A Recorder that keeps what it was given, to check what the dialogue reports."""

    states: list[tuple[str, str, str]] = field(default_factory=list)
    utterances: list[tuple[str, str]] = field(default_factory=list)
    outcomes: list[Outcome] = field(default_factory=list)
    plans: list[PlanView] = field(default_factory=list)
    models: list[ModelView] = field(default_factory=list)
    scenes: int = 0
    audio: list[tuple[str, str, int]] = field(default_factory=list)
    demo_ends: list[str] = field(default_factory=list)

    def set_step(self, step: int) -> None: pass
    def log_state(self, source: str, dest: str, trigger: str) -> None: self.states.append((source, dest, trigger))
    def log_utterance(self, speaker: str, text: str) -> None: self.utterances.append((speaker, text))
    def log_outcome(self, outcome: Outcome) -> None: self.outcomes.append(outcome)
    def log_scene(self, scene: Scene, arm: list[LinkPose] | None = None, sim_time: float | None = None) -> None:
        self.scenes += 1
    def log_plan(self, plan: PlanView) -> None: self.plans.append(plan)
    def log_model(self, model: ModelView) -> None: self.models.append(model)
    def log_image(self, image: np.ndarray) -> None: pass
    def log_audio(self, speaker: str, text: str, pcm: np.ndarray) -> None: self.audio.append((speaker, text, len(pcm)))
    def log_demo_watch(self, t: float, moved: float, resting: float, carried: bool) -> None: pass
    def log_demo_end(self, t: float, text: str) -> None: self.demo_ends.append(text)
    def close(self) -> None: pass


def registry() -> RelationRegistry:
    return RelationRegistry()
