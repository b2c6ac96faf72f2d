"""Remake the README's pictures: a recording in rerun's viewer and the pybullet window.

    .venv/bin/python -m scripts.screenshots [--out docs/images]

Runs the main job (`spatial-teach demo`) into a fresh memory and recording, photographs the
recording with `rerun FILE --screenshot-to` and the chat's pybullet window (`chat --gui`),
both on a virtual desktop (Xvfb). Needs the Debian packages .ci/run installs. Prints the
recording's size. Takes several minutes (software rendering).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from agent.core.outputs import check_output, write_binary_atomically
from tests.viewer.chat import Chat, checkout_env
from tests.viewer.desktop import Desktop, missing

BIN = Path(sys.executable).parent


def record_demo(tmp: Path) -> Path:
    rrd = tmp / "demo.rrd"
    subprocess.run([str(BIN / "spatial-teach"), "demo", "--memory", str(tmp / "memory.sqlite"), "--record", str(rrd)],
                   check=True, stdout=subprocess.DEVNULL, timeout=1800, env=checkout_env(None))
    return rrd


def photograph_recording(rrd: Path, out: Path, tmp: Path) -> None:
    """rerun's native viewer draws the file's own layout, then saves a screenshot and quits."""
    shot = tmp / "recording.png"  # the programs write into the temporary folder; `out` only through the door
    with Desktop(1600, 1000) as desktop:
        subprocess.run([str(BIN / "rerun"), str(rrd), "--window-size", "1600x1000", "--screenshot-to", str(shot)],
                       env=desktop.env, check=True, timeout=1800, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    from PIL import Image

    with Image.open(shot) as im:  # rerun saves at twice the window size; half keeps the repository small
        if im.width > 1600:
            small = im.resize((1600, round(im.height * 1600 / im.width)), Image.LANCZOS)
            write_binary_atomically(check_output(out, "png"), lambda fh: small.save(fh, format="PNG", optimize=True))
        else:
            write_binary_atomically(check_output(out, "png"), shot.read_bytes())


def photograph_gui(out: Path, tmp: Path) -> None:
    """The chat's pybullet window on the breakfast table, as a person teaching by dragging sees it."""
    with Desktop(1280, 900) as desktop:
        chat = Chat(["--gui", "--scene", "breakfast", "--memory", str(tmp / "gui.sqlite"), "--no-record"], env=desktop.env)
        try:
            chat.say("/scene", first_timeout=1200)
            window = desktop.wait_for_window("Bullet", timeout=120)
            time.sleep(5)  # let the first frames settle
            subprocess.run(["import", "-window", window, str(tmp / "gui.png")], env=desktop.env, check=True, timeout=120)
            write_binary_atomically(check_output(out, "png"), (tmp / "gui.png").read_bytes())
        finally:
            chat.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    args = parser.parse_args(argv)
    absent = missing("Xvfb", "import")
    if absent:
        print(f"needs the Debian packages {', '.join(absent)} (see .ci/run)", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rrd = record_demo(tmp)
        print(f"demo recording: {rrd.stat().st_size / 1024:.0f} KiB")
        photograph_recording(rrd, args.out / "recording.png", tmp)
        print(f"wrote {args.out / 'recording.png'}")
        photograph_gui(args.out / "gui.png", tmp)
        print(f"wrote {args.out / 'gui.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
