"""Sweeps: many evaluations (configurations × data sets × seeds × protocols) from one spec.

A spec (a TOML table, docs/evaluation.md "Sweeps") names a base learner, configurations
(overrides of its ModelConfig fields by dotted path, e.g. "planning.gate"), a grid crossed
with them, data sets (files, or options of `demos generate`), evaluation seeds and protocols.
Each cell is one evaluation. Its key is a sha256 of everything its report depends on (the
resolved configuration with every default, the data's sha256 or its generate options, the
protocol, seed, repetitions, relations and the code), so a re-run skips the cells it has, an
interrupted sweep resumes, and changing one field reruns only the cells that field touches.

This module validates, expands and runs one cell on given parts; the command (app) owns the
executors, the files and the world.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import types
import typing
from dataclasses import asdict, dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from agent.core.formats import Where, iter_json_lines, parse_demonstration
from agent.core.world import Demonstration
from agent.evaluation.scenarios import EvaluationConfig, Parts, evaluate
from agent.model.learning import LEARNERS, ModelConfig, default_candidates

SPEC_KEYS = ("name", "learner", "configurations", "grid", "data", "seeds", "protocols", "repetitions", "relations")
NONE = "none"
"""TOML has no null: the string "none" sets a field that may be None (e.g. "planning.gate")."""
KEY_LENGTH = 20
"""Hex digits of a cell's key kept in its folder name (80 bits)."""
METRICS = ("seen_after_1", "unseen_after_1", "claimed", "correct", "demonstrations", "plan_median_ms")
"""Per cell: seen and unseen after one interaction, claimed (a feasible placement, the paper's
metric) and correct after the last one, demonstrations after the last one, a plan's median time."""


class SpecError(ValueError):
    """A spec that cannot run, in one sentence that starts with the field it is about."""


@dataclass(frozen=True)
class OptionSpec:
    """One option a data set's `generate` table may give (from `demos generate`'s parser)."""

    kind: type
    default: Any = None
    choices: tuple[Any, ...] | None = None
    many: bool = False
    flag: str = ""
    """The command-line spelling, e.g. "--per-relation"."""
    check: Callable[[str], Any] | None = None
    """The parser's own conversion of one value (e.g. a rate in [0, 1]), run on the spec's value."""


@dataclass(frozen=True)
class Configuration:
    """A named learner: the base preset with overrides applied, every field resolved."""

    name: str
    learner: str
    """The preset it starts from (the spec's `learner`, or the configuration's own)."""
    model: ModelConfig
    candidates: int


@dataclass(frozen=True)
class DataSource:
    """A data set: a file (`path`, read by the command) or `demos generate` options."""

    name: str
    path: Path | None = None
    generate: tuple[tuple[str, Any], ...] | None = None
    """The options that differ from their defaults, sorted: {} and {seed = 0} are the same data,
    and an option added to `demos generate` later leaves the keys of the data sets that do not use it."""

    def identity(self, sha256: str | None) -> dict[str, Any]:
        if self.generate is not None:
            return {"generate": {k: list(v) if isinstance(v, tuple) else v for k, v in self.generate}}
        return {"sha256": sha256}


@dataclass(frozen=True)
class Cell:
    configuration: Configuration
    data: DataSource
    seed: int
    protocol: str


@dataclass(frozen=True)
class SweepSpec:
    name: str
    learner: str
    configurations: tuple[Configuration, ...]
    data: tuple[DataSource, ...]
    seeds: tuple[int, ...]
    protocols: tuple[str, ...]
    repetitions: int
    relations: tuple[str, ...] | None

    def cells(self) -> list[Cell]:
        """Configuration-major, then data, seed, protocol: the order of every table."""
        return [Cell(c, d, s, p) for c in self.configurations for d in self.data for s in self.seeds for p in self.protocols]


# --- protocols ------------------------------------------------------------------------------------


def known_protocols() -> tuple[str, ...]:
    """The protocols this code's evaluation has: "paper" until EvaluationConfig has a `protocol`."""
    from agent.evaluation import scenarios

    from agent.core import defaults

    by_field = {f.name: f for f in fields(EvaluationConfig)}
    if "protocol" not in by_field:
        return ("paper",)
    default: tuple[str, ...] = (str(by_field["protocol"].default),)
    return tuple(getattr(defaults, "PROTOCOLS", getattr(scenarios, "PROTOCOLS", default)))


# --- configurations: dotted overrides of a ModelConfig ----------------------------------------------


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{"planning": {"gate": 0.99}} and {"planning.gate": 0.99} both give {"planning.gate": 0.99}."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out |= _flatten(v, path + ".")
        else:
            out[path] = v
    return out


def _optional_of(hint: Any) -> tuple[Any, bool]:
    """(the type inside `X | None`, whether None is allowed)."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return (args[0] if len(args) == 1 else hint), len(args) < len(typing.get_args(hint))
    return hint, False


def _coerce(value: Any, hint: Any, where: str) -> Any:
    inner, nullable = _optional_of(hint)
    if value == NONE and nullable:
        return None
    if is_dataclass(inner):
        alternative = ', or "none"' if nullable else ""
        raise SpecError(f"{where}: is a table of settings; set one of its fields ({where}.NAME){alternative}")
    if inner is bool:
        if isinstance(value, bool):
            return value
    elif inner is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif inner is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            return float(value)
    elif inner is str:
        if isinstance(value, str):
            return value
    elif typing.get_origin(inner) is tuple:
        if isinstance(value, list) and all(isinstance(v, str) for v in value):
            return tuple(value)
    else:  # pragma: no cover - a field type this module does not know yet
        raise SpecError(f"{where}: cannot be set from a spec (its type is {inner})")
    wanted = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(inner, "a list of strings")
    if nullable:
        wanted += ' or "none"'
    raise SpecError(f"{where}: expected {wanted}, got {value!r}")


def _override(obj: Any, path: list[str], value: Any, where: str) -> Any:
    """`obj` with the field at `path` set to `value`; SpecError naming the field otherwise."""
    names = [f.name for f in fields(obj)]
    head = path[0]
    here = f"{where}{head}"
    if head not in names:
        raise SpecError(f"{here}: no such field of {type(obj).__name__} (it has {', '.join(names)})")
    hint = typing.get_type_hints(type(obj))[head]
    if len(path) == 1:
        new = _coerce(value, hint, here)
    else:
        current = getattr(obj, head)
        inner, _ = _optional_of(hint)
        if current is None:
            if not is_dataclass(inner):
                raise SpecError(f"{here}: is not a table of settings, so {here}.{path[1]} does not exist")
            current = typing.cast(Any, inner)()  # e.g. planning.gate on the paper learner: PlanningConfig()'s defaults
        if not is_dataclass(current):
            raise SpecError(f"{here}: is not a table of settings, so {here}.{path[1]} does not exist")
        new = _override(current, path[1:], value, here + ".")
    try:
        return replace(obj, **{head: new})
    except (ValueError, TypeError) as e:
        raise SpecError(f"{here}: {e}") from None


def resolve(base: ModelConfig, overrides: Mapping[str, Any], where: str = "") -> ModelConfig:
    """The base configuration with dotted-path overrides applied, in order."""
    model = base
    for path, value in _flatten(overrides).items():
        model = _override(model, path.split("."), value, where)
    return model


def _label(value: Any) -> str:
    return NONE if value is None else json.dumps(value) if isinstance(value, str) else str(value).lower() \
        if isinstance(value, bool) else str(value)


# --- the spec ---------------------------------------------------------------------------------------


def _int_list(raw: Any, where: str, default: list[int]) -> tuple[int, ...]:
    values = default if raw is None else raw
    if not isinstance(values, list) or not values or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                                             for v in values):
        raise SpecError(f"{where}: expected a non-empty list of integers >= 0, got {raw!r}")
    if len(set(values)) != len(values):
        raise SpecError(f"{where}: lists a value twice ({values})")
    return tuple(values)


def _str_list(raw: Any, where: str) -> tuple[str, ...]:
    if not isinstance(raw, list) or not raw or not all(isinstance(v, str) and v for v in raw):
        raise SpecError(f"{where}: expected a non-empty list of strings, got {raw!r}")
    if len(set(raw)) != len(raw):
        raise SpecError(f"{where}: lists a value twice ({raw})")
    return tuple(raw)


def _configurations(raw: Mapping[str, Any], base_name: str) -> tuple[Configuration, ...]:
    named = raw.get("configurations", {base_name: {}})
    if not isinstance(named, dict) or not named:
        raise SpecError("configurations: expected a table of NAME = {field = value, ...}, with at least one")
    grid = raw.get("grid", {})
    if not isinstance(grid, dict):
        raise SpecError("grid: expected a table of field = [values, ...]")
    axes = _flatten(grid)
    for path, values in axes.items():
        if not isinstance(values, list) or not values:
            raise SpecError(f"grid.{path}: expected a non-empty list of values, got {values!r}")
    out: list[Configuration] = []
    for name, overrides in named.items():
        if not isinstance(overrides, dict):
            raise SpecError(f"configurations.{name}: expected a table of field = value, got {overrides!r}")
        overrides = dict(overrides)
        learner = overrides.pop("learner", base_name)
        if learner not in LEARNERS:
            raise SpecError(f"configurations.{name}.learner: unknown learner {learner!r}; choose one of {', '.join(LEARNERS)}")
        model = resolve(LEARNERS[learner], overrides, f"configurations.{name}.")
        for combination in itertools.product(*axes.values()):
            point = dict(zip(axes, combination))
            cell_model = resolve(model, point, "grid.")
            label = name if not point else f"{name} " + ", ".join(f"{p}={_label(v)}" for p, v in point.items())
            out.append(Configuration(label, learner, cell_model, default_candidates(cell_model)))
    return tuple(out)


def _generate_options(raw: Any, where: str, options: Mapping[str, OptionSpec]) -> tuple[tuple[str, Any], ...]:
    if not isinstance(raw, dict):
        raise SpecError(f"{where}: expected a table of `demos generate` options, got {raw!r}")
    given = {k.replace("-", "_"): v for k, v in raw.items()}
    unknown = [k for k in given if k not in options]
    if unknown:
        raise SpecError(f"{where}.{unknown[0]}: `demos generate` has no such option (it has "
                        f"{', '.join(sorted(options))})")
    resolved: dict[str, Any] = {}
    for name, spec in sorted(options.items()):
        value = given.get(name, spec.default)
        if value is not None:
            items = value if spec.many else [value]
            if spec.many and (not isinstance(value, list) or not value):
                raise SpecError(f"{where}.{name}: expected a non-empty list, got {value!r}")
            for item in items:
                ok = isinstance(item, spec.kind) and not (isinstance(item, bool) and spec.kind is not bool)
                if spec.kind is float and isinstance(item, int) and not isinstance(item, bool):
                    ok = True
                if not ok:
                    raise SpecError(f"{where}.{name}: expected {spec.kind.__name__}, got {item!r}")
                if spec.choices is not None and item not in spec.choices:
                    raise SpecError(f"{where}.{name}: {item!r} is not one of {', '.join(map(str, spec.choices))}")
                if spec.check is not None:
                    try:
                        spec.check(str(item))
                    except Exception as e:  # the parser's own reason (argparse.ArgumentTypeError, ValueError)
                        raise SpecError(f"{where}.{name}: {e}") from None
            value = tuple(value) if spec.many else value
        if value != spec.default and value is not None:
            resolved[name] = value
    return tuple(resolved.items())


def _data(raw: Any, base_dir: Path, options: Mapping[str, OptionSpec]) -> tuple[DataSource, ...]:
    if not isinstance(raw, list) or not raw:
        raise SpecError("data: expected a list of data sets ([[data]] with file = \"...\" or generate = {...})")
    out = []
    for i, entry in enumerate(raw):
        where = f"data[{i}]"
        if not isinstance(entry, dict):
            raise SpecError(f"{where}: expected a table with file = \"...\" or generate = {{...}}")
        extra = [k for k in entry if k not in ("name", "file", "generate")]
        if extra:
            raise SpecError(f"{where}.{extra[0]}: unknown key (a data set has name, and file or generate)")
        if ("file" in entry) == ("generate" in entry):
            raise SpecError(f"{where}: give exactly one of file = \"...\" and generate = {{...}}")
        if "file" in entry:
            if not isinstance(entry["file"], str) or not entry["file"]:
                raise SpecError(f"{where}.file: expected a path, got {entry['file']!r}")
            path = (base_dir / entry["file"]).resolve()
            if not path.is_file():
                raise SpecError(f"{where}.file: no such file {path}")
            source = DataSource(str(entry.get("name", entry["file"])), path=path)
        else:
            generated = _generate_options(entry["generate"], f"{where}.generate", options)
            label = "generated " + ", ".join(f"{k} {_label(v)}" for k, v in generated)
            source = DataSource(str(entry.get("name", label.strip())), generate=generated)
        if not isinstance(entry.get("name", ""), str):
            raise SpecError(f"{where}.name: expected a string")
        out.append(source)
    names = [d.name for d in out]
    twice = [n for n in names if names.count(n) > 1]
    if twice:
        raise SpecError(f"data: two data sets are named {twice[0]!r}; give them names")
    return tuple(out)


def parse_spec(raw: Mapping[str, Any], base_dir: Path, generate_options: Mapping[str, OptionSpec],
               protocols: Sequence[str] | None = None) -> SweepSpec:
    """A validated sweep from a spec's table (tomllib's); SpecError names the field that is wrong.

    File paths are relative to `base_dir` (the spec's folder). Generate options and protocols are
    checked against those the code has now, so an option added to `demos generate` is accepted
    without a change here.
    """
    unknown = [k for k in raw if k not in SPEC_KEYS]
    if unknown:
        raise SpecError(f"{unknown[0]}: unknown key (a spec has {', '.join(SPEC_KEYS)})")
    learner = raw.get("learner", "default")
    if learner not in LEARNERS:
        raise SpecError(f"learner: unknown learner {learner!r}; choose one of {', '.join(LEARNERS)}")
    name = raw.get("name", "sweep")
    if not isinstance(name, str):
        raise SpecError(f"name: expected a string, got {name!r}")
    repetitions = raw.get("repetitions", 10)
    if not isinstance(repetitions, int) or isinstance(repetitions, bool) or repetitions < 1:
        raise SpecError(f"repetitions: expected an integer >= 1, got {repetitions!r}")
    relations = None if "relations" not in raw else _str_list(raw["relations"], "relations")
    known = tuple(protocols) if protocols is not None else known_protocols()
    chosen = _str_list(raw.get("protocols", [known[0]]), "protocols")
    for p in chosen:
        if p not in known:
            raise SpecError(f"protocols: unknown protocol {p!r}; this code has {', '.join(known)}")
    configurations = _configurations(raw, learner)
    labels = [c.name for c in configurations]
    if len(set(labels)) != len(labels):
        raise SpecError("configurations: two configurations have the same name")
    return SweepSpec(name, learner, configurations, _data(raw.get("data"), base_dir, generate_options),
                     _int_list(raw.get("seeds"), "seeds", [0]), chosen, repetitions, relations)


# --- keys -----------------------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    if is_dataclass(value) and not isinstance(value, type):
        return _plain(asdict(value))
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def code_version(roots: Iterable[Path], suffixes: tuple[str, ...] = (".py", ".c", ".toml", ".json", ".txt")) -> str:
    """sha256 over the source files under `roots` (paths and bytes, in sorted order).

    Every file the report can depend on: a change to the learner, the evaluation, the simulator
    or the relation records reruns every cell; a change elsewhere under them (a comment) does
    too, which costs time but never a stale figure.
    """
    digest = hashlib.sha256()
    for root in roots:
        files = sorted(p for p in root.rglob("*") if p.suffix in suffixes and p.is_file() and "__pycache__" not in p.parts)
        for p in files:
            digest.update(f"{root.name}/{p.relative_to(root).as_posix()}\0".encode())
            digest.update(hashlib.sha256(p.read_bytes()).digest())
    return digest.hexdigest()


def cell_inputs(spec: SweepSpec, cell: Cell, data_sha256: str | None, code: Mapping[str, str]) -> dict[str, Any]:
    """Everything the cell's report depends on, as plain JSON (its name is not: renaming reruns nothing)."""
    return {
        "learner": cell.configuration.learner,
        "model": _plain(cell.configuration.model),
        "candidates": cell.configuration.candidates,
        "data": cell.data.identity(data_sha256),
        "protocol": cell.protocol,
        "seed": cell.seed,
        "repetitions": spec.repetitions,
        "relations": list(spec.relations) if spec.relations is not None else None,
        "code": dict(code),
    }


def cell_key(inputs: Mapping[str, Any]) -> str:
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_LENGTH]


# --- one cell ------------------------------------------------------------------------------------------


def parse_demonstrations_text(text: str, name: str) -> list[Demonstration]:
    """A Demonstration JSON Lines file's content (formats.md), as a worker receives it."""
    demos: list[Demonstration] = []
    ids: set[str] = set()
    for lineno, d in iter_json_lines(text.splitlines(keepends=True), name):
        w = Where(name, lineno)
        demo = parse_demonstration(d, w)
        if demo.id in ids:
            raise w.error("id", f"duplicate id '{demo.id}'")
        ids.add(demo.id)
        demos.append(demo)
    return demos


def evaluation_config(spec: SweepSpec, cell: Cell) -> EvaluationConfig:
    """The cell's evaluation, in one process (the sweep runs cells side by side, not units)."""
    protocol: dict[str, Any] = {"protocol": cell.protocol} if "protocol" in {f.name for f in fields(EvaluationConfig)} else {}
    return EvaluationConfig(seed=cell.seed, repetitions=spec.repetitions, candidates=cell.configuration.candidates,
                            relations=spec.relations, mode="incremental", workers=1, learner=cell.configuration.learner,
                            **protocol)


def run_cell(config: EvaluationConfig, model: ModelConfig, demos: Sequence[Demonstration], parts: Parts,
             source: Mapping[str, Any]) -> dict[str, Any]:
    """The cell's evaluation report (formats.md), learned under `model`, on parts the caller keeps open."""
    from agent.memory.long_term import LongTermMemory

    def cell_parts() -> Parts:
        return replace(parts, new_memory=lambda mode, _learner: LongTermMemory(":memory:", mode=mode, config=model),
                       close=lambda: None)

    report = evaluate(demos, config, cell_parts, source=dict(source)).to_dict()
    report["config"]["model"] = _plain(model)
    return report


def metrics(report: Mapping[str, Any]) -> dict[str, float | None]:
    """The figures a sweep's table shows, from a report (percent, one demonstration count, ms)."""
    o = report["summary"]["overall"]

    def pct(series: str, k: int) -> float | None:
        value = o[series]["mean"][k]
        return None if value is None else round(100.0 * value, 1)

    plans = (report.get("run") or {}).get("plans") or {}
    return {"seen_after_1": pct("seen", 1), "unseen_after_1": pct("unseen", 1), "claimed": pct("all", -1),
            "correct": pct("all_correct", -1), "demonstrations": round(float(o["demonstrations"]["mean"][-1]), 2),
            "plan_median_ms": plans.get("median_ms")}


def spread(values: Sequence[float]) -> tuple[float, float]:
    """Mean and population standard deviation (ddof 0, as the evaluation's)."""
    mean = sum(values) / len(values)
    return mean, math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))
