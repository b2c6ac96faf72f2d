"""The evaluation report's summary, its validation against formats.md, and its Markdown table.

Pure: dicts in, dicts and strings out. The summary is recomputed from the per-task outcomes, so a
report can be re-judged or re-summarised by anyone, and `validate_report` checks that it was.

Ratios are fractions in [0, 1]. "seen" is undefined before the first interaction and "unseen"
after the last: those entries are null, never 0.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

METRICS = ("seen", "unseen", "all", "seen_correct", "unseen_correct", "all_correct")
"""Success ratios: "feasible" (the paper's metric: a feasible candidate was found) and
"_correct" (feasible *and* the simulated person judges the placement to satisfy the relation)."""

DECIMALS = 6


# --- per scenario ---------------------------------------------------------------------------------


def _ratio(outcomes: Sequence[dict[str, Any]], correct: bool) -> float | None:
    if not outcomes:
        return None
    key = "correct" if correct else "solved"
    return sum(1 for o in outcomes if o[key] is True) / len(outcomes)


def scenario_curves(repetition: dict[str, Any]) -> dict[str, list[float | None]]:
    """Per interaction k = 0..n: the success ratios and the number of demonstrations so far."""
    order = repetition["order"]
    curves: dict[str, list[float | None]] = {m: [] for m in (*METRICS, "demonstrations")}
    for it in repetition["interactions"]:
        k, tasks = it["after"], it["tasks"]
        groups = {"seen": order[:k], "unseen": order[k:], "all": order}
        for name, ids in groups.items():
            outcomes = [tasks[i] for i in ids]
            curves[name].append(_ratio(outcomes, False))
            curves[f"{name}_correct"].append(_ratio(outcomes, True))
        curves["demonstrations"].append(float(it["demonstrations"]))
    return curves


def baseline_ratios(baseline: dict[str, Any] | None) -> dict[str, float | None]:
    if baseline is None:
        return {"all": None, "all_correct": None}
    outcomes = list(baseline["tasks"].values())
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
    for metric in (*METRICS, "demonstrations"):
        stats = [mean_std(_stack(curves, metric, k)) for k in range(n_interactions)]
        out[metric] = {"mean": [m for m, _ in stats], "std": [s for _, s in stats]}
    return out


def summarize(report: dict[str, Any]) -> dict[str, Any]:
    """Means and standard deviations per interaction, per relation and over all relations.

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
    for rel, entry in report["relations"].items():
        curves = [scenario_curves(rep) for rep in entry["repetitions"]]
        n_int = max((len(c["all"]) for c in curves), default=0)
        longest = max(longest, n_int)
        series = _series(curves, n_int)
        base = baseline_ratios(entry.get("baseline"))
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


# --- validation -----------------------------------------------------------------------------------


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _check_outcome(o: Any, where: str, problems: list[str]) -> None:
    if not isinstance(o, dict):
        problems.append(f"{where}: expected an object")
        return
    solved, pos, correct = o.get("solved"), o.get("position", "missing"), o.get("correct", "missing")
    if not isinstance(solved, bool):
        problems.append(f"{where}.solved: expected true or false")
        return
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


def _check_tasks(tasks: Any, ids: set[str], where: str, problems: list[str]) -> None:
    if not isinstance(tasks, dict):
        problems.append(f"{where}: expected an object of outcomes by task id")
        return
    if set(tasks) != ids:
        problems.append(f"{where}: task ids {sorted(tasks)} differ from the order's {sorted(ids)}")
    for tid, o in tasks.items():
        _check_outcome(o, f"{where}.{tid}", problems)


def _check_repetition(rep: Any, where: str, problems: list[str]) -> None:
    if not isinstance(rep, dict) or not isinstance(rep.get("order"), list) or not isinstance(rep.get("interactions"), list):
        problems.append(f"{where}: expected an object with an order and interactions")
        return
    order, interactions = rep["order"], rep["interactions"]
    ids = set(order)
    if len(ids) != len(order) or not all(isinstance(i, str) for i in order):
        problems.append(f"{where}.order: expected distinct task ids")
    if len(interactions) != len(order) + 1:
        problems.append(f"{where}.interactions: expected {len(order) + 1} (k = 0..{len(order)}), got {len(interactions)}")
    previous = 0
    for k, it in enumerate(interactions):
        w = f"{where}.interactions[{k}]"
        if not isinstance(it, dict):
            problems.append(f"{w}: expected an object")
            continue
        if it.get("after") != k:
            problems.append(f"{w}.after: expected {k}")
        n = it.get("demonstrations")
        if not _is_int(n) or not previous <= n <= previous + (1 if k else 0):
            problems.append(f"{w}.demonstrations: expected {previous} or, after a demonstration, one more")
        elif k and "demonstrated" in it and it["demonstrated"] != (n == previous + 1):
            problems.append(f"{w}.demonstrated: disagrees with the number of demonstrations")
        if k and k <= len(order) and it.get("task", order[k - 1]) != order[k - 1]:
            problems.append(f"{w}.task: expected the order's task {order[k - 1]}")
        previous = n if _is_int(n) else previous
        _check_tasks(it.get("tasks"), ids, f"{w}.tasks", problems)
    if interactions and isinstance(interactions[0], dict) and interactions[0].get("demonstrations") != 0:
        problems.append(f"{where}.interactions[0].demonstrations: the robot starts with none")


def validate_report(report: Any) -> list[str]:
    """Every way `report` departs from formats.md's "Evaluation report" (empty: valid)."""
    problems: list[str] = []
    if not isinstance(report, dict):
        return ["report: expected a JSON object"]
    for key in ("config", "relations", "summary"):
        if key not in report:
            problems.append(f"{key}: is missing")
    if problems:
        return problems
    config = report["config"]
    for key in ("seed", "repetitions", "candidates"):
        if not _is_int(config.get(key)):
            problems.append(f"config.{key}: expected an integer")
    if not isinstance(report["relations"], dict):
        return problems + ["relations: expected an object keyed by relation id"]
    for rel, entry in report["relations"].items():
        where = f"relations.{rel}"
        if not isinstance(entry, dict) or not isinstance(entry.get("repetitions"), list):
            problems.append(f"{where}: expected an object with baseline and repetitions")
            continue
        if _is_int(config.get("repetitions")) and len(entry["repetitions"]) != config["repetitions"]:
            problems.append(f"{where}.repetitions: expected {config['repetitions']}, got {len(entry['repetitions'])}")
        orders = []
        for i, rep in enumerate(entry["repetitions"]):
            _check_repetition(rep, f"{where}.repetitions[{i}]", problems)
            if isinstance(rep, dict) and isinstance(rep.get("order"), list):
                orders.append(set(rep["order"]))
        if any(o != orders[0] for o in orders):
            problems.append(f"{where}.repetitions: the repetitions order different task sets")
        base = entry.get("baseline", "missing")
        if base == "missing":
            problems.append(f"{where}.baseline: is missing (null when the relation has none)")
        elif base is not None:
            if not isinstance(base, dict):
                problems.append(f"{where}.baseline: expected an object or null")
            else:
                _check_tasks(base.get("tasks"), orders[0] if orders else set(base.get("tasks") or {}),
                             f"{where}.baseline.tasks", problems)
    if not problems and report["summary"] != summarize(report):
        problems.append("summary: does not match the per-task outcomes (recompute with agent.evaluation.report.summarize)")
    return problems


# --- Markdown -------------------------------------------------------------------------------------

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
            rng = lambda v: f"{100 * min(v):.1f}–{100 * max(v):.1f} %" if v else "–"  # noqa: E731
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


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def markdown_summary(report: dict[str, Any]) -> str:
    """summary.md: the aggregate curves as a table, the paper comparison, one line per relation."""
    s, cfg, run = report["summary"], report["config"], report.get("run", {})
    o = s["overall"]
    out = ["# Evaluation summary", ""]
    demos = cfg.get("demonstrations", {})
    out.append(f"{o['relations']} relations × {cfg['repetitions']} repetitions ({o['scenarios']} learning scenarios), "
               f"{demos.get('count', '?')} demonstrations from `{demos.get('path', '?')}`, seed {cfg['seed']}, "
               f"{cfg['candidates']} candidates per plan.")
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
    return "\n".join(out) + "\n"
