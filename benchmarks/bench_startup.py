"""Start-up time of `spatial-teach chat`: launch to ready for the first line, timed whole.

Runs `printf '/quit\\n' | spatial-teach chat --no-record` N times (a fresh process each, a
fresh memory file each) and prints the median wall time and the median CPU time of the
child (user + system), with the load average, since wall time on a shared machine is noisy.
The goal is a median of at most 2 s on this machine.

The child runs without PYTHONDONTWRITEBYTECODE (unset if set), so that it reads and writes
.pyc files as on a person's machine; otherwise every module of ours compiles from source
each run (about 0.25 s). With --tree DIR [DIR ...] it times checkouts side by side, the runs
interleaved so that they share the machine's load, e.g. before and after a change:

    .venv/bin/python benchmarks/bench_startup.py [--runs 5] [--tree . /tmp/baseline]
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


def one_start(memory: Path, tree: Path | None = None) -> tuple[float, float]:
    """(wall, cpu) seconds of one chat process that quits at once (run in `tree`, a checkout)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "app", "chat", "--no-record", "--memory", str(memory)],
                          input="/quit\n", capture_output=True, text=True, timeout=120, cwd=tree, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"chat failed ({done.returncode}):\n{done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--tree", type=Path, nargs="+", help="checkouts to time side by side (default: this one)")
    args = parser.parse_args()
    trees: list[Path | None] = [t.resolve() for t in args.tree] if args.tree else [None]
    results: dict[Path | None, list[tuple[float, float]]] = {t: [] for t in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for i, tree in enumerate(trees):  # the first start may fill the OS file cache (and the reach-map cache)
            one_start(Path(tmp) / f"warm{i}.sqlite", tree)
        for k in range(args.runs):
            for i, tree in enumerate(trees):
                results[tree].append(one_start(Path(tmp) / f"m{i}-{k}.sqlite", tree))
    load = os.getloadavg()[0]
    print(f"chat start-up, launch -> ready for the first line, {args.runs} runs (goal: median <= 2 s)")
    for tree, runs in results.items():
        walls, cpus = zip(*runs)
        if tree is not None:
            print(f"{tree}:")
        print(f"  wall: median {statistics.median(walls):.2f} s   (min {min(walls):.2f}, max {max(walls):.2f})")
        print(f"  cpu:  median {statistics.median(cpus):.2f} s   (user + system of the chat process and its worker)")
    print(f"  load average while measuring: {load:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
