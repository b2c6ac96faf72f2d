"""Start-up time of `spatial-teach chat`: launch to ready for the first line, timed whole.

Runs `printf '/quit\\n' | spatial-teach chat --no-record` N times (a fresh process each, a
fresh memory file each) and prints the median wall time and the median CPU time of the
child (user + system), with the load average, since wall time on a shared machine is noisy.
The goal is a median of at most 2 s on this machine.

    .venv/bin/python benchmarks/bench_startup.py [--runs 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_start(memory: Path) -> tuple[float, float]:
    """(wall, cpu) seconds of one chat process that quits at once."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "agent", "chat", "--no-record", "--memory", str(memory)],
                          input="/quit\n", capture_output=True, text=True, timeout=120)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"chat failed ({done.returncode}):\n{done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        one_start(Path(tmp) / "warm.sqlite")  # the first start may fill the OS file cache (and the reach-map cache)
        results = [one_start(Path(tmp) / f"m{k}.sqlite") for k in range(args.runs)]
    walls, cpus = zip(*results)
    load = os.getloadavg()[0]
    print(f"chat start-up, launch -> ready for the first line, {args.runs} runs (goal: median <= 2 s)")
    print(f"  wall: median {statistics.median(walls):.2f} s   (min {min(walls):.2f}, max {max(walls):.2f})")
    print(f"  cpu:  median {statistics.median(cpus):.2f} s   (user + system of the chat process)")
    print(f"  load average while measuring: {load:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
