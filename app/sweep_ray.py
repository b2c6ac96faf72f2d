"""The Ray executor of a sweep (the optional extra `[cluster]`): the same tasks as the local one.

`--ray ADDRESS` connects to a running cluster (`ray start --head ...`, docs/evaluation.md
"Scaling out"); `--ray auto` to the one Ray finds on this machine or in RAY_ADDRESS. Each task
takes one CPU; a worker keeps its world for the next cell, as a local worker does. A data set's
text is put in the object store once and shared by its cells, so nodes need the package
installed but not the data files.
"""

from __future__ import annotations

import logging
import os
from typing import Any, Iterator, Sequence

from agent.core.errors import RobotError
from app.sweep_tasks import Call, Outcome


class RayUnavailable(RobotError):
    """--ray without the extra, or no cluster at the address, in one sentence (exit status 1)."""


LOOPBACK_VARIABLE = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray's single-machine mode: "0" keeps every address of the head and its workers on 127.0.0.1."""


def _loopback(address: str) -> bool:
    host = address.rsplit(":", 1)[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def _call(fn: Any, *args: Any) -> Outcome:
    return fn(*args)


class RayExecutor:
    name = "ray"

    def __init__(self, address: str) -> None:
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # never phone home
        if _loopback(address):
            # A head on loopback (ray start --head --node-ip-address 127.0.0.1 with this variable set):
            # without it Ray 2.60 swaps 127.0.0.1 for the machine's network address, and a driver
            # on loopback then waits for ever for a node it cannot see.
            os.environ.setdefault(LOOPBACK_VARIABLE, "0")
        try:
            import ray
        except ImportError:
            raise RayUnavailable("--ray needs Ray: pip install -e \".[cluster]\" (ray[default]==2.60.0)") from None
        self.ray = ray
        try:
            ray.init(address=address, logging_level=logging.WARNING, log_to_driver=False)
        except Exception as e:
            raise RayUnavailable(f"cannot connect to a Ray cluster at {address}: {e}") from None
        self.remote = ray.remote(num_cpus=1)(_call)
        self._shared: dict[int, Any] = {}

    def _shared_ref(self, value: Any) -> Any:
        """Large strings (a data set's text) are put in the object store once."""
        if isinstance(value, str) and len(value) > 4096:
            ref = self._shared.get(id(value))
            if ref is None:
                ref = self._shared[id(value)] = self.ray.put(value)
            return ref
        return value

    def map(self, calls: Sequence[Call]) -> Iterator[tuple[int, Outcome]]:
        ray = self.ray
        pending = {self.remote.remote(fn, *[self._shared_ref(a) for a in args]): i for i, (fn, args) in enumerate(calls)}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    i = pending.pop(ref)
                    try:
                        outcome = ray.get(ref)
                    except Exception as e:  # the task or its worker died: that cell failed
                        outcome = ("failed", f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}")
                    yield i, outcome
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise

    def close(self, now: bool = False) -> None:
        self._shared.clear()
        self.ray.shutdown()  # the driver leaves; the cluster stays up
