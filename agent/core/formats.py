"""Readers and writers of the public data formats (../shared/spec/formats.md).

`parse_*`/`dump_*` are pure (dicts in, values out); `read_*`/`write_*` wrap them with file
I/O. Readers never guess: a malformed input raises `FormatError` naming the line and field.

Every reader goes through one guarded entry point: `load_json` (bytes or text of one JSON
document) refuses what Python's json module would turn into a crash or a silent surprise
(invalid UTF-8, lone surrogates, nesting deeper than MAX_DEPTH, integers of thousands of
digits, numbers that overflow to infinity, NaN), and `check_schema` validates the result
against the record's JSON Schema (docs/schemas/, draft 2020-12) with the `jsonschema`
library, translating the schema error into "line N, field a.b: ...". What a schema cannot
say (unique names, unit quaternions, the catalogue, reference counts from the relation
registry) is checked here, once per record type.
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator, cast

from agent.core.catalogue import lookup
from agent.core.errors import FormatError, RobotError
from agent.core.outputs import write_atomically
from agent.core.relations import RelationRegistry
from agent.core.world import (
    DEFAULT_ROBOT_BASE,
    DEFAULT_TABLE_SIZE,
    IDENTITY,
    Demonstration,
    Quat,
    Scene,
    SceneObject,
    Vec3,
)

if TYPE_CHECKING:  # jsonschema is imported where a record is first validated (~0.2 s at start-up)
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import ValidationError

SCHEMA_DIR = Path(__file__).resolve().parent / "schemas"
"""The published schemas (docs/schemas links here, so the package ships them)."""

MAX_DEPTH = 32
"""JSON nesting allowed in any input; the formats need 6."""
MAX_INT_DIGITS = 30
MAX_LINE_BYTES = 1_000_000
"""One JSON Lines line (a demonstration of a 64-object scene is about 20 kB)."""
MAX_SCENE_OBJECTS = 64
"""Objects per scene or batch request (scene.schema.json's maxItems): planning cost grows with it."""

_DEFAULT_RELATIONS = RelationRegistry()


class Where:
    """Where we are in a file, so that errors can name path, line and field."""

    def __init__(self, path: str | None = None, line: int | None = None, text: str | None = None) -> None:
        self.path, self.line, self.text = path, line, text

    def error(self, field: str | None, message: str, hint: str | None = None) -> FormatError:
        line = self.line
        if line is None and self.text is not None and hint is not None:
            line = _line_of(self.text, hint)
        return FormatError(message, self.path, line, field)


def _line_of(text: str, needle: str) -> int | None:
    idx = text.find(needle)
    return None if idx < 0 else text.count("\n", 0, idx) + 1


# --- the guarded JSON entry point ----------------------------------------------------------------


class _Refused(ValueError):
    """A number the formats cannot hold, found while decoding (the json hooks cannot say where)."""

    def __init__(self, message: str, token: str) -> None:
        super().__init__(message)
        self.token = token


def _int(token: str) -> int:
    if len(token.lstrip("-")) > MAX_INT_DIGITS:
        raise _Refused(f"an integer of {len(token.lstrip('-'))} digits is beyond what the formats hold", token[:40])
    return int(token)


def _float(token: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        raise _Refused(f"the number {token[:40]} is out of range (it would be infinite)", token[:40])
    return value


def _constant(token: str) -> float:
    raise _Refused(f"{token} is not a number JSON allows", token)


def decode_text(data: bytes, where: Where) -> str:
    """UTF-8 text, or a FormatError naming the line and column of the first bad byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = where.line if where.line is not None else data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise FormatError(f"not UTF-8 text (byte 0x{data[e.start]:02x} at column {column})", where.path, line, None) from None


def load_json(source: str | bytes, where: Where | None = None) -> Any:
    """One JSON document, refused with line and field if it is anything a reader should not trust."""
    w = where or Where()
    text = decode_text(source, w) if isinstance(source, bytes) else source
    if w.text is None and w.line is None:
        w = Where(w.path, None, text)
    try:
        value = json.loads(text, parse_int=_int, parse_float=_float, parse_constant=_constant)
    except json.JSONDecodeError as e:
        line = w.line if w.line is not None else e.lineno
        raise FormatError(f"not valid JSON: {e.msg} (column {e.colno})", w.path, line, None) from None
    except RecursionError:
        raise FormatError(f"nested deeper than {MAX_DEPTH} levels", w.path, w.line, None) from None
    except _Refused as e:
        raise w.error(None, str(e), e.token) from None
    _check_tree(value, w)
    return value


def _check_tree(value: Any, where: Where) -> None:
    """No nesting beyond MAX_DEPTH and no lone surrogates ("\\ud800"), which no text can hold."""
    stack: list[tuple[Any, tuple[str | int, ...]]] = [(value, ())]
    while stack:
        v, path = stack.pop()
        if len(path) > MAX_DEPTH:
            raise where.error(field_name(path[:MAX_DEPTH]), f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(v, dict):
            for k, item in v.items():
                _check_string(k, path, where)
                stack.append((item, (*path, k)))
        elif isinstance(v, list):
            stack.extend((item, (*path, i)) for i, item in enumerate(v))
        elif isinstance(v, str):
            _check_string(v, path, where)


def _check_string(s: str, path: tuple[str | int, ...], where: Where) -> None:
    if s.isascii():
        return
    try:
        s.encode("utf-8")
    except UnicodeEncodeError as e:
        raise where.error(field_name(path) or None, f"contains a lone surrogate (U+{ord(s[e.start]):04X}), which is not text") from None


def field_name(path: Iterable[str | int]) -> str:
    """("objects", 1, "size") -> "objects[1].size"."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


# --- schemas -----------------------------------------------------------------------------------------

SCHEMAS = ("scene", "demonstration", "command-request", "report")


@cache
def published(name: str) -> dict[str, Any]:
    """A published schema as its file says (docs/schemas/<name>.schema.json)."""
    schema: dict[str, Any] = json.loads((SCHEMA_DIR / f"{name}.schema.json").read_text(encoding="utf-8"))
    return schema


def _inlined(node: Any, doc: str) -> Any:
    """The schema with every "$ref" (to its own $defs or a sibling file) replaced by its target.

    The published files keep their references; validating the inlined copy is about twice as
    fast, because jsonschema then resolves nothing per instance. The schemas are not recursive.
    """
    if isinstance(node, list):
        return [_inlined(v, doc) for v in node]
    if not isinstance(node, dict):
        return node
    if "$ref" in node:
        file, _, pointer = node["$ref"].partition("#")
        target_doc = file.removesuffix(".schema.json") if file else doc
        target: Any = published(target_doc)
        for part in filter(None, pointer.split("/")):
            target = target[part]
        return _inlined(target, target_doc)
    return {k: _inlined(v, doc) for k, v in node.items() if k not in ("$defs", "$id")}


@cache
def validator(name: str) -> Draft202012Validator:
    """The jsonschema validator of one published schema."""
    from jsonschema import Draft202012Validator

    return Draft202012Validator(_inlined(published(name), name))


def check_schema(name: str, value: Any, where: Where | None = None, prefix: str = "") -> None:
    """Raise the most relevant schema error as a FormatError naming line and field."""
    from jsonschema.exceptions import best_match

    error = best_match(validator(name).iter_errors(value))
    if error is not None:
        raise _translate(error, value, where or Where(), prefix)


_TYPE_WORDS = {"object": "a JSON object", "array": "a list", "number": "a number", "integer": "an integer",
               "string": "a string", "boolean": "true or false", "null": "null"}


def _translate(error: ValidationError, value: Any, where: Where, prefix: str) -> FormatError:
    path = list(error.absolute_path)
    kw, limit, inst = error.validator, error.validator_value, error.instance
    if path and isinstance(path[-1], int) and error.schema.get("type") == "number":
        # One bad component of a vector: name the vector, as people write it ([x, y, z]).
        path, inst = path[:-1], _at(value, path[:-1])
        kw, limit = "numbers", error.schema
    shown = _shown(inst)
    if kw == "required":
        missing = next((k for k in limit if not (isinstance(inst, dict) and k in inst)), "?")
        path, message = [*path, missing], "is missing"
    elif kw == "type":
        types = [limit] if isinstance(limit, str) else list(limit)
        message = f"expected {' or '.join(_TYPE_WORDS.get(t, t) for t in types)}, got {shown}"
    elif kw in ("minItems", "maxItems"):
        schema = error.schema
        if schema.get("minItems") == schema.get("maxItems"):
            message = f"expected a list of {limit}, got {shown}"
        elif kw == "minItems":
            message = f"expected at least {limit} item{'s' if limit != 1 else ''}, got {shown}"
        else:
            message = f"has {len(inst)} items, more than the limit of {limit}"
    elif kw == "numbers":
        bounds = [w for k, w in (("exclusiveMinimum", "greater than {}"), ("minimum", "at least {}"),
                                 ("maximum", "at most {}")) if k in limit for w in [w.format(limit[k])]]
        message = f"expected numbers{' ' + ' and '.join(bounds) if bounds else ''}, got {shown}"
    elif kw == "enum":
        message = f"must be one of {', '.join(json.dumps(v) for v in limit)}, got {shown}"
    elif kw in ("minLength", "pattern") and error.schema.get("minLength") == 1:
        message = f"expected a non-empty name, got {shown}"
    elif kw == "pattern":
        message = f"expected lower_snake_case (a relation id), got {shown}"
    elif kw == "maxLength":
        message = f"is {len(inst)} characters long, more than the limit of {limit}"
    elif kw == "minProperties":
        message = "expected at least one entry"
    else:
        message = error.message
    field = field_name([p for p in ([prefix] if prefix else [])] + path) or None
    return where.error(field, message, _hint(value, path))


def _at(value: Any, path: list[Any]) -> Any:
    for p in path:
        try:
            value = value[p]
        except (KeyError, IndexError, TypeError):
            return None
    return value


def _shown(value: Any) -> str:
    text = json.dumps(value, ensure_ascii=False)
    return text if len(text) <= 60 else text[:57] + "..."


def _hint(value: Any, path: list[Any]) -> str | None:
    """Text to find the line by in a multi-line file: the innermost named object on the path."""
    hint = f'"{path[0]}"' if path and isinstance(path[0], str) else None
    node = value
    for p in path:
        node = _at(node, [p])
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            hint = json.dumps(node["name"])
    return hint


# --- reading files ---------------------------------------------------------------------------------


def read_bytes(path: str | Path) -> bytes:
    """A file's bytes; a missing, unreadable or non-regular file is a FormatError naming it."""
    p = Path(path)
    try:
        if p.is_dir():
            raise FormatError("cannot read it (it is a directory, not a file)", str(path))
        return p.read_bytes()
    except OSError as e:
        raise FormatError(f"cannot read it ({e.strerror or e})", str(path)) from None


def read_json(path: str | Path) -> tuple[Any, Where]:
    """One JSON document from a file, through the guarded entry point; the Where finds lines in it."""
    data = read_bytes(path)
    where = Where(str(path))
    text = decode_text(data, where)
    where = Where(str(path), None, text)
    return load_json(text, where), where


def iter_json_lines(lines: Iterable[bytes | str], path: str) -> Iterator[tuple[int, Any]]:
    """(line number, parsed JSON or the FormatError of that line) for each non-blank line.

    A bad line does not stop the iteration, so that a batch can answer every line.
    """
    for lineno, raw in enumerate(lines, 1):
        w = Where(path, lineno)
        try:
            if len(raw) > MAX_LINE_BYTES:
                raise w.error(None, f"the line is longer than the limit of {MAX_LINE_BYTES} bytes")
            text = decode_text(raw, w) if isinstance(raw, bytes) else raw
            if not text.strip():
                continue
            yield lineno, load_json(text, w)
        except FormatError as e:
            yield lineno, e


def iter_jsonl(path: str | Path) -> Iterator[tuple[int, Any]]:
    """(line number, parsed JSON) for each non-blank line; the first bad line raises, naming it."""
    try:
        fh = open(path, "rb")
    except OSError as e:  # not a malformed file: a missing or unreadable one (exit status 1)
        raise RobotError(f"cannot read {path}: {e.strerror or e}") from None
    with fh:
        for lineno, value in iter_json_lines(fh, str(path)):
            if isinstance(value, FormatError):
                raise value
            yield lineno, value


# --- Scene -------------------------------------------------------------------------------


def parse_scene(d: Any, where: Where | None = None, field: str = "") -> Scene:
    """A Scene from its formats.md dict; catalogue objects may omit shape, size and colour."""
    w = where or Where()
    check_schema("scene", d, w, field)
    return _scene(d, w, field)


def _is_unit(q: tuple[float, ...]) -> bool:
    return abs(math.sqrt(sum(v * v for v in q)) - 1.0) <= 1e-3


def _scene(d: dict[str, Any], w: Where, field: str) -> Scene:
    """The scene of a schema-valid dict: what the schema cannot check, checked here."""
    pre = f"{field}." if field else ""  # the schema fixes the arrays' lengths: hence the casts below
    table_size = cast(tuple[float, float], tuple(float(v) for v in d.get("table", {}).get("size", DEFAULT_TABLE_SIZE)))
    base = cast(Vec3, tuple(float(v) for v in d.get("robot", {}).get("base_position", DEFAULT_ROBOT_BASE)))
    objects: list[SceneObject] = []
    seen: dict[str, str] = {}
    for i, o in enumerate(d["objects"]):
        f, name = f"{pre}objects[{i}]", o["name"]
        hint = json.dumps(name)
        if not name.isprintable():  # a line break or a control character could forge a line of a transcript
            raise w.error(f"{f}.name", f"{hint} holds a control character or a line break; names must be printable", hint)
        key = name.strip().casefold()  # 'cup', 'Cup' and 'cup ' are one name to a person typing /move cup
        if key in seen:
            other = "" if seen[key] == name else f" (the same as {json.dumps(seen[key])}, ignoring case and spaces)"
            raise w.error(f"{f}.name", f"duplicate object name {hint}{other}", hint)
        seen[key] = name
        entry = lookup(name)
        shape = o.get("shape", entry.shape if entry else None)
        if shape is None:
            raise w.error(f"{f}.shape", f"'{name}' is not in the object catalogue, so shape and size are required", hint)
        size_raw = o.get("size", list(entry.size) if entry and shape == entry.shape else None)
        if size_raw is None:
            raise w.error(f"{f}.size", "is missing", hint)
        orientation = cast(Quat, tuple(float(v) for v in o.get("orientation", IDENTITY)))
        if not _is_unit(orientation):
            raise w.error(f"{f}.orientation", "must be a unit quaternion [qx, qy, qz, qw]", hint)
        color_raw = o.get("color", list(entry.color) if entry else None)
        color = None if color_raw is None else cast(Vec3, tuple(float(c) for c in color_raw))
        objects.append(SceneObject(name, shape, cast(Vec3, tuple(float(v) for v in size_raw)),
                                   cast(Vec3, tuple(float(v) for v in o["position"])), orientation,
                                   color, o.get("active", True)))
    return Scene(tuple(objects), table_size, base)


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
    d, where = read_json(path)
    return parse_scene(d, where)


def write_scene(path: str | Path, scene: Scene) -> None:
    write_atomically(path, lambda fh: fh.write(json.dumps(dump_scene(scene), indent=2) + "\n"))


# --- Demonstration -------------------------------------------------------------------------


def parse_demonstration(d: Any, where: Where | None = None, relations: RelationRegistry | None = None,
                        known_only: bool = False, trusted: bool = False) -> Demonstration:
    """One demonstration line, checked against the schema and the relation registry.

    A relation in `relations` (default: the twelve of formats.md) must get as many references
    as its spec accepts; a relation not in it is accepted as one learned elsewhere under a new
    name, unless `known_only`. `trusted` skips the schema (the slow part, ~15x the rest) for
    records this program wrote itself, e.g. the memory's rows; the other checks still run.
    """
    w = where or Where()
    if not trusted:
        check_schema("demonstration", d, w)
    registry = relations if relations is not None else _DEFAULT_RELATIONS
    relation, target, refs = d["relation"], d["target"], d["references"]
    spec = registry.get(relation)
    if spec is None and known_only:
        raise w.error("relation", f"unknown relation '{relation}' (known: {', '.join(registry.ids)})")
    if spec is not None and not spec.accepts(len(refs)):
        wanted = spec.min_references if spec.max_references == spec.min_references else (
            f"at least {spec.min_references}" if spec.max_references is None
            else f"{spec.min_references} to {spec.max_references}")
        raise w.error("references", f"'{relation}' takes {wanted} reference{'' if wanted == 1 else 's'}, got {len(refs)}")
    if target in refs:
        raise w.error("references", f"must not contain the target '{target}'")
    if len(set(refs)) != len(refs):
        raise w.error("references", "names an object twice")
    scene = _scene(d["scene"], w, "scene")
    for f, name in [("target", target)] + [(f"references[{i}]", r) for i, r in enumerate(refs)]:
        if name not in scene:
            raise w.error(f, f"'{name}' is not an object of the scene")
    if target not in d["final"]:
        raise w.error(f"final.{target}", "the target's final pose is missing")
    final: dict[str, tuple[Vec3, Quat]] = {}  # the schema fixes the arrays' lengths
    for name, pose in d["final"].items():
        f = f"final.{name}"
        if name not in scene:
            raise w.error(f, f"'{name}' is not an object of the scene")
        orn = cast(Quat, tuple(float(v) for v in pose.get("orientation", scene.get(name).orientation)))
        if not _is_unit(orn):
            raise w.error(f"{f}.orientation", "must be a unit quaternion [qx, qy, qz, qw]")
        final[name] = (cast(Vec3, tuple(float(v) for v in pose["position"])), orn)
    return Demonstration(d["id"], relation, target, tuple(refs), scene, final, d.get("command"))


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


def read_demonstrations(path: str | Path, relations: RelationRegistry | None = None,
                        known_only: bool = False) -> list[Demonstration]:
    return list(iter_demonstrations(path, relations, known_only))


def iter_demonstrations(path: str | Path, relations: RelationRegistry | None = None,
                        known_only: bool = False) -> Iterator[Demonstration]:
    """The file's demonstrations one at a time, as read: a checker of a large file holds one, not all
    (only the ids are kept, to refuse a duplicate naming its line)."""
    ids: set[str] = set()
    for lineno, d in iter_jsonl(path):
        w = Where(str(path), lineno)
        demo = parse_demonstration(d, w, relations, known_only)
        if demo.id in ids:
            raise w.error("id", f"duplicate id '{demo.id}'")
        ids.add(demo.id)
        yield demo


def demonstration_lines(demos: Iterable[Demonstration]) -> Iterator[str]:
    for demo in demos:
        yield json.dumps(dump_demonstration(demo), separators=(",", ":")) + "\n"


def write_demonstrations(path: str | Path, demos: Iterable[Demonstration]) -> None:
    """Write atomically: a failed write leaves the old file as it was (agent.core.outputs)."""
    write_atomically(path, lambda fh: fh.writelines(demonstration_lines(demos)))


# --- Grounded command batch input ------------------------------------------------------------


def parse_command_request(d: Any, where: Where | None = None) -> tuple[str, str, list[str], str | None]:
    """(id, text, objects, context_target) of one batch-input line."""
    check_schema("command-request", d, where)
    return d["id"], d["text"], list(d["objects"]), d.get("context_target")
