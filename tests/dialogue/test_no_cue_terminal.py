"""A chat at a terminal without a cue (issue 26): the robot watches on the wall clock and speaks on its own.

`spatial-teach chat --no-cue` on a pseudo-terminal, as a person types it: after the /move,
nothing more is typed, and the robot's thanks appears by itself once the cup has rested.
"""

from __future__ import annotations

import os
import pty
import select
import subprocess
import time
from pathlib import Path

import pytest

from tests.dialogue.conftest import SCRIPTS
from tests.viewer.chat import EXE, checkout_env

pytestmark = pytest.mark.slow


class Terminal:
    def __init__(self, args: list[str]) -> None:
        self.master, slave = pty.openpty()
        self.process = subprocess.Popen([str(EXE), "chat", *args], stdin=slave, stdout=slave, stderr=subprocess.DEVNULL,
                                        env=checkout_env(None), close_fds=True)
        os.close(slave)
        self.seen = ""

    def type(self, line: str) -> None:
        os.write(self.master, (line + "\n").encode())

    def wait_for(self, text: str, timeout: float) -> float:
        """Seconds until `text` appears in the output (everything so far is in `seen`)."""
        start = time.monotonic()
        while text not in self.seen:
            left = timeout - (time.monotonic() - start)
            if left <= 0:
                raise TimeoutError(f"{text!r} not seen within {timeout} s; the terminal shows:\n{self.seen[-2000:]}")
            ready, _, _ = select.select([self.master], [], [], min(left, 0.5))
            if ready:
                try:
                    self.seen += os.read(self.master, 4096).decode(errors="replace")
                except OSError:  # the chat ended
                    raise TimeoutError(f"the chat ended; it showed:\n{self.seen[-2000:]}") from None
        return time.monotonic() - start

    def close(self) -> None:
        try:
            self.type("/quit")
            self.process.wait(timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()
        os.close(self.master)


def test_at_a_terminal_the_robot_thanks_on_its_own_once_the_moved_cup_rests(tmp_path: Path) -> None:
    term = Terminal(["--no-cue", "--no-record", "--memory", str(tmp_path / "m.sqlite"), "--scene", str(SCRIPTS / "scene.json")])
    try:
        term.wait_for("talk to the robot", timeout=300)  # the welcome (the prompt goes to stderr)
        term.type("put the cup to the right of the plate")
        term.wait_for("show me", timeout=120)
        term.type("/move cup 0.25 0.0")
        term.wait_for("(the person moves the cup", timeout=60)
        waited = term.wait_for("Thanks, I think I now know the meaning of 'to the right of'", timeout=30)
        assert waited < 15
    finally:
        term.close()
