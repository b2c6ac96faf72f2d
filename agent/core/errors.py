"""Exceptions for bugs, bad configuration and malformed files; rendered only by the CLI.

Errors a person can cause in conversation (unknown words, infeasible tasks) are values,
not exceptions (see agent.core.outcomes and the planner's results).
"""

from __future__ import annotations

from typing import ClassVar


class RobotError(Exception):
    """Base of every error the CLI renders as one clear sentence and an exit code."""

    exit_code: ClassVar[int] = 1


class FormatError(RobotError):
    """A malformed input file: names the file, the line and the field (formats.md)."""

    exit_code = 2

    def __init__(self, message: str, path: str | None = None, line: int | None = None, field: str | None = None) -> None:
        self.path, self.line, self.field, self.reason = path, line, field, message
        where = ":".join(str(p) for p in (path, line) if p is not None)
        parts = [p for p in (where, f"field '{field}'" if field else None) if p]
        super().__init__(f"{', '.join(parts)}: {message}" if parts else message)


class MemoryFileError(RobotError):
    """A memory file that is corrupt, foreign, from an incompatible version, or that cannot be written
    (agent.memory.ports: the one failure of the store a caller handles; nothing was changed)."""

    exit_code = 3
