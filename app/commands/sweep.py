"""`spatial-teach sweep SPEC.toml --out DIR`: many evaluations from one spec, locally or on Ray.

Writes DIR/cells/KEY/report.json (each cell's evaluation report, formats.md) and cell.json (its
inputs and figures), DIR/data/ (generated data sets), and the tables DIR/results.csv (and
results.parquet when pandas and pyarrow are installed), DIR/summary.md and DIR/plots/*.png.
A cell whose cell.json says "ok" is done: a re-run skips it (docs/evaluation.md "Sweeps").
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import time
import tomllib
from pathlib import Path
from typing import Any, Callable, TextIO

from agent.core.errors import FormatError

CSV_COLUMNS = ("configuration", "data", "seed", "protocol", "status", "seen_after_1", "unseen_after_1", "claimed",
               "correct", "demonstrations", "plan_median_ms", "key", "error")
LABELS = {"seen_after_1": "seen after 1 [%]", "unseen_after_1": "unseen after 1 [%]", "claimed": "claimed after the last [%]",
          "correct": "correct after the last [%]", "demonstrations": "demonstrations after the last",
          "plan_median_ms": "plan time, median [ms]"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", type=Path, metavar="SPEC.toml", help="the sweep: learner, configurations, grid, data, seeds, protocols")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (cells already there are kept)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local processes (default: the number of CPUs; 1 = in this process)")
    where.add_argument("--ray", metavar="ADDRESS", help="run the cells on a Ray cluster (host:port, or auto); needs the [cluster] extra")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")


def read_spec(path: Path) -> Any:
    from app.sweep import SpecError, parse_spec
    from app.sweep_tasks import generate_options

    if not path.is_file():
        raise FormatError("no such sweep spec", str(path))
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise FormatError(f"not a TOML file: {e}", str(path)) from None
    try:
        return parse_spec(raw, path.resolve().parent, generate_options())
    except SpecError as e:
        raise FormatError(str(e), str(path)) from None


def code() -> dict[str, str]:
    """The code a report depends on: the version and a hash of agent/, sim/ and templates/."""
    import agent
    import sim
    from agent import __version__
    from agent.core.paths import templates_dir
    from app.sweep import code_version

    roots = [Path(agent.__file__).parent, Path(sim.__file__).parent, templates_dir()]
    return {"version": __version__, "sources": code_version(roots)}


class Plan:
    """The sweep's cells with their keys, what is done, and the data each pending cell needs."""

    def __init__(self, spec: Any, out: Path) -> None:
        from app.sweep import cell_inputs, cell_key

        self.spec, self.out = spec, out
        self.code = code()
        self.texts: dict[str, str] = {}  # data set name -> its JSON Lines text (files read now, generated when needed)
        self.sha: dict[str, str | None] = {}
        self.data_files: dict[str, Path] = {}
        for d in spec.data:
            if d.path is not None:
                text = d.path.read_bytes()
                self.texts[d.name], self.sha[d.name] = text.decode("utf-8", "replace"), hashlib.sha256(text).hexdigest()
            else:
                ident = json.dumps({"data": d.identity(None), "code": self.code}, sort_keys=True)
                self.data_files[d.name] = out / "data" / f"{hashlib.sha256(ident.encode()).hexdigest()[:20]}.jsonl"
                self.sha[d.name] = None
        self.cells = spec.cells()
        self.inputs = [cell_inputs(spec, c, self.sha[c.data.name], self.code) for c in self.cells]
        self.keys = [cell_key(i) for i in self.inputs]
        self.records: dict[str, dict[str, Any]] = {}
        for key in dict.fromkeys(self.keys):
            record = self._record(key)
            if record is not None and record.get("status") == "ok" and (self.cell_dir(key) / "report.json").is_file():
                self.records[key] = record

    def cell_dir(self, key: str) -> Path:
        return self.out / "cells" / key

    def _record(self, key: str) -> dict[str, Any] | None:
        try:
            record = json.loads((self.cell_dir(key) / "cell.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return record if isinstance(record, dict) else None

    def pending(self) -> list[int]:
        """Indices of the cells to run, one per key."""
        seen: set[str] = set()
        out = []
        for i, key in enumerate(self.keys):
            if key not in self.records and key not in seen:
                seen.add(key)
                out.append(i)
        return out


def _write_json(path: Path, value: Any) -> None:
    from agent.core.outputs import check_output, write_atomically

    check_output(path, "json")
    write_atomically(path, lambda fh: fh.write(json.dumps(value, separators=(",", ":")) + "\n"))


def _source(plan: Plan, data: Any) -> dict[str, Any]:
    from app.commands.evaluate import display_path

    if data.path is not None:
        return {"path": display_path(data.path), "sha256": plan.sha[data.name]}
    return {"generate": data.identity(None)["generate"], "sha256": plan.sha[data.name]}


def _writer(text: str) -> Callable[[TextIO], object]:
    return lambda fh: fh.write(text)


def execute(plan: Plan, executor: Any, progress: Any = None) -> int:
    """Run the pending cells (generating their data first); write each one as it finishes. Cells run."""
    from agent.core.outputs import check_output, write_atomically
    from app.sweep import evaluation_config, metrics
    from app.sweep_tasks import Call, CellTask, run_cell_task, run_generate_task

    pending = plan.pending()
    failed_data: dict[str, str] = {}
    missing = list(dict.fromkeys(plan.cells[i].data.name for i in pending if plan.cells[i].data.name not in plan.texts))
    by_name = {d.name: d for d in plan.spec.data}
    for name in missing:  # generated by an earlier run: read back
        if plan.data_files[name].is_file():
            plan.texts[name] = plan.data_files[name].read_text(encoding="utf-8")
    missing = [n for n in missing if n not in plan.texts]
    if missing:
        (plan.out / "data").mkdir(exist_ok=True)
        calls: list[Call] = [(run_generate_task, (by_name[n].generate,)) for n in missing]
        for i, (status, result) in executor.map(calls):
            name = missing[i]
            if status == "ok":
                write_atomically(check_output(plan.data_files[name], "jsonl"), _writer(result))
                plan.texts[name] = result
            else:
                failed_data[name] = f"generating {name} failed: {result}"
    for d in plan.spec.data:
        if d.name in plan.texts and plan.sha[d.name] is None:
            plan.sha[d.name] = hashlib.sha256(plan.texts[d.name].encode("utf-8")).hexdigest()
    runnable, total, done = [], len(dict.fromkeys(plan.keys)), len(plan.records)
    if progress:
        progress(done, total)
    for i in pending:
        cell = plan.cells[i]
        if cell.data.name in failed_data:
            _store(plan, i, {"status": "failed", "error": failed_data[cell.data.name]})
            done += 1
            if progress:
                progress(done, total)
            continue
        runnable.append(i)
    cell_calls: list[Call] = [(run_cell_task, (CellTask(plan.keys[i], evaluation_config(plan.spec, plan.cells[i]), plan.cells[i].configuration.model,
                                        plan.cells[i].data.name, _source(plan, plan.cells[i].data)),
                              plan.texts[plan.cells[i].data.name])) for i in runnable]
    for j, (status, result) in executor.map(cell_calls):
        i = runnable[j]
        if status == "ok":
            report, cpu_seconds = result
            cell_dir = plan.cell_dir(plan.keys[i])
            cell_dir.mkdir(parents=True, exist_ok=True)
            _write_json(cell_dir / "report.json", report)  # first: cell.json saying "ok" marks the cell done
            _store(plan, i, {"status": "ok", "metrics": metrics(report), "run": report.get("run"), "cpu_seconds": cpu_seconds})
        else:
            _store(plan, i, {"status": "failed", "error": result})
        done += 1
        if progress:
            progress(done, total)
    return len(runnable)


def _store(plan: Plan, i: int, outcome: dict[str, Any]) -> None:
    cell, key = plan.cells[i], plan.keys[i]
    record = {"key": key, "configuration": cell.configuration.name, "data": cell.data.name, "seed": cell.seed,
              "protocol": cell.protocol, **outcome, "inputs": plan.inputs[i]}
    cell_dir = plan.cell_dir(key)
    cell_dir.mkdir(parents=True, exist_ok=True)
    _write_json(cell_dir / "cell.json", record)
    plan.records[key] = record


# --- the tables ------------------------------------------------------------------------------------------


def rows(plan: Plan) -> list[dict[str, Any]]:
    """One row per cell of the spec, in its order (a failed cell: status failed and its error)."""
    out = []
    for cell, key in zip(plan.cells, plan.keys):
        record = plan.records.get(key, {"status": "not run"})
        row = {"configuration": cell.configuration.name, "data": cell.data.name, "seed": cell.seed, "protocol": cell.protocol,
               "status": record["status"], "key": key, "error": record.get("error", "")}
        row |= {m: (record.get("metrics") or {}).get(m) for m in LABELS}
        out.append(row)
    return out


def _fmt(metric: str, value: float | None) -> str:
    if value is None:
        return "–"
    return f"{value:.2f}" if metric in ("demonstrations", "plan_median_ms") else f"{value:.1f}"


def by_configuration(table: list[dict[str, Any]]) -> dict[str, dict[str, tuple[float, float, int]]]:
    """Per configuration and metric: (mean, population std, cells) over its cells that ran."""
    from app.sweep import spread

    out: dict[str, dict[str, tuple[float, float, int]]] = {}
    for row in table:
        out.setdefault(row["configuration"], {})
    for name in out:
        for m in LABELS:
            values = [r[m] for r in table if r["configuration"] == name and r["status"] == "ok" and r[m] is not None]
            if values:
                mean, std = spread(values)
                out[name][m] = (mean, std, len(values))
    return out


def summary_markdown(plan: Plan, table: list[dict[str, Any]]) -> str:
    spec = plan.spec
    ok = sum(r["status"] == "ok" for r in table)
    lines = [f"# Sweep: {spec.name}", "",
             f"{len(table)} cells ({len(spec.configurations)} configurations × {len(spec.data)} data sets × "
             f"{len(spec.seeds)} seeds × {len(spec.protocols)} protocols) of the `{spec.learner}` learner, "
             f"{spec.repetitions} repetitions, relations: {', '.join(spec.relations) if spec.relations else 'all in each file'}; "
             f"{ok} ran, {len(table) - ok} failed. Code {plan.code['version']}, sources {plan.code['sources'][:12]}.", "",
             "*Claimed*: the robot found a feasible placement (the paper's metric), after the last interaction. "
             "*Correct*: feasible and judged correct by the simulated person. Plan time varies between runs; the other "
             "figures do not.", "",
             "## By configuration", "",
             "Mean ± standard deviation (population) over the configuration's cells (data sets × seeds × protocols).", "",
             "| configuration | cells | seen after 1 | unseen after 1 | claimed | correct | demonstrations | plan median ms |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, stats in by_configuration(table).items():
        cells = sum(r["configuration"] == name for r in table)
        figures = [f"{_fmt(m, stats[m][0])} ± {_fmt(m, stats[m][1])}" if m in stats else "–" for m in LABELS]
        lines.append(f"| {name} | {cells} | " + " | ".join(figures) + " |")
    lines += ["", "## Cells", "",
              "| configuration | data | seed | protocol | seen / unseen after 1 | claimed | demonstrations | correct | plan median ms |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in table:
        head = f"| {r['configuration']} | {r['data']} | {r['seed']} | {r['protocol']} | "
        if r["status"] != "ok":
            lines.append(head + f"{r['status']}: {r['error']} | | | | |".replace("\n", " "))
            continue
        lines.append(head + f"{_fmt('seen_after_1', r['seen_after_1'])} / {_fmt('unseen_after_1', r['unseen_after_1'])} | "
                     f"{_fmt('claimed', r['claimed'])} | {_fmt('demonstrations', r['demonstrations'])} | "
                     f"{_fmt('correct', r['correct'])} | {_fmt('plan_median_ms', r['plan_median_ms'])} |")
    return "\n".join(lines) + "\n"


def write_tables(plan: Plan, plots: bool) -> list[Path]:
    """results.csv and summary.md; results.parquet and the plots only when the results changed (or are missing)."""
    from agent.core.outputs import check_output, write_atomically

    table = rows(plan)
    paths = [plan.out / "results.csv", plan.out / "summary.md"]
    for p in paths:
        check_output(p, "text")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    try:
        redraw = paths[0].read_text(encoding="utf-8") != buffer.getvalue()
    except OSError:
        redraw = True
    write_atomically(paths[0], lambda fh: fh.write(buffer.getvalue()))
    write_atomically(paths[1], lambda fh: fh.write(summary_markdown(plan, table)))
    parquet = plan.out / "results.parquet"
    if redraw or not parquet.is_file():  # pandas takes a second to import: not for a sweep with nothing new
        paths += [p for p in [_write_parquet(parquet, table)] if p]
    if plots:
        from app.plots import plot_sweep

        plot_dir = plan.out / "plots"
        if redraw or not plot_dir.is_dir():
            plot_dir.mkdir(exist_ok=True)
            paths += plot_sweep(by_configuration(table), LABELS, plot_dir)
    return paths


def _write_parquet(path: Path, table: list[dict[str, Any]]) -> Path | None:
    """results.parquet when pandas and pyarrow are already installed (they are not added for this)."""
    import importlib.util

    if importlib.util.find_spec("pandas") is None or importlib.util.find_spec("pyarrow") is None:
        return None
    import pandas
    from agent.core.outputs import check_output, write_binary_atomically

    frame = pandas.DataFrame(table, columns=list(CSV_COLUMNS))
    write_binary_atomically(check_output(path, "parquet"), lambda fh: frame.to_parquet(fh, index=False))
    return path


def make_executor(args: argparse.Namespace, cells: int) -> Any:
    """Ray at --ray; else local processes, no more than there are cells to run."""
    import os

    if args.ray:
        from app.sweep_ray import RayExecutor

        return RayExecutor(args.ray)
    from app.sweep_tasks import LocalExecutor

    return LocalExecutor(min(cells, args.workers if args.workers is not None else os.cpu_count() or 1))


def run(args: argparse.Namespace) -> int:
    from agent.core.outputs import check_output_dir
    from app.commands.evaluate import ProgressBar

    if args.workers is not None and args.workers < 1:
        raise FormatError("--workers must be at least 1")
    start = time.perf_counter()
    spec = read_spec(args.spec)
    check_output_dir(args.out)
    args.out.mkdir(exist_ok=True)
    (args.out / "cells").mkdir(exist_ok=True)
    plan = Plan(spec, args.out)
    todo = len(plan.pending())
    ran = 0
    if todo:
        executor = make_executor(args, todo)
        try:
            ran = execute(plan, executor, ProgressBar(desc="sweeping", unit="cell"))
        finally:
            executor.close()
    paths = write_tables(plan, plots=not args.no_plots)
    table = rows(plan)
    failed = [r for r in table if r["status"] != "ok"]
    cells = len(dict.fromkeys(plan.keys))
    print(f"{cells} cells: {cells - todo} already done, {ran} run, {len(failed)} failed, in {time.perf_counter() - start:.1f} s")
    for r in failed:
        print(f"  failed: {r['configuration']} / {r['data']} / seed {r['seed']} / {r['protocol']}: {r['error']}")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 1 if failed else 0
