"""Readers and writers of the public data formats (../shared/spec/formats.md).

`parse_*`/`dump_*` are pure (dicts in, values out); `read_*`/`write_*` wrap them with file
I/O. Readers never guess: a malformed input raises `FormatError` naming the line and field.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable, Iterator

from agent.core.catalogue import lookup
from agent.core.errors import FormatError
from agent.core.relations import RELATION_ID
from agent.core.world import (
    DEFAULT_ROBOT_BASE,
    DEFAULT_TABLE_SIZE,
    IDENTITY,
    SHAPES,
    Demonstration,
    Scene,
    SceneObject,
)


class Where:
    """Where we are in a file, so that errors can name path, line and field."""

    def __init__(self, path: str | None = None, line: int | None = None, text: str | None = None) -> None:
        self.path, self.line, self.text = path, line, text

    def error(self, field: str, message: str, hint: str | None = None) -> FormatError:
        line = self.line
        if line is None and self.text is not None and hint is not None:
            line = _line_of(self.text, hint)
        return FormatError(message, self.path, line, field)


def _line_of(text: str, needle: str) -> int | None:
    idx = text.find(needle)
    return None if idx < 0 else text.count("\n", 0, idx) + 1


def _numbers(value: Any, n: int, field: str, where: Where, hint: str | None = None) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise where.error(field, f"expected a list of {n} numbers, got {json.dumps(value)}", hint)
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise where.error(field, f"expected finite numbers, got {json.dumps(value)}", hint)
        out.append(float(v))
    return tuple(out)


def _require(d: Any, key: str, field: str, where: Where, hint: str | None = None) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise where.error(field, "is missing", hint)
    return d[key]


# --- Scene -------------------------------------------------------------------------------


def parse_scene(d: Any, where: Where | None = None, field: str = "") -> Scene:
    """A Scene from its formats.md dict; catalogue objects may omit shape, size and colour."""
    w = where or Where()
    pre = f"{field}." if field else ""
    if not isinstance(d, dict):
        raise w.error(field or "scene", "expected a JSON object")
    table = d.get("table", {})
    if not isinstance(table, dict):
        raise w.error(f"{pre}table", "expected a JSON object", '"table"')
    table_size = _numbers(table.get("size", list(DEFAULT_TABLE_SIZE)), 2, f"{pre}table.size", w, '"table"')
    if min(table_size) <= 0:
        raise w.error(f"{pre}table.size", "must be positive", '"table"')
    robot = d.get("robot", {})
    if not isinstance(robot, dict):
        raise w.error(f"{pre}robot", "expected a JSON object", '"robot"')
    base = _numbers(robot.get("base_position", list(DEFAULT_ROBOT_BASE)), 3, f"{pre}robot.base_position", w, '"robot"')
    objs_raw = _require(d, "objects", f"{pre}objects", w)
    if not isinstance(objs_raw, list):
        raise w.error(f"{pre}objects", "expected a list", '"objects"')
    objects: list[SceneObject] = []
    seen: set[str] = set()
    for i, o in enumerate(objs_raw):
        f = f"{pre}objects[{i}]"
        if not isinstance(o, dict):
            raise w.error(f, "expected a JSON object", '"objects"')
        name = _require(o, "name", f"{f}.name", w, '"objects"')
        if not isinstance(name, str) or not name.strip():
            raise w.error(f"{f}.name", "expected a non-empty string", '"objects"')
        hint = f'"{name}"'
        if name in seen:
            raise w.error(f"{f}.name", f"duplicate object name '{name}'", hint)
        seen.add(name)
        entry = lookup(name)
        shape = o.get("shape", entry.shape if entry else None)
        if shape is None:
            raise w.error(f"{f}.shape", f"'{name}' is not in the object catalogue, so shape and size are required", hint)
        if shape not in SHAPES:
            raise w.error(f"{f}.shape", f"must be one of {', '.join(SHAPES)}, got {json.dumps(shape)}", hint)
        size_raw = o.get("size", list(entry.size) if entry and shape == entry.shape else None)
        if size_raw is None:
            raise w.error(f"{f}.size", "is missing", hint)
        size = _numbers(size_raw, 3, f"{f}.size", w, hint)
        if min(size) <= 0:
            raise w.error(f"{f}.size", "extents must be positive", hint)
        position = _numbers(_require(o, "position", f"{f}.position", w, hint), 3, f"{f}.position", w, hint)
        orientation = _numbers(o.get("orientation", list(IDENTITY)), 4, f"{f}.orientation", w, hint)
        if abs(math.sqrt(sum(q * q for q in orientation)) - 1.0) > 1e-3:
            raise w.error(f"{f}.orientation", "must be a unit quaternion [qx, qy, qz, qw]", hint)
        color_raw = o.get("color", list(entry.color) if entry else None)
        color = None if color_raw is None else _numbers(color_raw, 3, f"{f}.color", w, hint)
        if color is not None and not all(0.0 <= c <= 1.0 for c in color):
            raise w.error(f"{f}.color", "RGB components must lie in [0, 1]", hint)
        active = o.get("active", True)
        if not isinstance(active, bool):
            raise w.error(f"{f}.active", "expected true or false", hint)
        objects.append(SceneObject(name, shape, size, position, orientation, color, active))  # type: ignore[arg-type]
    return Scene(tuple(objects), table_size, base)  # type: ignore[arg-type]


def dump_scene(scene: Scene) -> dict[str, Any]:
    objs = []
    for o in scene.objects:
        d: dict[str, Any] = {
            "name": o.name,
            "shape": o.shape,
            "size": [round(v, 6) for v in o.size],
            "position": [round(v, 6) for v in o.position],
            "orientation": [round(v, 8) for v in o.orientation],
        }
        if o.color is not None:
            d["color"] = [round(v, 4) for v in o.color]
        if not o.active:
            d["active"] = False
        objs.append(d)
    return {
        "table": {"size": list(scene.table_size)},
        "robot": {"base_position": list(scene.robot_base)},
        "objects": objs,
    }


def read_scene(path: str | Path) -> Scene:
    text = Path(path).read_text(encoding="utf-8")
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise FormatError(f"not valid JSON: {e.msg}", str(path), e.lineno, None) from None
    return parse_scene(d, Where(str(path), None, text))


def write_scene(path: str | Path, scene: Scene) -> None:
    Path(path).write_text(json.dumps(dump_scene(scene), indent=2) + "\n", encoding="utf-8")


# --- Demonstration -------------------------------------------------------------------------


def parse_demonstration(d: Any, where: Where | None = None, known_relation: Any = None) -> Demonstration:
    """One demonstration line. `known_relation(id) -> bool` may restrict relation ids."""
    w = where or Where()
    if not isinstance(d, dict):
        raise w.error("demonstration", "expected a JSON object")
    did = _require(d, "id", "id", w)
    if not isinstance(did, str) or not did:
        raise w.error("id", "expected a non-empty string")
    relation = _require(d, "relation", "relation", w)
    if not isinstance(relation, str) or not RELATION_ID.match(relation):
        raise w.error("relation", f"expected a relation id, got {json.dumps(relation)}")
    if known_relation is not None and not known_relation(relation):
        raise w.error("relation", f"unknown relation '{relation}'")
    target = _require(d, "target", "target", w)
    if not isinstance(target, str):
        raise w.error("target", "expected an object name")
    refs = _require(d, "references", "references", w)
    if not isinstance(refs, list) or not refs or not all(isinstance(r, str) for r in refs):
        raise w.error("references", "expected a non-empty list of object names")
    if target in refs:
        raise w.error("references", f"must not contain the target '{target}'")
    if len(set(refs)) != len(refs):
        raise w.error("references", "names an object twice")
    command = d.get("command")
    if command is not None and not isinstance(command, str):
        raise w.error("command", "expected a string")
    scene = parse_scene(_require(d, "scene", "scene", w), w, "scene")
    for f, name in [("target", target)] + [(f"references[{i}]", r) for i, r in enumerate(refs)]:
        if name not in scene:
            raise w.error(f, f"'{name}' is not an object of the scene")
    final_raw = _require(d, "final", "final", w)
    if not isinstance(final_raw, dict):
        raise w.error("final", "expected a JSON object of poses by object name")
    if target not in final_raw:
        raise w.error(f"final.{target}", "the target's final pose is missing")
    final = {}
    for name, pose in final_raw.items():
        f = f"final.{name}"
        if name not in scene:
            raise w.error(f, f"'{name}' is not an object of the scene")
        pos = _numbers(_require(pose, "position", f"{f}.position", w), 3, f"{f}.position", w)
        orn = _numbers(pose.get("orientation", list(scene.get(name).orientation)), 4, f"{f}.orientation", w)
        final[name] = (pos, orn)
    return Demonstration(did, relation, target, tuple(refs), scene, final, command)  # type: ignore[arg-type]


def dump_demonstration(demo: Demonstration) -> dict[str, Any]:
    d: dict[str, Any] = {"id": demo.id}
    if demo.command is not None:
        d["command"] = demo.command
    d |= {
        "relation": demo.relation,
        "target": demo.target,
        "references": list(demo.references),
        "scene": dump_scene(demo.scene),
        "final": {
            n: {"position": [round(v, 6) for v in p], "orientation": [round(v, 8) for v in o]}
            for n, (p, o) in demo.final.items()
        },
    }
    return d


def iter_jsonl(path: str | Path) -> Iterator[tuple[int, Any]]:
    """(line number, parsed JSON) for each non-blank line; bad JSON names its line."""
    with open(path, encoding="utf-8") as fh:
        for lineno, line in enumerate(fh, 1):
            if not line.strip():
                continue
            try:
                yield lineno, json.loads(line)
            except json.JSONDecodeError as e:
                raise FormatError(f"not valid JSON: {e.msg} (column {e.colno})", str(path), lineno, None) from None


def read_demonstrations(path: str | Path, known_relation: Any = None) -> list[Demonstration]:
    demos: list[Demonstration] = []
    ids: set[str] = set()
    for lineno, d in iter_jsonl(path):
        w = Where(str(path), lineno)
        demo = parse_demonstration(d, w, known_relation)
        if demo.id in ids:
            raise w.error("id", f"duplicate id '{demo.id}'")
        ids.add(demo.id)
        demos.append(demo)
    return demos


def write_demonstrations(path: str | Path, demos: Iterable[Demonstration]) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        for demo in demos:
            fh.write(json.dumps(dump_demonstration(demo), separators=(",", ":")) + "\n")


# --- Grounded command batch input ------------------------------------------------------------


def parse_command_request(d: Any, where: Where | None = None) -> tuple[str, str, list[str], str | None]:
    """(id, text, objects, context_target) of one batch-input line."""
    w = where or Where()
    if not isinstance(d, dict):
        raise w.error("line", "expected a JSON object")
    cid = _require(d, "id", "id", w)
    if not isinstance(cid, str):
        raise w.error("id", "expected a string")
    text = _require(d, "text", "text", w)
    if not isinstance(text, str):
        raise w.error("text", "expected a string")
    objects = _require(d, "objects", "objects", w)
    if not isinstance(objects, list) or not all(isinstance(o, str) for o in objects):
        raise w.error("objects", "expected a list of object names")
    ctx = d.get("context_target")
    if ctx is not None and not isinstance(ctx, str):
        raise w.error("context_target", "expected an object name")
    return cid, text, objects, ctx

