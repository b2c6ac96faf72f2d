"""FIELD=VALUE settings on a learner's configuration, so a benchmark can compare variants by name.

`planning.gate=0.99` sets PlanningConfig.gate of the learner's ModelConfig, `augment_copies=2` a
field of ModelConfig itself, `prior=none` drops a part that may be None. The value is read as the
field's annotated type (int, float, bool, str, a comma-separated tuple of str, or `none`), and the
configuration's own checks (`__post_init__`) judge it. Anything else is a ValueError naming the
field and what it could have been.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Sequence, TypeVar

from agent.model.learning import ModelConfig

C = TypeVar("C")


def _types(annotation: object) -> set[str]:
    return set(re.findall(r"\w+", str(annotation)))


def _value(text: str, annotation: object, name: str) -> object:
    types = _types(annotation)
    if text.lower() == "none":
        if "None" not in types:
            raise ValueError(f"{name} cannot be none (it is {annotation})")
        return None
    try:
        if "bool" in types:
            if text.lower() not in ("true", "false"):
                raise ValueError
            return text.lower() == "true"
        if "int" in types and "float" not in types:
            return int(text)
        if "float" in types:
            return float(text)
    except ValueError:
        raise ValueError(f"{name}={text!r}: expected {annotation}") from None
    if "tuple" in types:
        return tuple(part.strip() for part in text.split(",") if part.strip())
    if "str" in types:
        return text
    raise ValueError(f"{name} is a {annotation}: set its fields, e.g. {name}.FIELD=VALUE")


def _set(config: C, path: list[str], text: str, prefix: str) -> C:
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        raise ValueError(f"{prefix.rstrip('.')} is not a configuration with fields")
    fields = {f.name: f for f in dataclasses.fields(config)}
    head, rest = path[0], path[1:]
    name = prefix + head
    if head not in fields:
        raise ValueError(f"unknown field {name!r}; {type(config).__name__} has {', '.join(fields)}")
    if rest:
        inner = getattr(config, head)
        if inner is None:
            raise ValueError(f"{name} is none in this learner, so it has no {rest[0]!r} to set")
        value: object = _set(inner, rest, text, name + ".")
    else:
        value = _value(text, fields[head].type, name)
    try:
        return dataclasses.replace(config, **{head: value})
    except (TypeError, ValueError) as e:  # the configuration's own checks
        raise ValueError(f"{name}={text}: {e}") from None


def apply_overrides(config: ModelConfig, assignments: Sequence[str]) -> ModelConfig:
    """The configuration with each FIELD=VALUE applied in order; ValueError naming a bad one."""
    for assignment in assignments:
        field_path, sep, text = assignment.partition("=")
        if not sep or not field_path.strip():
            raise ValueError(f"{assignment!r}: expected FIELD=VALUE, e.g. planning.gate=0.99")
        config = _set(config, field_path.strip().split("."), text.strip(), "")
    return config


def describe(assignments: Sequence[str]) -> str:
    """A short label of the settings, for a table's row ("" without any)."""
    return " ".join(a.strip() for a in assignments)

