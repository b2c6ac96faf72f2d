"""Latency of one dialogue turn, from utterance to the robot's reply, for a command that plans successfully.

Between turns the person moves an untouched object (/move, alternating between two spots), so the
scene is new at every turn and no cache keyed by the scene is warm (goal: median <= 20 ms).

The robot has learned "right of" from two demonstrations on the breakfast table; then it is
told N times "put the cup to the right of the plate". The reply ("OK, I will put ...") is
said after grounding, planning (50 candidates, pybullet feasibility) and recording, and
before the arm moves; the arm motion is excluded by a world wrapper whose pick-and-place
reports success without moving. Printed: medians (and 95th percentiles) with and without
recording, plus where the time goes.

The NLU runs as in `chat`, in its worker process (nlu.worker), unless `--nlu process` (one
pipeline in this process, as the tests share it).

    .venv/bin/python benchmarks/bench_turn.py [--turns 50] [--nlu worker|process]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from agent.core.ports import ExecutionResult
from app.compose import open_session
from app.session import SessionOptions

COMMAND = "put the cup to the right of the plate"


class NoMotion:
    """The real world, except that pick-and-place succeeds at once (the arm motion is not measured)."""

    def __init__(self, world: Any) -> None:
        self._world = world

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)

    def pick_and_place(self, target: str, position: Sequence[float]) -> ExecutionResult:
        return ExecutionResult(True, "ok", tuple(float(v) for v in position), 0.0)  # type: ignore[arg-type]  # a 3-vector


class Timed:
    """Wraps a callable and keeps the duration of each call."""

    def __init__(self, fn: Any) -> None:
        self.fn, self.times = fn, []

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.times.append(time.perf_counter() - t)


def measure(record: bool, turns: int, understander: Any, tmp: Path) -> dict[str, list[float]]:
    first_reply: list[float] = []
    said_at: list[float] = []
    options = SessionOptions(scene="breakfast", memory=str(tmp / f"m-{record}.sqlite"), no_record=not record,
                             record=str(tmp / "bench.rrd") if record else None)
    session = open_session(options, understander=understander,
                           on_say=lambda text: said_at.append(time.perf_counter()))
    try:
        session.say(COMMAND)  # taught twice, so the model has some spread
        session.move("cup", 0.25, -0.03)
        session.say("put it here")
        session.move("cup", -0.10, 0.12)
        session.say(COMMAND)
        session.move("cup", 0.27, -0.10)
        session.say("no, put it here")
        assert session.dialogue.memory.entry("right_of").n_demonstrations == 2  # type: ignore[union-attr]  # taught above
        session.move("cup", -0.10, 0.12)
        session.dialogue.world = NoMotion(session.world)
        nlu = Timed(session.dialogue.understander.understand)
        session.dialogue.understander.understand = nlu  # type: ignore[method-assign]  # a timed stand-in
        planner = Timed(session.dialogue.planner)
        session.dialogue.planner = planner
        camera = Timed(session.world.camera_image)
        for _ in range(10):
            camera(*options.image_size)
        full: list[float] = []
        spots = [(-0.30, -0.22), (-0.30, -0.12)]
        for k in range(turns):
            session.move("spoon", *spots[k % 2])  # a /move between turns: the scene is new each time
            said_at.clear()
            t = time.perf_counter()
            replies = session.say(COMMAND)
            full.append(time.perf_counter() - t)
            assert replies[-1] == "Done.", replies
            first_reply.append(said_at[0] - t)
    finally:
        session.close()
    return {"reply": first_reply, "turn": full, "nlu": nlu.times, "plan": planner.times, "camera": camera.times}


def ms(xs: list[float]) -> str:
    a = np.asarray(xs) * 1e3
    return f"median {np.median(a):6.1f} ms   p95 {np.percentile(a, 95):6.1f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--turns", type=int, default=50)
    parser.add_argument("--nlu", choices=("worker", "process"), default="worker",
                        help="worker: the NLU in its own process, as chat runs it; process: in this one")
    args = parser.parse_args()
    understander = None  # each session starts its worker
    if args.nlu == "process":
        from nlu import SpacyUnderstander

        understander = SpacyUnderstander()
        understander.setup()
    with tempfile.TemporaryDirectory() as tmp:
        results = {record: measure(record, args.turns, understander, Path(tmp)) for record in (False, True)}
    print(f"one dialogue turn, {args.turns} turns each, 50 candidates, breakfast scene, NLU in the {args.nlu} "
          f"(goal: reply <= 20 ms, a /move between turns)")
    for record, r in results.items():
        label = "with recording   " if record else "without recording"
        print(f"  {label}  utterance -> reply: {ms(r['reply'])}")
        print(f"  {label}  whole turn (reply + logging the scene after it):       {ms(r['turn'])}")
    r = results[False]
    print(f"  a step in which something moved also renders a 160x120 camera image after the reply: "
          f"+{statistics.median(results[True]['camera']) * 1e3:.1f} ms (median)")
    print(f"  of which: NLU {statistics.median(r['nlu']) * 1e3:.1f} ms, plan {statistics.median(r['plan']) * 1e3:.1f} ms (medians)")


if __name__ == "__main__":
    main()
