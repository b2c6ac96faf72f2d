"""Where the project's files live: templates, the memory file, recordings."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def templates_dir() -> Path:
    """templates/ of this checkout (the project is installed editable, see README)."""
    return Path(os.environ.get("SPATIAL_TEACH_TEMPLATES", ROOT / "templates"))


def default_memory_path() -> Path:
    """$SPATIAL_TEACH_MEMORY, else the user's data directory (XDG)."""
    env = os.environ.get("SPATIAL_TEACH_MEMORY")
    if env:
        return Path(env)
    data = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return data / "spatial-teach" / "memory.sqlite"


def logs_dir() -> Path:
    return Path(os.environ.get("SPATIAL_TEACH_LOGS", "logs"))
