"""The NLU build: training time, and whether every training gives the same bits as the shipped model.

    .venv/bin/python benchmarks/bench_nlu_build.py [--repeats 3]

Runs the full `spatial-teach nlu train` (1600 steps) `--repeats` times, each in a fresh process
into its own temporary directory; prints the median wall time, the dev F, whether the builds are
identical to each other and to nlu/model/, and the first build's exact match on
tests/data/nlu_heldout.jsonl. Exit status 1 if any build differs from another or from the
shipped model trained in this environment (nlu/fingerprint.py).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's code, also where another one is installed (a worktree)

from nlu.fingerprint import differing_files, environment_differences, training_environment  # noqa: E402
from nlu.train import DEFAULT_MODEL_DIR, read_record  # noqa: E402


def _spatial_teach(*args: str) -> str:
    done = subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, check=True)
    return done.stdout


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-nlu-build-") as tmp:
        builds, seconds = [], []
        for i in range(args.repeats):
            out = Path(tmp) / f"model-{i}"
            start = time.perf_counter()
            _spatial_teach("nlu", "train", "--output", str(out))
            seconds.append(time.perf_counter() - start)
            builds.append(out)
            record = read_record(out) or {}
            print(f"build {i}: {seconds[-1]:.1f} s, dev F {record['dev_scores']['ents_f']:.4f}")
        shipped = read_record(DEFAULT_MODEL_DIR) or {}
        env = environment_differences(shipped, {"environment": training_environment()})
        among = sorted({f for b in builds[1:] for f in differing_files(builds[0], b)})
        versus_shipped = differing_files(builds[0], DEFAULT_MODEL_DIR)
        print(f"median {statistics.median(seconds):.1f} s over {len(seconds)} builds "
              f"(min {min(seconds):.1f}, max {max(seconds):.1f})")
        print("builds identical to each other" if not among else f"builds differ in {', '.join(among)}")
        print("identical to the shipped model nlu/model/" if not versus_shipped else
              f"differs from the shipped model in {', '.join(versus_shipped)}"
              + (f" (shipped in another environment: {'; '.join(env)})" if env else ""))
        report = _spatial_teach("nlu", "eval", "--model", str(builds[0]))
        print(next(line for line in report.splitlines() if line.startswith("all")))
        return 1 if among or (versus_shipped and not env) else 0


if __name__ == "__main__":
    raise SystemExit(main())
