"""Pure, vectorised geometry of objects on the table: extents, footprints, supports, gaps.

Used by the feasibility broad phase, the scene generator and the simulated person. All
lengths in metres, world frame of formats.md; arrays are float64. No pybullet here.
"""

from __future__ import annotations

import numpy as np

from agent.core.world import Scene, SceneObject, quat_to_matrix

UPRIGHT_TOLERANCE = 1e-3
"""|R[2,2]| above 1 - this counts as upright (the object's z axis is vertical)."""


def rotation(obj: SceneObject) -> np.ndarray:
    return quat_to_matrix(obj.orientation)


def is_upright(obj: SceneObject) -> bool:
    """True when the object's own z axis is (anti)parallel to gravity, so its footprint is exact."""
    return abs(rotation(obj)[2, 2]) > 1.0 - UPRIGHT_TOLERANCE


def yaw_matrix(yaw: float | np.ndarray) -> np.ndarray:
    """(3, 3) or (K, 3, 3) rotation(s) about +z."""
    yaw = np.asarray(yaw, float)
    c, s = np.cos(yaw), np.sin(yaw)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def half_extents(size: np.ndarray | tuple[float, ...], rot: np.ndarray) -> np.ndarray:
    """World AABB half extents of a box of full `size` under rotation(s) `rot` ((3,3) or (K,3,3)).

    For a cylinder or sphere this bounds the object conservatively (its box is bounded);
    for upright cylinders and spheres we use `shape_half_extents`, which is exact.
    """
    return np.abs(rot) @ (np.asarray(size, float) / 2.0)


def shape_half_extents(obj: SceneObject, extra_yaw: np.ndarray | None = None) -> np.ndarray:
    """World AABB half extents of `obj` (exact for boxes at any rotation and upright cylinders/spheres).

    With `extra_yaw` (K,), the extents after first turning the object by each yaw about +z.
    """
    size = np.asarray(obj.size, float)
    rot = rotation(obj)
    rots = rot[None] if extra_yaw is None else yaw_matrix(extra_yaw) @ rot
    if obj.shape == "sphere":
        r = size.max() / 2.0
        return np.full((len(rots), 3), r) if extra_yaw is not None else np.full(3, r)
    if obj.shape == "cylinder" and is_upright(obj):
        ext = np.array([size[0] / 2.0, size[0] / 2.0, size[2] / 2.0])
        return np.tile(ext, (len(rots), 1)) if extra_yaw is not None else ext
    ext = half_extents(size, rots)
    return ext if extra_yaw is not None else ext[0]


def aabb(obj: SceneObject) -> tuple[np.ndarray, np.ndarray]:
    """World AABB (lo, hi) of `obj` at its pose, tight for upright cylinders and spheres."""
    c = np.asarray(obj.position, float)
    e = shape_half_extents(obj)
    return c - e, c + e


def distinct_yaws(obj: SceneObject, n: int) -> np.ndarray:
    """The `n` collision-check yaws k·2π/n, minus those the shape cannot tell apart.

    An upright cylinder or a sphere looks the same at every yaw, and a box the same after a
    half turn, so checking them again would only cost time; the verdict is unchanged.
    """
    yaws = np.arange(n) * (2.0 * np.pi / n)
    if obj.shape == "sphere" or (obj.shape == "cylinder" and is_upright(obj)):
        return yaws[:1]
    if obj.shape == "box" and n % 2 == 0:
        return yaws[: n // 2]
    return yaws


def contains_xy(obj: SceneObject, xy: np.ndarray) -> np.ndarray:
    """(N,) bool: is each point (N, 2) inside the object's top face as seen from above?

    Exact for upright boxes and cylinders; spheres have no flat top and support nothing;
    tilted objects use their AABB (documented approximation).
    """
    return TopFace(obj).contains(xy)


class TopFace:
    """An object's top face seen from above, with its pose worked out once (see `contains_xy`)."""

    def __init__(self, obj: SceneObject) -> None:
        self.centre = np.asarray(obj.position[:2], float)
        self.size = np.asarray(obj.size, float)
        self.kind = "none" if obj.shape == "sphere" else "aabb" if not is_upright(obj) else obj.shape
        if self.kind == "aabb":
            self.lo, self.hi = (b[:2] for b in aabb(obj))
        elif self.kind == "box":
            self.rot = rotation(obj)[:2, :2]
        self.top = top_z(obj)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(np.asarray(xy, float))
        if self.kind == "none":
            return np.zeros(len(xy), bool)
        if self.kind == "aabb":
            return np.all((xy >= self.lo) & (xy <= self.hi), axis=1)
        d = xy - self.centre
        if self.kind == "cylinder":
            return np.einsum("ij,ij->i", d, d) <= (self.size[0] / 2.0) ** 2
        local = d @ self.rot  # rows: d expressed in the object's x, y axes
        return (np.abs(local[:, 0]) <= self.size[0] / 2.0) & (np.abs(local[:, 1]) <= self.size[1] / 2.0)


def top_z(obj: SceneObject) -> float:
    return float(aabb(obj)[1][2])


def supports(scene: Scene, xy: np.ndarray, exclude: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """For each point (N, 2): the index of the highest object whose top is under it (-1 = the table)
    and that top's height (0 for the table)."""
    return Supports(scene, exclude)(xy)


class Supports:
    """`supports` for one scene, its objects' top faces worked out once and tested all at once
    (the feasibility check asks the same scene again and again, for many points)."""

    def __init__(self, scene: Scene, exclude: str | None = None) -> None:
        faces = [(i, TopFace(obj)) for i, obj in enumerate(scene.objects) if obj.name != exclude]
        faces = [(i, f) for i, f in faces if f.kind != "none"]
        self.index = np.array([i for i, _ in faces], int)
        self.top = np.array([f.top for _, f in faces], float)
        self.kinds = [f.kind for _, f in faces]
        self.centre = np.array([f.centre for _, f in faces], float).reshape(-1, 2)
        half = np.array([f.size[:2] / 2.0 for _, f in faces], float).reshape(-1, 2)
        self.half = half
        self.radius2 = half[:, 0] ** 2
        self.rot = np.array([f.rot if f.kind == "box" else np.eye(2) for _, f in faces], float).reshape(-1, 2, 2)
        self.lo = np.array([f.lo if f.kind == "aabb" else np.zeros(2) for _, f in faces], float).reshape(-1, 2)
        self.hi = np.array([f.hi if f.kind == "aabb" else np.zeros(2) for _, f in faces], float).reshape(-1, 2)
        kinds = np.array(self.kinds, object)
        self.is_box, self.is_round, self.is_aabb = kinds == "box", kinds == "cylinder", kinds == "aabb"

    def __call__(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each point (N, 2): the highest top under it (index, height); ties: the first object."""
        xy = np.atleast_2d(np.asarray(xy, float))
        if not len(self.top):
            return np.full(len(xy), -1, int), np.zeros(len(xy))
        d = xy[:, None, :] - self.centre[None]  # (N, F, 2)
        dx, dy = d[..., 0], d[..., 1]
        inside = np.zeros(dx.shape, bool)
        if self.is_box.any():
            r = self.rot
            lx = dx * r[:, 0, 0] + dy * r[:, 1, 0]
            ly = dx * r[:, 0, 1] + dy * r[:, 1, 1]
            inside |= self.is_box & (np.abs(lx) <= self.half[:, 0]) & (np.abs(ly) <= self.half[:, 1])
        if self.is_round.any():
            inside |= self.is_round & (dx * dx + dy * dy <= self.radius2)
        if self.is_aabb.any():
            inside |= self.is_aabb & np.all((xy[:, None] >= self.lo) & (xy[:, None] <= self.hi), axis=2)
        tops = np.where(inside & (self.top > 0.0), self.top, -np.inf)
        best = np.argmax(tops, axis=1)
        found = np.isfinite(tops[np.arange(len(xy)), best])
        return np.where(found, self.index[best], -1), np.where(found, self.top[best], 0.0)


def rest_z(obj: SceneObject, support_height: np.ndarray | float) -> np.ndarray:
    """The centre height at which `obj` (at its orientation) rests on a surface at `support_height`."""
    return np.asarray(support_height, float) + shape_half_extents(obj)[2]


def box_gap_xy(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray) -> np.ndarray:
    """Horizontal distance between axis-aligned boxes (broadcasting over leading axes); 0 if they overlap."""
    d = np.maximum(0.0, np.maximum(lo_a[..., :2] - hi_b[..., :2], lo_b[..., :2] - hi_a[..., :2]))
    return np.sqrt(np.sum(d * d, axis=-1))


# --- exact distances of upright prisms (box / cylinder footprints extruded vertically) -----------


def _segment_point_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    q = a + t[..., None] * ab
    return np.linalg.norm(p - q, axis=-1)


def _polygon(obj: SceneObject, centre: np.ndarray) -> np.ndarray:
    """(4, 2) corners of an upright box's footprint centred at `centre` (2,)."""
    hx, hy = obj.size[0] / 2.0, obj.size[1] / 2.0
    rot = rotation(obj)[:2, :2]
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return centre + local @ rot.T


def _inside_polygon(p: np.ndarray, poly: np.ndarray) -> bool:
    sign = None
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
        s = cross >= 0
        if sign is None:
            sign = s
        elif s != sign:
            return False
    return True


def _polygon_distance(pa: np.ndarray, pb: np.ndarray) -> float:
    if any(_inside_polygon(v, pb) for v in pa) or any(_inside_polygon(v, pa) for v in pb):
        return 0.0
    best = np.inf
    for poly, other in ((pa, pb), (pb, pa)):
        for i in range(len(other)):
            a, b = other[i], other[(i + 1) % len(other)]
            best = min(best, float(_segment_point_distance(poly, a, b).min()))
    # edges crossing each other without a vertex inside
    for i in range(len(pa)):
        for j in range(len(pb)):
            if _segments_cross(pa[i], pa[(i + 1) % len(pa)], pb[j], pb[(j + 1) % len(pb)]):
                return 0.0
    return best


def _segments_cross(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


def footprint_distance(a: SceneObject, b: SceneObject) -> float:
    """Exact horizontal distance between the footprints of two upright boxes/cylinders (0 if they overlap).

    Spheres count as vertical cylinders of their diameter (conservative). Tilted objects fall
    back to their AABBs.
    """
    if not (is_upright(a) and is_upright(b)):
        la, ha = aabb(a)
        lb, hb = aabb(b)
        return float(box_gap_xy(la, ha, lb, hb))
    ca, cb = np.asarray(a.position[:2], float), np.asarray(b.position[:2], float)
    round_a, round_b = a.shape != "box", b.shape != "box"
    ra, rb = max(a.size[:2]) / 2.0, max(b.size[:2]) / 2.0
    if round_a and round_b:
        return max(0.0, float(np.linalg.norm(ca - cb)) - ra - rb)
    if round_a or round_b:
        circle_c, circle_r, box = (ca, ra, b) if round_a else (cb, rb, a)
        poly = _polygon(box, np.asarray(box.position[:2], float))
        if _inside_polygon(circle_c, poly):
            return 0.0
        d = min(float(_segment_point_distance(circle_c, poly[i], poly[(i + 1) % 4])) for i in range(4))
        return max(0.0, d - circle_r)
    return _polygon_distance(_polygon(a, ca), _polygon(b, cb))


def object_distance(a: SceneObject, b: SceneObject) -> float:
    """Distance between two objects as vertical prisms: sqrt(horizontal² + vertical gap²).

    Exact for upright boxes and cylinders (the Minkowski difference of two prisms is a
    prism). Spheres count as upright cylinders of their diameter, so for them it can only be
    smaller than the truth: conservative when used to keep objects apart.
    """
    la, ha = aabb(a)
    lb, hb = aabb(b)
    dz = max(0.0, float(la[2] - hb[2]), float(lb[2] - ha[2]))
    dxy = footprint_distance(a, b)
    return float(np.hypot(dxy, dz))
