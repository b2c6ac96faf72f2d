"""The dialogue: a state machine over one person teaching one robot (paper §3.4 and §4.4).

An utterance is grounded (a question about the robot's knowledge, a command, a cue or an
error); a command is stored with the scene at that time and planned; a feasible plan is
executed, otherwise the robot asks to be shown; the cue after a demonstration turns
(scene at command time, relation, scene now) into a sample that updates the model.

The machine is data: `State` and `TRANSITIONS` below are the whole control flow, and
`spatial-teach diagram` draws them. Callbacks only talk to ports (agent.core.ports) and the
memory; this module never imports nlu, sim, spacy, pybullet or rerun. Every sentence
comes from templates/ through agent.dialogue.replies.
"""

from __future__ import annotations

import logging
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any, Callable, Iterator, Protocol

import numpy as np
from transitions import EventData, Machine

from agent.core.catalogue import lookup
from agent.dialogue.confirmation import answer
from agent.dialogue.meta import MetaRequest, describe, parse_meta, resolve_relation, unfit_relation_name
from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome
from agent.core.ports import ExecutionResult, NullRecorder, PlacementModel, Recorder, Simulator, Understander
from agent.core.relations import DEFAULT_RELATIONS, RelationSpec, slug
from agent.dialogue.replies import objects_phrase, plural, render
from agent.core.world import Demonstration, Scene, Task

if TYPE_CHECKING:
    from agent.memory.long_term import LongTermMemory
    from agent.memory.working import WorkingMemory

logger = logging.getLogger(__name__)


class State(str, Enum):
    IDLE = "idle"
    """Listening; nothing is pending (a correction of the last executed task is still welcome)."""
    UNDERSTAND = "understand"
    """Grounding an utterance: a question about what it knows, a command, a cue or an error."""
    COMMAND = "command"
    """Storing the grounded command with the scene snapshot at this time (relational-command segment)."""
    PLAN = "plan"
    """Sampling candidates from the relation's model and checking their feasibility."""
    EXECUTE = "execute"
    """The arm picks and places the target."""
    QUERY = "query"
    """Asking the person for a demonstration."""
    WAIT_FOR_CUE = "wait_for_cue"
    """Listening; a demonstration of the pending task is awaited."""
    UPDATE = "update"
    """The cue came: checking what moved, and learning the sample if the target did."""
    THANK = "thank"
    """Thanking for a demonstration that was learned."""
    CLARIFY = "clarify"
    """Answering an utterance that could not be acted on (an NLU error, a cue with no task)."""
    ANSWER = "answer"
    """Answering a question about its knowledge, or undoing / forgetting what it learned."""
    CONFIRM = "confirm"
    """Listening for yes or no: a heard command was read back before anything moves (issue 13)."""


LISTENING = frozenset({State.IDLE, State.WAIT_FOR_CUE, State.CONFIRM})
_PRIOR_IDS = frozenset(s.id for s in DEFAULT_RELATIONS)
MAX_RELATION_NAME = 40
"""Characters in a relation name taught at run time ("on the other side of" has 20)."""

# The whole control flow. Transitions sharing a trigger are tried in order; the first whose
# conditions hold is taken. Every state except the two listening ones fires its next trigger
# itself (queued), so one utterance runs the machine until it listens again.
TRANSITIONS: list[dict[str, Any]] = [
    {"trigger": "hear", "source": ["idle", "wait_for_cue"], "dest": "understand"},
    {"trigger": "grounded", "source": "understand", "dest": "answer", "conditions": "heard_meta"},
    # --- confirmation of heard commands (issue 13): one guarded way in, yes / no / anything else out
    {"trigger": "grounded", "source": "understand", "dest": "confirm", "conditions": ["heard_command", "needs_confirmation"]},
    {"trigger": "hear", "source": ["confirm"], "dest": "command", "conditions": "said_yes", "before": "_take_confirmed"},
    {"trigger": "hear", "source": ["confirm"], "dest": "wait_for_cue", "conditions": ["said_no", "awaiting_demo"],
     "after": "_say_cancelled"},
    {"trigger": "hear", "source": ["confirm"], "dest": "idle", "conditions": "said_no", "after": "_say_cancelled"},
    {"trigger": "hear", "source": ["confirm"], "dest": "understand"},
    # ---
    {"trigger": "grounded", "source": "understand", "dest": "command", "conditions": "heard_command"},
    {"trigger": "grounded", "source": "understand", "dest": "update", "conditions": ["heard_cue", "has_task"]},
    {"trigger": "grounded", "source": "understand", "dest": "clarify"},
    {"trigger": "stored", "source": "command", "dest": "plan"},
    {"trigger": "planned", "source": "plan", "dest": "execute", "conditions": "plan_ok"},
    {"trigger": "planned", "source": "plan", "dest": "query"},
    {"trigger": "executed", "source": "execute", "dest": "idle", "conditions": "execution_ok"},
    {"trigger": "executed", "source": "execute", "dest": "query"},
    {"trigger": "asked", "source": "query", "dest": "wait_for_cue"},
    {"trigger": "learned", "source": "update", "dest": "thank"},
    {"trigger": "rejected", "source": "update", "dest": "wait_for_cue"},
    {"trigger": "thanked", "source": "thank", "dest": "idle"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "wait_for_cue", "conditions": "awaiting_demo"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "idle"},
]


class PlanLike(Protocol):
    """What the dialogue reads of agent.model.placement.Plan."""

    status: str
    position: np.ndarray | None

    @property
    def ok(self) -> bool: ...


Planner = Callable[[Task, PlacementModel | None, Any, int, np.random.Generator], PlanLike]


@dataclass(frozen=True)
class DialogueConfig:
    candidates: int = 50
    """Placing candidates sampled per plan (paper §4.4: 50)."""
    move_tolerance: float = 5e-3
    """Metres an object must move to count as moved by the person."""


@dataclass
class PendingTask:
    """The latest command, for as long as a demonstration or correction of it may come."""

    command: GroundedCommand
    text: str
    t_command: int
    """Working-memory time of the scene when the command was given (the sample's initial scene)."""
    t_baseline: int
    """Scene a cue is compared with to see what the person moved (command time, or after execution)."""
    awaiting: bool = False
    """True once the robot asked to be shown; False after it executed the task itself."""


@dataclass
class _Turn:
    """Scratch state of one utterance while the machine runs through it."""

    text: str
    t: int = -1
    meta: MetaRequest | None = None
    outcome: Outcome | None = None
    task: Task | None = None
    plan: PlanLike | None = None
    result: ExecutionResult | None = None
    query: str = "no_model"
    query_fields: dict[str, object] = field(default_factory=dict)
    replies: list[str] = field(default_factory=list)
    heard: bool = False
    """Transcribed from speech rather than typed: a command is read back before it is acted on."""


@contextmanager
def _quiet(name: str) -> Iterator[None]:
    log = logging.getLogger(name)
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _unbound() -> RuntimeError:
    return RuntimeError("a trigger stub: the state machine binds it when the DialogueManager is built")


def _default_planner() -> Planner:
    from agent.model.placement import plan

    return plan  # type: ignore[return-value]


class DialogueManager:
    """One robot's side of the conversation; `respond(text)` runs one turn and returns the replies."""

    def __init__(
        self,
        *,
        understander: Understander,
        world: Simulator,
        memory: LongTermMemory,
        working: WorkingMemory | None = None,
        recorder: Recorder | None = None,
        rng: np.random.Generator | None = None,
        config: DialogueConfig = DialogueConfig(),
        planner: Planner | None = None,
        on_say: Callable[[str], None] | None = None,
    ) -> None:
        if working is None:
            from agent.memory.working import WorkingMemory

            working = WorkingMemory()
        self.understander = understander
        self.world = world
        self.memory = memory
        self.working = working
        self.recorder: Recorder = recorder or NullRecorder()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.config = config
        self.planner = planner or _default_planner()
        self.on_say = on_say
        self.pending: PendingTask | None = None
        self.last_target: str | None = None
        self._turn = _Turn("")
        self._unconfirmed: _Turn | None = None
        """The heard command read back and awaiting yes or no (state confirm)."""
        self.state: str
        with _quiet("transitions.core"):  # it warns about every convenience method model_override skips, by design
            self.machine = self._build_machine()

    def _build_machine(self) -> Machine:
        return Machine(
            model=self,
            states=[s.value for s in State],
            transitions=TRANSITIONS,
            initial=State.IDLE.value,
            auto_transitions=False,
            queued=True,
            send_event=True,
            after_state_change="_record_state",
            on_exception="_on_exception",
            model_override=True,  # bind the trigger stubs below, add nothing else to the model
        )

    # --- public --------------------------------------------------------------------------------

    @property
    def current(self) -> State:
        return State(self.state)

    def respond(self, text: str, *, heard: bool = False) -> list[str]:
        """Hear one utterance; run the machine until it listens again; the robot's replies.

        `heard`: the text is a recogniser's transcript, so a command is read back first.
        """
        if self.current not in LISTENING:
            raise RuntimeError(f"the dialogue is not listening (state {self.state})")
        self._turn = _Turn(text, heard=heard)
        self.recorder.log_utterance("person", text)
        self.hear()
        return list(self._turn.replies)

    def last_grounding(self) -> tuple[str, str | None]:
        """What the last utterance was understood as: (kind, relation | error code | meta intent)."""
        t = self._turn
        if t.meta is not None:
            return "meta", t.meta.intent
        match t.outcome:
            case GroundedCommand(relation=r):
                return "command", r
            case Cue(correction=c):
                return "cue", "correction" if c else None
            case NluError(error=e):
                return "error", e
        return "none", None

    def pending_task(self) -> Task | None:
        """The task a demonstration is awaited for, in the scene at command time."""
        if self.pending is None or not self.pending.awaiting:
            return None
        return self._task_of(self.pending)

    # --- triggers: stubs the machine replaces (model_override), so readers and type checkers see them

    def hear(self) -> bool: raise _unbound()
    def grounded(self) -> bool: raise _unbound()
    def stored(self) -> bool: raise _unbound()
    def planned(self) -> bool: raise _unbound()
    def executed(self) -> bool: raise _unbound()
    def asked(self) -> bool: raise _unbound()
    def learned(self) -> bool: raise _unbound()
    def rejected(self) -> bool: raise _unbound()
    def thanked(self) -> bool: raise _unbound()
    def resume(self) -> bool: raise _unbound()

    # --- conditions (pure predicates over the turn and the pending task) -----------------------

    def heard_meta(self, event: EventData) -> bool:
        return self._turn.meta is not None

    def heard_command(self, event: EventData) -> bool:
        return isinstance(self._turn.outcome, GroundedCommand)

    def heard_cue(self, event: EventData) -> bool:
        return isinstance(self._turn.outcome, Cue)

    def has_task(self, event: EventData) -> bool:
        return self.pending is not None

    def awaiting_demo(self, event: EventData) -> bool:
        return self.pending is not None and self.pending.awaiting

    def needs_confirmation(self, event: EventData) -> bool:
        return self._turn.heard

    def said_yes(self, event: EventData) -> bool:
        return answer(self._turn.text) == "yes"

    def said_no(self, event: EventData) -> bool:
        return answer(self._turn.text) == "no"

    def plan_ok(self, event: EventData) -> bool:
        return self._turn.plan is not None and self._turn.plan.ok

    def execution_ok(self, event: EventData) -> bool:
        return self._turn.result is not None and self._turn.result.ok

    # --- states --------------------------------------------------------------------------------

    def on_enter_understand(self, event: EventData) -> None:
        scene = self.world.observe()
        self._turn.t = self.working.observe(scene)
        self._turn.meta = parse_meta(self._turn.text)
        if self._turn.meta is None:
            outcome = self.understander.understand(self._turn.text, scene.names, context_target=self.last_target)
            self._turn.outcome = outcome
            self.recorder.log_outcome(outcome)
        self.grounded()

    def on_enter_confirm(self, event: EventData) -> None:
        command = self._turn.outcome
        assert isinstance(command, GroundedCommand)
        self._unconfirmed = self._turn
        self._say("confirm_command", **self._task_fields(command))

    def _take_confirmed(self, event: EventData) -> None:
        """A yes: the turn goes on with the command read back (its text and scene time)."""
        assert self._unconfirmed is not None
        u, self._unconfirmed = self._unconfirmed, None
        self._turn.text, self._turn.t, self._turn.outcome = u.text, u.t, u.outcome

    def _say_cancelled(self, event: EventData) -> None:
        self._unconfirmed = None
        self._say("confirm_cancelled")

    def on_enter_command(self, event: EventData) -> None:
        command = self._turn.outcome
        assert isinstance(command, GroundedCommand)
        if self.pending is not None and self.pending.awaiting:
            old = self.pending.command
            self._say("dropped_pending", **self._task_fields(old))
        self.working.set_command(command, self._turn.t)
        self.pending = PendingTask(command, self._turn.text, self._turn.t, self._turn.t)
        self.last_target = command.target
        self.stored()

    def on_enter_plan(self, event: EventData) -> None:
        assert self.pending is not None
        c = self.pending.command
        task = self._task_of(self.pending)
        model = self.memory.model(c.relation)
        plan = self.planner(task, model, self.world, self.config.candidates, self.rng)
        self.recorder.log_plan(task, plan, model)
        self._turn.task, self._turn.plan = task, plan
        self._turn.query = "no_model" if plan.status == "no_model" else "insufficient_model"
        self.planned()

    def on_enter_execute(self, event: EventData) -> None:
        assert self.pending is not None and self._turn.plan is not None and self._turn.plan.position is not None
        c = self.pending.command
        self._say("executing", **self._task_fields(c))
        result = self.world.pick_and_place(c.target, [float(v) for v in self._turn.plan.position])
        self._turn.result = result
        scene = self._observe_and_log()
        self.pending.t_baseline = self.working.observe(scene)
        if result.ok:
            self._say("done")
        else:
            self._turn.query = "execution_failed"
            self._turn.query_fields = {"target": c.target, "failure": self._failure_words(result.reason)}
        self.executed()

    def on_enter_query(self, event: EventData) -> None:
        assert self.pending is not None
        self.pending.awaiting = True
        fields = dict(self._turn.query_fields) or self._task_fields(self.pending.command)
        self._say(self._turn.query, **fields)
        self.asked()

    def on_enter_update(self, event: EventData) -> None:
        assert self.pending is not None
        c = self.pending.command
        now = self.world.observe()
        self.working.observe(now)
        moved = self.working.scene_at(self.pending.t_baseline).moved_objects(now, self.config.move_tolerance)
        if c.target not in moved:
            self.pending.awaiting = True
            if moved:
                self._say("wrong_object", moved=objects_phrase(moved), target=c.target)
            else:
                self._say("nothing_moved", target=c.target)
            self.rejected()
            return
        try:
            self.memory.add_demonstration(self._sample(self.working.scene_at(self.pending.t_command), now))
        except Exception as e:  # a full disk, a locked or vanished file: the update is one transaction
            logger.warning("could not store the demonstration of %s: %s", c.relation, e)
            logger.debug("store failure", exc_info=True)
            self.pending.awaiting = True
            self._say("store_failed", reason=str(e) or type(e).__name__)
            self.rejected()
            return
        self._log_model(c.relation)
        self.learned()

    def on_enter_thank(self, event: EventData) -> None:
        assert self.pending is not None
        self._say("thanks", word=self._word(self.pending.command.relation))
        self.pending = None
        self.working.clear_command()
        self.thanked()

    def on_enter_clarify(self, event: EventData) -> None:
        outcome = self._turn.outcome
        if isinstance(outcome, NluError):
            self._say_text(outcome.message)  # the NLU's own sentence, from its templates
            if outcome.error == "unknown_relation":
                self._say("new_relation_hint")
        else:
            self._say("no_task")
        self.resume()

    def on_enter_answer(self, event: EventData) -> None:
        meta = self._turn.meta
        assert meta is not None
        if meta.intent == "new_relation":
            self._answer_new_relation(meta.phrase or "", meta.references)
        else:
            {"what_do_you_know": self._answer_knowledge, "what_does_mean": self._answer_meaning,
             "undo": self._answer_undo, "forget": self._answer_forget}[meta.intent](meta.phrase)
        self.resume()

    # --- hooks ---------------------------------------------------------------------------------

    def _record_state(self, event: EventData) -> None:
        assert event.transition is not None
        self.recorder.log_state(event.transition.source, event.transition.dest, event.event.name)

    def _on_exception(self, event: EventData) -> None:
        """A bug: put the machine back to listening, so the session can go on, and raise it."""
        logger.debug("exception in state %s on %s", self.state, event.event.name)
        self.machine.set_state(State.IDLE.value)
        assert event.error is not None
        raise event.error

    # --- helpers -------------------------------------------------------------------------------

    def _say(self, key: str, **fields: object) -> None:
        self._say_text(render(key, **fields))

    def _say_text(self, text: str) -> None:
        self._turn.replies.append(text)
        self.recorder.log_utterance("robot", text)
        if self.on_say is not None:
            self.on_say(text)

    def _task_of(self, pending: PendingTask) -> Task:
        """The pending command as a task, in the scene at command time."""
        c = pending.command
        return Task(self.working.scene_at(pending.t_command), c.relation, c.target, c.references)

    def _spec(self, relation: str) -> RelationSpec:
        return self.memory.relations[relation]

    def _word(self, relation: str) -> str:
        """How the robot names a relation: "right" for right_of (as in the paper); a relation taught
        under a new name by its whole phrase ("next to"), since its short word may mean nothing alone."""
        spec = self._spec(relation)
        return spec.word if spec.id in _PRIOR_IDS else spec.phrase

    def _task_fields(self, c: GroundedCommand) -> dict[str, object]:
        spec = self._spec(c.relation)
        return {"target": c.target, "word": self._word(c.relation), "phrase": spec.phrase,
                "references": objects_phrase(c.references)}

    def _failure_words(self, reason: str) -> str:
        key = f"failure_{reason}"
        try:
            return render(key)
        except KeyError:
            return render("failure_other", reason=reason)

    def _observe_and_log(self) -> Scene:
        scene = self.world.observe()
        self.recorder.log_scene(scene, self.world.arm_links(), getattr(self.world, "sim_time", None))
        return scene

    def _sample(self, initial: Scene, now: Scene) -> Demonstration:
        """D = (scene at command time, relation, poses now of every object that moved since)."""
        assert self.pending is not None
        c = self.pending.command
        moved = initial.moved_objects(now, self.config.move_tolerance)
        final = {n: (now.get(n).position, now.get(n).orientation) for n in dict.fromkeys([c.target, *moved])}
        return Demonstration(id=self._next_demo_id(c.relation), relation=c.relation, target=c.target,
                             references=tuple(c.references), scene=initial, final=final, command=self.pending.text)

    def _next_demo_id(self, relation: str) -> str:
        """<relation>-<NNN>: deterministic, and unique among the stored demonstrations."""
        demos = self.memory.demonstrations()
        taken = {d.id for d in demos}
        k = sum(d.relation == relation for d in demos) + 1
        while f"{relation}-{k:03d}" in taken:
            k += 1
        return f"{relation}-{k:03d}"

    def _log_model(self, relation: str) -> None:
        params: dict[str, float] = {"demonstrations": float(self._n_demos(relation))}
        dist = self.memory.distribution(relation)
        if dist is not None and dist.n > 0:
            params |= dist.summary()
        self.recorder.log_model(relation, params)

    def _n_demos(self, relation: str) -> int:
        entry = self.memory.entry(relation)
        return entry.n_demonstrations if entry else 0

    # --- answers about its knowledge -------------------------------------------------------------

    def _answer_knowledge(self, phrase: str | None) -> None:
        learned = [e for e in self.memory.entries() if e.n_demonstrations > 0]
        if not learned:
            self._say("knows_nothing")
            return
        items = [render("knows_item", phrase=e.spec.phrase, n=e.n_demonstrations,
                        demonstrations=plural(e.n_demonstrations, "demonstration")) for e in learned]
        text = ", ".join(items[:-1]) + f" {render('and')} " + items[-1] if len(items) > 1 else items[0]
        self._say("knows", count=len(learned), relations=plural(len(learned), "relation"), items=text)

    def _relation_or_say(self, phrase: str | None) -> RelationSpec | None:
        spec = resolve_relation(phrase or "", self.memory.relations)
        if spec is None:
            known = ", ".join(f"'{s.phrase}'" for s in self.memory.relations)
            self._say("relation_unknown", phrase=phrase or "", known=known)
        return spec

    def _answer_meaning(self, phrase: str | None) -> None:
        spec = self._relation_or_say(phrase)
        if spec is None:
            return
        n = self._n_demos(spec.id)
        if n == 0:
            self._say("meaning_unknown", phrase=spec.phrase)
            return
        dist = self.memory.distribution(spec.id)
        summary = describe(spec, self.memory.demonstrations(spec.id), *(
            (dist.mu_phi, dist.kappa, float(dist.mean[0])) if dist is not None else (None, None, None)))
        self._say("meaning", phrase=spec.phrase, n=n, demonstrations=plural(n, "demonstration"), summary=summary)

    def _answer_undo(self, phrase: str | None) -> None:
        demo = self.memory.undo_last()
        if demo is None:
            self._say("nothing_to_undo")
            return
        spec = self._spec(demo.relation)
        self._log_model(demo.relation)
        n = self._n_demos(demo.relation)
        if n:
            self._say("undone", phrase=spec.phrase, n=n, demonstrations=plural(n, "demonstration"))
        else:
            self._say("undone_all", phrase=spec.phrase)

    def _answer_new_relation(self, phrase: str, references: int) -> None:
        """Add a relation under a new name to prior knowledge (persisted); the NLU shares the registry."""
        phrase = " ".join(phrase.split())
        refusal = self._relation_name_refusal(phrase)
        if refusal is not None:
            self._say(refusal, phrase=phrase)
            return
        known = resolve_relation(phrase, self.memory.relations)
        rid = slug(phrase)
        if known is not None or rid in self.memory.relations:
            self._say("relation_known", phrase=known.phrase if known else phrase)
            return
        self.memory.add_relation(RelationSpec(rid, phrase, references, references))
        self._say("new_relation", phrase=phrase,
                  example=render("new_relation_example_two" if references == 2 else "new_relation_example_one"))

    def _relation_name_refusal(self, phrase: str) -> str | None:
        """The reply key refusing `phrase` as a new relation's name, or None if it can be one.

        A name without letters, or an object's name (which the NLU would then read as the
        relation, so that object could never be commanded again), would be stored for good.
        """
        if not any(ch.isalpha() for ch in phrase):
            return "relation_name_empty"
        if len(phrase) > MAX_RELATION_NAME:
            return "relation_name_too_long"
        if phrase.lower() in {n.lower() for n in self.world.observe().names} or lookup(phrase) is not None:
            return "relation_name_is_object"
        if unfit_relation_name(phrase):
            return "relation_name_unfit"
        return None

    def _answer_forget(self, phrase: str | None) -> None:
        spec = self._relation_or_say(phrase)
        if spec is None:
            return
        n = self.memory.forget(spec.id)
        if n == 0:
            self._say("nothing_to_forget", phrase=spec.phrase)
            return
        self._log_model(spec.id)
        self._say("forgotten", phrase=spec.phrase, n=n, demonstrations=plural(n, "demonstration"))


def mermaid() -> str:
    """The state machine as a mermaid diagram (what `spatial-teach diagram` writes)."""
    from transitions.extensions import GraphMachine

    class _Drawing:
        pass

    model = _Drawing()
    GraphMachine(model=model, states=[s.value for s in State], transitions=TRANSITIONS, initial=State.IDLE.value,
                 auto_transitions=False, graph_engine="mermaid", show_conditions=True, title="spatial-teach dialogue")
    return str(model.get_graph().source)  # type: ignore[attr-defined]
