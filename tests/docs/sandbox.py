"""A throw-away directory in which a command copied from the docs runs as a reader would run it.

It looks like a checkout of the project after the README's install: `.venv/bin/` (the test's
own venv, with `rerun` beside `spatial-teach`), the folders the docs' commands name (tests/,
benchmarks/, results/, ...: links to the real ones, read only in use), a copy of the files a
command writes to (docs/dialogue.md and .mmd), and the input files a command names that a
checkout does not have (`requests.jsonl`, `my.jsonl`, a recording in logs/). HOME, XDG_DATA_HOME
and SPATIAL_TEACH_MEMORY point inside it, so the user's memory is never touched, and there is
no display. Paths under /tmp/ in a command are taken to be under the sandbox's own tmp/ (and
TMPDIR is that tmp/), so runs do not meet each other there.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[2]
LINKED = ("tests", "benchmarks", "results", "scripts", "templates", "data", "voice", "nlu")
COPIED = ("docs/dialogue.md", "docs/dialogue.mmd")
TIMEOUT = 180.0
_TMP = re.compile(r"(?<![\w.~/-])/tmp/")


@dataclass(frozen=True)
class Ran:
    returncode: int
    stdout: str
    stderr: str
    seconds: float


def _venv(into: Path) -> None:
    """`.venv/` whose bin/ holds this interpreter's programs, and `rerun` (rerun-sdk's program)
    even where the venv takes its packages from another one and has no bin/rerun of its own."""
    real = Path(sys.prefix)
    (into / "bin").mkdir(parents=True)
    for entry in real.iterdir():
        if entry.name != "bin":
            (into / entry.name).symlink_to(entry)
    for program in (real / "bin").iterdir():
        (into / "bin" / program.name).symlink_to(program)
    if not (into / "bin" / "rerun").exists():
        spec = importlib.util.find_spec("rerun_cli")
        if spec is not None and spec.origin is not None:
            (into / "bin" / "rerun").symlink_to(Path(spec.origin).parent / "rerun")


def _inputs(into: Path) -> None:
    """Input files the docs' commands name that a checkout does not have."""
    from tests.dialogue.test_recording import record_a_turn

    requests = [{"id": "c1", "text": "Put the tea to the right of the cup", "objects": ["tea", "cup", "milk"]},
                {"id": "c2", "text": "no, put it here", "objects": ["tea", "cup", "milk"]}]
    (into / "requests.jsonl").write_text("".join(json.dumps(r) + "\n" for r in requests), encoding="utf-8")
    shutil.copy(ROOT / "data" / "demos.jsonl", into / "my.jsonl")
    (into / "logs").mkdir()
    record_a_turn(into / "logs" / "demo-20261212-072512.rrd")


def make(into: Path) -> Path:
    """Fill `into` (an empty directory) as a sandbox; returns it."""
    _venv(into / ".venv")
    for name in LINKED:
        (into / name).symlink_to(ROOT / name)
    for name in COPIED:
        (into / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, into / name)
    (into / "tmp").mkdir()
    (into / "home").mkdir()
    _inputs(into)
    return into


def environment(sandbox: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "VIRTUAL_ENV", "PYTHONHOME")}
    real_bin = str(Path(sys.prefix) / "bin")
    path = [p for p in env.get("PATH", "").split(os.pathsep) if p and p != real_bin]
    env.update(PATH=os.pathsep.join([str(sandbox / ".venv" / "bin"), *path]), HOME=str(sandbox / "home"),
               TMPDIR=str(sandbox / "tmp"),
               XDG_DATA_HOME=str(sandbox / "home" / ".local" / "share"),
               SPATIAL_TEACH_MEMORY=str(sandbox / "home" / ".local" / "share" / "spatial-teach" / "memory.sqlite"))
    return env


def as_run(text: str, sandbox: Path) -> str:
    """The command line as it runs in the sandbox: the doc's text, with /tmp/ the sandbox's tmp/."""
    return _TMP.sub(str(sandbox / "tmp") + "/", text)


def run(text: str, sandbox: Path, started: Callable[[subprocess.Popen[str]], None] | None = None) -> Ran:
    """Run one command line with bash in the sandbox, no input, no display (`started` is told its process)."""
    start = time.monotonic()
    process = subprocess.Popen(["bash", "-c", as_run(text, sandbox)], cwd=sandbox, env=environment(sandbox),
                               stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    if started is not None:
        started(process)
    try:
        out, err = process.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # the command's own process group, nothing else
        out, err = process.communicate()
        return Ran(-1, out, f"{err}\ntimed out after {TIMEOUT:.0f} s", time.monotonic() - start)
    return Ran(process.returncode, out, err, time.monotonic() - start)
