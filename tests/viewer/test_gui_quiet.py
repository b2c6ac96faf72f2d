"""`chat --gui` keeps pybullet's own output out of the chat and says once when there is no display."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

EXE = Path(sys.executable).parent / "spatial-teach"


def test_c_level_prints_are_diverted_while_python_still_prints() -> None:
    code = ("import os, sim.client as c\nc._divert_c_stdout()\nos.write(1, b'ven = Mesa/X.org\\n')\n"
            "print('robot: hello')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "robot: hello\n"


def test_without_a_display_gui_says_so_once(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    done = subprocess.run([str(EXE), "chat", "--gui", "--no-record", "--memory", str(tmp_path / "m.sqlite")],
                          input="/quit\n", capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("no display") == 1, done.stderr
    assert done.stdout == ""
