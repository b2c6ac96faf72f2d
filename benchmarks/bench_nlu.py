"""Language front end figures: pipeline load time, time per utterance, held-out accuracy per relation.

    .venv/bin/python benchmarks/bench_nlu.py [--repeats 5] [--data tests/data/nlu_heldout.jsonl ...]

Load time is measured in fresh interpreters (import spacy + spacy.load + ruler), as a user pays it;
parse time is understand() (NER + grounding) on every held-out utterance, median over repeats.
Goals (issue 4): load <= 2 s, parse <= 5 ms, accuracy >= 95 % per relation.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LOAD = ("import time; t = time.perf_counter(); from nlu.understander import SpacyUnderstander; "
        "u = SpacyUnderstander(); u.setup(); print(time.perf_counter() - t)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--data", type=Path, nargs="+",
                        default=[ROOT / "tests" / "data" / "nlu_heldout.jsonl",
                                 ROOT / "tests" / "data" / "nlu_heldout_fresh.jsonl",
                                 ROOT / "tests" / "data" / "nlu_heldout_blind.jsonl"])
    args = parser.parse_args()

    loads = [float(subprocess.run([sys.executable, "-c", LOAD], capture_output=True, text=True, check=True,
                                  cwd=ROOT).stdout) for _ in range(args.repeats)]
    print(f"load (import + spacy.load + ruler, fresh process): median {statistics.median(loads):.3f} s "
          f"(min {min(loads):.3f}, max {max(loads):.3f}, n={len(loads)})")

    from nlu.heldout import evaluate, format_report, read_labelled
    from nlu.understander import SpacyUnderstander

    u = SpacyUnderstander()
    u.setup()
    for path in args.data:
        if not path.is_file():
            continue
        rows = read_labelled(path)
        for r in rows[:20]:  # warm-up
            u.understand(r.text, list(r.objects), r.context_target)
        times = []
        for _ in range(args.repeats):
            for r in rows:
                t = time.perf_counter()
                u.understand(r.text, list(r.objects), r.context_target)
                times.append(time.perf_counter() - t)
        ms = sorted(1000 * t for t in times)
        print(f"\n{path.relative_to(ROOT)}: {len(rows)} utterances")
        print(f"parse + ground one utterance: median {statistics.median(ms):.2f} ms, "
              f"p95 {ms[int(0.95 * len(ms))]:.2f} ms, max {ms[-1]:.2f} ms (n={len(ms)})")
        print(format_report(evaluate(u, rows)))


if __name__ == "__main__":
    main()
