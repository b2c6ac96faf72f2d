"""Hypothesis strategies shared by the test suites: coordinates, sample streams, scenes, tasks, demonstrations.

Organised like attrs' tests/strategies.py: small building blocks composed into bigger ones.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from agent.core.relations import DEFAULT_RELATIONS, RelationSpec
from agent.core.world import Demonstration, Scene, SceneObject, Task, yaw_quat

finite = dict(allow_nan=False, allow_infinity=False)

radii = st.floats(0.0, 5.0, **finite)
heights = st.floats(-2.0, 2.0, **finite)
angles = st.floats(-math.pi, math.pi, **finite)
near_pi = st.sampled_from([math.pi, -math.pi]).flatmap(
    lambda edge: st.floats(0.0, 1e-3, **finite).map(lambda d: edge - math.copysign(d, edge))
)
"""Angles within a milliradian of +-pi, where naive averaging of angles breaks."""


@st.composite
def coords(draw: st.DrawFn, phi: st.SearchStrategy[float] = angles) -> tuple[float, float, float]:
    """One (r, phi, h) sample."""
    return (draw(radii), draw(phi), draw(heights))


@st.composite
def streams(draw: st.DrawFn, min_size: int = 1, max_size: int = 30) -> np.ndarray:
    """(M, 3) sample streams: arbitrary, clustered near +-pi, or one sample repeated."""
    kind = draw(st.sampled_from(["any", "near_pi", "repeated", "cluster"]))
    n = draw(st.integers(min_size, max_size))
    if kind == "repeated":
        return np.array([draw(coords())] * n, float)
    if kind == "near_pi":
        return np.array(draw(st.lists(coords(near_pi), min_size=n, max_size=n)), float)
    if kind == "cluster":
        centre = np.array(draw(coords()))
        spread = draw(st.sampled_from([1e-6, 1e-3, 0.1]))
        noise = np.array(draw(st.lists(st.tuples(*[st.floats(-1, 1, **finite)] * 3), min_size=n, max_size=n)))
        return centre + spread * noise
    return np.array(draw(st.lists(coords(), min_size=n, max_size=n)), float)


positions_xy = st.tuples(st.floats(-0.45, 0.45, **finite), st.floats(-0.3, 0.3, **finite))
sizes = st.tuples(*[st.floats(0.01, 0.3, **finite)] * 3)


@st.composite
def scene_objects(draw: st.DrawFn, name: str) -> SceneObject:
    """A box standing on the table (z = half its height), possibly turned about +z."""
    sx, sy, sz = draw(sizes)
    x, y = draw(positions_xy)
    yaw = draw(st.sampled_from([0.0, 0.3, math.pi / 2, 2.0]))
    return SceneObject(name, "box", (sx, sy, sz), (x, y, sz / 2), yaw_quat(yaw))


@st.composite
def tasks(draw: st.DrawFn, spec: RelationSpec | None = None) -> Task:
    """A task for one of the twelve relations (or `spec`), with as many references as it takes."""
    spec = spec or draw(st.sampled_from(DEFAULT_RELATIONS))
    hi = spec.max_references if spec.max_references is not None else spec.min_references + 2
    n_refs = draw(st.integers(spec.min_references, hi))
    names = ["target"] + [f"ref{i}" for i in range(n_refs)]
    scene = Scene(tuple(draw(scene_objects(n)) for n in names))
    return Task(scene, spec.id, "target", tuple(names[1:]))


@st.composite
def demonstrations(draw: st.DrawFn, spec: RelationSpec | None = None, id: str | None = None) -> Demonstration:
    """A demonstration: a task plus a final target position somewhere on the table."""
    task = draw(tasks(spec))
    x, y = draw(positions_xy)
    z = task.scene.get(task.target).size[2] / 2
    did = id or draw(st.text("abcdefghijklmnopqrstuvwxyz0123456789-", min_size=1, max_size=12))
    return Demonstration(did, task.relation, task.target, task.references, task.scene,
                         {task.target: ((x, y, z), (0.0, 0.0, 0.0, 1.0))})
