"""Where the project's files live: templates, shipped data, the memory file, recordings.

templates/ and data/ sit at the top of a checkout; a wheel ships them inside the package as
agent/templates and agent/data (setup.py maps them), found here with importlib.resources, so
`pip install .` works as well as the editable install from a checkout.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
"""The checkout (or, installed, the site-packages directory holding the package)."""


def shipped_dir(name: str) -> Path:
    """agent/<name> of an installed wheel if it is there, else <name>/ at the top of the checkout."""
    packaged = Path(str(resources.files("agent") / name))
    return packaged if packaged.is_dir() else ROOT / name


def templates_dir() -> Path:
    """$SPATIAL_TEACH_TEMPLATES, else the shipped templates/."""
    env = os.environ.get("SPATIAL_TEACH_TEMPLATES")
    return Path(env) if env else shipped_dir("templates")


def data_dir() -> Path:
    """The shipped data/ (the committed demonstrations)."""
    return shipped_dir("data")


def default_memory_path() -> Path:
    """$SPATIAL_TEACH_MEMORY, else the user's data directory (XDG)."""
    env = os.environ.get("SPATIAL_TEACH_MEMORY")
    if env:
        return Path(env)
    data = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return data / "spatial-teach" / "memory.sqlite"


def logs_dir() -> Path:
    return Path(os.environ.get("SPATIAL_TEACH_LOGS", "logs"))
