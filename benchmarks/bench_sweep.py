"""What a sweep costs: local processes against one, Ray against local processes, a resumed sweep.

    .venv/bin/python benchmarks/bench_sweep.py                 # 3 rounds, interleaved: serial, 2 workers, Ray, resume
    .venv/bin/python benchmarks/bench_sweep.py --rounds 1 --no-ray

Each round runs the same sweep (the default and the paper learner x 4 evaluation seeds on the
committed data, 12 relations x 10 repetitions: 8 cells) from scratch with `--workers 1`,
`--workers 2` and `--ray` against a head this script starts on loopback (2 CPUs) and stops,
then once more with nothing to do. It prints each wall time, their medians, the ratios, and the
cost model's inputs: seconds per cell by learner and data size (one more data set of 5
demonstrations per relation), and the start-up overhead per worker.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from agent.core.outputs import write_atomically

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SPEC = """
name = "bench"
repetitions = {repetitions}
seeds = {seeds}
[configurations]
default = {{}}
paper = {{ learner = "paper" }}
[[data]]
name = "seed 0"
file = "{demos}"
"""
SIZES = SPEC + """
[[data]]
name = "5 per relation"
generate = {{ per_relation = 5 }}
"""


def sweep(spec: Path, out: Path, *where: str) -> float:
    start = time.perf_counter()
    subprocess.run([str(BIN / "spatial-teach"), "sweep", str(spec), "--out", str(out), "--no-plots", *where], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=os.environ | {"RAY_USAGE_STATS_ENABLED": "0"})
    return time.perf_counter() - start


def start_head(temp: str) -> tuple[subprocess.Popen[bytes], str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = Path(temp) / "head.log"
    # Ray starts its workers at niceness 15: on a machine shared with other jobs they would yield to all of
    # them, while local workers do not. 0 compares the executors, not the priorities.
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_worker_niceness": "0"}
    with open(log, "w") as fh:
        process = subprocess.Popen([str(BIN / "ray"), "start", "--head", "--block", "--port", str(port), "--node-ip-address",
                                    "127.0.0.1", "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats",
                                    "--temp-dir", temp], stdout=fh, stderr=subprocess.STDOUT, env=env)
    while "Ray runtime started" not in log.read_text(errors="replace"):
        if process.poll() is not None:
            raise SystemExit(log.read_text())
        time.sleep(0.5)
    return process, f"127.0.0.1:{port}"


def cell_seconds(out: Path, what: str = "cpu") -> dict[str, list[float]]:
    """Per (learner, data) the cells' own CPU seconds ("cpu", which the other jobs on the machine do not
    inflate) or wall seconds ("wall", the report's "run"), from cell.json."""
    seconds: dict[str, list[float]] = {}
    for cell in (out / "cells").glob("*/cell.json"):
        record = json.loads(cell.read_text())
        if record["status"] == "ok":
            value = record["cpu_seconds"] if what == "cpu" else record["run"]["total_seconds"]
            seconds.setdefault(f"{record['configuration']}, {record['data']}", []).append(value)
    return seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=4, help="evaluation seeds per learner (cells = 2 x this)")
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    temp = tempfile.mkdtemp(prefix="st-bench-", dir="/tmp")
    spec = Path(temp) / "bench.toml"
    spec_text = SPEC.format(repetitions=args.repetitions, seeds=list(range(args.seeds)), demos=ROOT / "data" / "demos.jsonl")
    write_atomically(spec, lambda fh: fh.write(spec_text))
    head = None
    try:
        if not args.no_ray:
            head, address = start_head(tempfile.mkdtemp(prefix="r-", dir=temp))
        times: dict[str, list[float]] = {"serial": [], "2 workers": [], "ray": [], "resume": []}
        for r in range(args.rounds):
            kinds = [("serial", ("--workers", "1")), ("2 workers", ("--workers", "2"))]
            kinds += [] if head is None else [("ray", ("--ray", address))]
            for name, where in kinds:
                out = Path(temp) / f"{name}-{r}".replace(" ", "-")
                times[name].append(sweep(spec, out, *where))
                print(f"round {r + 1}: {name:9s} {times[name][-1]:6.1f} s   load average {os.getloadavg()[0]:.1f}", flush=True)
            times["resume"].append(sweep(spec, Path(temp) / f"serial-{r}", "--workers", "2"))
            print(f"round {r + 1}: resume    {times['resume'][-1]:6.2f} s (nothing to do)", flush=True)
        med = {k: statistics.median(v) for k, v in times.items() if v}
        cells = 2 * args.seeds
        print(f"medians of {args.rounds} ({cells} cells): " + ", ".join(f"{k} {v:.1f} s" for k, v in med.items()))
        print(f"2 workers / serial: {med['2 workers'] / med['serial']:.2f}")
        if "ray" in med:
            print(f"ray / 2 workers: {med['ray'] / med['2 workers']:.2f}")
        for r in range(args.rounds):
            wall = cell_seconds(Path(temp) / f"serial-{r}", "wall")
            total_cell = sum(sum(v) for v in wall.values())
            print(f"serial round {r + 1}: {times['serial'][r]:.1f} s wall, of which cells {total_cell:.1f} s: "
                  f"{times['serial'][r] - total_cell:.1f} s of start-up (the command, one world)")
        for key, values in sorted(cell_seconds(Path(temp) / "serial-0").items()):
            print(f"  one cell ({key}): median {statistics.median(values):.2f} CPU s")
        # Data size: the same learners on 5 demonstrations per relation (generated once).
        sizes = Path(temp) / "sizes.toml"
        sizes_text = SIZES.format(repetitions=args.repetitions, seeds=[0], demos=ROOT / "data" / "demos.jsonl")
        write_atomically(sizes, lambda fh: fh.write(sizes_text))
        sweep(sizes, Path(temp) / "sizes", "--workers", "1")
        for key, values in sorted(cell_seconds(Path(temp) / "sizes").items()):
            print(f"  one cell ({key}): {statistics.median(values):.2f} CPU s")
    finally:
        if head is not None:
            head.send_signal(signal.SIGTERM)
            head.wait(60)
        shutil.rmtree(temp, ignore_errors=True)


if __name__ == "__main__":
    main()
