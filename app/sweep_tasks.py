"""What a sweep's workers run (a cell, or a generated data set), and the local executor.

A task never raises into its executor: it returns ("ok", result) or ("failed", one sentence),
so a cell that fails is a row of the table, not the end of the sweep. Each worker process
builds its world once and keeps it for every cell it runs (pybullet clients are per process).
The same functions run in Ray's workers (app/sweep_ray.py), so both executors give the same
reports.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import signal
import tempfile
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import active_children, get_context
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

Outcome = tuple[str, Any]
"""("ok", result) or ("failed", message)."""
Call = tuple[Callable[..., Outcome], tuple[Any, ...]]

_PARTS: Any = None


def _worker_parts() -> Any:
    global _PARTS
    if _PARTS is None:
        from app.commands.evaluate import make_sim_parts

        _PARTS = make_sim_parts()
    return _PARTS


def _failed(e: BaseException) -> Outcome:
    return "failed", f"{type(e).__name__}: {e}".strip()


@dataclass(frozen=True)
class CellTask:
    """One cell: its evaluation config, its resolved learner and its data's description."""

    key: str
    config: Any  # agent.evaluation.scenarios.EvaluationConfig
    model: Any  # agent.model.learning.ModelConfig
    data_name: str
    source: Mapping[str, Any]


def run_cell_task(task: CellTask, data_text: str) -> Outcome:
    """(the cell's evaluation report as a dict, the CPU seconds it took in this worker), or why it failed.

    CPU seconds, unlike the report's wall time, do not grow with the other jobs on a shared
    machine: they are what the cost model (docs/evaluation.md "Scaling out") counts.
    """
    try:
        from app.sweep import parse_demonstrations_text, run_cell

        parts = _worker_parts()
        start = time.process_time()
        demos = parse_demonstrations_text(data_text, task.data_name)
        if not demos:
            return "failed", f"{task.data_name} contains no demonstrations"
        report = run_cell(task.config, task.model, demos, parts, task.source)
        return "ok", (report, round(time.process_time() - start, 3))
    except Exception as e:  # a failing cell is reported in the table, not fatal to the sweep
        return _failed(e)


# --- generated data sets: `demos generate`, with the options its parser has ----------------------------


def _generate_parser() -> argparse.ArgumentParser:
    from app.commands import demos

    parser = argparse.ArgumentParser(prog="spatial-teach demos", add_help=False)
    demos.add_arguments(parser)
    return parser


def _generate_actions() -> list[argparse.Action]:
    sub = next(a for a in _generate_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return [a for a in sub.choices["generate"]._actions if a.option_strings and a.dest not in ("out", "help")]


def generate_options() -> dict[str, Any]:
    """The options of `demos generate` as the spec's `generate` table may give them (app.sweep.OptionSpec)."""
    from app.sweep import OptionSpec

    out = {}
    for a in _generate_actions():
        flag = max(a.option_strings, key=len)
        if isinstance(a, argparse._StoreTrueAction):
            out[a.dest] = OptionSpec(bool, False, None, False, flag)
        else:  # a converter that is not a type (e.g. a rate in [0, 1]) checks the value; its default tells the kind
            converter = a.type if callable(a.type) and not isinstance(a.type, type) else None
            kind = a.type if isinstance(a.type, type) else type(a.default) if a.default is not None and converter else str
            out[a.dest] = OptionSpec(kind, a.default, tuple(a.choices) if a.choices else None, a.nargs in ("+", "*"), flag,
                                     converter)
    return out


def generate_argv(options: Sequence[tuple[str, Any]]) -> list[str]:
    """The `demos generate` arguments of a data set's resolved options (defaults left out)."""
    specs = generate_options()
    argv: list[str] = []
    for name, value in options:
        spec = specs[name]
        if value is None or value == spec.default:
            continue
        if spec.kind is bool:
            argv += [spec.flag] if value else []
        elif spec.many:
            argv += [spec.flag, *map(str, value)]
        else:
            argv += [spec.flag, str(value)]
    return argv


def run_generate_task(options: tuple[tuple[str, Any], ...]) -> Outcome:
    """The JSON Lines text `spatial-teach demos generate` writes with these options."""
    try:
        from app.commands import demos

        with tempfile.TemporaryDirectory(prefix="spatial-teach-sweep-") as tmp:
            out = Path(tmp) / "demos.jsonl"
            args = _generate_parser().parse_args(["generate", "--out", str(out), *generate_argv(options)])
            with contextlib.redirect_stdout(io.StringIO()):
                status = demos.run(args)
            if status != 0 or not out.exists():
                return "failed", f"demos generate {' '.join(generate_argv(options))} exited with status {status}"
            return "ok", out.read_text(encoding="utf-8")
    except Exception as e:
        return _failed(e)


# --- the local executor ------------------------------------------------------------------------------------


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: only the parent answers it (and ends the workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalExecutor:
    """Cells in this process (workers=1) or in a pool of spawned processes, kept for every call of map."""

    name = "local"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def map(self, calls: Sequence[Call]) -> Iterator[tuple[int, Outcome]]:
        """(index, outcome) of each call, as they finish."""
        if self.workers <= 1:
            for i, (fn, args) in enumerate(calls):
                yield i, fn(*args)
            return
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"), initializer=_ignore_sigint)
        futures: dict[Future[Outcome], int] = {self._pool.submit(fn, *args): i for i, (fn, args) in enumerate(calls)}
        try:
            for fut in as_completed(futures):
                try:
                    outcome = fut.result()
                except Exception as e:  # the worker died (e.g. killed): that cell failed
                    outcome = _failed(e)
                yield futures[fut], outcome
        except BaseException:
            self.close(now=True)
            raise

    def close(self, now: bool = False) -> None:
        if self._pool is None:
            return
        if now:  # interrupted: end the workers now, not after the queue
            self._pool.shutdown(wait=False, cancel_futures=True)
            for child in active_children():
                child.terminate()
        else:
            self._pool.shutdown()
        self._pool = None
