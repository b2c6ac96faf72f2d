"""Reading the plain files of templates/: lines, tagged lines, and the hash that marks a stale model.

Shared by the adapters that learn from templates/ (nlu/ trains its NER, voice/ its language
model), which may not import each other.
"""

from __future__ import annotations

import hashlib
import re
import tomllib
from pathlib import Path
from typing import Any, Iterable

from agent.core.errors import FormatError


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML file of templates/; a broken one is a FormatError naming the file and the line, not a traceback."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        found = re.search(r"\(at line (\d+), column \d+\)", str(e))
        reason = str(e)[:found.start()].strip() if found else str(e)
        raise FormatError(f"not valid TOML: {reason}", str(path), int(found.group(1)) if found else None) from None
    except UnicodeDecodeError as e:
        raise FormatError(f"not UTF-8 text ({e.reason})", str(path)) from None
    except OSError as e:
        raise FormatError(f"cannot read it ({e.strerror or e})", str(path)) from None


def read_lines(path: Path) -> list[str]:
    """Non-blank, non-comment lines, whitespace-normalised."""
    out = []
    for raw in path.read_text(encoding="utf-8").splitlines():
        line = raw.strip()
        if line and not line.startswith("#"):
            out.append(" ".join(line.split()))
    return out


def tagged(lines: list[str], tag: str) -> list[str]:
    """The text after "tag:" of the lines that start with it."""
    head = f"{tag}:"
    return [line[len(head):].strip() for line in lines if line.startswith(head)]


def normalise(text: str) -> str:
    """Lower case, words only: how a transcript is compared with template phrases ("No, HERE!" -> "no here")."""
    return " ".join(re.sub(r"[^a-z' ]+", " ", text.lower().replace("\u2019", "'")).split())


def files_sha256(directory: Path, files: Iterable[Path], extra: bytes = b"") -> str:
    """sha256 over files (names relative to `directory`, and contents), then `extra`."""
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(directory).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    h.update(extra)
    return h.hexdigest()
