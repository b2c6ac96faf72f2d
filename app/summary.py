"""summary.md and the paper comparison: an evaluation report as Markdown tables.

Presentation only: the figures come from the report's summary (agent.evaluation.report), which
is recomputed from the per-task outcomes when a report is read.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from agent.evaluation.report import CLAIM_AFTER, Report, claimed_rows, confirmation_rows

PAPER = {
    "baseline": (52.5, 24.9),
    "seen@1": (83.3, 13.1),
    "unseen@1": (51.9, 18.3),
    "demonstrations@2": (1.53, 0.19),
    "unseen@5": (85.3, 9.9),
    "demonstrations@5": (2.13, 0.41),
    "all@10": (93.0, 9.1),
    "demonstrations@10": (2.81, 0.87),
    "between seen@1": (70.0, 45.8),
    "between seen@3": (56.7, 26.0),
    "between all@10": (67.0, 4.6),
    "between demonstrations@10": (4.90, 0.83),
    "between baseline": (10.0, None),
}
"""Kartmann & Asfour 2023, §5.1.3 (percent, or a number of demonstrations)."""


def _pct(m: float | None, s: float | None = None) -> str:
    if m is None:
        return "–"
    return f"{100 * m:.1f} %" if s is None else f"{100 * m:.1f} ± {100 * s:.1f} %"


def _num(m: float | None, s: float | None = None) -> str:
    if m is None:
        return "–"
    return f"{m:.2f}" if s is None else f"{m:.2f} ± {s:.2f}"


def _at(stats: dict[str, Any], k: int, spread: str = "std") -> tuple[float | None, float | None]:
    if k >= len(stats["mean"]):
        return None, None
    return stats["mean"][k], stats[spread][k]


def comparison_rows(summary: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """(figure, paper, this project, this project's correct-placement variant) for the paper's
    quantitative claims; the overall spread is std_relations, as the paper's (see summarize)."""
    o, rels = summary["overall"], summary["relations"]
    rows: list[tuple[str, str, str, str]] = []

    def paper(key: str, pct: bool = True) -> str:
        m, s = PAPER[key]
        if s is None:
            return f"{m:.1f} %" if pct else f"{m:.2f}"
        return f"{m:.1f} ± {s:.1f} %" if pct else f"{m:.2f} ± {s:.2f}"

    b = o["baseline"]
    rows.append(("baseline, all tasks (over relations)", paper("baseline"),
                 _pct(b["all"]["mean"], b["all"]["std"]), _pct(b["all_correct"]["mean"], b["all_correct"]["std"])))
    for label, metric, k in (("seen after 1 interaction", "seen", 1), ("unseen after 1 interaction", "unseen", 1),
                             ("unseen after 5 interactions", "unseen", 5), ("all after 10 interactions", "all", 10)):
        key = f"{metric}@{k}"
        rows.append((label, paper(key), _pct(*_at(o[metric], k, "std_relations")),
                     _pct(*_at(o[f"{metric}_correct"], k, "std_relations"))))
        if metric in ("unseen", "all") and k in (5, 10):
            rows.append((f"demonstrations after {k}", paper(f"demonstrations@{k}", False),
                         _num(*_at(o["demonstrations"], k, "std_relations")), ""))
        if metric == "unseen" and k == 1:
            seen = [m for m in o["seen"]["mean"][2:] if m is not None]
            seen_c = [m for m in o["seen_correct"]["mean"][2:] if m is not None]
            rng: Callable[[list[float]], str] = lambda v: f"{100 * min(v):.1f}–{100 * max(v):.1f} %" if v else "–"  # noqa: E731
            rows.append(("seen plateau, interactions 2–10", "89–92 %", rng(seen), rng(seen_c)))
            rows.append(("demonstrations after 2", paper("demonstrations@2", False),
                         _num(*_at(o["demonstrations"], 2, "std_relations")), ""))
    if "between" in rels:
        r = rels["between"]
        rows.append(("between: seen after 1", paper("between seen@1"), _pct(*_at(r["seen"], 1)), _pct(*_at(r["seen_correct"], 1))))
        rows.append(("between: seen after 3", paper("between seen@3"), _pct(*_at(r["seen"], 3)), _pct(*_at(r["seen_correct"], 3))))
        last = len(r["all"]["mean"]) - 1
        rows.append((f"between: all after {last}", paper("between all@10"), _pct(*_at(r["all"], last)),
                     _pct(*_at(r["all_correct"], last))))
        rows.append((f"between: demonstrations after {last}", paper("between demonstrations@10", False),
                     _num(*_at(r["demonstrations"], last)), ""))
        rows.append(("between: baseline", paper("between baseline"), _pct(r["baseline"]["all"]),
                     _pct(r["baseline"]["all_correct"])))
    return rows


def _points(claimed: float | None, correct: float | None) -> str:
    return "–" if claimed is None or correct is None else f"{100 * (claimed - correct):.1f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def markdown_summary(report: Report) -> str:
    """summary.md: the aggregate curves as a table, the paper comparison, one line per relation."""
    s, cfg, run = report.summary, report.config, report.run or {}
    o = s["overall"]
    out = ["# Evaluation summary", ""]
    demos = cfg.get("demonstrations", {})
    out.append(f"{o['relations']} relations × {cfg['repetitions']} repetitions ({o['scenarios']} learning scenarios), "
               f"{demos.get('count', '?')} demonstrations from `{demos.get('path', '?')}`, seed {cfg['seed']}, "
               f"{cfg['candidates']} candidates per plan."
               + (f" Protocol: {cfg['protocol']}." if "protocol" in cfg else ""))
    if run:
        plans = run.get("plans", {})
        out.append(f"Run: mode {run.get('mode')}, {run.get('workers')} worker(s), {run.get('total_seconds')} s in total; "
                   f"{plans.get('count')} plans, median {plans.get('median_ms')} ms, 95th percentile {plans.get('p95_ms')} ms.")
    out += ["", "*Feasible*: the robot found a feasible placing position (the paper's metric). "
            "*Correct*: feasible, and the simulated person judges that the position satisfies the relation.", ""]

    out += ["## All relations", "",
            "Mean ± standard deviation over all learning scenarios (pooled), after k interactions.", ""]
    rows = []
    for k in s["interactions"]:
        rows.append([str(k), _num(*_at(o["demonstrations"], k))]
                    + [_pct(*_at(o[m], k)) for m in ("seen", "unseen", "all", "seen_correct", "unseen_correct", "all_correct")])
    out += _table(["k", "demonstrations", "seen", "unseen", "all", "seen (correct)", "unseen (correct)", "all (correct)"], rows)
    b = o["baseline"]
    out += ["", f"Baseline (Table 1), all tasks, over relations: feasible {_pct(b['all']['mean'], b['all']['std'])}, "
            f"correct {_pct(b['all_correct']['mean'], b['all_correct']['std'])}.", ""]

    out += ["## Compared with the paper", "",
            "Overall spreads here are the standard deviation between the relations' means, which is what the "
            "paper's figures are (see docs/evaluation.md); per-relation spreads are over repetitions.", ""]
    out += _table(["figure", "paper", "here (feasible)", "here (correct)"], comparison_rows(s))

    out += ["", "## Per relation", "",
            "After the first and the last interaction, mean ± standard deviation over repetitions.", ""]
    rows = []
    for rel, r in s["relations"].items():
        last = len(r["all"]["mean"]) - 1
        rows.append([f"`{rel}`", str(r["tasks"]), _pct(*_at(r["seen"], 1)), _pct(*_at(r["unseen"], 1)),
                     _pct(*_at(r["all"], last)), _pct(*_at(r["all_correct"], last)), _num(*_at(r["demonstrations"], last)),
                     _pct(r["baseline"]["all"]), _pct(r["baseline"]["all_correct"])])
    out += _table(["relation", "tasks", "seen after 1", "unseen after 1", "all at end", "all at end (correct)",
                   "demonstrations at end", "baseline", "baseline (correct)"], rows)

    corrections = "protocol" in cfg
    out += ["", "## Claimed and correct", "",
            f"After {CLAIM_AFTER} interactions (after the last where a relation has fewer tasks), means over scenarios. "
            "*Claimed*: the robot placed the target (feasible); *correct*: the person also accepts the placement; "
            "*claimed − correct*: the tasks it claims and gets wrong, in points."
            + (" *Corrections*: demonstrations given because a placement was wrong." if corrections else ""), ""]
    rows = [[name if name == "all relations" else f"`{name}`", _pct(claimed), _pct(correct), _points(claimed, correct),
             _num(demonstrations)] + ([_num(fixed)] if corrections else [])
            for name, claimed, correct, demonstrations, fixed in claimed_rows(report)]
    out += _table(["relation", "claimed", "correct", "claimed − correct", "demonstrations"]
                  + (["corrections"] if corrections else []), rows)
    confirmed = confirmation_rows(report)
    if confirmed:
        weight = cfg["confirmations"]["weight"]
        out += ["", "## Demonstrations and confirmations", "",
                f"After {CLAIM_AFTER} interactions, means over scenarios. *Confirmations*: \"Like this?\" asked where the "
                "robot was unsure and answered by the person's judge (*yes*: the placement was learned; a no is followed "
                f"by a demonstration). *Cost*: demonstrations + {weight:g} × confirmations.", ""]
        out += _table(["relation", "demonstrations", "confirmations", "of them yes", "cost"],
                      [[name if name == "all relations" else f"`{name}`", _num(d), _num(c), _num(a), _num(cost)]
                       for name, d, c, a, cost in confirmed])
    if "order" in cfg:  # evaluate --order (issue 27): only such a report has this section
        out += ["", "## Taught one after another", "",
                f"In one memory, in this order; models borrowed between relations: {'on' if cfg.get('transfer') else 'off'}. "
                "*Correct before its first*: the share of its tasks solved correctly before its own first "
                "demonstration; *demonstrations*: how many it took, means over repetitions.", ""]
        rows = [[f"`{rel}`", _pct(r["all_correct"]["mean"][0]), _num(r["demonstrations"]["mean"][-1])]
                for rel, r in s["relations"].items()]
        total = sum(r["demonstrations"]["mean"][-1] or 0.0 for r in s["relations"].values())
        out += _table(["relation", "correct before its first", "demonstrations"], rows)
        out += ["", f"Demonstrations over all {len(rows)} relations: {total:.2f}."]
    return "\n".join(out) + "\n"
