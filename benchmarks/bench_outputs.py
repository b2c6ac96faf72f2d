"""What the output door costs a write (issue 29): a direct write against check_output + atomic write.

    .venv/bin/python benchmarks/bench_outputs.py [--rounds 9]

For the files the program writes most often in a session: a spoken reply (`chat --speak-to`,
a 2 s 16 kHz WAV, 64 KB) and a figure-sized PNG (100 KB). The door checks the path (stat,
reads 64 bytes, a shared flock), writes a temporary file, fsyncs it and renames it; a direct
write does none of that. Prints the median milliseconds per write of each, side by side, in
one run (interleaved, so the shared machine's load falls on both alike).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from agent.core.audio import wav_bytes
from agent.core.outputs import check_output, write_binary_atomically


def direct(path: Path, data: bytes, kind: str) -> None:
    with open(path, "wb") as fh:  # the baseline: what the writers did before
        fh.write(data)


def door(path: Path, data: bytes, kind: str) -> None:
    write_binary_atomically(check_output(path, kind), data)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--writes", type=int, default=20, help="writes per round and way")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    files = {"wav": wav_bytes((rng.standard_normal(32000) * 3000).astype(np.int16)),
             "png": b"\x89PNG\r\n\x1a\n" + rng.bytes(100_000)}
    with tempfile.TemporaryDirectory(prefix="bench-outputs-") as tmp:
        for kind, data in files.items():
            times: dict[str, list[float]] = {"direct": [], "door": []}
            for _ in range(args.rounds):
                for name, write in (("direct", direct), ("door", door)):
                    path = Path(tmp) / f"{name}.{kind}"
                    start = time.perf_counter()
                    for _ in range(args.writes):
                        write(path, data, kind)
                    times[name].append((time.perf_counter() - start) / args.writes * 1000)
            med = {k: statistics.median(v) for k, v in times.items()}
            print(f"{kind} ({len(data) // 1000} KB): direct {med['direct']:.2f} ms, door {med['door']:.2f} ms "
                  f"per write (medians of {args.rounds} rounds of {args.writes})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
