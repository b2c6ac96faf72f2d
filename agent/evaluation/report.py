"""The evaluation report: its typed records, their summary, reading (and validating) them.

Pure: records in, dicts out (the Markdown of summary.md is app/summary.py's). The records are written as formats.md JSON (`to_dict`)
and validated once, when read (`Report.from_dict`); the summary is recomputed from the per-task
outcomes, so a report can be re-judged or re-summarised by anyone, and reading checks that it was.

Ratios are fractions in [0, 1]. "seen" is undefined before the first interaction and "unseen"
after the last: those entries are null, never 0.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence, TypeGuard

import numpy as np

METRICS = ("seen", "unseen", "all", "seen_correct", "unseen_correct", "all_correct")
"""Success ratios: "feasible" (the paper's metric: a feasible candidate was found) and
"_correct" (feasible *and* the simulated person judges the placement to satisfy the relation)."""

DECIMALS = 6

CONFIRMATION_SERIES = ("confirmations", "cost")
"""Summary series of a report with confirmations ("Like this?", config "confirmations"): the
questions answered so far, and demonstrations + weight x confirmations."""


# --- per scenario ---------------------------------------------------------------------------------


def _ratio(outcomes: Sequence[TaskOutcome], correct: bool) -> float | None:
    if not outcomes:
        return None
    return sum(1 for o in outcomes if (o.correct if correct else o.solved) is True) / len(outcomes)


def scenario_curves(repetition: Repetition, confirmation_weight: float | None = None) -> dict[str, list[float | None]]:
    """Per interaction k = 0..n: the success ratios and the number of demonstrations so far; with a
    `confirmation_weight` (a report with confirmations) also the "Like this?" questions answered so far
    and the cost, demonstrations + weight x confirmations."""
    order = repetition.order
    curves: dict[str, list[float | None]] = {m: [] for m in (*METRICS, "demonstrations")}
    if confirmation_weight is not None:
        asked = 0
        curves |= {m: [] for m in CONFIRMATION_SERIES}
    for it in repetition.interactions:
        k, tasks = it.after, it.tasks
        groups = {"seen": order[:k], "unseen": order[k:], "all": order}
        for name, ids in groups.items():
            outcomes = [tasks[i] for i in ids]
            curves[name].append(_ratio(outcomes, False))
            curves[f"{name}_correct"].append(_ratio(outcomes, True))
        curves["demonstrations"].append(float(it.demonstrations))
        if confirmation_weight is not None:
            asked += it.confirmation is not None
            curves["confirmations"].append(float(asked))
            curves["cost"].append(it.demonstrations + confirmation_weight * asked)
    return curves


def baseline_ratios(baseline: Tasks | None) -> dict[str, float | None]:
    if baseline is None:
        return {"all": None, "all_correct": None}
    outcomes = list(baseline.values())
    return {"all": _ratio(outcomes, False), "all_correct": _ratio(outcomes, True)}


# --- statistics -----------------------------------------------------------------------------------


def _round(x: float | None) -> float | None:
    return None if x is None else round(float(x), DECIMALS) + 0.0


def mean_std(values: Sequence[float | None]) -> tuple[float | None, float | None]:
    """Mean and population standard deviation (ddof 0, as the paper's 70.0 ± 45.8 % over ten 0/1
    values shows) of the defined values; (None, None) when none is defined."""
    v = [x for x in values if x is not None]
    if not v:
        return None, None
    a = np.asarray(v, float)
    return _round(a.mean()), _round(a.std())


def _stack(curves: Sequence[dict[str, list[float | None]]], metric: str, k: int) -> list[float | None]:
    return [c[metric][k] if k < len(c[metric]) else None for c in curves]


def _series(curves: Sequence[dict[str, list[float | None]]], n_interactions: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for metric in curves[0] if curves else (*METRICS, "demonstrations"):
        stats = [mean_std(_stack(curves, metric, k)) for k in range(n_interactions)]
        out[metric] = {"mean": [m for m, _ in stats], "std": [s for _, s in stats]}
    return out


def summarize(relations: dict[str, RelationResults], confirmation_weight: float | None = None) -> dict[str, Any]:
    """Means and standard deviations per interaction, per relation and over all relations.

    With a `confirmation_weight` (a report with confirmations) the series include "confirmations"
    and "cost" (CONFIRMATION_SERIES); without one the summary is what it was before them.

    Per relation: over its repetitions. Overall: "mean" and "std" pool every (relation, repetition)
    scenario; "std_relations" is the standard deviation of the per-relation means, which is the
    spread the paper's aggregate figures show (e.g. 83.3 ± 13.1 % of seen tasks after one
    interaction, where each scenario's value is 0 or 1, cannot be a pooled deviation). The
    baseline is one value per relation; its overall mean and std are over relations.
    """
    per_relation: dict[str, Any] = {}
    all_curves: list[dict[str, list[float | None]]] = []
    relation_means: list[dict[str, list[float | None]]] = []
    baselines: list[dict[str, float | None]] = []
    longest = 0
    for rel, entry in relations.items():
        curves = [scenario_curves(rep, confirmation_weight) for rep in entry.repetitions]
        n_int = max((len(c["all"]) for c in curves), default=0)
        longest = max(longest, n_int)
        series = _series(curves, n_int)
        base = baseline_ratios(entry.baseline)
        per_relation[rel] = {
            "tasks": n_int - 1 if n_int else 0,
            "scenarios": len(curves),
            **series,
            "baseline": {k: _round(v) for k, v in base.items()},
        }
        all_curves += curves
        relation_means.append({m: s["mean"] for m, s in series.items()})
        baselines.append(base)

    overall: dict[str, Any] = {"relations": len(per_relation), "scenarios": len(all_curves)}
    pooled = _series(all_curves, longest)
    between = _series(relation_means, longest)
    for metric, stats in pooled.items():
        overall[metric] = {**stats, "std_relations": between[metric]["std"]}
    overall["baseline"] = {}
    for key in ("all", "all_correct"):
        m, s = mean_std([b[key] for b in baselines])
        overall["baseline"][key] = {"mean": m, "std": s}
    return {"interactions": list(range(longest)), "overall": overall, "relations": per_relation}


# --- records ---------------------------------------------------------------------------------------


class ReportError(ValueError):
    """A report that departs from formats.md "Evaluation report"; `problems` name each field."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__("; ".join(problems))
        self.problems = problems


@dataclass(frozen=True)
class TaskOutcome:
    """One task planned with one model: solved (a feasible position found) and, if so, judged correct."""

    solved: bool
    position: tuple[float, float, float] | None = None
    correct: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"solved": self.solved, "position": None if self.position is None else list(self.position),
                "correct": self.correct}


Tasks = dict[str, TaskOutcome]


@dataclass(frozen=True)
class Confirmation:
    """"Like this?": the robot placed the target where it was unsure, and the person answered."""

    position: tuple[float, float, float]
    """Where the robot put it (a feasible candidate outside its acceptance test)."""
    accepted: bool
    """Yes: the placement was learned as a sample (no demonstration); no: the person demonstrated."""

    def to_dict(self) -> dict[str, Any]:
        return {"position": list(self.position), "accepted": self.accepted}


def _tasks_dict(tasks: Tasks) -> dict[str, Any]:
    return {tid: o.to_dict() for tid, o in tasks.items()}


@dataclass(frozen=True)
class Interaction:
    """The evaluation on all tasks after `after` interactions (0: before the first)."""

    after: int
    demonstrations: int
    tasks: Tasks
    task: str | None = None
    """The task attempted in this interaction (None before the first)."""
    demonstrated: bool | None = None
    corrected: bool = False
    """The demonstration corrected a placement the person judged wrong (the "corrections"
    protocol); written only when true, so the paper protocol's reports keep their shape."""
    confirmation: Confirmation | None = None
    """The robot asked "Like this?" about its attempt (evaluate --confirmations on); written only then."""

    def to_dict(self) -> dict[str, Any]:
        attempt: dict[str, Any] = {} if self.task is None else {"task": self.task, "demonstrated": self.demonstrated}
        if self.corrected:
            attempt["corrected"] = True
        if self.confirmation is not None:
            attempt["confirmation"] = self.confirmation.to_dict()
        return {"after": self.after, **attempt, "demonstrations": self.demonstrations, "tasks": _tasks_dict(self.tasks)}


@dataclass(frozen=True)
class Repetition:
    """One learning scenario: the shuffled task order and the evaluation after each interaction."""

    order: tuple[str, ...]
    interactions: tuple[Interaction, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"order": list(self.order), "interactions": [it.to_dict() for it in self.interactions]}


@dataclass(frozen=True)
class RelationResults:
    baseline: Tasks | None
    """The Table 1 baseline on every task; None for a relation Table 1 does not define."""
    repetitions: tuple[Repetition, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"baseline": None if self.baseline is None else {"tasks": _tasks_dict(self.baseline)},
                "repetitions": [r.to_dict() for r in self.repetitions]}


@dataclass(frozen=True)
class Report:
    """formats.md "Evaluation report": the config, every task's outcome, the summary and the run."""

    config: dict[str, Any]
    relations: dict[str, RelationResults]
    summary: dict[str, Any]
    run: dict[str, Any] | None = None
    """Timing and how the work was split: the only part that may differ between identical runs."""

    def to_dict(self) -> dict[str, Any]:
        out = {"config": self.config, "relations": {r: e.to_dict() for r, e in self.relations.items()},
               "summary": self.summary}
        return out if self.run is None else out | {"run": self.run}

    @classmethod
    def from_dict(cls, data: Any, *, summarize: bool = False) -> Report:
        """The report a formats.md JSON object holds; ReportError names every field that is wrong.

        The summary must match the outcomes, unless `summarize` asks to compute it (a report made by hand).
        """
        problems: list[str] = []
        report = _parse_report(data, problems, with_summary=not summarize)
        if problems or report is None:
            raise ReportError(problems or ["report: expected a JSON object"])
        return report


def read_report(path: str | Path) -> Report:
    """Read and validate report.json (once, here: the records are trusted from then on)."""
    with open(path, encoding="utf-8") as fh:
        return Report.from_dict(json.load(fh))


def validate_report(report: Any) -> list[str]:
    """Every way `report` (a formats.md JSON object) departs from "Evaluation report" (empty: valid)."""
    try:
        Report.from_dict(report)
    except ReportError as e:
        return e.problems
    return []


# --- reading: the formats.md rules -----------------------------------------------------------------


def _is_int(x: Any) -> TypeGuard[int]:
    return isinstance(x, int) and not isinstance(x, bool)


def _parse_outcome(o: Any, where: str, problems: list[str]) -> TaskOutcome | None:
    if not isinstance(o, dict):
        problems.append(f"{where}: expected an object")
        return None
    solved, pos, correct = o.get("solved"), o.get("position", "missing"), o.get("correct", "missing")
    if not isinstance(solved, bool):
        problems.append(f"{where}.solved: expected true or false")
        return None
    n = len(problems)
    if solved:
        if not (isinstance(pos, list) and len(pos) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pos)):
            problems.append(f"{where}.position: a solved task needs a position of 3 finite numbers")
        if not isinstance(correct, bool):
            problems.append(f"{where}.correct: a solved task needs true or false")
    else:
        if pos is not None:
            problems.append(f"{where}.position: must be null for an unsolved task")
        if correct is not None:
            problems.append(f"{where}.correct: must be null for an unsolved task")
    if len(problems) > n:
        return None
    return TaskOutcome(solved, tuple(pos) if solved else None, correct if solved else None)


def _parse_tasks(tasks: Any, ids: set[str], where: str, problems: list[str]) -> Tasks:
    if not isinstance(tasks, dict):
        problems.append(f"{where}: expected an object of outcomes by task id")
        return {}
    if set(tasks) != ids:
        problems.append(f"{where}: task ids {sorted(tasks)} differ from the order's {sorted(ids)}")
    parsed = {tid: _parse_outcome(o, f"{where}.{tid}", problems) for tid, o in tasks.items()}
    return {tid: o for tid, o in parsed.items() if o is not None}


def _parse_interaction(it: Any, k: int, order: list[str], previous: int, before: Tasks, where: str,
                       problems: list[str]) -> Interaction | None:
    """`before`: the evaluation after k - 1 interactions, which holds the robot's attempt at this task."""
    if not isinstance(it, dict):
        problems.append(f"{where}: expected an object")
        return None
    if it.get("after") != k:
        problems.append(f"{where}.after: expected {k}")
    n = it.get("demonstrations")
    if not _is_int(n) or not previous <= n <= previous + (1 if k else 0):
        problems.append(f"{where}.demonstrations: expected {previous} or, after a demonstration, one more")
        n = previous
    elif k and "demonstrated" in it and it["demonstrated"] != (n == previous + 1):
        problems.append(f"{where}.demonstrated: disagrees with the number of demonstrations")
    task = None
    if k and k <= len(order):
        task = it.get("task", order[k - 1])
        if task != order[k - 1]:
            problems.append(f"{where}.task: expected the order's task {order[k - 1]}")
    tasks = _parse_tasks(it.get("tasks"), set(order), f"{where}.tasks", problems)
    corrected = it.get("corrected", False)
    if corrected is not False:
        attempt = before.get(task) if task is not None else None
        if corrected is not True:
            problems.append(f"{where}.corrected: expected true (or no field)")
        elif n != previous + 1 or attempt is None or not attempt.solved:
            problems.append(f"{where}.corrected: only a demonstration after a placement can correct it")
        corrected = corrected is True
    confirmation = _parse_confirmation(it.get("confirmation"), n - previous, before.get(task) if task else None,
                                       f"{where}.confirmation", problems, demonstrated_before=previous > 0)
    return Interaction(k, n, tasks, task, (n == previous + 1) if task is not None else None, corrected, confirmation)


def _parse_confirmation(c: Any, added: int, attempt: TaskOutcome | None, where: str,
                        problems: list[str], demonstrated_before: bool = True) -> Confirmation | None:
    """An interaction's "Like this?" (None when it has none): asked only about an attempt the robot did
    not claim, or (--transfer on) one it placed with a model borrowed from a related relation, which
    it has only before the relation's first demonstration; a yes adds no demonstration, a no is followed by one."""
    if c is None:
        return None
    if not isinstance(c, dict) or not isinstance(c.get("accepted"), bool):
        problems.append(f"{where}: expected an object with a position and accepted true or false")
        return None
    pos = c.get("position")
    if not (isinstance(pos, list) and len(pos) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pos)):
        problems.append(f"{where}.position: expected 3 finite numbers")
        return None
    if attempt is None or (attempt.solved and demonstrated_before):
        problems.append(f"{where}: the robot asks only about a task it did not place by its model, "
                        "or one placed by a borrowed model before the relation's first demonstration")
    if added != (0 if c["accepted"] else 1):
        problems.append(f"{where}.accepted: a yes adds no demonstration, a no is followed by one")
    return Confirmation((float(pos[0]), float(pos[1]), float(pos[2])), c["accepted"])


def _parse_repetition(rep: Any, where: str, problems: list[str]) -> Repetition | None:
    if not isinstance(rep, dict) or not isinstance(rep.get("order"), list) or not isinstance(rep.get("interactions"), list):
        problems.append(f"{where}: expected an object with an order and interactions")
        return None
    order, raw = rep["order"], rep["interactions"]
    if len(set(order)) != len(order) or not all(isinstance(i, str) for i in order):
        problems.append(f"{where}.order: expected distinct task ids")
    if len(raw) != len(order) + 1:
        problems.append(f"{where}.interactions: expected {len(order) + 1} (k = 0..{len(order)}), got {len(raw)}")
    interactions: list[Interaction] = []
    before: Tasks = {}
    previous = 0
    for k, it in enumerate(raw):
        parsed = _parse_interaction(it, k, order, previous, before, f"{where}.interactions[{k}]", problems)
        if parsed is not None:
            interactions.append(parsed)
            previous, before = parsed.demonstrations, parsed.tasks
    if raw and isinstance(raw[0], dict) and raw[0].get("demonstrations") != 0:
        problems.append(f"{where}.interactions[0].demonstrations: the robot starts with none")
    return Repetition(tuple(order), tuple(interactions))


def _parse_relation(entry: Any, repetitions: Any, where: str, problems: list[str]) -> RelationResults | None:
    if not isinstance(entry, dict) or not isinstance(entry.get("repetitions"), list):
        problems.append(f"{where}: expected an object with baseline and repetitions")
        return None
    if _is_int(repetitions) and len(entry["repetitions"]) != repetitions:
        problems.append(f"{where}.repetitions: expected {repetitions}, got {len(entry['repetitions'])}")
    reps = [_parse_repetition(rep, f"{where}.repetitions[{i}]", problems) for i, rep in enumerate(entry["repetitions"])]
    orders = [set(r.order) for r in reps if r is not None]
    if any(o != orders[0] for o in orders):
        problems.append(f"{where}.repetitions: the repetitions order different task sets")
    base = entry.get("baseline", "missing")
    baseline: Tasks | None = None
    if base == "missing":
        problems.append(f"{where}.baseline: is missing (null when the relation has none)")
    elif base is not None:
        if not isinstance(base, dict):
            problems.append(f"{where}.baseline: expected an object or null")
        else:
            baseline = _parse_tasks(base.get("tasks"), orders[0] if orders else set(base.get("tasks") or {}),
                                    f"{where}.baseline.tasks", problems)
    return RelationResults(baseline, tuple(r for r in reps if r is not None))


def _parse_report(data: Any, problems: list[str], with_summary: bool = True) -> Report | None:
    if not isinstance(data, dict):
        return None
    for key in ("config", "relations", "summary") if with_summary else ("config", "relations"):
        if key not in data:
            problems.append(f"{key}: is missing")
    if problems:
        return None
    config = data["config"]
    for key in ("seed", "repetitions", "candidates"):
        if not _is_int(config.get(key)):
            problems.append(f"config.{key}: expected an integer")
    if not isinstance(data["relations"], dict):
        problems.append("relations: expected an object keyed by relation id")
        return None
    parsed = {rel: _parse_relation(entry, config.get("repetitions"), f"relations.{rel}", problems)
              for rel, entry in data["relations"].items()}
    relations = {rel: r for rel, r in parsed.items() if r is not None}
    if problems:
        return None
    weight = confirmation_weight(config, problems)
    if weight is None and "confirmations" not in config and any(
            it.confirmation is not None for r in relations.values() for rep in r.repetitions for it in rep.interactions):
        problems.append("config.confirmations: the interactions hold confirmations; the config must give their weight")
    summary = summarize(relations, weight)
    if with_summary and data["summary"] != summary:
        problems.append("summary: does not match the per-task outcomes (recompute with agent.evaluation.report.summarize)")
    return Report(config, relations, summary, data.get("run"))


def confirmation_weight(config: dict[str, Any], problems: list[str] | None = None) -> float | None:
    """The weight of a confirmation in the cost (config "confirmations": {"weight": w}); None: a report without them."""
    c = config.get("confirmations")
    if c is None:
        return None
    w = c.get("weight") if isinstance(c, dict) else None
    if not (isinstance(w, (int, float)) and not isinstance(w, bool) and 0 <= w <= 1):
        if problems is not None:
            problems.append("config.confirmations.weight: expected a number in [0, 1]")
        return None
    return float(w)


# --- claimed and correct --------------------------------------------------------------------------


CLAIM_AFTER = 10
"""Claimed − correct is read after this many interactions (the paper's "after 10"), or after the
last where a relation has fewer tasks."""


def _clamped(stats: dict[str, Any], k: int) -> int:
    return min(k, len(stats["mean"]) - 1)


def corrections_after(repetitions: Sequence[Repetition], k: int) -> float | None:
    """Mean number of the first k interactions' demonstrations that corrected a wrong placement."""
    if not repetitions:
        return None
    return sum(sum(1 for it in rep.interactions if 0 < it.after <= k and it.corrected) for rep in repetitions) / len(repetitions)


def claimed_rows(report: Report, k: int = CLAIM_AFTER) -> list[tuple[str, float | None, float | None, float | None, float | None]]:
    """(relation or "all relations", claimed, correct, demonstrations, corrections) after k interactions.

    Claimed: the robot placed the target (the paper's "feasible"); correct: the person also
    accepts the placement; their difference is the share of tasks the robot claims and gets wrong.
    Overall values pool every scenario, as the summary's do.
    """
    s = report.summary
    o = s["overall"]
    rows = []
    if o["all"]["mean"]:
        ko = _clamped(o["all"], k)
        every = [rep for entry in report.relations.values() for rep in entry.repetitions]
        rows.append(("all relations", o["all"]["mean"][ko], o["all_correct"]["mean"][ko], o["demonstrations"]["mean"][ko],
                     corrections_after(every, ko)))
    for rel, r in s["relations"].items():
        if not r["all"]["mean"]:
            continue
        kr = _clamped(r["all"], k)
        rows.append((rel, r["all"]["mean"][kr], r["all_correct"]["mean"][kr], r["demonstrations"]["mean"][kr],
                     corrections_after(report.relations[rel].repetitions, kr)))
    return rows


def accepted_after(repetitions: Sequence[Repetition], k: int) -> float | None:
    """Mean number of the first k interactions' "Like this?" answered yes (learned without a demonstration)."""
    if not repetitions:
        return None
    return sum(sum(1 for it in rep.interactions if 0 < it.after <= k and it.confirmation is not None
                   and it.confirmation.accepted) for rep in repetitions) / len(repetitions)


def confirmation_rows(report: Report, k: int = CLAIM_AFTER) -> list[tuple[str, float, float, float, float]]:
    """(relation or "all relations", demonstrations, confirmations, of them accepted, cost) after k
    interactions, means over scenarios; empty for a report without confirmations."""
    s = report.summary
    o = s["overall"]
    if "confirmations" not in o or not o["demonstrations"]["mean"]:
        return []
    ko = _clamped(o["demonstrations"], k)
    every = [rep for entry in report.relations.values() for rep in entry.repetitions]
    rows = [("all relations", o["demonstrations"]["mean"][ko], o["confirmations"]["mean"][ko],
             accepted_after(every, ko) or 0.0, o["cost"]["mean"][ko])]
    for rel, r in s["relations"].items():
        if not r["demonstrations"]["mean"]:
            continue
        kr = _clamped(r["demonstrations"], k)
        rows.append((rel, r["demonstrations"]["mean"][kr], r["confirmations"]["mean"][kr],
                     accepted_after(report.relations[rel].repetitions, kr) or 0.0, r["cost"]["mean"][kr]))
    return rows
