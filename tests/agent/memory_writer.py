"""A writer process for the crash-safety tests: learns demonstrations until it is killed.

    python -m tests.agent.memory_writer PATH [PAUSE_AT]

With PAUSE_AT = k it stops inside the k-th update's transaction — after the sample and the
new model are written, before COMMIT — prints "mid-update" and waits to be killed. (Only the
timing is doctored: the memory code that runs is the real one.)
"""

from __future__ import annotations

import sys
import time

from agent.memory import long_term as memory
from tests.agent.helpers import demo


def main(path: str, pause_at: int | None) -> None:
    store = memory.LongTermMemory._store_model
    calls = 0

    def store_then_maybe_wait(self, *args, **kwargs):
        nonlocal calls
        store(self, *args, **kwargs)
        calls += 1
        if calls == pause_at:
            print("mid-update", flush=True)
            time.sleep(120)

    memory.LongTermMemory._store_model = store_then_maybe_wait  # type: ignore[method-assign]  # the test patches the writer
    with memory.LongTermMemory(path) as m:
        start = len(m)
        for i in range(start, start + 100_000):
            m.add_demonstration(demo("right_of", (0.05 + 1e-4 * (i % 97), 0.10 - 1e-4 * (i % 89)), f"right_of-{i:06d}"))
            print(f"committed {i}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else None)
