"""The dialogue: a state machine over one person teaching one robot (paper §3.4 and §4.4).

An utterance is grounded by the NLU (a request, a command, a cue or an error); a command is
stored with the scene at that time and planned; a feasible plan is executed, otherwise the
robot says why and asks to be shown; the cue after a valid demonstration turns (the scene at
the cue with the target where it started, relation, the target's pose now) into a sample that
updates the model. Four states last between turns (idle, wait_for_cue, done, confirm).

The machine is data: `State` and `TRANSITIONS` below are the whole control flow, and
`spatial-teach diagram` draws them. Callbacks only talk to ports (agent.core.ports) and the
memory; this module never imports nlu, sim, spacy, pybullet or rerun. Every sentence
comes from templates/ through agent.dialogue.replies.
"""

from __future__ import annotations

import copy
import logging
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Callable, Iterator, cast

import numpy as np
from transitions import EventData, Machine

from agent.core.catalogue import lookup
from agent.core.defaults import PAPER_CANDIDATES
from agent.core.errors import MemoryFileError
from agent.core.outcomes import Cue, GroundedCommand, NluError, Outcome, Request
from agent.core.ports import (ExecutionResult, NullRecorder, PlacementModel, PlanLike, Planner, Recorder, SearchedModel,
                              Simulator, Understander)
from agent.core.relations import RelationSpec, slug, stacks
from agent.core.world import Demonstration, Scene, Task, Vec3
from agent.dialogue.checking import holds, support, where_is, would_stand
from agent.dialogue.meta import borrowed_in_units, describe, learned_in_units, unfit_relation_name
from agent.dialogue.reasons import why_infeasible, why_untypical
from agent.dialogue.replies import counted, objects_phrase, plural, render, spoken_phrase
from agent.dialogue.validity import ValidityConfig, demonstration_problem
from agent.dialogue.views import model_view, plan_view
from agent.model import placement
from agent.model.transfer import transfer_of
from agent.memory.ports import Forgotten, Memory
from agent.memory.working import WorkingMemory

logger = logging.getLogger(__name__)


class State(str, Enum):
    # --- listening: the states that last between turns ---
    IDLE = "idle"
    """Listening; nothing is pending."""
    WAIT_FOR_CUE = "wait_for_cue"
    """Listening; the robot asked to be shown the pending task and awaits the cue."""
    DONE = "done"
    """Listening; the robot did the pending task itself, and a correction of it is welcome."""
    CONFIRM = "confirm"
    """Listening; the robot asked a yes/no question ("forget 'behind' — are you sure?", or a heard
    command read back: "You want the cup to the right of the plate?")."""
    # --- momentary: each runs once per utterance and fires its next trigger itself ---
    UNDERSTAND = "understand"
    """Grounding an utterance: a request, a command, a cue or an error."""
    COMMAND = "command"
    """Storing the grounded command with the scene snapshot at this time (relational-command segment)."""
    PLAN = "plan"
    """Sampling candidates from the relation's model and checking their feasibility."""
    EXECUTE = "execute"
    """The arm picks and places the target."""
    QUERY = "query"
    """Asking the person for a demonstration (saying why it cannot do the task itself)."""
    UPDATE = "update"
    """The cue came: checking the demonstration is valid, and learning the sample if it is."""
    THANK = "thank"
    """Thanking for a demonstration that was learned."""
    CLARIFY = "clarify"
    """Answering an utterance that could not be acted on (an NLU error, a cue with no task)."""
    ANSWER = "answer"
    """Answering a request: greetings, help, questions, undo, forget, cancel, yes/no, new relations."""


LISTENING = frozenset({State.IDLE, State.WAIT_FOR_CUE, State.DONE, State.CONFIRM})
_LISTENING = [s.value for s in State if s in LISTENING]
MAX_RELATION_NAME = 40
"""Characters in a relation name taught at run time ("on the other side of" has 20)."""
_ANSWERED_AROUND_A_QUESTION = frozenset({"greeting", "thanks", "help", "what_known", "what_means", "holds", "where_is",
                                         "where_would"})
"""Requests answered while "shall I learn it anyway?" stays open (it is asked again after them)."""

# The whole control flow. Transitions sharing a trigger are tried in order; the first whose
# conditions hold is taken. Every momentary state fires its next trigger itself (queued), so
# one utterance runs the machine until it listens again. Where a momentary state goes back to
# listening, `_Turn.after` (set from the state the utterance was heard in, and changed by
# cancel, forget and yes/no) says which listening state.
TRANSITIONS: list[dict[str, Any]] = [
    {"trigger": "hear", "source": _LISTENING, "dest": "understand"},
    {"trigger": "grounded", "source": "understand", "dest": "answer", "conditions": "heard_request"},
    {"trigger": "grounded", "source": "understand", "dest": "answer", "conditions": ["heard_command", "needs_confirmation"]},
    {"trigger": "grounded", "source": "understand", "dest": "command", "conditions": "heard_command"},
    {"trigger": "grounded", "source": "understand", "dest": "update", "conditions": ["heard_cue", "has_task"]},
    {"trigger": "grounded", "source": "understand", "dest": "clarify"},
    {"trigger": "saw_end", "source": "wait_for_cue", "dest": "update"},
    {"trigger": "wondered", "source": "wait_for_cue", "dest": "confirm"},
    {"trigger": "saw_end", "source": "confirm", "dest": "update"},  # "Like this?" answered by showing (cue optional)
    {"trigger": "wondered", "source": "confirm", "dest": "confirm"},
    {"trigger": "stored", "source": "command", "dest": "plan"},
    {"trigger": "planned", "source": "plan", "dest": "execute", "conditions": "plan_ok"},
    {"trigger": "planned", "source": "plan", "dest": "execute", "conditions": "placing_unsure"},
    {"trigger": "planned", "source": "plan", "dest": "query"},
    {"trigger": "executed", "source": "execute", "dest": "confirm", "conditions": ["execution_ok", "asking"]},
    {"trigger": "executed", "source": "execute", "dest": "command", "conditions": ["execution_ok", "more_tasks"]},
    {"trigger": "executed", "source": "execute", "dest": "done", "conditions": "execution_ok"},
    {"trigger": "executed", "source": "execute", "dest": "query"},
    {"trigger": "asked", "source": "query", "dest": "wait_for_cue"},
    {"trigger": "learned", "source": "update", "dest": "thank"},
    {"trigger": "doubted", "source": "update", "dest": "confirm"},
    {"trigger": "rejected", "source": "update", "dest": "done", "conditions": "back_to_done"},
    {"trigger": "rejected", "source": "update", "dest": "wait_for_cue"},
    {"trigger": "thanked", "source": "thank", "dest": "command", "conditions": "more_tasks"},
    {"trigger": "thanked", "source": "thank", "dest": "idle"},
    {"trigger": "resume", "source": "answer", "dest": "understand", "conditions": "carry_on"},
    {"trigger": "resume", "source": "answer", "dest": "update", "conditions": "end_confirmed"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "command", "conditions": ["more_tasks", "task_finished"]},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "confirm", "conditions": "asking"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "wait_for_cue", "conditions": "back_to_waiting"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "done", "conditions": "back_to_done"},
    {"trigger": "resume", "source": ["clarify", "answer"], "dest": "idle"},
]


@dataclass(frozen=True)
class DialogueConfig:
    candidates: int = PAPER_CANDIDATES
    """Placing candidates sampled per plan (paper §4.4: 50)."""
    move_tolerance: float = 5e-3
    """Metres an object must move to count as moved by the person."""
    validity: ValidityConfig = ValidityConfig()
    """What makes a demonstration fit to learn from (agent.dialogue.validity)."""
    confirmations: bool = False
    """Where unsure (`DialogueManager._unsure`), place the target and ask "Like this?" rather than
    asking to be shown; a yes is learned as a demonstration (issue 27, docs/dialogue.md)."""


@dataclass
class PendingTask:
    """The latest command, while the robot waits to be shown it (wait_for_cue) or to be corrected (done)."""

    command: GroundedCommand
    text: str
    t_command: int
    """Working-memory time of the scene when the command was given (where the target starts)."""
    t_baseline: int
    """Scene a cue is compared with to see what the person moved (command time, or after execution)."""
    guess_declined: bool = False
    """The person said no to the robot's "Like this?": the place then shown is expected to differ from
    what the robot believes, so it is not questioned again ("shall I learn it anyway?")."""


@dataclass(frozen=True)
class Placement:
    """One of the robot's own placements, as "put it back" takes it back: where the target stood before."""

    target: str
    position: Vec3
    """The target's centre before the robot moved it."""


@dataclass(frozen=True)
class Lesson:
    """One learning action of the person's, as undo takes it back: a demonstration (or correction), or a forget."""

    kind: str
    """"demonstration" | "forget" (a whole relation) | "forget_some" (some of its demonstrations)."""
    relation: str
    demonstrations: tuple[Demonstration, ...]
    forgotten: Forgotten | None = None
    """forget and forget_some: what the memory deleted, for `Memory.restore`."""


@dataclass(frozen=True)
class Question:
    """A yes/no question the robot asked; the answer runs `on_yes` (or not), then listening goes on in `resume`."""

    on_yes: Callable[[], None]
    on_no: Callable[[], None]
    dropped: Callable[[], None]
    """Said when the person goes on with something else instead of answering."""
    resume: State
    stays_open: Callable[[Outcome], bool] | None = None
    """Utterances answered while the question stays open (then `again` is said); None: every other utterance drops it."""
    again: Callable[[], None] = lambda: None
    """Asks the question again, after an utterance that left it open."""
    cancel: Callable[[], None] | None = None
    """What "cancel" does; None: the same as "no" (forget, undo). A question about the pending task drops the task."""
    shown: Callable[[], None] | None = None
    """With the cue optional, what the person showing the place instead of answering means ("Like this?":
    a no, and then the demonstration); None: the robot does not watch for a demonstration while it is open."""


@dataclass
class _Turn:
    """Scratch state of one utterance while the machine runs through it."""

    text: str
    source: State = State.IDLE
    """The listening state the utterance was heard in."""
    after: State = State.IDLE
    """The listening state to go back to once it is answered."""
    t: int = -1
    outcome: Outcome | None = None
    carry: str | None = None
    """An utterance to understand again after this one (a command held up by an unknown relation)."""
    heard: bool = False
    """The text is a recogniser's transcript (issue 13): a command in it is read back first."""
    confirmed: bool = False
    """The person said yes to the command read back: it is carried on without asking again."""
    end_confirmed: bool = False
    """The person said yes to "Is this where it goes?" (issue 26): learn as if the cue had been said."""
    kept: Question | None = None
    """The open question this utterance was answered around (asked again after the answer)."""
    task: Task | None = None
    plan: PlanLike | None = None
    result: ExecutionResult | None = None
    query: str = "no_model"
    query_fields: dict[str, object] = field(default_factory=dict)
    unsure: tuple[np.ndarray, str | None] | None = None
    """Where the robot places though unsure, and why it is unsure (it then asks "Like this?")."""
    replies: list[str] = field(default_factory=list)
    robot_moved: list[str] = field(default_factory=list)
    """What the robot itself picked up and put down in this turn (a task, "put it back")."""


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


class DialogueManager:
    """One robot's side of the conversation; `respond(text)` runs one turn and returns the replies."""

    def __init__(
        self,
        *,
        understander: Understander,
        world: Simulator,
        memory: Memory,
        working: WorkingMemory | None = None,
        recorder: Recorder | None = None,
        rng: np.random.Generator | None = None,
        config: DialogueConfig = DialogueConfig(),
        planner: Planner | None = None,
        on_say: Callable[[str], None] | None = None,
    ) -> None:
        if working is None:
            working = WorkingMemory()
        self.understander = understander
        self.world = world
        self.memory = memory
        self.working = working
        self.recorder: Recorder = recorder or NullRecorder()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.config = config
        self.planner: Planner = planner or placement.plan
        self.on_say = on_say
        self.pending: PendingTask | None = None
        self.question: Question | None = None
        self.lessons: list[Lesson] = []
        """The person's learning actions of this session, newest last: what undo takes back."""
        self.queue: list[GroundedCommand] = []
        """Tasks of the last command still to come after the pending one, in the order said (issue 30)."""
        self._queue_text = ""
        """The utterance the queue's tasks were said in (a demonstration of one is stored with it)."""
        self.placements: list[Placement] = []
        """The robot's own placements of this session, newest last: what "put it back" takes back."""
        self.ended = False
        """The person said goodbye: the chat ends, as /quit ends it."""
        self.last_target: str | None = None
        self._held_up: str | None = None
        """The last utterance if it named a relation the robot does not know (carried on once it is taught)."""
        self._turn = _Turn("")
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
        self._turn = _Turn(text, source=self.current, after=self.current, heard=heard)
        self.recorder.log_utterance("person", text)
        self.hear()
        return list(self._turn.replies)

    def last_grounding(self) -> tuple[str, str | None]:
        """What the last utterance was understood as: (kind, relation | error code | request)."""
        match self._turn.outcome:
            case GroundedCommand(relation=r):
                return "command", r
            case Cue(correction=c):
                return "cue", "correction" if c else None
            case Request(request=q):
                return "request", q
            case NluError(error=e):
                return "error", e
        return "none", None

    def pending_task(self) -> Task | None:
        """The task a demonstration is awaited for, in the scene now with the target where it started.

        A demonstration is read relative to the references as they stand when the cue is given;
        only the target's start (closer, farther, other side) is taken from command time. While
        "Like this?" is open a demonstration answers it too (`watching`), so the task is given then.
        """
        if self.pending is None or not (self._listening() is State.WAIT_FOR_CUE or self.watching()):
            return None
        c = self.pending.command
        return Task(self._demonstration_scene(self.world.observe()), c.relation, c.target, c.references)

    def moved_by_robot(self) -> list[str]:
        """What the robot itself moved in the last turn: no part of a person's demonstration (the watch's start)."""
        return list(self._turn.robot_moved)

    def watching(self) -> bool:
        """Does the robot watch for the end of a demonstration (cue optional, issue 26)? While it waits
        for one, and while its "Like this?" is open: a person may answer that by moving the object."""
        if self.pending is None:
            return False
        if self.current is State.CONFIRM:
            return self.question is not None and self.question.shown is not None
        return self.current is State.WAIT_FOR_CUE

    def demonstration_ended(self, doubt: str | None = None, others: tuple[str, ...] = ()) -> list[str]:
        """The robot saw the person finish showing the pending task, without a cue (issue 26); the replies.

        A sure end is learned as if the cue had been said; an uncertain one (`doubt`, from
        agent.dialogue.demo_end) asks "Is this where it goes?" first: yes learns, no keeps waiting.
        Shown while "Like this?" is open, it is the answer: a no, then this demonstration.
        Nothing happens unless the robot is watching (`watching`).
        """
        if not self.watching():
            return []
        assert self.pending is not None
        source = self.current
        # Shown while "Like this?" was open, that question is answered (a no): what follows is as from
        # waiting for the demonstration, also if the memory fails in it (the turn goes back there).
        self._turn = _Turn("", source=State.WAIT_FOR_CUE, after=State.WAIT_FOR_CUE)
        if source is State.CONFIRM:
            assert self.question is not None
            shown, self.question = self.question.shown, None
            assert shown is not None
            shown()
        if doubt is None:
            self.saw_end()
            return list(self._turn.replies)
        fields = self._task_fields(self.pending.command)

        def learn() -> None:
            self._turn.end_confirmed = True

        self.question = Question(on_yes=learn, on_no=lambda: self._say("end_not_yet", **fields), dropped=lambda: None,
                                 resume=State.WAIT_FOR_CUE, stays_open=_answered_around,
                                 again=lambda: self._say("end_again", **fields), cancel=self._cancel_task)
        self._say("end_doubt", **fields, why=render(f"end_why_{doubt}", **fields, others=objects_phrase(list(others))))
        self.wondered()
        return list(self._turn.replies)

    # --- triggers: stubs the machine replaces (model_override), so readers and type checkers see them

    def hear(self) -> bool: raise _unbound()
    def grounded(self) -> bool: raise _unbound()
    def stored(self) -> bool: raise _unbound()
    def planned(self) -> bool: raise _unbound()
    def executed(self) -> bool: raise _unbound()
    def asked(self) -> bool: raise _unbound()
    def learned(self) -> bool: raise _unbound()
    def rejected(self) -> bool: raise _unbound()
    def doubted(self) -> bool: raise _unbound()
    def thanked(self) -> bool: raise _unbound()
    def saw_end(self) -> bool: raise _unbound()
    def wondered(self) -> bool: raise _unbound()
    def resume(self) -> bool: raise _unbound()

    # --- conditions (pure predicates over the turn) ----------------------------------------------

    def heard_request(self, event: EventData) -> bool:
        return isinstance(self._turn.outcome, Request)

    def heard_command(self, event: EventData) -> bool:
        return isinstance(self._turn.outcome, GroundedCommand)

    def heard_cue(self, event: EventData) -> bool:
        return isinstance(self._turn.outcome, Cue)

    def has_task(self, event: EventData) -> bool:
        return self.pending is not None and self._turn.after in (State.WAIT_FOR_CUE, State.DONE)

    def needs_confirmation(self, event: EventData) -> bool:
        """A heard (not typed) command is read back before anything moves (issue 13)."""
        return self._turn.heard and not self._turn.confirmed

    def plan_ok(self, event: EventData) -> bool:
        return self._turn.plan is not None and self._turn.plan.ok

    def placing_unsure(self, event: EventData) -> bool:
        return self._turn.unsure is not None

    def execution_ok(self, event: EventData) -> bool:
        return self._turn.result is not None and self._turn.result.ok

    def more_tasks(self, event: EventData) -> bool:
        return bool(self.queue)

    def task_finished(self, event: EventData) -> bool:
        """Nothing is awaited for the pending task any more (done, learned or cancelled): the next may start."""
        return self._turn.after in (State.IDLE, State.DONE)

    def carry_on(self, event: EventData) -> bool:
        return self._turn.carry is not None

    def end_confirmed(self, event: EventData) -> bool:
        return self._turn.end_confirmed and self.pending is not None

    def asking(self, event: EventData) -> bool:
        return self._turn.after is State.CONFIRM

    def back_to_waiting(self, event: EventData) -> bool:
        return self._turn.after is State.WAIT_FOR_CUE

    def back_to_done(self, event: EventData) -> bool:
        return self._turn.after is State.DONE

    # --- states --------------------------------------------------------------------------------

    def on_enter_understand(self, event: EventData) -> None:
        turn = self._turn
        if turn.carry is not None:
            turn.text, turn.carry = turn.carry, None
        scene = self.world.observe()
        turn.t = self.working.observe(scene)
        outcome = self.understander.understand(turn.text, scene.names, context_target=self.last_target)
        turn.outcome = outcome
        self.recorder.log_outcome(outcome)
        held_up, self._held_up = self._held_up, None
        if isinstance(outcome, NluError) and outcome.error == "unknown_relation":
            self._held_up = turn.text
        elif isinstance(outcome, Request) and outcome.request == "new_relation":
            self._held_up = held_up
        if self.question is not None and not (isinstance(outcome, Request)
                                              and outcome.request in ("yes", "no", "cancel", "goodbye")):
            if self.question.stays_open is not None and self.question.stays_open(outcome):
                turn.kept = self.question
            else:
                question, self.question = self.question, None  # the person went on with something else
                question.dropped()
                turn.after = question.resume
        self.grounded()

    def on_enter_command(self, event: EventData) -> None:
        assert event.transition is not None
        if event.transition.source != State.UNDERSTAND.value:  # the task before is finished: the next one
            self._next_task()
            return
        command = self._turn.outcome
        assert isinstance(command, GroundedCommand)
        if self.pending is not None and self._turn.after is State.WAIT_FOR_CUE:
            self._say("dropped_pending", **self._task_fields(self.pending.command))
        if self.queue:
            self._say("dropped_queue", tasks=self._tasks_phrase(self.queue))
        tasks = command.tasks
        if len(tasks) > 1:  # what it understood, before anything moves
            self._say("tasks_understood", first=self._task_phrase(tasks[0]), rest=self._tasks_phrase(tasks[1:]))
        self.queue, self._queue_text = list(tasks[1:]), self._turn.text
        self.last_target = tasks[-1].target  # "it" in the next utterance: the object named last
        self._store(tasks[0], self._turn.t, several=len(tasks) > 1)

    def _next_task(self) -> None:
        """Start the next task of the queue, in the scene as it is now (after the task before)."""
        command = self.queue.pop(0)
        turn = self._turn
        turn.t = self.working.observe(self.world.observe())
        turn.task, turn.plan, turn.result, turn.unsure = None, None, None, None
        turn.query, turn.query_fields = "no_model", {}
        self._store(command, turn.t, several=True)

    def _store(self, command: GroundedCommand, t: int, several: bool) -> None:
        self.working.set_command(command, t)
        self.pending = PendingTask(command, self._queue_text, t, t)  # the utterance that asked for it
        if several:
            self.recorder.log_utterance("queue", render("queue_log", now=self._task_phrase(command),
                                                        rest=self._tasks_phrase(self.queue) or render("queue_log_last")))
        self.stored()

    def on_enter_plan(self, event: EventData) -> None:
        assert self.pending is not None
        c = self.pending.command
        task = self._task_of(self.pending)
        model = self.memory.model(c.relation)
        plan = self.planner(task, model, self.world, self.config.candidates, self.rng)
        if not isinstance(self.recorder, NullRecorder):  # drawing the model costs a little; nobody would see it
            self.recorder.log_plan(plan_view(task, plan, model))
        self._turn.task, self._turn.plan = task, plan
        if plan.ok and transfer_of(plan) is not None:
            self._say_borrowed(plan)
        if plan.status == "no_model":
            self._turn.query = "no_model"
        elif plan.status == "untypical" and model is not None and not _agrees(model, task):
            self._turn.query = "undecided"  # its demonstrations contradict each other, none outvoted
        elif plan.status == "untypical" and model is not None:
            key, fields = why_untypical(task, plan.candidates, plan.reasons, model.accepts(task, plan.candidates))
            self._turn.query = "untypical"
            self._turn.query_fields = self._task_fields(c) | {"why": render(key, **fields)}
        elif not plan.ok:
            key, fields = why_infeasible(task, plan.candidates, plan.reasons)
            self._turn.query = "insufficient_model"
            self._turn.query_fields = self._task_fields(c) | {"why": render(key, **fields)}
        self._turn.unsure = self._unsure(task, plan, model)
        self.planned()

    def _say_borrowed(self, plan: PlanLike) -> None:
        """Say that the plan comes from another relation's model ("I haven't been shown 'left of', but ...")."""
        link = transfer_of(plan)
        if link is not None:
            self._say("transferred", phrase=self._spec(link.relation).phrase, source=self._spec(link.source).phrase,
                      guess=render(f"transferred_{link.kind}"))

    def on_enter_execute(self, event: EventData) -> None:
        assert self.pending is not None and self._turn.plan is not None
        unsure = self._turn.unsure
        position = self._turn.plan.position if unsure is None else unsure[0]
        assert position is not None
        c = self.pending.command
        self._say("executing", **self._task_fields(c))
        result = self._pick_and_place(c.target, position)
        self._turn.result = result
        if result.ok:  # where it stood when the command was given: where "put it back" returns it
            before = self.working.scene_at(self.pending.t_command).get(c.target).position
            self.placements.append(Placement(c.target, cast(Vec3, tuple(float(v) for v in before))))
        scene = self._observe_and_log()
        self.pending.t_baseline = self.working.observe(scene)
        if result.ok and unsure is not None:
            self._ask_like_this(unsure[1])
        elif result.ok:
            self._say("done")
        else:
            self._turn.query = "execution_failed"
            self._turn.query_fields = {"target": c.target, "failure": self._failure_words(result.reason)}
        self.executed()

    def on_enter_query(self, event: EventData) -> None:
        assert self.pending is not None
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
            if moved:
                self._say("wrong_object", moved=objects_phrase(moved), target=c.target)
            else:
                self._say("nothing_moved", target=c.target)
            self.rejected()
            return
        if self._invalid(now):
            self.rejected()
            return
        sample = self._sample(now)
        if not self.pending.guess_declined and self._surprising(sample, now):
            self._ask_to_learn_anyway(sample)
            self.doubted()
            return
        if self._learn(sample):
            self.learned()
        else:
            self.rejected()

    def _learn(self, sample: Demonstration) -> bool:
        """Store the sample and update the model (one memory transaction); False, having said why, if it could not be stored."""
        try:
            demo, _ = self.memory.add_taught(sample)
        except MemoryFileError as e:  # a full disk, a locked or vanished file: the update is one transaction
            logger.warning("could not store the demonstration of %s: %s", sample.relation, e)
            logger.debug("store failure", exc_info=True)
            self._say("store_failed", reason=str(e) or type(e).__name__)
            return False
        self.lessons.append(Lesson("demonstration", sample.relation, (demo,)))
        self._log_model(sample.relation)
        return True

    def on_enter_thank(self, event: EventData) -> None:
        assert self.pending is not None
        self._say("thanks", phrase=self._spoken(self.pending.command.relation))
        self._drop_pending()
        self.thanked()

    def on_enter_clarify(self, event: EventData) -> None:
        outcome = self._turn.outcome
        if isinstance(outcome, NluError):
            self._say_text(outcome.message)  # the NLU's own sentence, from its templates
            if outcome.error == "unknown_relation":
                self._say("new_relation_hint")
        else:
            self._say("no_task")
        self._ask_again()
        self.resume()

    def on_enter_answer(self, event: EventData) -> None:
        request = self._turn.outcome
        if isinstance(request, GroundedCommand):
            self._read_back(request)
            self.resume()
            return
        assert isinstance(request, Request)
        handler = getattr(self, f"_answer_{request.request}", None)
        if handler is None:  # a request a newer NLU knows and this dialogue does not
            self._say("request_unknown")
        else:
            handler(request)
        self._ask_again()
        self.resume()

    # --- hooks ---------------------------------------------------------------------------------

    def _record_state(self, event: EventData) -> None:
        assert event.transition is not None and event.transition.dest is not None  # no internal transitions
        self.recorder.log_state(event.transition.source, event.transition.dest, event.event.name)

    def _on_exception(self, event: EventData) -> None:
        """A memory that cannot be read just now (locked by another program, gone): said, and the turn
        is as if unsaid, the state it was heard in kept. Anything else is a bug: the machine goes back
        to listening, so the session can go on, and it is raised."""
        logger.debug("exception in state %s on %s", self.state, event.event.name)
        if isinstance(event.error, MemoryFileError):
            self.machine.set_state(self._turn.source.value)
            self._say("memory_unavailable", reason=str(event.error))
            return
        self.machine.set_state(State.IDLE.value)
        self.pending, self.question, self.queue = None, None, []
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

    def _listening(self) -> State:
        """The listening state the dialogue is in, seen through an open question."""
        if self.current is State.CONFIRM and self.question is not None:
            return self.question.resume
        return self.current

    def _drop_pending(self) -> None:
        self.pending = None
        self.working.clear_command()

    def _task_of(self, pending: PendingTask) -> Task:
        """The pending command as a task, in the scene at command time (what the planner plans in)."""
        c = pending.command
        return Task(self.working.scene_at(pending.t_command), c.relation, c.target, c.references, c.degree)

    def _demonstration_scene(self, now: Scene) -> Scene:
        """The scene a demonstration is read in: everything as it stands now, the target where it started."""
        assert self.pending is not None
        start = self.working.scene_at(self.pending.t_command).get(self.pending.command.target)
        return now.with_pose(start.name, start.position, start.orientation)

    def _spec(self, relation: str) -> RelationSpec:
        return self.memory.relations[relation]

    def _spoken(self, relation: str) -> str:
        """How the robot says a relation: as the phrase a person would ("to the right of", "on top of")."""
        return spoken_phrase(self._spec(relation))

    def _task_fields(self, c: GroundedCommand) -> dict[str, object]:
        return {"target": c.target, "phrase": self._spoken(c.relation), "references": objects_phrase(c.references)}

    def _task_phrase(self, c: GroundedCommand) -> str:
        """"the cup to the left of the plate": one task, as the robot says it."""
        return render("task_phrase", **self._task_fields(c))

    def _tasks_phrase(self, tasks: list[GroundedCommand] | tuple[GroundedCommand, ...]) -> str:
        """"the fork behind the plate, then the knife next to the spoon": tasks in the order they come."""
        return render("tasks_then").join(self._task_phrase(c) for c in tasks)

    def _failure_words(self, reason: str) -> str:
        key = f"failure_{reason}"
        try:
            return render(key)
        except KeyError:
            return render("failure_other", reason=reason)

    def _observe_and_log(self) -> Scene:
        scene = self.world.observe()
        self.recorder.log_scene(scene, self.world.arm_links(), self.world.sim_time)
        return scene

    def _sample(self, now: Scene) -> Demonstration:
        """D = (scene at the cue with the target where it started, relation, the target's pose now)."""
        assert self.pending is not None
        c = self.pending.command
        target = now.get(c.target)
        # The memory gives the id (<relation>-<NNN>) in the transaction that stores it (add_taught).
        return Demonstration(id=f"{c.relation}-new", relation=c.relation, target=c.target,
                             references=tuple(c.references), scene=self._demonstration_scene(now),
                             final={c.target: (target.position, target.orientation)}, command=self.pending.text)

    def _log_model(self, relation: str) -> None:
        if not isinstance(self.recorder, NullRecorder):
            self.recorder.log_model(model_view(self.memory, relation))

    def _n_demos(self, relation: str) -> int:
        entry = self.memory.entry(relation)
        return entry.n_demonstrations if entry else 0

    def _demonstrations_phrase(self, n: int) -> str:
        return counted(n, "demonstration")

    def _read_back(self, command: GroundedCommand) -> None:
        """Ask "You want the cup to the right of the plate?"; a yes carries the heard command on."""
        text = self._turn.text

        def go_on() -> None:
            self._turn.carry, self._turn.confirmed = text, True

        self.question = Question(on_yes=go_on, on_no=lambda: self._say("confirm_cancelled"),
                                 dropped=lambda: None, resume=self._turn.after)
        self._turn.after = State.CONFIRM
        if command.then:  # the whole queue, in order
            self._say("confirm_tasks", tasks=self._tasks_phrase(command.tasks))
        else:
            self._say("confirm_command", **self._task_fields(command))

    # --- answers to requests (one method per formats.md request) -------------------------------

    def _answer_greeting(self, request: Request) -> None:
        self._say("greeting")
        self._remind()

    def _answer_thanks(self, request: Request) -> None:
        self._say("you_are_welcome")
        self._remind()

    def _answer_help(self, request: Request) -> None:
        self._say("help")
        self._remind()

    def _remind(self) -> None:
        if self.pending is not None and self._turn.after is State.WAIT_FOR_CUE:
            self._say("still_waiting", **self._task_fields(self.pending.command))

    def _answer_cancel(self, request: Request) -> None:
        if self.question is not None:
            question, self.question = self.question, None
            self._turn.after = question.resume
            (question.cancel or question.on_no)()
        elif self.pending is not None and self._turn.after is State.WAIT_FOR_CUE:
            self._cancel_task()
        else:
            self._say("nothing_to_cancel")

    def _cancel_task(self, key: str = "cancelled") -> None:
        """"Cancel": the robot stops waiting for (or asking about) the pending task, and learns nothing
        of it; `key` says so ("like_this_cancelled": the target it placed and asked about stays)."""
        assert self.pending is not None
        self._say(key, **self._task_fields(self.pending.command))
        self._drop_pending()
        self._turn.after = State.IDLE
        if self.queue:  # the next task starts once this answer is given (resume -> command)
            self._say("tasks_left", tasks=self._tasks_phrase(self.queue))

    def _answer_yes(self, request: Request) -> None:
        self._answer_question(yes=True)

    def _answer_no(self, request: Request) -> None:
        self._answer_question(yes=False)

    def _answer_question(self, yes: bool) -> None:
        if self.question is None:
            self._say("no_question")
            self._remind()
            return
        question, self.question = self.question, None
        self._turn.after = question.resume
        (question.on_yes if yes else question.on_no)()

    def _answer_what_known(self, request: Request) -> None:
        learned = [e for e in self.memory.entries() if e.n_demonstrations > 0]
        if not learned:
            self._say("knows_nothing")
            return
        items = [render("knows_item", phrase=spoken_phrase(e.spec), demonstrations=self._demonstrations_phrase(e.n_demonstrations))
                 for e in learned]
        self._say("knows", count=len(learned), relations=plural(len(learned), "relation"), items=_listed(items))
        borrowed = [render("knows_borrowed_item", phrase=e.spec.phrase, source=source) for e in self.memory.entries()
                    if e.n_demonstrations == 0 and (source := self._borrowed_source(e.spec.id)) is not None]
        if borrowed:  # issue 27: what it would act on without being shown, said as such
            self._say("knows_borrowed", items=_listed(borrowed))

    def _answer_what_means(self, request: Request) -> None:
        spec = self.memory.relations.get(request.relation) if request.relation else None
        if spec is not None and self._n_demos(spec.id) == 0 and self._answer_borrowed_meaning(spec):
            return
        learned = self._learned_or_say(request.relation, "meaning_unknown")
        if learned is None:
            return
        spec, n = learned
        m = learned_in_units(self.memory, spec.id)
        summary = describe(m) if m is not None else ""
        source = m.prior_from if m is not None else None  # a borrowed prior still counts: said, as it is placed by
        self._say("meaning" if source is None else "meaning_blended", phrase=spoken_phrase(spec),
                  demonstrations=self._demonstrations_phrase(n), summary=summary,
                  source=self._spec(source).phrase if source is not None else "")

    def _answer_borrowed_meaning(self, spec: RelationSpec) -> bool:
        """What a relation the robot has not been shown means, by the model it would borrow (issue
        27): said as borrowed, as when it acts on it. False: it has none to borrow (not said)."""
        borrowed = borrowed_in_units(self.memory, spec.id)
        if borrowed is None:
            return False
        link, m = borrowed
        self._say("meaning_borrowed", phrase=spec.phrase, source=self._spec(link.source).phrase,
                  guess=render(f"transferred_{link.kind}"), summary=describe(m) if m is not None else "")
        return True

    def _answer_holds(self, request: Request) -> None:
        spec = self._relation_or_say(request.relation)
        if spec is None or request.target is None:
            return
        fields = {"target": request.target, "phrase": spoken_phrase(spec), "references": objects_phrase(request.references)}
        model = self.memory.model(spec.id)
        demos = self.memory.demonstrations(spec.id)
        link = transfer_of(model)
        if link is not None:  # never shown, but it places by a borrowed model: it judges by that one too, and says so
            demos = self.memory.demonstrations(link.source)
            fields |= {"short": spec.phrase, "source": self._spec(link.source).phrase}
        if model is None or not demos:
            self._say("holds_unknown", **fields)
            return
        now = self.world.observe()
        task = Task(now, spec.id, request.target, tuple(request.references))
        verdict = holds(model, task, demos, start=self._start_of(request.target, now))
        borrowed = "_borrowed" if link is not None else ""
        if verdict is None:
            self._say("holds_borrowed_unsure" if link is not None else "holds_too_few", **fields)
        elif not verdict and not _agrees(model, task):
            self._say("holds_borrowed_unsure" if link is not None else "holds_undecided", **fields)
        else:
            self._say(("holds_yes" if verdict else "holds_no") + borrowed, **fields)

    def _pick_and_place(self, name: str, position: np.ndarray) -> ExecutionResult:
        """The arm moves `name` there; the turn remembers that the robot moved it."""
        self._turn.robot_moved.append(name)
        return self.world.pick_and_place(name, [float(v) for v in position])

    def _start_of(self, name: str, now: Scene) -> np.ndarray | None:
        """Where `name` stood before it was last moved (the working memory's snapshots), or None if it never moved."""
        for t in range(self._turn.t - 1, -1, -1):
            before = self.working.scene_at(t)
            if name in before and name in before.moved_objects(now, self.config.move_tolerance):
                return before.position(name)
        return None

    def _answer_where_is(self, request: Request) -> None:
        if request.target is None or request.target not in self.world.observe():
            self._say("where_unknown", target=request.target or "")
            return
        key, fields = where_is(self.world.observe(), request.target)
        self._say(key, **fields)

    def _answer_where_would(self, request: Request) -> None:
        """"Where would you put the cup left of the plate?": the plan the robot would make now, said;
        nothing moves, no task is kept. Planned with a copy of the session's generator, so that the
        same command said next, the scene unchanged, places where this said."""
        spec = self._relation_or_say(request.relation)
        if spec is None or request.target is None:
            return
        now = self.world.observe()
        if request.target not in now or any(r not in now for r in request.references):
            self._say("where_unknown", target=request.target if request.target not in now else
                      next(r for r in request.references if r not in now))
            return
        self.last_target = request.target  # "put it there" next is about the object just asked about
        task = Task(now, spec.id, request.target, tuple(request.references), request.degree)
        model = self.memory.model(spec.id)
        plan = self.planner(task, model, self.world, self.config.candidates, copy.deepcopy(self.rng))
        if not isinstance(self.recorder, NullRecorder):
            self.recorder.log_plan(plan_view(task, plan, model, hypothetical=True))
        fields = {"target": request.target, "phrase": spoken_phrase(spec), "references": objects_phrase(request.references)}
        if plan.status == "no_model" or model is None:
            self._say("would_unknown_waiting" if self._waiting_for(task) else "would_unknown", **fields)
        elif plan.ok and plan.position is not None:
            self._say_borrowed(plan)
            key, place = would_stand(now, request.target, plan.position, request.references)
            self._say(key, **place)
        elif plan.status == "untypical" and not _agrees(model, task):
            self._say("would_undecided", **fields)
        elif plan.status == "untypical":
            key, why = why_untypical(task, plan.candidates, plan.reasons, model.accepts(task, plan.candidates))
            unsure = self._unsure(task, plan, model)
            stand = would_stand(now, request.target, unsure[0], request.references) if unsure is not None else None
            if stand is not None and stand[0] == "would_near":
                self._say("would_tentative", why=render(key, **why), **stand[1])
            else:
                self._say("would_untypical", why=render(key, **why), **fields)
        else:
            key, why = why_infeasible(task, plan.candidates, plan.reasons)
            self._say("would_insufficient", why=render(key, **why))

    def _waiting_for(self, task: Task) -> bool:
        """The robot waits to be shown this very task (asked about it then, it says so, not "say: put ...")."""
        c = self.pending.command if self.pending is not None else None
        return c is not None and self._turn.after is State.WAIT_FOR_CUE and \
            (c.target, c.relation, tuple(c.references)) == (task.target, task.relation, tuple(task.references))

    def _answer_put_back(self, request: Request) -> None:
        """"Put it back": the robot's own last placement is undone in the world, through the same port
        and feasibility check the placing uses. Not a lesson: the memory is untouched."""
        if not self.placements:
            self._say("put_back_nothing")
            return
        placement = self.placements[-1]
        now = self.world.observe()
        if placement.target not in now:
            self.placements.pop()
            self._say("put_back_nothing")
            return
        # Where it stood on another object (the tray), it goes back on top of that one; otherwise a
        # relation no record has: it rests on the table, not on a reference (agent.core.relations.stacks).
        under = support(now.with_pose(placement.target, placement.position), placement.target)
        stacked = next((spec.id for spec in self.memory.relations if stacks(spec.id)), None)
        if under is not None and stacked is not None:
            task = Task(now, stacked, placement.target, (under,))
        else:
            task = Task(now, "put_back", placement.target, ())
        check = self.world.check(task, np.array([placement.position], float))
        if not check.feasible[0]:
            _, fields = why_infeasible(task, check.positions, check.reasons)  # for a collision: the object in the way
            self._say("put_back_blocked", target=placement.target, why=render(f"put_back_{check.reasons[0].value}", **fields))
            return
        result = self._pick_and_place(placement.target, check.positions[0])
        self._observe_and_log()
        if not result.ok:
            self._say("put_back_failed", target=placement.target, failure=self._failure_words(result.reason))
            return
        self.placements.pop()
        self._say("put_back_done", target=placement.target)
        if self.pending is not None and self._turn.after is State.DONE and self.pending.command.target == placement.target:
            self._drop_pending()  # the placement a correction would refer to is gone
            self._turn.after = State.IDLE

    def _answer_goodbye(self, request: Request) -> None:
        """"Bye": the chat ends as /quit ends it, whatever was open; nothing is learned or forgotten."""
        if self.question is not None:
            self._turn.after, self.question = self.question.resume, None
        self.ended = True
        self._say("goodbye")

    def _answer_undo(self, request: Request) -> None:
        if self._turn.heard:  # a misheard "undo" must not take a lesson back unasked (issue 13)
            self._ask_before_undo()
        else:
            self._undo()

    def _ask_before_undo(self) -> None:
        """Say what undo would take back and wait for yes or no; nothing to take back is said at once."""
        if self.lessons:
            lesson = self.lessons[-1]
            relation, kind = lesson.relation, lesson.kind
        else:
            demo = self.memory.newest()  # a demonstration from an earlier session
            if demo is None:
                self._say("nothing_to_undo")
                return
            relation, kind = demo.relation, "demonstration"
        fields: dict[str, object] = {"phrase": self._spoken(relation)}
        kept, sure = {"forget": ("undo_kept_forgotten", "undo_sure_forget"),
                      "forget_some": ("undo_kept_some", "undo_sure_some")}.get(kind, ("undo_kept", "undo_sure"))
        if kind == "forget_some":
            fields["demonstrations"] = self._demonstrations_phrase(len(self.lessons[-1].demonstrations))
        self.question = Question(on_yes=self._undo, on_no=lambda: self._say(kept, **fields),
                                 dropped=lambda: self._say(kept, **fields), resume=self._turn.after)
        self._turn.after = State.CONFIRM
        self._say(sure, **fields)

    def _undo(self) -> None:
        if not self.lessons:
            demo = self.memory.undo_last()  # a demonstration from an earlier session
            if demo is None:
                self._say("nothing_to_undo")
            else:
                self._say_undone(demo.relation)
            return
        lesson = self.lessons.pop()
        if lesson.kind == "forget_some":
            self._restore(lesson)
            return
        if lesson.kind == "forget":
            assert lesson.forgotten is not None
            try:  # refused, nothing changed, if another session taught the relation again meanwhile
                self.memory.restore(lesson.forgotten)
            except (MemoryFileError, ValueError) as e:
                self._say("memory_unchanged", reason=str(e) or type(e).__name__)
                return
            self._log_model(lesson.relation)
            self._say("unforgotten", phrase=self._spoken(lesson.relation),
                      demonstrations=self._demonstrations_phrase(len(lesson.demonstrations)))
            return
        # By id: the newest sample of the relation may be another session's lesson, not this one.
        demo = self.memory.remove(lesson.demonstrations[-1].id, expected=lesson.demonstrations[-1])
        if demo is None:
            self._say("undo_gone", phrase=self._spoken(lesson.relation), id=lesson.demonstrations[-1].id)
            return
        self._say_undone(lesson.relation)

    def _say_undone(self, relation: str) -> None:
        self._log_model(relation)
        n = self._n_demos(relation)
        source = self._borrowed_source(relation) if n == 0 else None
        if n:
            self._say("undone", phrase=self._spoken(relation), demonstrations=self._demonstrations_phrase(n))
        elif source is not None:  # not "I don't know what it means" of a relation it would act on by a borrowed model
            self._say("undone_all_borrowed", phrase=self._spoken(relation), source=source)
        else:
            self._say("undone_all", phrase=self._spoken(relation))

    def _borrowed_source(self, relation: str) -> str | None:
        """The phrase of the relation whose model a relation without demonstrations borrows (issue 27); None if none."""
        link = transfer_of(self.memory.model(relation))
        return self._spec(link.source).phrase if link is not None else None

    def _answer_forget(self, request: Request) -> None:
        if request.count is not None:  # "that one was wrong", "forget the last two demonstrations of left of"
            self._forget_newest(request)
            return
        if request.relation is None:  # "forget that": the last demonstration
            self._answer_undo(request)
            return
        learned = self._learned_or_say(request.relation, "nothing_to_forget")
        if learned is None:
            return
        spec, n = learned
        fields = {"phrase": spoken_phrase(spec), "demonstrations": self._demonstrations_phrase(n)}

        def forget() -> None:
            forgotten = self.memory.forget_returning(spec.id)
            if not forgotten.demonstrations:  # another session forgot or reset it while the question was open
                self._say("nothing_to_forget", phrase=fields["phrase"])
                return
            self.lessons.append(Lesson("forget", spec.id, forgotten.demonstrations, forgotten))
            self._log_model(spec.id)
            self._say("forgotten", phrase=fields["phrase"],
                      demonstrations=self._demonstrations_phrase(len(forgotten.demonstrations)))

        self.question = Question(on_yes=forget, on_no=lambda: self._say("kept", **fields),
                                 dropped=lambda: self._say("kept", **fields), resume=self._turn.after)
        self._turn.after = State.CONFIRM
        self._say("forget_sure", **fields)

    # --- a surprising demonstration, and taking demonstrations back (issue 25) ------------------

    def _surprising(self, sample: Demonstration, now: Scene) -> bool:
        """Is the demonstration outside what the robot has learned (`holds` says no, from two demonstrations on)?

        Judged with the target where the person put it, in the scene as it stands, and the
        relations measured from where the target started (closer, farther, other side; the
        azimuth of close to) from its start in the demonstration's own scene.
        """
        try:
            model = self.memory.model(sample.relation)
            demos = self.memory.demonstrations(sample.relation)
        except MemoryFileError:  # the store is gone: storing the sample will fail and say so
            return False
        if model is None or len(demos) < 2:
            return False
        task = Task(now, sample.relation, sample.target, sample.references)
        return holds(model, task, demos, start=sample.scene.position(sample.target)) is False

    def _ask_to_learn_anyway(self, sample: Demonstration) -> None:
        """"That is not where I would have put it ... shall I learn it anyway?": yes learns it, no keeps the task pending."""
        assert self.pending is not None
        fields = self._task_fields(self.pending.command)
        resume = self._turn.after

        def learn() -> None:
            if self._learn(sample):
                self._say("thanks", phrase=fields["phrase"])
                self._drop_pending()
                self._turn.after = State.IDLE

        def decline() -> None:
            self._say("surprise_not_learned", **fields)

        self.question = Question(on_yes=learn, on_no=decline, dropped=lambda: self._say("surprise_dropped", **fields),
                                 resume=resume, stays_open=_answered_around,
                                 again=lambda: self._say("surprise_again", **fields), cancel=self._cancel_task)
        self._say("surprising", **fields)

    # --- "Like this?": placing where unsure, and asking (issue 27) ------------------------------

    def _unsure(self, task: Task, plan: PlanLike, model: PlacementModel | None) -> tuple[np.ndarray, str | None] | None:
        """Where to place and ask "Like this?" instead of asking to be shown, and why the robot is
        unsure; None: ask to be shown (or act, on a plan that is ok). The one place that decides it.

        Unsure: the plan comes from a model borrowed from a related relation (why: None, for the
        robot said so before acting), or a feasible place exists but none the model accepts (an
        "untypical" plan; its densest feasible candidate is placed). Any other plan that is ok is
        acted on without asking. Off unless `DialogueConfig.confirmations`.
        """
        if not self.config.confirmations or model is None:
            return None
        position = placement.asked_position(plan)
        if position is None:
            return None
        if plan.ok:
            return position, None
        key, fields = why_untypical(task, plan.candidates, plan.reasons, model.accepts(task, plan.candidates))
        return position, render(key, **fields)

    def _ask_like_this(self, why: str | None) -> None:
        """The target stands where the robot was unsure: "Like this?". Yes learns it as a demonstration;
        no asks to be shown (the target stays where the robot put it); anything else leaves it placed (done)."""
        assert self.pending is not None
        fields = self._task_fields(self.pending.command)

        def accept() -> None:
            learned = self._learn_placement()
            if learned is True:
                self._say("like_this_learned", phrase=fields["phrase"])
                self._drop_pending()
                self._turn.after = State.IDLE
            elif learned is None:  # it could not be stored (said why): the question stays, to be answered again
                self.question = question
                self._turn.after = State.CONFIRM
                self._say("like_this_again", **fields)

        def show_me() -> None:
            assert self.pending is not None
            self.pending.guess_declined = True
            self._say("like_this_show_me_moved" if self._moved_since_placed(self.world.observe()) else "like_this_show_me", **fields)
            self._turn.after = State.WAIT_FOR_CUE

        def cancel() -> None:  # the target stays as it is: where the robot put it, unless the person has moved it since
            assert self.pending is not None
            moved = self.pending.command.target in self._moved_since_placed(self.world.observe())
            self._cancel_task("like_this_cancelled_moved" if moved else "like_this_cancelled")

        def shown() -> None:  # (cue optional) moved and put down instead of an answer: no, and here
            assert self.pending is not None
            self.pending.guess_declined = True

        question = Question(on_yes=accept, on_no=show_me, dropped=lambda: self._say("like_this_dropped", **fields),
                            resume=State.DONE, stays_open=_answered_around,
                            again=lambda: self._say("like_this_again", **fields),
                            cancel=cancel, shown=shown)
        self.question = question
        self._turn.after = State.CONFIRM
        if why is None:  # a borrowed model: the robot said so before it acted
            self._say("like_this_borrowed")
        else:
            self._say("like_this", why=why, **fields)

    def _learn_placement(self) -> bool | None:
        """The person accepted the robot's placement: learn the scene as it stands, as a demonstration.
        True: learned; False: refused, having said why (the task waits for the cue); None: it could not
        be stored (said why).

        Refused if anything moved since the robot put the target down: then the yes is not about the
        robot's placement, and what the person did is taken through the cue like any demonstration.
        The validity check applies (a reference the arm knocked over is not learned); the surprise
        check does not: the person has just said that it is right.
        """
        assert self.pending is not None
        now = self.world.observe()
        moved = self._moved_since_placed(now)
        if moved:
            target = self.pending.command.target
            self._say("like_this_moved_target" if moved == [target] else "like_this_moved", moved=objects_phrase(moved),
                      **self._task_fields(self.pending.command))
            self._turn.after = State.WAIT_FOR_CUE
            return False
        if self._invalid(now):
            return False
        return True if self._learn(self._sample(now)) else None

    def _moved_since_placed(self, now: Scene) -> list[str]:
        """The objects moved in `now` since the robot put the target down (the pending task's baseline)."""
        assert self.pending is not None
        return self.working.scene_at(self.pending.t_baseline).moved_objects(now, self.config.move_tolerance)

    def _invalid(self, now: Scene) -> bool:
        """Is the scene `now` no valid demonstration of the pending command? Then the robot has said
        what is wrong and asked to be shown again (the task waits for the cue)."""
        assert self.pending is not None
        c = self.pending.command
        start = self.working.scene_at(self.pending.t_command)
        problem = demonstration_problem(start, now, c.relation, c.target, tuple(c.references), self.config.validity)
        if problem is None:
            return False
        self._say(problem.key, **problem.fields)
        self._say("show_again", **self._task_fields(c))
        self._turn.after = State.WAIT_FOR_CUE
        return True

    def _ask_again(self) -> None:
        """After an answer given while a question stays open, ask it again."""
        if self._turn.kept is not None and self.question is self._turn.kept:
            self.question.again()

    def _forget_newest(self, request: Request) -> None:
        """Forget the newest demonstrations: of a relation ("the last two of left of"), or the one just given."""
        if request.relation is None:
            self._forget_just_given()
            return
        learned = self._learned_or_say(request.relation, "nothing_to_forget")
        if learned is None:
            return
        spec, n = learned
        count = request.count or 1
        if count > n:
            self._say("forget_too_many", phrase=spoken_phrase(spec), demonstrations=self._demonstrations_phrase(n))
            return
        if count == n:  # all of them: the same as forgetting the relation, which asks first
            self._answer_forget(Request("forget", relation=spec.id))
            return
        ids = [s.id for s in self.memory.stored(spec.id)][-count:]
        self._forget_ids(spec.id, ids, "forgot_newest")

    def _forget_just_given(self) -> None:
        """"That one was wrong": the newest demonstration taught in this conversation that is still stored."""
        if self.question is not None and self._turn.kept is self.question:  # asked whether to learn it: a no
            self._answer_question(yes=False)
            return
        if self.pending is not None and self._turn.after is State.DONE:  # about the robot's own placement
            self._say("wrong_placement", **self._task_fields(self.pending.command))
            return
        for lesson in reversed(self.lessons):
            if lesson.kind != "demonstration":
                continue
            demo = lesson.demonstrations[-1]
            if demo.id in {s.id for s in self.memory.stored(demo.relation)}:
                self._forget_ids(demo.relation, [demo.id], "forgot_just_given")
                return
        self._say("nothing_just_given")

    def _forget_ids(self, relation: str, ids: list[str], key: str) -> None:
        """Forget these demonstrations of one relation (one transaction), say so, and keep them for undo.

        Heard rather than typed, it asks first, as undo does (issue 13).
        """
        if self._turn.heard:
            fields = {"phrase": self._spoken(relation), "ids": ", ".join(ids)}
            self.question = Question(on_yes=lambda: self._forget_now(relation, ids, key),
                                     on_no=lambda: self._say("forget_some_kept", **fields),
                                     dropped=lambda: self._say("forget_some_kept", **fields), resume=self._turn.after)
            self._turn.after = State.CONFIRM
            self._say("forget_some_sure", **fields)
            return
        self._forget_now(relation, ids, key)

    def _forget_now(self, relation: str, ids: list[str], key: str) -> None:
        try:
            forgotten = self.memory.forget_demonstrations(ids)
        except MemoryFileError as e:
            self._say("memory_unchanged", reason=str(e) or type(e).__name__)
            return
        except ValueError as e:  # another session took them away meanwhile
            self._say("memory_unchanged", reason=str(e))
            return
        self.lessons.append(Lesson("forget_some", relation, forgotten.demonstrations, forgotten))
        self._log_model(relation)
        n = self._n_demos(relation)
        key = f"{key}_none" if n == 0 else key if len(ids) > 1 else f"{key}_one"  # none left: only the one just given
        source = self._borrowed_source(relation) if n == 0 else None
        if source is not None:  # it still acts on a borrowed model: said so, not "I don't know what it means"
            key = f"{key}_borrowed"
        self._say(key, phrase=self._spoken(relation), ids=", ".join(ids), source=source,
                  forgotten=self._demonstrations_phrase(len(ids)), demonstrations=self._demonstrations_phrase(n))

    def _restore(self, lesson: Lesson) -> None:
        """Undo of a forget_some: the demonstrations go back where they were, and the model is refitted."""
        assert lesson.forgotten is not None
        try:
            self.memory.restore(lesson.forgotten)
        except (MemoryFileError, ValueError) as e:
            self._say("memory_unchanged", reason=str(e) or type(e).__name__)
            return
        self._log_model(lesson.relation)
        self._say("restored" if len(lesson.demonstrations) > 1 else "restored_one", phrase=self._spoken(lesson.relation), ids=", ".join(d.id for d in lesson.demonstrations),
                  forgotten=self._demonstrations_phrase(len(lesson.demonstrations)),
                  demonstrations=self._demonstrations_phrase(self._n_demos(lesson.relation)))

    def _learned_or_say(self, relation: str | None, unknown_key: str) -> tuple[RelationSpec, int] | None:
        """The relation and its number of demonstrations; None, having said so, if unknown or not learned."""
        spec = self._relation_or_say(relation)
        if spec is None:
            return None
        n = self._n_demos(spec.id)
        if n == 0:
            self._say(unknown_key, phrase=spoken_phrase(spec))
            return None
        return spec, n

    def _relation_or_say(self, relation: str | None) -> RelationSpec | None:
        spec = self.memory.relations.get(relation) if relation else None
        if spec is None:
            self._say("relation_unknown", phrase=relation or "", known=", ".join(f"'{spoken_phrase(s)}'" for s in self.memory.relations))
        return spec

    def _answer_new_relation(self, request: Request) -> None:
        """Add a relation under a new name to prior knowledge (persisted) and tell the understander.

        A command held up because it named this relation is carried on, so the robot asks to be
        shown without the person repeating it.
        """
        phrase = " ".join((request.phrase or "").strip("'\"` ").split())
        refusal = self._relation_name_refusal(phrase)
        if refusal is not None:
            self._say(refusal, phrase=phrase)
            return
        known = self.memory.relations.by_phrase(phrase.lower())
        rid = slug(phrase)
        if known is not None or rid in self.memory.relations:
            self._say("relation_known", phrase=spoken_phrase(known) if known else phrase)
            return
        like = self.memory.relations.get(request.relation) if request.relation else None
        if like is not None:  # "'next to' is like 'close to'": measured as that one is, borrowing its model (issue 27)
            self.memory.add_relation(replace(like, id=rid, phrase=phrase))
            self.memory.add_like(rid, like.id)
        else:
            references = request.reference_count or 1
            self.memory.add_relation(RelationSpec(rid, phrase, references, references))
        self.understander.set_relations(self.memory.relations)
        held_up, self._held_up = self._held_up, None
        if held_up is not None:
            self._say("new_relation_carry_on", phrase=phrase)
            self._turn.carry = held_up
            return
        if like is not None:
            self._say("relation_like", phrase=phrase, source=like.phrase)
            return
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


def mermaid() -> str:
    """The state machine as a mermaid diagram (what `spatial-teach diagram` writes)."""
    from transitions.extensions import GraphMachine

    class _Drawing:
        pass

    model = _Drawing()
    GraphMachine(model=model, states=[s.value for s in State], transitions=TRANSITIONS, initial=State.IDLE.value,
                 auto_transitions=False, graph_engine="mermaid", show_conditions=True, title="spatial-teach dialogue")
    return str(model.get_graph().source)  # type: ignore[attr-defined]  # GraphMachine adds get_graph to the model at run time


def _answered_around(outcome: Outcome) -> bool:
    """Whether an utterance is answered while a learning question stays open ("shall I learn it
    anyway?", "like this?"): questions and chit-chat are; a new command, a new cue, or a change to
    what is learned drops it. "That one was wrong" stays, and is a no."""
    if isinstance(outcome, NluError):
        return True
    return isinstance(outcome, Request) and (outcome.request in _ANSWERED_AROUND_A_QUESTION or (
        outcome.request == "forget" and outcome.relation is None and outcome.count == 1))


def _listed(items: list[str]) -> str:
    """'a', 'a and b', 'a, b and c'."""
    return ", ".join(items[:-1]) + f" {render('and')} " + items[-1] if len(items) > 1 else items[0]


def _agrees(model: PlacementModel, task: Task) -> bool:
    """Do the model's demonstrations agree for this task (a robust model says; any other model always does)?"""
    # The port's promise (agent.core.ports.PlacementModel): a model with a PlanningConfig is a SearchedModel.
    return model.planning is None or cast(SearchedModel, model).agrees(task)
