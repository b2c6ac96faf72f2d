"""Output files: checked before the work starts, written atomically, never over the memory.

A command that writes a file first asks `check_output` whether it may (the folder exists, the
path is not a directory, not the robot's memory file and not a file of another kind), so it
fails in a second rather than after a long run; then `write_atomically` writes a temporary
file in the same folder and renames it over the old one, so a full disk or a kill leaves the
old file as it was.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Iterable, TextIO

from agent.core.errors import RobotError

SQLITE_MAGIC = b"SQLite format 3\x00"
RRD_MAGIC = b"RRF2"

KINDS: dict[str, str] = {
    "jsonl": "a JSON Lines file",
    "json": "a JSON file",
    "rrd": "a rerun recording",
    "text": "a text file",
}


class OutputError(RobotError):
    """An output path the command refuses to write (or could not write), in one sentence (exit status 1)."""


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def _looks_like(head: bytes, kind: str) -> bool:
    """Could a file starting with `head` have been written as `kind`? (empty files could)"""
    if not head:
        return True
    if head.startswith(SQLITE_MAGIC):
        return False
    if kind == "rrd":
        return head.startswith(RRD_MAGIC)
    if b"\x00" in head:
        return False
    if kind in ("jsonl", "json"):
        return head.lstrip()[:1] in (b"{", b"[", b"")
    return True


def check_output(path: str | Path, kind: str, protect: Iterable[str | Path] = ()) -> Path:
    """The path, if writing `kind` there destroys nothing it should not; else an OutputError."""
    p = Path(path)
    what = KINDS[kind]
    for guarded in protect:
        if str(guarded) != ":memory:" and _same_file(p, Path(guarded)):
            raise OutputError(f"{p} is the robot's memory file; writing {what} there would destroy what it learned, "
                              "so choose another path")
    if not p.parent.is_dir():
        raise OutputError(f"cannot write {p}: its folder {p.parent} does not exist; create it or choose another path")
    if p.is_dir():
        raise OutputError(f"cannot write {p}: it is a directory; give a file name")
    if p.exists() or p.is_symlink():
        try:
            mode = p.stat().st_mode
            if not stat.S_ISREG(mode):
                raise OutputError(f"cannot write {p}: it is not a regular file")
            with open(p, "rb") as fh:
                head = fh.read(64)
        except OSError as e:
            raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
        if not _looks_like(head, kind):
            found = "an SQLite database" if head.startswith(SQLITE_MAGIC) else "a file of another kind"
            raise OutputError(f"refusing to overwrite {p}: it is {found}, not {what}")
    if not os.access(p.parent, os.W_OK):
        raise OutputError(f"cannot write {p}: its folder {p.parent} is not writable")
    return p


def check_output_dir(path: str | Path) -> Path:
    """A folder to write several outputs into: it exists, or its parent does (it is made then)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"cannot write into {p}: it exists and is not a directory; give a directory")
    if not p.exists() and not p.parent.is_dir():
        raise OutputError(f"cannot write into {p}: its folder {p.parent} does not exist; create it or choose another path")
    return p


def write_atomically(path: str | Path, write: Callable[[TextIO], object]) -> None:
    """Write text through `write(fh)` into a temporary file beside `path`, then rename it over `path`.

    On any failure the temporary file is removed, the old file is left as it was, and an
    OutputError names the file.
    """
    p = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    except OSError as e:
        raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        if p.exists():
            os.chmod(tmp, stat.S_IMODE(p.stat().st_mode))
        else:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            kept = "the old file is unchanged" if p.exists() else "nothing was written"
            raise OutputError(f"cannot write {p}: {e.strerror or e}; {kept}") from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
