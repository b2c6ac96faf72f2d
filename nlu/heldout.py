"""Exact-match accuracy of an Understander on labelled utterances (tests/data/nlu_heldout*.jsonl).

A line is {"id", "text", "objects", "context_target"?, "gold", "class"?} where gold is a
formats.md output without "id"/"message": a command must match in kind, target, relation,
references (in order), degree and further tasks (`then`, each alike; both absent unless said), a cue in `correction`, a request in its name and arguments, an error in
its code. Results are grouped by the gold relation (cues, requests and errors as groups of their
own) and, where lines carry one, by their "class" (a kind of phrasing). A **misread** is a wrong
answer the robot would act on (a command or request other than the gold one), counted apart
from refusals (an error where the gold is something else), because acting wrongly is worse.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from agent.core.outcomes import outcome_to_dict
from agent.core.ports import Understander


@dataclass(frozen=True)
class Labelled:
    id: str
    text: str
    objects: tuple[str, ...]
    context_target: str | None
    gold: dict[str, Any]
    cls: str | None = None
    """The kind of phrasing the line tests, if labelled ("synonyms", "negation", ...)."""

    @property
    def group(self) -> str:
        kind = self.gold["kind"]
        return str(self.gold["relation"]) if kind == "command" else {"cue": "cue", "request": "request"}.get(kind, "error")


def read_labelled(path: str | Path) -> list[Labelled]:
    rows = []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.strip():
                d = json.loads(line)
                cls = d.get("class")
                rows.append(Labelled(d["id"], d["text"], tuple(d["objects"]), d.get("context_target"), d["gold"],
                                     None if cls is None else str(cls)))
    return rows


_COMPARED = {"command": ("kind", "target", "relation", "references", "degree", "then"), "cue": ("kind", "correction"),
             "request": ("kind", "request", "relation", "target", "references", "phrase"), "error": ("kind", "error")}


def comparable(outcome: dict[str, Any]) -> dict[str, Any]:
    """The fields exact match looks at (a request's absent arguments count as absent)."""
    keys = _COMPARED[outcome["kind"]]
    out = {k: outcome.get(k) for k in keys}
    if outcome["kind"] == "request":
        out["references"] = list(outcome.get("references") or [])
    if outcome["kind"] == "command":  # several tasks: each compared as a command is
        out["then"] = [{k: t.get(k) for k in ("target", "relation", "references", "degree")}
                       for t in outcome.get("then") or []]
    return out


def is_misread(got: dict[str, Any], gold: dict[str, Any]) -> bool:
    """A wrong answer the robot would act on: a command or request other than the gold one."""
    return got["kind"] in ("command", "request") and comparable(got) != comparable(gold)


@dataclass
class Report:
    totals: dict[str, int] = field(default_factory=dict)
    correct: dict[str, int] = field(default_factory=dict)
    class_totals: dict[str, int] = field(default_factory=dict)
    class_correct: dict[str, int] = field(default_factory=dict)
    wrong: list[tuple[Labelled, dict[str, Any]]] = field(default_factory=list)

    def accuracy(self, group: str | None = None) -> float:
        if group is None:
            return sum(self.correct.values()) / max(1, sum(self.totals.values()))
        return self.correct.get(group, 0) / max(1, self.totals.get(group, 0))

    def class_accuracy(self, cls: str) -> float:
        return self.class_correct.get(cls, 0) / max(1, self.class_totals.get(cls, 0))

    @property
    def misreads(self) -> list[tuple[Labelled, dict[str, Any]]]:
        return [(row, got) for row, got in self.wrong if is_misread(got, row.gold)]


def _count(totals: dict[str, int], correct: dict[str, int], key: str, ok: bool) -> None:
    totals[key] = totals.get(key, 0) + 1
    correct[key] = correct.get(key, 0) + int(ok)


def evaluate(understander: Understander, rows: Sequence[Labelled]) -> Report:
    report = Report()
    for row in rows:
        got = outcome_to_dict(understander.understand(row.text, list(row.objects), row.context_target))
        ok = comparable(got) == comparable(row.gold)
        _count(report.totals, report.correct, row.group, ok)
        if row.cls is not None:
            _count(report.class_totals, report.class_correct, row.cls, ok)
        if not ok:
            report.wrong.append((row, {k: v for k, v in got.items() if k != "message"}))
    return report


def _table(head: str, totals: dict[str, int], correct: dict[str, int], order: Sequence[str]) -> list[str]:
    lines = [f"{head:<16}{'n':>5}{'correct':>9}{'accuracy':>10}"]
    for g in order:
        lines.append(f"{g:<16}{totals[g]:>5}{correct.get(g, 0):>9}{correct.get(g, 0) / max(1, totals[g]):>10.1%}")
    return lines


def format_report(report: Report, show_errors: bool = False) -> str:
    order = sorted(report.totals, key=lambda g: (g in ("cue", "request", "error"), g))
    lines = _table("group", report.totals, report.correct, order)
    n = sum(report.totals.values())
    lines.append(f"{'all':<16}{n:>5}{sum(report.correct.values()):>9}{report.accuracy():>10.1%}")
    if report.class_totals:
        lines += [""] + _table("class", report.class_totals, report.class_correct, sorted(report.class_totals))
    refusals = sum(1 for row, got in report.wrong if got["kind"] == "error" and row.gold["kind"] != "error")
    lines.append(f"misreads (acted on wrongly): {len(report.misreads)}; refusals: {refusals}")
    if show_errors:
        for row, got in report.wrong:
            mark = "MISREAD " if is_misread(got, row.gold) else ""
            lines.append(f"  {mark}{row.id} {row.text!r}: expected {comparable(row.gold)}, got {comparable(got)}")
    return "\n".join(lines)
