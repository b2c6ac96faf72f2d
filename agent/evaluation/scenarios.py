"""The paper's learning scenarios (§5.1) -> the evaluation report (formats.md "Evaluation report").

A learning scenario for relation s starts with no model. For k = 1..n the robot attempts task T_k
with its current model and is given demonstration D_k only when it fails (the paper's protocol)
or, with the "corrections" protocol, also when the person judges its placement wrong ("no, put
it here": D_k is the right place, counted as a demonstration). With confirmations, where the
robot is unsure (a feasible place outside its acceptance test) it places there and asks "Like
this?": the person's judge answers; yes stores that placement as a sample (no demonstration),
no is followed by D_k as a failure is. After each interaction
(and once before the first) the current model is evaluated on all n tasks. Repeated with a seeded
shuffle of the task order. The baselines (Table 1) are evaluated once on all tasks.

The robot learns exactly as in the dialogue: through the real long-term memory
(`memory.add_demonstration`), planning with `agent.model.placement.plan` and the simulator's
feasibility check. This module never imports `sim` or `nlu`: the feasibility checker and the
person's judge arrive as ports (`Parts`), built by the command module, once per worker process.

Determinism: every random generator is derived from (seed, relation, repetition, model state,
task) with stable hashes, so the report is the same however the work is split across processes.
"""

from __future__ import annotations

import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import active_children, get_context
from typing import Any, Callable, Iterable, Protocol, Sequence, cast

import numpy as np

from agent.core.defaults import CORRECTIONS_PROTOCOL, PAPER_CANDIDATES, PAPER_LEARNER, PAPER_PROTOCOL, PROTOCOLS
from agent.core.ports import FeasibilityChecker, PlacementModel, PlanLike, Planner
from agent.core.relations import FrameMode, RelationRegistry, RelationSpec
from agent.core.seeds import stable_key
from agent.core.world import Demonstration, Task
from agent.evaluation.report import (Confirmation, Interaction, RelationResults, Repetition, Report, Tasks, TaskOutcome,
                                     summarize)
from agent.memory.long_term import LongTermMemory
from agent.model.baselines import baseline_model
from agent.model import placement

POSITION_DECIMALS = 6
"""Positions are rounded to 1e-6 m in the report, so that batch and incremental learning, whose
float parameters may differ in the last bits, give byte-identical reports."""

CONFIRMATION_WEIGHT = 0.2
"""What one "Like this?" answered costs the person, in demonstrations (docs/evaluation.md says why 0.2)."""

_LEARNED, _BASELINE, _ORDER = 0, 1, 2
"""Tags that keep the three kinds of random stream apart."""


# --- the parts the scenarios run on -------------------------------------------------------------


class Learner(Protocol):
    """What a scenario needs of the long-term memory (agent.memory.long_term.LongTermMemory)."""

    relations: RelationRegistry

    transfer: bool

    def add_relation(self, spec: RelationSpec) -> None: ...
    def add_demonstration(self, demo: Demonstration) -> object: ...
    def model(self, relation_id: str) -> PlacementModel | None: ...
    def close(self) -> None: ...


Judge = Callable[[Task, Sequence[float]], bool]


def _real_memory(mode: str, learner: str = PAPER_LEARNER) -> Learner:
    from agent.model.learning import learner_config

    return LongTermMemory(":memory:", mode=mode, config=learner_config(learner))


@dataclass
class Parts:
    """The ports a worker runs scenarios on; `checker` and `judge` come from the command module."""

    checker: FeasibilityChecker
    judge: Judge
    new_memory: Callable[[str, str], Learner] = _real_memory
    """(mode, learner name) -> a fresh memory."""
    plan: Planner = placement.plan
    baseline: Callable[[str], PlacementModel | None] = baseline_model
    close: Callable[[], None] = lambda: None


PartsFactory = Callable[[], Parts]
"""Builds the parts in a worker process; must be picklable (a module-level function)."""


@dataclass(frozen=True)
class EvaluationConfig:
    """Everything the report's results depend on (`mode` and `workers` must not change them)."""

    seed: int = 0
    repetitions: int = 10
    candidates: int = PAPER_CANDIDATES
    relations: tuple[str, ...] | None = None
    """Relation ids to evaluate, in this order; None: every relation of the file, in file order."""
    mode: str = "incremental"
    workers: int = 1
    learner: str = PAPER_LEARNER
    """A preset of agent.model.learning.LEARNERS; the report names it unless it is the paper's."""
    protocol: str = PAPER_PROTOCOL
    """Who demonstrates when (agent.core.defaults.PROTOCOLS); the report names it unless it is the paper's."""
    confirmations: bool = False
    """Where unsure, the robot places and asks "Like this?" (the report says so, with the weight, only when on)."""
    confirmation_weight: float = CONFIRMATION_WEIGHT
    """A confirmation's cost in demonstrations, for the summary's "cost" series."""
    order: tuple[str, ...] | None = None
    """Teach these relations one after another in one memory per repetition (each its scenario as
    without, but the memory keeps what the earlier ones taught); None: each relation from nothing."""
    transfer: bool = False
    """A relation without demonstrations of its own plans with a model borrowed from a related one
    (agent.model.transfer); only an `order` gives it anything to borrow from."""


# --- seeds ----------------------------------------------------------------------------------------


def plan_rng(seed: int, relation: str, repetition: int, n_demonstrations: int, task_id: str) -> np.random.Generator:
    """The generator for planning one task with the model learned from the first n demonstrations.

    Keyed on the model's state (how many samples of this repetition's order it has seen: its
    demonstrations, and with confirmations the placements the person accepted)
    rather than on the interaction: an interaction without a demonstration leaves the model, and
    therefore its evaluation, unchanged; and the robot's attempt at T_k is the very plan the
    evaluation after k-1 interactions made of T_k.
    """
    return np.random.default_rng([seed, _LEARNED, stable_key(relation), repetition, n_demonstrations, stable_key(task_id)])


def baseline_rng(seed: int, relation: str, task_id: str) -> np.random.Generator:
    return np.random.default_rng([seed, _BASELINE, stable_key(relation), stable_key(task_id)])


def task_order(seed: int, relation: str, repetition: int, task_ids: Sequence[str]) -> list[str]:
    """The repetition's seeded shuffle of the tasks (file order in, permuted ids out)."""
    rng = np.random.default_rng([seed, _ORDER, stable_key(relation), repetition])
    return [task_ids[i] for i in rng.permutation(len(task_ids))]


# --- one unit of work: a learning scenario or a baseline -----------------------------------------


@dataclass(frozen=True)
class Unit:
    """One learning scenario (relation, repetition), or the baseline (repetition None)."""

    relation: str
    repetition: int | None
    demos: tuple[Demonstration, ...]
    seed: int
    candidates: int
    mode: str
    learner: str = PAPER_LEARNER
    protocol: str = PAPER_PROTOCOL
    chain: tuple[tuple[str, tuple[Demonstration, ...]], ...] = ()
    """With an `order`: every relation's (id, demonstrations), taught in this order in one memory;
    `relation` and `demos` are then the first's. Empty: one relation's scenario in its own memory."""
    transfer: bool = False
    confirmations: bool = False


@dataclass
class UnitResult:
    relation: str
    repetition: int | None
    payload: Repetition | Tasks | None
    """The scenario's Repetition, or the baseline's outcomes (None: the relation has no baseline)."""
    plan_seconds: list[float] = field(default_factory=list)


def relation_spec(relation: str, demos: Sequence[Demonstration]) -> RelationSpec:
    """A prior-knowledge entry for a relation the registry lacks (learned under a new name).

    The file says only how many references it takes; we assume an absolute frame (azimuth along
    +x, radius scaled by the references' box), as the directional relations have.
    """
    counts = [len(d.references) for d in demos]
    return RelationSpec(relation, relation.replace("_", " "), min(counts), max(counts), FrameMode.ABSOLUTE)


def _outcome(task: Task, plan: PlanLike, judge: Judge) -> TaskOutcome:
    if not plan.ok or plan.position is None:
        return TaskOutcome(False)
    x, y, z = (round(float(v), POSITION_DECIMALS) + 0.0 for v in plan.position)  # +0.0: no "-0.0"
    return TaskOutcome(True, (x, y, z), bool(judge(task, [x, y, z])))


def tentative(plan: PlanLike) -> tuple[float, float, float] | None:
    """Where the robot would place and ask "Like this?" (the dialogue's `_unsure`), rounded as the report's positions."""
    position = placement.asked_position(plan)
    if position is None:
        return None
    x, y, z = (round(float(v), POSITION_DECIMALS) + 0.0 for v in position)
    return x, y, z


def confirmed_sample(demo: Demonstration, position: Sequence[float]) -> Demonstration:
    """The robot's placement the person accepted, as a sample: the task's scene, the target where the robot put it."""
    start = demo.scene.get(demo.target)
    x, y, z = (float(v) for v in position)
    return Demonstration(id=f"{demo.id}-confirmed", relation=demo.relation, target=demo.target,
                         references=demo.references, scene=demo.scene, final={demo.target: ((x, y, z), start.orientation)})


def needs_demonstration(attempt: TaskOutcome, protocol: str) -> bool:
    """Whether the person demonstrates after the robot's attempt: when it found no placement
    (both protocols), or, with corrections, when the person judges the placement wrong."""
    if not attempt.solved:
        return True
    return protocol == CORRECTIONS_PROTOCOL and attempt.correct is False


def _timed_plan(parts: Parts, task: Task, model: PlacementModel | None, n: int, rng: np.random.Generator,
                times: list[float]) -> PlanLike:
    start = time.perf_counter()
    plan = parts.plan(task, model, parts.checker, n, rng)
    if model is not None:
        times.append(time.perf_counter() - start)
    return plan


def run_scenario(unit: Unit, parts: Parts) -> UnitResult:
    """One learning scenario: the repetition's order and the evaluation after each interaction."""
    memory = parts.new_memory(unit.mode, unit.learner)
    memory.transfer = unit.transfer
    try:
        return _scenario(unit.relation, unit.demos, unit, parts, memory)
    finally:
        memory.close()


def run_chain(unit: Unit, parts: Parts) -> list[UnitResult]:
    """The scenarios of `unit.chain`'s relations one after another, in one memory: each starts
    with what the earlier ones taught (and, with `transfer`, may borrow from it)."""
    memory = parts.new_memory(unit.mode, unit.learner)
    memory.transfer = unit.transfer
    try:
        return [_scenario(rel, demos, unit, parts, memory) for rel, demos in unit.chain]
    finally:
        memory.close()


def _scenario(rel: str, unit_demos: tuple[Demonstration, ...], unit: Unit, parts: Parts, memory: Learner) -> UnitResult:
    assert unit.repetition is not None
    rep = unit.repetition
    demos = {d.id: d for d in unit_demos}
    order = task_order(unit.seed, rel, rep, [d.id for d in unit_demos])
    times: list[float] = []
    if rel not in memory.relations:
        memory.add_relation(relation_spec(rel, unit_demos))

    unsure: dict[str, tuple[float, float, float] | None] = {}

    def evaluate_model(model: PlacementModel | None, n_samples: int) -> Tasks:
        out = {}
        unsure.clear()
        for d in unit_demos:
            rng = plan_rng(unit.seed, rel, rep, n_samples, d.id)
            plan = _timed_plan(parts, d.task, model, unit.candidates, rng, times)
            out[d.id] = _outcome(d.task, plan, parts.judge)
            unsure[d.id] = tentative(plan) if unit.confirmations else None
        return out

    n_demos = n_samples = 0  # samples: the demonstrations and the placements confirmed
    # Before its first demonstration a relation has no model, or (transfer) one borrowed from another.
    tasks = evaluate_model(memory.model(rel) if unit.transfer else None, 0)
    interactions = [Interaction(0, 0, tasks)]
    for k, task_id in enumerate(order, 1):
        # The attempt at T_k is the plan the last evaluation made of T_k: same model, same rng.
        attempt, asked = tasks[task_id], unsure[task_id]
        confirmation = None
        if asked is not None:  # an attempt not placed but feasible, or placed by a borrowed model
            confirmation = Confirmation(asked, bool(parts.judge(demos[task_id].task, list(asked))))
        # A no to "Like this?" is followed by "show me", as in the dialogue, even where the robot had
        # placed (by a borrowed model) and the paper's protocol would not demonstrate after a placement.
        if confirmation is not None:
            demonstrated = not confirmation.accepted
        else:
            demonstrated = needs_demonstration(attempt, unit.protocol)
        if demonstrated or confirmation is not None and confirmation.accepted:
            memory.add_demonstration(demos[task_id] if demonstrated else confirmed_sample(demos[task_id], asked or ()))
            n_demos += demonstrated
            n_samples += 1
            tasks = evaluate_model(memory.model(rel), n_samples)
        interactions.append(Interaction(k, n_demos, tasks, task_id, demonstrated, demonstrated and attempt.solved,
                                        confirmation))
    return UnitResult(rel, rep, Repetition(tuple(order), tuple(interactions)), times)


def run_baseline(unit: Unit, parts: Parts) -> UnitResult:
    """The relation's fixed-offset model on all tasks, through the same feasibility check; None
    (no baseline) for a relation Table 1 does not define."""
    model = parts.baseline(unit.relation)
    if model is None:
        return UnitResult(unit.relation, None, None)
    times: list[float] = []
    tasks = {}
    for d in unit.demos:
        rng = baseline_rng(unit.seed, unit.relation, d.id)
        tasks[d.id] = _outcome(d.task, _timed_plan(parts, d.task, model, unit.candidates, rng, times), parts.judge)
    return UnitResult(unit.relation, None, tasks, times)


def run_unit(unit: Unit, parts: Parts) -> list[UnitResult]:
    if unit.repetition is None:
        return [run_baseline(unit, parts)]
    return run_chain(unit, parts) if unit.chain else [run_scenario(unit, parts)]


# --- worker processes -------------------------------------------------------------------------------

_WORKER_PARTS: Parts | None = None


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _init_worker(make_parts: PartsFactory) -> None:
    global _WORKER_PARTS
    # Ctrl-C reaches the whole process group: only the parent answers it (and ends the workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER_PARTS = make_parts()


def _run_in_worker(unit: Unit) -> list[UnitResult]:
    assert _WORKER_PARTS is not None, "worker not initialised"
    return run_unit(unit, _WORKER_PARTS)


def _execute(units: list[Unit], make_parts: PartsFactory, workers: int,
             progress: Callable[[int, int], None] | None) -> list[UnitResult]:
    """Run the units in-process (workers=1) or in a process pool; results in the units' order."""
    results: list[list[UnitResult] | None] = [None] * len(units)
    done = 0
    if progress:
        progress(0, len(units))
    if workers <= 1:
        parts = make_parts()
        try:
            for i, unit in enumerate(units):
                results[i] = run_unit(unit, parts)
                done += 1
                if progress:
                    progress(done, len(units))
        finally:
            parts.close()
    else:
        # spawn: each worker builds its own physics client from scratch (pybullet is per process).
        pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_init_worker,
                                   initargs=(make_parts,))
        try:
            # The workers start while SIGINT is ignored, and inherit that from their first
            # instruction: a Ctrl-C during their start-up cannot kill them mid-import.
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if _main_thread() else None
            try:
                futures = {pool.submit(_run_in_worker, unit): i for i, unit in enumerate(units)}
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                done += 1
                if progress:
                    progress(done, len(units))
        except BaseException:
            # Interrupted (Ctrl-C, SIGTERM) or failed: end the workers now, not after the queue.
            pool.shutdown(wait=False, cancel_futures=True)
            for child in active_children():
                child.terminate()
            raise
        pool.shutdown()
    return [r for rs in results if rs is not None for r in rs]


# --- the whole evaluation ----------------------------------------------------------------------------


def group_by_relation(demos: Iterable[Demonstration], relations: Sequence[str] | None) -> dict[str, list[Demonstration]]:
    """Demonstrations per relation, in file order; relations as asked, else in order of appearance."""
    groups: dict[str, list[Demonstration]] = {}
    for d in demos:
        groups.setdefault(d.relation, []).append(d)
    if relations is None:
        return groups
    missing = [r for r in relations if r not in groups]
    if missing:
        raise ValueError(f"no demonstrations of {', '.join(missing)} in the file (it has {', '.join(groups) or 'none'})")
    return {r: groups[r] for r in dict.fromkeys(relations)}


def plan_time_stats(seconds: Sequence[float]) -> dict[str, Any]:
    if not seconds:
        return {"count": 0, "median_ms": None, "p95_ms": None}
    a = np.asarray(seconds) * 1e3
    return {"count": int(a.size), "median_ms": round(float(np.median(a)), 3),
            "p95_ms": round(float(np.percentile(a, 95)), 3)}


def evaluate(demos: Sequence[Demonstration], config: EvaluationConfig, make_parts: PartsFactory,
             progress: Callable[[int, int], None] | None = None,
             source: dict[str, Any] | None = None) -> Report:
    """The evaluation report: every task's outcome per interaction, the baselines, the summary.

    `source` describes the demonstration file (path, sha256) for the report's config. The report's
    "run" section (mode, workers, timing) is the only part allowed to differ between runs with the
    same config and data.
    """
    from agent import __version__

    from agent.model.learning import learner_config

    if config.mode not in ("incremental", "batch"):
        raise ValueError(f"mode must be incremental or batch, got {config.mode!r}")
    if config.protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be {' or '.join(PROTOCOLS)}, got {config.protocol!r}")
    if not 0.0 <= config.confirmation_weight <= 1.0:
        raise ValueError(f"a confirmation's weight must be in [0, 1] (a share of a demonstration), got {config.confirmation_weight!r}")
    learner_config(config.learner)  # an unknown learner fails here, not in every worker
    start = time.perf_counter()
    groups = group_by_relation(demos, config.order or config.relations)
    units = []
    for rel, group in groups.items():
        for rep in [None, *([] if config.order else range(config.repetitions))]:
            units.append(Unit(rel, rep, tuple(group), config.seed, config.candidates, config.mode, config.learner,
                              config.protocol, transfer=config.transfer, confirmations=config.confirmations))
    if config.order:
        chain = tuple((rel, tuple(group)) for rel, group in groups.items())
        first, first_demos = chain[0]
        for rep in range(config.repetitions):
            units.append(Unit(first, rep, first_demos, config.seed, config.candidates, config.mode, config.learner,
                              config.protocol, chain, config.transfer, config.confirmations))
    results = _execute(units, make_parts, config.workers, progress)

    baselines: dict[str, Tasks | None] = {rel: None for rel in groups}
    repetitions: dict[str, list[Repetition]] = {rel: [] for rel in groups}
    plan_seconds: list[float] = []
    for r in results:
        plan_seconds += r.plan_seconds
        if r.repetition is None:
            baselines[r.relation] = cast("Tasks | None", r.payload)  # a baseline unit's payload
        else:
            repetitions[r.relation].append(cast(Repetition, r.payload))
    relations = {rel: RelationResults(baselines[rel], tuple(repetitions[rel])) for rel in groups}
    weight = config.confirmation_weight if config.confirmations else None
    report_config = {
        "version": __version__,
        "seed": config.seed,
        "repetitions": config.repetitions,
        "candidates": config.candidates,
        "relations": list(groups),
        "demonstrations": {"count": sum(len(g) for g in groups.values()), **(source or {})},
        "position_decimals": POSITION_DECIMALS,
        # The paper learner's reports keep the format they had before learners were named.
        **({} if config.learner == PAPER_LEARNER else {"learner": config.learner}),
        **({} if config.protocol == PAPER_PROTOCOL else {"protocol": config.protocol}),
        **({} if weight is None else {"confirmations": {"weight": weight}}),
        # Optional (issue 27): only a run that taught the relations in one memory or borrowed models says so.
        **({} if not config.order else {"order": list(config.order)}),
        **({} if not config.transfer else {"transfer": True}),
    }
    run = {
        "mode": config.mode,
        "workers": config.workers,
        "total_seconds": round(time.perf_counter() - start, 3),
        "plans": plan_time_stats(plan_seconds),
    }
    return Report(report_config, relations, summarize(relations, weight), run)


def results_part(report: dict[str, Any]) -> dict[str, Any]:
    """A report's JSON (`Report.to_dict()`) without its "run" section: what must be identical across modes and workers."""
    return {k: v for k, v in report.items() if k != "run"}
