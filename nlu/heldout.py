"""Exact-match accuracy of an Understander on labelled utterances (tests/data/nlu_heldout.jsonl).

A line is {"id", "text", "objects", "context_target"?, "gold"} where gold is a formats.md output
without "id"/"message": a command must match in kind, target, relation and references (in order),
a cue in `correction`, an error in its code. Results are grouped by the gold relation, with
cues and errors as groups of their own.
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

    @property
    def group(self) -> str:
        kind = self.gold["kind"]
        return str(self.gold["relation"]) if kind == "command" else "cue" if kind == "cue" else "error"


def read_labelled(path: str | Path) -> list[Labelled]:
    rows = []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.strip():
                d = json.loads(line)
                rows.append(Labelled(d["id"], d["text"], tuple(d["objects"]), d.get("context_target"), d["gold"]))
    return rows


def comparable(outcome: dict[str, Any]) -> dict[str, Any]:
    """The fields exact match looks at."""
    keys = {"command": ("kind", "target", "relation", "references"), "cue": ("kind", "correction"),
            "error": ("kind", "error")}[outcome["kind"]]
    return {k: outcome[k] for k in keys}


@dataclass
class Report:
    totals: dict[str, int] = field(default_factory=dict)
    correct: dict[str, int] = field(default_factory=dict)
    wrong: list[tuple[Labelled, dict[str, Any]]] = field(default_factory=list)

    def accuracy(self, group: str | None = None) -> float:
        if group is None:
            return sum(self.correct.values()) / max(1, sum(self.totals.values()))
        return self.correct.get(group, 0) / max(1, self.totals.get(group, 0))


def evaluate(understander: Understander, rows: Sequence[Labelled]) -> Report:
    report = Report()
    for row in rows:
        got = comparable(outcome_to_dict(understander.understand(row.text, list(row.objects), row.context_target)))
        ok = got == comparable(row.gold)
        report.totals[row.group] = report.totals.get(row.group, 0) + 1
        report.correct[row.group] = report.correct.get(row.group, 0) + int(ok)
        if not ok:
            report.wrong.append((row, got))
    return report


def format_report(report: Report, show_errors: bool = False) -> str:
    lines = [f"{'group':<14}{'n':>5}{'correct':>9}{'accuracy':>10}"]
    for g in sorted(report.totals, key=lambda g: (g in ("cue", "error"), g)):
        lines.append(f"{g:<14}{report.totals[g]:>5}{report.correct.get(g, 0):>9}{report.accuracy(g):>10.1%}")
    n = sum(report.totals.values())
    lines.append(f"{'all':<14}{n:>5}{sum(report.correct.values()):>9}{report.accuracy():>10.1%}")
    if show_errors:
        for row, got in report.wrong:
            lines.append(f"  {row.id} {row.text!r}: expected {comparable(row.gold)}, got {got}")
    return "\n".join(lines)
