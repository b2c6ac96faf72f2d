"""The paper's evaluation figures from a report summary (the project's only matplotlib user).

Colours follow the paper's Figure 7: seen green, unseen orange, all blue, baseline grey,
demonstrations purple. Solid lines are the paper's metric (a feasible placement was found);
dashed lines additionally require the simulated person to judge the placement correct.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

COLOURS = {"seen": "#2ca02c", "unseen": "#ff7f0e", "all": "#1f77b4", "baseline": "#808080", "demonstrations": "#3d283f"}


def _band(ax: Any, x: list[int], stats: dict[str, Any], spread: str, colour: str, label: str, band: bool = True,
          style: str = "-") -> None:
    import numpy as np

    mean = np.array([np.nan if m is None else m for m in stats["mean"]], float)
    std = np.array([np.nan if s is None else s for s in stats[spread]], float)
    scale = 100.0 if label != "demonstrations" else 1.0
    ax.plot(x, scale * mean, style, color=colour, label=label, marker="o" if style == "-" else None, markersize=3)
    if band:
        ax.fill_between(x, scale * (mean - std), scale * (mean + std), color=colour, alpha=0.15, linewidth=0)


def _panel(ax: Any, series: dict[str, Any], x: list[int], spread: str, baseline: dict[str, Any], title: str,
           legend: bool) -> tuple[list[Any], list[str]]:
    """Draw one panel; return its legend entries (handles, labels)."""
    for metric in ("all", "seen", "unseen"):
        _band(ax, x, series[metric], spread, COLOURS[metric], metric)
        _band(ax, x, series[f"{metric}_correct"], spread, COLOURS[metric], f"{metric} (correct)", band=False, style="--")
    base_m, base_s = baseline["all"]
    if base_m is not None:
        ax.axhline(100 * base_m, color=COLOURS["baseline"], label="baseline")
        if base_s:
            ax.axhspan(100 * (base_m - base_s), 100 * (base_m + base_s), color=COLOURS["baseline"], alpha=0.1)
    if baseline["all_correct"][0] is not None:
        ax.axhline(100 * baseline["all_correct"][0], color=COLOURS["baseline"], linestyle="--", label="baseline (correct)")
    ax.set_ylim(-5, 105)
    ax.set_xlim(x[0], x[-1])
    ax.set_xticks(x)
    ax.set_xlabel("interactions")
    ax.set_ylabel("tasks solved [%]")
    ax.set_title(title)
    twin = ax.twinx()
    _band(twin, x, series["demonstrations"], spread, COLOURS["demonstrations"], "demonstrations")
    twin.set_ylim(-0.5, max(x[-1], 1) + 0.5)
    twin.set_ylabel("demonstrations", color=COLOURS["demonstrations"])
    lines, labels = ax.get_legend_handles_labels()
    lines2, labels2 = twin.get_legend_handles_labels()
    if legend:
        ax.legend(lines + lines2, labels + labels2, loc="lower right", fontsize="small", ncols=2)
    return lines + lines2, labels + labels2


def _save(fig: Any, path: Path, dpi: int) -> None:
    """A figure as PNG through the output door: checked (never over the memory or another kind of
    file), written atomically, a link at `path` replaced rather than written through."""
    from agent.core.outputs import check_output, write_binary_atomically
    from agent.core.paths import default_memory_path

    check_output(path, "png", protect=[default_memory_path()])
    write_binary_atomically(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi))


FIGURES = ("aggregate.png", "relations.png")
"""The figures plot_summary writes (evaluate checks them before it runs)."""


def plot_summary(summary: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Write aggregate.png (all relations) and relations.png (one panel per relation); their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    o = summary["overall"]
    x = summary["interactions"]
    fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    base = {k: (o["baseline"][k]["mean"], o["baseline"][k]["std"]) for k in ("all", "all_correct")}
    _panel(ax, o, x, "std_relations", base,
           f"All relations ({o['relations']} relations, {o['scenarios']} scenarios; bands: std between relations)", True)
    paths.append(out / "aggregate.png")
    _save(fig, paths[-1], 120)
    plt.close(fig)

    rels = summary["relations"]
    if rels:
        ncols = min(4, len(rels))
        nrows = -(-len(rels) // ncols)
        fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.4 * nrows), layout="constrained", squeeze=False)
        entries: dict[str, Any] = {}
        for i, (rel, r) in enumerate(rels.items()):
            ax = axes[i // ncols][i % ncols]
            xr = list(range(len(r["all"]["mean"])))
            handles, labels = _panel(ax, r, xr, "std", {k: (r["baseline"][k], None) for k in ("all", "all_correct")},
                                     rel, False)
            entries.update({label: h for h, label in zip(handles, labels) if label not in entries})
        fig.legend(list(entries.values()), list(entries), loc="outside lower center", ncols=len(entries),
                   fontsize="small")
        for j in range(len(rels), nrows * ncols):
            axes[j // ncols][j % ncols].set_visible(False)
        paths.append(out / "relations.png")
        _save(fig, paths[-1], 100)
        plt.close(fig)
    return paths


def plot_sweep(stats: dict[str, dict[str, tuple[float, float, int]]], labels: dict[str, str], out_dir: str | Path) -> list[Path]:
    """One PNG per metric of a sweep: the configurations side by side, mean ± std over their cells."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    names = list(stats)
    for metric, label in labels.items():
        present = [n for n in names if metric in stats[n]]
        if not present:
            continue
        fig, ax = plt.subplots(figsize=(max(4.0, 1.1 * len(present) + 2.0), 4.0), layout="constrained")
        means = [stats[n][metric][0] for n in present]
        stds = [stats[n][metric][1] for n in present]
        ax.bar(range(len(present)), means, yerr=stds, capsize=4, color=COLOURS["all"], alpha=0.8)
        ax.set_xticks(range(len(present)), present, rotation=20 if len(present) > 3 else 0, ha="right" if len(present) > 3 else "center",
                      fontsize="small")
        ax.set_ylabel(label)
        ax.set_title(f"{label}: mean ± std over each configuration's cells", fontsize="medium")
        paths.append(out / f"{metric}.png")
        _save(fig, paths[-1], 100)
        plt.close(fig)
    return paths
