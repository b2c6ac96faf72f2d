"""Output files: checked before the work starts, written atomically, never over the memory.

This module is the program's one door for writes (tests/test_static_checks.py fails on a write
anywhere else). A command that writes a file first asks `check_output` whether it may (the
folder exists, the path is not a directory, not the robot's memory file or one of SQLite's
files beside it, not a file of another kind, not being written by another process), so it
fails in a second rather than after a long run; then `write_atomically` (text) or
`write_binary_atomically` writes a temporary file in the same folder and renames it over the
old one, so a full disk or a kill leaves the old file as it was, and a symbolic link is
replaced, never written through. A recording, which rerun streams into the file as the
session goes, is `claim_stream`ed instead: checked, opened without following a link and
locked against a second writer until the session ends. A folder (a trained model) is
replaced by `replace_folder`, and only if it is one the project made.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import IO, BinaryIO, Callable, Iterable, TextIO

from agent.core.errors import RobotError

SQLITE_MAGIC = b"SQLite format 3\x00"
RRD_MAGIC = b"RRF2"
SQLITE_SIDECARS = ("-journal", "-wal", "-shm")
"""The files SQLite keeps beside a database: writing over one of the memory's loses or corrupts it."""

KINDS: dict[str, str] = {
    "jsonl": "a JSON Lines file",
    "json": "a JSON file",
    "rrd": "a rerun recording",
    "text": "a text file",
    "wav": "a WAV file",
    "png": "a PNG image",
    "parquet": "a Parquet table",
    "npz": "a NumPy archive",
}
MAGIC: dict[str, bytes] = {"rrd": RRD_MAGIC, "wav": b"RIFF", "png": b"\x89PNG\r\n\x1a\n", "parquet": b"PAR1",
                           "npz": b"PK\x03\x04"}
"""How a file of each binary kind starts: only such a file (or an empty one) is overwritten with that kind."""


class OutputError(RobotError):
    """An output path the command refuses to write (or could not write), in one sentence (exit status 1)."""


class OutputInUse(OutputError):
    """The path is being written by another process (a claimed recording)."""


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
    if kind in MAGIC:
        return head.startswith(MAGIC[kind]) and (kind != "wav" or head[8:12] == b"WAVE")
    if b"\x00" in head:
        return False
    if kind in ("jsonl", "json"):
        return head.lstrip()[:1] in (b"{", b"[", b"")
    return True


def _guarded(protect: Iterable[str | Path]) -> Iterable[Path]:
    for guarded in protect:
        if str(guarded) != ":memory:":
            yield Path(guarded)
            yield from (Path(f"{guarded}{suffix}") for suffix in SQLITE_SIDECARS)


def check_output(path: str | Path, kind: str, protect: Iterable[str | Path] = ()) -> Path:
    """The path, if writing `kind` there destroys nothing it should not; else an OutputError.

    `protect`: the memory files (their SQLite journal, WAL and shared-memory files are guarded with them).
    """
    p = Path(path)
    what = KINDS[kind]
    for guarded in _guarded(protect):
        if _same_file(p, guarded):
            raise OutputError(f"{p} is the robot's memory file{' (' + guarded.name + ')' if guarded.name != p.name else ''}; "
                              f"writing {what} there would destroy what it learned, so choose another path")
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
                busy = not _try_lock(fh, fcntl.LOCK_SH)
        except OSError as e:
            raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
        if not _looks_like(head, kind):
            found = "an SQLite database" if head.startswith(SQLITE_MAGIC) else "a file of another kind"
            raise OutputError(f"refusing to overwrite {p}: it is {found}, not {what}")
        if busy:
            raise OutputInUse(f"cannot write {p}: another process is writing it (a session recording there?); "
                              "choose another path")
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
    _write(Path(path), lambda fd: os.fdopen(fd, "w", encoding="utf-8", newline="\n"), write)


def write_binary_atomically(path: str | Path, write: Callable[[BinaryIO], object] | bytes) -> None:
    """`write_atomically` for bytes (or a writer of bytes: savefig, to_parquet, np.savez, Image.save)."""
    def writer(fh: BinaryIO) -> object:
        return fh.write(write) if isinstance(write, bytes) else write(fh)
    _write(Path(path), lambda fd: os.fdopen(fd, "wb"), writer)


def _write(p: Path, opener: Callable[[int], IO], write: Callable[..., object]) -> None:  # type: ignore[type-arg]
    try:  # whatever the caller checked: a database is never replaced (the memory is SQLite's to write)
        with open(p, "rb") as fh:
            if fh.read(len(SQLITE_MAGIC)) == SQLITE_MAGIC:
                raise OutputError(f"refusing to overwrite {p}: it is an SQLite database")
    except OSError:
        pass
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    except OSError as e:
        raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
    try:
        with opener(fd) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        if p.exists():
            os.chmod(tmp, stat.S_IMODE(p.stat().st_mode))
        else:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)  # a link at `p` is replaced, its target untouched
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            kept = "the old file is unchanged" if p.exists() else "nothing was written"
            raise OutputError(f"cannot write {p}: {e.strerror or e}; {kept}") from None
        raise


class Claim:
    """A file held open and locked (flock) for one writer, until `release()`: a recording in progress."""

    def __init__(self, path: Path, fd: int) -> None:
        self.path, self._fd = path, fd

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    close = release
    """As for a file: closing it lets go of its lock."""


def claim_stream(path: str | Path, kind: str, protect: Iterable[str | Path] = ()) -> Claim:
    """Check `path` for `kind`, then create it (not through a link) and lock it against any other writer.

    For files another library streams into in place (rerun's recording): it may open and write the
    path once this returns; `check_output` in any other process refuses the path while it is held.
    """
    return hold_lock(check_output(path, kind, protect), what=KINDS[kind])


def hold_lock(path: str | Path, what: str = "a lock file") -> Claim:
    """`path` created if need be (never through a link, its content untouched) and locked by this
    process until `release()`; OutputInUse if another process holds it (e.g. a viewer's port lock)."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise OutputError(f"cannot write {p}: it is a symbolic link, and {what} is written in place; "
                              "give it a path of its own") from None
        raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
    with os.fdopen(os.dup(fd), "rb") as probe:
        locked = _try_lock(probe, fcntl.LOCK_EX)
    if not locked:
        os.close(fd)
        raise OutputInUse(f"cannot write {p}: another process is writing it (a session recording there?); "
                          "choose another path")
    return Claim(p, fd)


def _try_lock(fh: IO[bytes], how: int) -> bool:
    try:
        fcntl.flock(fh.fileno(), how | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def check_folder(path: str | Path, ours: Callable[[Path], str | None]) -> Path:
    """A folder `replace_folder` may replace: none, an empty one, or one `ours` recognises as the
    project's (it returns None, else why not in a few words); else an OutputError."""
    p = Path(path)
    if p.is_symlink() or (p.exists() and not p.is_dir()):
        raise OutputError(f"{p} is {'a symbolic link' if p.is_symlink() else 'a file'}, not a folder this program "
                          "wrote; refusing to replace it: name a new or empty directory")
    if not p.parent.is_dir():
        raise OutputError(f"cannot write {p}: its folder {p.parent} does not exist; create it or choose another path")
    if p.exists() and any(p.iterdir()) and (why := ours(p)) is not None:
        raise OutputError(f"{p} is not a folder this program wrote ({why}); refusing to replace it: "
                          "name a new or empty directory")
    if not os.access(p.parent, os.W_OK):
        raise OutputError(f"cannot write {p}: its folder {p.parent} is not writable")
    return p


def replace_folder(path: str | Path, source: str | Path, ours: Callable[[Path], str | None]) -> None:
    """Put a copy of the finished folder `source` at `path`, replacing the old folder (checked again
    with `ours`) only once the copy is complete; a failure leaves the old folder as it was."""
    p = check_folder(path, ours)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{p.name}-", dir=p.parent))
    except OSError as e:
        raise OutputError(f"cannot write {p}: {e.strerror or e}") from None
    new, old, moved = staging / "new", staging / "old", False
    try:
        shutil.copytree(source, new)
        check_folder(p, ours)
        if p.exists():
            p.rename(old)
            moved = True
        new.rename(p)
        moved = False
    except OSError as e:
        if moved:
            old.rename(p)
        raise OutputError(f"cannot write {p}: {e.strerror or e}; the old folder is unchanged") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
