"""Cost of learning: one incremental update vs one batch refit, with 10, 1,000 and 100,000 stored samples.

    .venv/bin/python benchmarks/bench_model.py [--sizes 10 1000 100000] [--repeats 15] [--layers model memory dialogue]

Prints medians of three layers:
- model: CylindricalDistribution.update(x) vs CylindricalDistribution.fit(stream) (pure maths);
- memory: LongTermMemory.add_demonstration in "incremental" vs "batch" mode on a memory already
  holding N samples (one transaction each), on an SQLite file (fsync included) and on ":memory:",
  and the time to open the file (which runs PRAGMA quick_check);
- dialogue: storing a taught demonstration as the dialogue does (DialogueManager.on_enter_update
  calls LongTermMemory.add_taught, which allocates the id <relation>-<NNN> in the insert's
  transaction, then reads the entry and the model to log them), on an SQLite file. Beside it,
  what the id cost before (the dialogue's _next_demo_id parsed every stored demonstration),
  measured up to 10,000 stored. Goal: flat in the number stored.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agent.model.cylindrical import CylindricalDistribution  # noqa: E402
from agent.core.formats import dump_demonstration, parse_demonstration  # noqa: E402
from agent.model.learning import demonstration_coords  # noqa: E402
from agent.memory.long_term import LongTermMemory  # noqa: E402
from agent.core.relations import RelationRegistry  # noqa: E402
from tests.agent.helpers import demo  # noqa: E402

SPEC = RelationRegistry()["right_of"]


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def fmt(seconds: float) -> str:
    return f"{seconds * 1e6:9.1f} µs" if seconds < 1e-3 else f"{seconds * 1e3:9.2f} ms"


def demo_at(i: int, rng: np.random.Generator):
    x, y = rng.uniform(0.0, 0.12), rng.uniform(0.0, 0.2)
    return demo("right_of", (float(x), float(y)), f"right_of-{i:07d}")


def fill(m: LongTermMemory, n: int, rng: np.random.Generator) -> None:
    """Make `m` hold n samples: bulk-inserted rows in the memory's own schema, then one real update."""
    rows = []
    for i in range(n):
        d = demo_at(i, rng)
        r, phi, h = demonstration_coords(d, SPEC, m.config)
        rows.append((d.id, d.relation, json.dumps(dump_demonstration(d), separators=(",", ":")), r, phi, h, "-"))
    last = rows.pop()
    with m._transaction():
        m._conn.executemany("INSERT INTO samples (id, relation, demonstration, r, phi, h, added_at) "
                            "VALUES (?, ?, ?, ?, ?, ?, ?)", rows)
    mode, m.mode = m.mode, "batch"
    m.add_demonstration(parse_demonstration(json.loads(last[2])))  # the model comes from one batch refit
    m.mode = mode


def add_cost(m: LongTermMemory, mode: str, n: int, repeats: int, rng: np.random.Generator) -> float:
    m.mode = mode
    counter = iter(range(10**9))
    return median_seconds(lambda: m.add_demonstration(demo_at(n + 10**6 * (mode == "batch") + next(counter), rng)), repeats)


def dialogue_store(m: LongTermMemory, rng: np.random.Generator) -> None:
    """What the dialogue does with a demonstration it was shown (agent.dialogue.manager)."""
    stored, _ = m.add_taught(demo_at(0, rng))
    m.entry(stored.relation)
    m.distribution(stored.relation)


def dialogue_layer(sizes: list[int], repeats: int, rng: np.random.Generator) -> None:
    print("dialogue path (store a taught demonstration: id allocated in the insert's transaction), median of",
          repeats)
    print(f"{'samples':>9} | {'store file':>11} | {'before: id scan':>16}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"dialogue-{n}.sqlite"
            with LongTermMemory(path) as m:
                fill(m, n, rng)
                store = median_seconds(lambda: dialogue_store(m, rng), repeats)
                scan = fmt(median_seconds(m.demonstrations, 3)) if n <= 10_000 else "-"
            print(f"{n:>9} | {fmt(store):>11} | {scan:>16}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 1_000, 100_000])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--layers", nargs="+", choices=("model", "memory", "dialogue"),
                        default=["model", "memory", "dialogue"])
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    if "dialogue" in args.layers:
        dialogue_layer(args.sizes, args.repeats, rng)
        print()
    if "model" in args.layers:
        model_layer(args.sizes, args.repeats, rng)
        print()
    if "memory" in args.layers:
        memory_layer(args.sizes, args.repeats, rng)


def model_layer(sizes: list[int], repeats: int, rng: np.random.Generator) -> None:

    print("model layer (pure maths), median of", repeats)
    print(f"{'samples':>9} | {'update(x)':>12} | {'fit(stream)':>12}")
    for n in sizes:
        stream = np.column_stack([rng.normal(1.2, 0.1, n), rng.vonmises(0.0, 50.0, n), rng.normal(2.5, 0.05, n)])
        dist = CylindricalDistribution.fit(stream)
        x = stream[0]
        # The lambdas run inside this iteration (median_seconds calls them): no late binding.
        print(f"{n:>9} | {fmt(median_seconds(lambda: dist.update(x), repeats * 20)):>12} | "  # noqa: B023
              f"{fmt(median_seconds(lambda: CylindricalDistribution.fit(stream), repeats)):>12}")  # noqa: B023


def memory_layer(sizes: list[int], repeats: int, rng: np.random.Generator) -> None:
    print("memory layer (one transaction per demonstration), median of", repeats)
    print("  file = SQLite file with fsync (shared disk: noisy); ram = the same on ':memory:'")
    print(f"{'samples':>9} | {'incr. file':>11} | {'batch file':>11} | {'incr. ram':>11} | {'batch ram':>11} | "
          f"{'open file':>10} | file size")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            slow = 5 if n >= 50_000 else repeats
            path = Path(tmp) / f"memory-{n}.sqlite"
            with LongTermMemory(path) as m:
                fill(m, n, rng)
                inc_file = add_cost(m, "incremental", n, repeats, rng)
                batch_file = add_cost(m, "batch", n, slow, rng)
            opened = median_seconds(lambda: LongTermMemory(path).close(), 5)  # noqa: B023  # called right here
            size = path.stat().st_size / 1e6
            with LongTermMemory(":memory:") as m:
                fill(m, n, rng)
                inc_ram = add_cost(m, "incremental", n, repeats, rng)
                batch_ram = add_cost(m, "batch", n, slow, rng)
            print(f"{n:>9} | {fmt(inc_file):>11} | {fmt(batch_file):>11} | {fmt(inc_ram):>11} | {fmt(batch_ram):>11} | "
                  f"{fmt(opened):>10} | {size:.1f} MB")


if __name__ == "__main__":
    main()
