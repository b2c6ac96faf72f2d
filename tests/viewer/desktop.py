"""A virtual desktop for seeing what a person sees: Xvfb, screenshots, the mouse (xdotool), OCR.

Used by the browser and GUI tests and by scripts/screenshots.py. Each tool is a Debian
package (`.ci/run` installs them); `missing()` names the absent ones so tests can skip.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Iterator

import numpy as np

TOOLS = {"Xvfb": "xvfb", "xdotool": "xdotool", "import": "imagemagick", "chromium": "chromium", "tesseract": "tesseract-ocr"}
"""Program -> the Debian package that has it."""


def missing(*programs: str) -> list[str]:
    """The Debian packages of `programs` that are not installed here."""
    return [TOOLS.get(p, p) for p in programs if shutil.which(p) is None]


class Desktop:
    """An Xvfb X server on a free display number, for the duration of a `with` block."""

    def __init__(self, width: int = 1600, height: int = 1000) -> None:
        self.width, self.height = width, height
        self.display = ""
        self.process: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> Desktop:
        for n in range(90, 140):
            if Path(f"/tmp/.X11-unix/X{n}").exists() or Path(f"/tmp/.X{n}-lock").exists():
                continue
            self.process = subprocess.Popen(
                ["Xvfb", f":{n}", "-screen", "0", f"{self.width}x{self.height}x24", "-nolisten", "tcp"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and self.process.poll() is None:
                if Path(f"/tmp/.X11-unix/X{n}").exists():
                    self.display = f":{n}"
                    return self
                time.sleep(0.1)
            self.process.kill()
            self.process.wait()
        raise RuntimeError("could not start Xvfb on any display :90-:139")

    def __exit__(self, *exc: object) -> None:
        if self.process is not None:
            self.process.terminate()
            self.process.wait(timeout=10)

    @property
    def env(self) -> dict[str, str]:
        """The environment for programs that should draw on this desktop."""
        runtime = Path(tempfile.gettempdir()) / f"xdg-{os.getuid()}"
        runtime.mkdir(mode=0o700, exist_ok=True)
        return dict(os.environ, DISPLAY=self.display, XDG_RUNTIME_DIR=str(runtime))

    def screenshot(self, path: Path) -> np.ndarray:
        """The whole screen, saved to `path`, as an (H, W, 3) uint8 array."""
        subprocess.run(["import", "-window", "root", str(path)], env=self.env, check=True, timeout=60)
        return read_png(path)

    def xdotool(self, *args: str) -> str:
        done = subprocess.run(["xdotool", *args], env=self.env, capture_output=True, text=True, timeout=60)
        return done.stdout

    def drag(self, start: tuple[int, int], end: tuple[int, int], steps: int = 25, pause: float = 0.05,
             hold: float = 2.0, via: tuple[int, int] | None = None) -> None:
        """Press the left button at `start`, move to `end` (through `via`) in small steps, as a hand would; release."""
        self.xdotool("mousemove", str(start[0]), str(start[1]))
        time.sleep(0.5)
        self.xdotool("mousedown", "1")
        time.sleep(0.5)
        legs = [(start, via), (via, end)] if via is not None else [(start, end)]
        for a, b in legs:
            for t in np.linspace(0.0, 1.0, steps)[1:]:
                x, y = (1 - t) * np.array(a) + t * np.array(b)
                self.xdotool("mousemove", str(int(round(x))), str(int(round(y))))
                time.sleep(pause)
        time.sleep(hold)  # the carried object follows the mouse through a force-limited constraint: let it catch up
        self.xdotool("mouseup", "1")

    def wait_for_window(self, name: str, timeout: float) -> str:
        """The id of the first window whose title contains `name` (after waiting for it to appear)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ids = self.xdotool("search", "--onlyvisible", "--name", name).split()
            if ids:
                return ids[0]
            time.sleep(0.5)
        raise TimeoutError(f"no window named {name!r} within {timeout:.0f} s")


def read_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def words(path: Path) -> str:
    """The text tesseract reads in an image, lower-cased."""
    done = subprocess.run(["tesseract", str(path), "-", "--psm", "11"], capture_output=True, text=True, timeout=120)
    return done.stdout.lower()


def iter_until(timeout: float, every: float) -> Iterator[float]:
    """Yield the elapsed time every `every` seconds until `timeout` (for polling loops)."""
    start = time.monotonic()
    while (elapsed := time.monotonic() - start) < timeout:
        yield elapsed
        time.sleep(every)


class Browser:
    """Chromium showing one URL full-screen on a desktop (software WebGL, a throw-away profile).

    Chromium has been seen to exit at start-up in a long CI run (a blank screen for the whole
    wait), though never when the test ran alone; `keep_alive` starts it again, at most
    `RESTARTS` times, and its messages go to chromium.log beside the profile.
    """

    RESTARTS = 2

    def __init__(self, desktop: Desktop, url: str, profile: Path) -> None:
        self.args = ["chromium", "--no-sandbox", "--no-first-run", "--no-default-browser-check", "--disable-dev-shm-usage",
                     f"--user-data-dir={profile}", "--window-position=0,0", f"--window-size={desktop.width},{desktop.height}",
                     "--kiosk", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", url]
        self.env = desktop.env
        self.log = profile.parent / "chromium.log"
        self.exits: list[int] = []
        self.process = self._start()

    def _start(self) -> subprocess.Popen[bytes]:
        with open(self.log, "ab") as log:
            return subprocess.Popen(self.args, env=self.env, stdout=log, stderr=subprocess.STDOUT)

    def keep_alive(self) -> None:
        """Start Chromium again if it has exited (what it printed is in `self.log`)."""
        code = self.process.poll()
        if code is not None and len(self.exits) < self.RESTARTS:
            self.exits.append(code)
            self.process = self._start()

    def close(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def wait_for_text(desktop: Desktop, phrase: str, shots: Path, timeout: float, every: float = 10.0,
                  browser: Browser | None = None) -> tuple[np.ndarray, str]:
    """Screenshots until OCR reads `phrase` on the screen (or the time is up): the last picture
    and its text. With a `browser`, it is kept running meanwhile."""
    img, text = np.zeros((1, 1, 3), np.uint8), ""
    for k, _ in enumerate(iter_until(timeout, every)):
        if browser is not None:
            browser.keep_alive()
        path = shots / f"screen-{k:02d}.png"
        img = desktop.screenshot(path)
        text = words(path)
        if phrase.lower() in " ".join(text.split()):
            break
    return img, text
