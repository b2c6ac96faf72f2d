"""What the robot says: utterances rendered by key from templates/responses.toml.

Keeping every sentence in one data file lets the wording change (or be translated)
without touching the dialogue logic, and lets tests check that no key is missing.
"""

from __future__ import annotations

import string
import tomllib
from functools import lru_cache
from pathlib import Path
from typing import Sequence

from agent.core.errors import FormatError
from agent.core.paths import templates_dir
from agent.core.relations import RelationSpec, command_phrase


@lru_cache(maxsize=4)
def _load(path: Path) -> dict[str, str]:
    """The file's templates, every one checked, so that a broken file fails at start, not mid-chat."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise FormatError(f"cannot read the response templates ({e})", str(path)) from None
    bad = [k for k, v in data.items() if not isinstance(v, str)]
    if bad:
        raise FormatError(f"every response must be a string, not: {bad}", str(path))
    for key, template in data.items():
        try:
            fields_of(template)
        except ValueError as e:
            raise FormatError(f"{key}: not a valid template ({e})", str(path), None, key) from None
    return data


def responses(path: Path | None = None) -> dict[str, str]:
    """All templates by key (cached per file)."""
    return _load(path or templates_dir() / "responses.toml")


def fields_of(template: str) -> set[str]:
    """The {field} names a template needs."""
    return {name for _, name, _, _ in string.Formatter().parse(template) if name}


def render(key: str, /, **fields: object) -> str:
    """The sentence for `key` with its fields filled in; a missing key or field is a bug (KeyError)."""
    return responses()[key].format(**fields)


def plural(n: int, noun: str) -> str:
    """The template word for `noun` that fits the count: plural(1, "demonstration") -> "demonstration"."""
    return render(f"{noun}_one" if n == 1 else f"{noun}_many")


def counted(n: int, noun: str) -> str:
    """The count with its word: counted(2, "demonstration") -> "2 demonstrations"."""
    return f"{n} {plural(n, noun)}"


def objects_phrase(names: Sequence[str]) -> str:
    """Reference names in plain English: ["fork", "spoon"] -> "the fork and the spoon"."""
    items = [f"the {n}" for n in names]
    if len(items) <= 1:
        return "".join(items)
    return f"{', '.join(items[:-1])} {render('and')} {items[-1]}"


def spoken_phrase(spec: RelationSpec) -> str:
    """A relation as a person says it: "to the right of", "on top of".

    A spoken_<id> response (a translation, say) if there is one, else how its record's command says
    it (templates/relations.toml `command`), else its phrase.
    """
    try:
        return render(f"spoken_{spec.id}")
    except KeyError:
        return command_phrase(spec)
