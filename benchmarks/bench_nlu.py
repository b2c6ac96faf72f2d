"""Language front end figures: load time, cold and warm time per utterance, held-out accuracy.

    .venv/bin/python benchmarks/bench_nlu.py [--repeats 5] [--data tests/data/nlu_heldout.jsonl ...]

Load time is measured in fresh interpreters (import spacy + spacy.load + ruler), as a user pays it.
Parse + ground is understand() on every held-out utterance: **cold** is the first time a sentence
is seen, in a fresh interpreter per repeat (no result or word cache holds it yet); **warm** is the
same sentence again in the same process (the understander's result cache answers). Medians over
all utterances of all repeats. Goals (issue 10): warm <= 1 ms, cold <= 3 ms; >= 97 % exact match on
the newest blind set, no class below 90 %, no misreads.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's code, also where another one is installed (a worktree)
DATA = ROOT / "tests" / "data"
LOAD = ("import time; t = time.perf_counter(); from nlu.understander import SpacyUnderstander; "
        "u = SpacyUnderstander(); u.setup(); print(time.perf_counter() - t)")
TIMES = """
import json, sys, time
from nlu.heldout import read_labelled
from nlu.understander import SpacyUnderstander
u = SpacyUnderstander(); u.setup()
u.understand("put the mug left of the jar", ["mug", "jar"])  # the first call pays lazy set-up
rows = [r for p in sys.argv[1:] for r in read_labelled(p)]
out = {"cold": [], "warm": []}
for kind in ("cold", "warm"):
    for r in rows:
        t = time.perf_counter(); u.understand(r.text, list(r.objects), r.context_target)
        out[kind].append(1000 * (time.perf_counter() - t))
print(json.dumps(out))
"""


def _summary(ms: list[float]) -> str:
    s = sorted(ms)
    return f"median {statistics.median(s):.3f} ms, p95 {s[int(0.95 * len(s))]:.3f} ms, max {s[-1]:.2f} ms (n={len(s)})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--data", type=Path, nargs="+", default=sorted(DATA.glob("nlu_*.jsonl")))
    args = parser.parse_args()
    paths = [p for p in args.data if p.is_file()]

    loads = [float(subprocess.run([sys.executable, "-c", LOAD], capture_output=True, text=True, check=True,
                                  cwd=ROOT).stdout) for _ in range(args.repeats)]
    print(f"load (import + spacy.load + ruler, fresh process): median {statistics.median(loads):.3f} s "
          f"(min {min(loads):.3f}, max {max(loads):.3f}, n={len(loads)})")

    cold: list[float] = []
    warm: list[float] = []
    for _ in range(args.repeats):
        run = json.loads(subprocess.run([sys.executable, "-c", TIMES, *map(str, paths)], capture_output=True,
                                        text=True, check=True, cwd=ROOT).stdout)
        cold += run["cold"]
        warm += run["warm"]
    print(f"parse + ground, cold (first time each sentence is seen): {_summary(cold)}")
    print(f"parse + ground, warm (seen before): {_summary(warm)}")

    from nlu.heldout import evaluate, format_report, read_labelled
    from nlu.understander import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    for path in paths:
        rows = read_labelled(path)
        print(f"\n{path.relative_to(ROOT)}: {len(rows)} utterances")
        print(format_report(evaluate(u, rows)))


if __name__ == "__main__":
    main()
