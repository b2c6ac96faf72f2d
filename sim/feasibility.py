"""Feasibility of placing candidates (paper §4.4 step 2): on the table, stable, reachable, collision-free.

A candidate is judged with the target virtually placed there at its original orientation
and, for collisions, at `rotations` yaws about gravity, against every other object within
`margin`. The checker keeps its own physics client with static ghost bodies, so it can judge
any task scene whatever the world currently shows, and it never disturbs the world.

Speed: a vectorised broad phase on bounding boxes settles most (candidate, rotation, object)
triples. The pairs whose inflated boxes overlap are measured, all at once, with the shapes
Bullet itself collides (`sim.clearance`: exact for upright boxes, cylinders and spheres); only
tilted objects, and distances within 0.1 mm of the margin, go to pybullet's `getClosestPoints`.
Both steps are conservative, so the verdicts equal those of querying pybullet for every pair
(`SimConfig(broad_phase=False)`, tested).

With an upright target, all of it runs in one compiled pass per candidate (`sim/_native.c`,
`SimConfig(native=True)`): the same arithmetic as the numpy path, which stays as its reference
and for tilted targets, but with no fixed cost per array operation and stopping at a
candidate's first collision. pybullet is still asked about the pairs numpy would ask it about.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agent.core.ports import CandidateCheck, Reason
from agent.core.relations import stacks
from agent.core.world import DEFAULT_ROBOT_BASE, Scene, SceneObject, Task
from sim import _native, arm, bodies, clearance, geometry
from sim import client as sim_client
from sim.config import SimConfig

_OK, _COLLISION, _OFF_TABLE, _UNREACHABLE, _UNSTABLE = range(5)
_REASONS = (Reason.OK, Reason.COLLISION, Reason.OFF_TABLE, Reason.UNREACHABLE, Reason.UNSTABLE)
_EPS = 1e-9
_S_STACK, _S_REFERENCE, _S_SKIP = 6, 7, 10  # the scalars sim/_native.c reads that depend on the task


def _shape_key(obj: SceneObject) -> tuple[str, tuple[float, ...]]:
    return obj.shape, tuple(round(float(v), 7) for v in obj.size)


def _yaw_quaternions(base: tuple[float, ...], yaws: np.ndarray) -> list[tuple[float, float, float, float]]:
    """Orientations yaw(k) ⊗ base: the object turned about world z, as pybullet quaternions."""
    out = []
    bx, by, bz, bw = base
    for yaw in yaws:
        s, c = float(np.sin(yaw / 2)), float(np.cos(yaw / 2))
        # (0, 0, s, c) * (bx, by, bz, bw)
        out.append((c * bx - s * by, c * by + s * bx, c * bz + s * bw, c * bw - s * bz))
    return out


@dataclass
class _Prepared:
    """What a task scene needs for checking, computed once per (scene, target)."""

    scene: Scene
    target: SceneObject
    other_names: list[str]
    lo: np.ndarray  # (M, 3) AABBs of the other objects
    hi: np.ndarray
    extents: np.ndarray  # (K, 3) target half extents at each distinct yaw
    quats: list[tuple[float, float, float, float]]
    target_extent: np.ndarray  # (3,) at the original orientation
    supports: geometry.Supports  # what each candidate would stand on (the target excluded)
    modelled: np.ndarray  # (M,) bool: the other object is upright (sim.clearance measures it)
    others: clearance.Prisms  # the other objects as Bullet's rounded prisms (rows where modelled)
    turned: clearance.Prisms | None  # the target at each distinct yaw; None when it is not upright
    core: clearance.Prisms | None  # the upright cylinder inside the target at every yaw
    bodies: dict[str, int]  # name -> ghost body (assigned when pybullet is first asked about this scene)
    native: "_Packed | None" = None  # the same, packed for sim/_native.c (upright targets)


@dataclass(frozen=True)
class _Packed:
    """A prepared scene as the compiled check reads it: contiguous float64 rows (sim/_native.c
    names the columns)."""

    faces: np.ndarray  # (F, 16) the top faces of `Supports`
    reach: np.ndarray  # (16,) the robot base, the reachability grid's axes and the grasp
    others: np.ndarray  # (M, 17) each other object's AABB, whether it is modelled, its prism
    extents: np.ndarray  # (K, 3) the target's half extents at each distinct yaw
    turned: np.ndarray  # (K, 10) the target's prism at each distinct yaw
    core: np.ndarray  # (10,) its core
    scalars: np.ndarray  # (14,) the table, the target's extent, the margin; a task sets the stacking entries


class FeasibilityChecker:
    """Implements the `FeasibilityChecker` port; owned by a `PybulletWorld`, usable on its own."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.c: sim_client.BulletClient | None = None
        self._pool: dict[tuple[str, tuple[float, ...]], list[int]] = {}
        self._cache: dict[tuple[Scene, str], _Prepared] = {}
        self._active: _Prepared | None = None
        self._by_id: dict[tuple[int, str], _Prepared] = {}
        self._shown: _Prepared | None = None
        self._solver: arm.IkSolver | None = None
        self.reach: arm.ReachMap | None = None
        self._reach_ok = np.zeros(0, np.uint8)  # the map's grid as sim/_native.c reads it

    # --- lifecycle ---------------------------------------------------------------------------

    def setup(self) -> None:
        if self.c is not None:
            return
        self.c, _ = sim_client.connect(gui=False)
        self.reach = arm.reach_map(self.config.reach_tolerance)
        self._reach_ok = np.ascontiguousarray(self.reach.ok, np.uint8)

    @property
    def solver(self) -> arm.IkSolver | None:
        """The IK solver's own Panda, loaded at the first pick-and-place rather than at start-up
        (the candidate check needs only the reachability map); None before setup."""
        if self._solver is None and self.c is not None:
            self._solver = arm.IkSolver(self.c, DEFAULT_ROBOT_BASE)
        return self._solver

    def shutdown(self) -> None:
        sim_client.disconnect(self.c)
        self.c, self._solver, self._active, self._shown = None, None, None, None
        self._pool.clear()
        self._cache.clear()
        self._by_id.clear()

    # --- the check ---------------------------------------------------------------------------

    def check(self, task: Task, positions: np.ndarray) -> CandidateCheck:
        """Judge (N, 3) candidate positions for `task.target` in `task.scene`; z of the input is ignored.

        Returns the resting positions (bottom on the highest support under the footprint
        centre) and one `Reason` per candidate, the first failing test in the order
        off_table, unstable, unreachable, collision.
        """
        self.setup()
        pos = np.atleast_2d(np.asarray(positions, float))
        if pos.size == 0:
            return CandidateCheck(np.zeros((0, 3)), [])
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must be (N, 3), got {pos.shape}")
        prep = self._activate(task.scene, task.target)
        scene = prep.scene
        stack = stacks(task.relation)  # the record says whether the target rests on its reference
        if stack and not task.references:
            raise ValueError(f"relation {task.relation!r} needs a reference to stand on")
        for ref in task.references:
            if ref not in scene:
                raise ValueError(f"reference {ref!r} is not an object of the scene")

        if prep.native is not None:
            return self._check_native(task, prep, pos, stack)

        finite = np.isfinite(pos[:, :2]).all(axis=1)
        xy = np.where(finite[:, None], pos[:, :2], 0.0)  # a broken proposal is judged off the table below
        support, height = prep.supports(xy)
        rest = np.column_stack([xy, height + prep.target_extent[2]])
        code = np.full(len(pos), _OK)

        sx, sy = scene.table_size
        if stack:
            off = (np.abs(xy[:, 0]) > sx / 2) | (np.abs(xy[:, 1]) > sy / 2)
        else:
            ex, ey = prep.target_extent[:2]
            off = (np.abs(xy[:, 0]) + ex > sx / 2 + _EPS) | (np.abs(xy[:, 1]) + ey > sy / 2 + _EPS)
        off |= ~finite
        code[off] = _OFF_TABLE

        if stack:
            on_reference = support == scene.names.index(task.references[0])
            code[(code == _OK) & ~on_reference] = _UNSTABLE

        todo = np.flatnonzero(code == _OK)
        if len(todo):
            code[todo[~self._reachable(scene, rest[todo], prep.target_extent)]] = _UNREACHABLE

        # Standing on another object when the relation does not ask for it: that object is in the way.
        if not stack:
            code[(code == _OK) & (support >= 0)] = _COLLISION

        todo_idx = np.flatnonzero(code == _OK)
        if len(todo_idx):
            skip = task.references[0] if stack else None
            hit = self._collides(prep, rest[todo_idx], skip)
            code[todo_idx[hit]] = _COLLISION
        rest[~finite] = pos[~finite]
        verdict = CandidateCheck(rest, [_REASONS[k] for k in code.tolist()])
        verdict.__dict__["feasible"] = code == _OK  # the cached property, without a pass over the enums
        return verdict

    def _check_native(self, task: Task, prep: _Prepared, pos: np.ndarray, stack: bool) -> CandidateCheck:
        """`check` by the compiled pass (sim/_native.c); pybullet for the pairs it leaves open."""
        packed = prep.native
        assert packed is not None
        scalars = packed.scalars.copy()
        if stack:
            ref = task.references[0]
            scalars[_S_STACK], scalars[_S_REFERENCE] = 1.0, prep.scene.names.index(ref)
            scalars[_S_SKIP] = prep.other_names.index(ref) if ref in prep.other_names else -1
        pos = np.ascontiguousarray(pos, float)
        codes = np.empty(len(pos), np.int32)
        rest = np.empty_like(pos)
        asks = _native.check(scalars, packed.faces, packed.reach, self._reach_ok, packed.others, packed.extents,
                             packed.turned, packed.core, pos, codes, rest)
        if asks:
            ask = np.array(asks, int)
            unsure = np.unique(ask[:, 0])
            near = np.zeros((len(unsure), len(prep.extents), len(prep.other_names)), bool)
            near[np.searchsorted(unsure, ask[:, 0]), ask[:, 1], ask[:, 2]] = True
            hit = np.zeros(len(unsure), bool)
            self._ask_pybullet(prep, rest[unsure], list(range(len(prep.other_names))), near, hit)
            codes[unsure[hit]] = _COLLISION
        verdict = CandidateCheck(rest, _native.lookup(codes, _REASONS))
        verdict.__dict__["feasible"] = codes == _OK
        return verdict

    def _reachable(self, scene: Scene, rest: np.ndarray, extent: np.ndarray) -> np.ndarray:
        """Top-down grasp reachable at the placing pose and at the approach pose above it."""
        assert self.reach is not None
        depth = min(self.config.grasp_depth, float(extent[2]))
        grasp = rest.copy()
        grasp[:, 2] = rest[:, 2] + extent[2] - depth
        approach = grasp.copy()
        approach[:, 2] += self.config.approach_height
        both = self.reach.reachable(np.asarray(scene.robot_base, float), np.vstack([grasp, approach]))
        return both[: len(rest)] & both[len(rest):]

    def _collides(self, prep: _Prepared, rest: np.ndarray, skip: str | None) -> np.ndarray:
        """(n,) bool: within `margin` of another object at any of the distinct yaws.

        In three steps, each settling what it can: the box enclosing the target at every yaw
        rules out far objects; the target's core (the upright cylinder inside it at every yaw)
        finds candidates that collide whatever the yaw; the rest are measured yaw by yaw.
        """
        margin = self.config.margin
        keep = [i for i, name in enumerate(prep.other_names) if name != skip]
        hit = np.zeros(len(rest), bool)
        if not keep:
            return hit
        lo_o, hi_o = prep.lo[keep], prep.hi[keep]
        if self.config.broad_phase:
            reach = prep.extents.max(axis=0)  # the target at every yaw lies inside this box
            apart = np.maximum((lo_o - reach)[None] - rest[:, None], rest[:, None] - (hi_o + reach)[None]).max(-1)
            near_any = apart < margin  # (n, M)
            if prep.turned is not None:
                self._core_hits(prep, rest, keep, near_any, hit)
            todo = np.flatnonzero(near_any.any(axis=1) & ~hit)
        else:
            todo = np.arange(len(rest))
        if not len(todo):
            return hit
        sub, sub_hit = rest[todo], np.zeros(len(todo), bool)
        lo_t = sub[:, None, :] - prep.extents[None]  # (n, K, 3)
        hi_t = sub[:, None, :] + prep.extents[None]
        # Separation along the best axis; boxes farther apart than the margin cannot be closer than it.
        sep = np.maximum(lo_o[None, None] - hi_t[:, :, None], lo_t[:, :, None] - hi_o[None, None]).max(-1)  # (n, K, M)
        if not self.config.broad_phase:
            near = np.ones_like(sep, bool)
        else:
            near = sep < margin
            if prep.turned is not None:
                near = self._measure(prep, sub, keep, near, sub_hit)
        self._ask_pybullet(prep, sub, keep, near, sub_hit)
        hit[todo] = sub_hit
        return hit

    def _ask_pybullet(self, prep: _Prepared, rest: np.ndarray, keep: list[int], near: np.ndarray,
                      hit: np.ndarray) -> None:
        """pybullet's verdict on the (candidate, yaw, object) pairs in `near`, into `hit`."""
        margin = self.config.margin
        # pybullet's client wrapper builds a bound call at every attribute access: bind once.
        assert self.c is not None  # setup() connected
        place = self.c.resetBasePositionAndOrientation
        closest = self.c.getClosestPoints
        if self._shown is not prep:
            self._show(prep)
        target_body = prep.bodies[prep.target.name]
        other_bodies = [prep.bodies[prep.other_names[i]] for i in keep]
        rest_rows = rest.tolist()
        for n in np.flatnonzero(near.any(axis=(1, 2))).tolist():
            yaws, objects = np.nonzero(near[n])  # the near (yaw, object) pairs of this candidate, yaw by yaw
            ks, ms = yaws.tolist(), objects.tolist()
            i = 0
            while i < len(ks) and not hit[n]:
                k = ks[i]
                place(target_body, rest_rows[n], prep.quats[k])
                while i < len(ks) and ks[i] == k:
                    pts = closest(target_body, other_bodies[ms[i]], margin)
                    i += 1
                    if pts and min(pt[8] for pt in pts) < margin:
                        hit[n] = True
                        break

    def _core_hits(self, prep: _Prepared, rest: np.ndarray, keep: list[int], near: np.ndarray,
                   hit: np.ndarray) -> None:
        """Mark in `hit` the candidates whose core (inside the target at every yaw) is already
        surely within the margin of an upright object."""
        assert prep.core is not None
        n, m = np.nonzero(near & prep.modelled[keep][None])
        if len(n):
            core = prep.core[np.zeros(len(n), int)]
            d = clearance.distance(core, rest[n, 0], rest[n, 1], rest[n, 2], prep.others[np.asarray(keep)[m]],
                                   cutoff=self.config.margin)
            hit[n[d < self.config.margin - clearance.BAND]] = True

    def _measure(self, prep: _Prepared, rest: np.ndarray, keep: list[int], near: np.ndarray,
                 hit: np.ndarray) -> np.ndarray:
        """Settle the near pairs of upright objects by Bullet's own shapes (sim.clearance): mark the
        candidates that surely collide in `hit`; return the pairs pybullet must still judge."""
        assert prep.turned is not None
        margin = self.config.margin
        modelled = prep.modelled[keep]
        n, k, m = np.nonzero(near & modelled[None, None])
        if not len(n):
            return near
        objects = np.asarray(keep)[m]
        d = clearance.distance(prep.turned[k], rest[n, 0], rest[n, 1], rest[n, 2], prep.others[objects],
                               cutoff=margin + clearance.BAND)
        hit[n[d < margin - clearance.BAND]] = True
        ask = near & ~modelled[None, None]
        unsure = np.abs(d - margin) <= clearance.BAND
        ask[n[unsure], k[unsure], m[unsure]] = True
        ask[hit] = False
        return ask

    # --- per-scene caching -------------------------------------------------------------------

    def _prepare(self, scene: Scene, target_name: str) -> _Prepared:
        if target_name not in scene:
            raise ValueError(f"target {target_name!r} is not an object of the scene")
        target = scene.get(target_name)
        others = [o for o in scene.objects if o.name != target_name]
        boxes = [geometry.aabb(o) for o in others]
        lo = np.array([b[0] for b in boxes]).reshape(-1, 3)
        hi = np.array([b[1] for b in boxes]).reshape(-1, 3)
        yaws = geometry.distinct_yaws(target, self.config.rotations)
        modelled = np.array([clearance.upright(o) for o in others], bool)
        turned = core = None
        if clearance.upright(target):
            turned = clearance.turned(clearance.prisms([target]), yaws)
            core = clearance.core(clearance.prisms([target]))
        prep = _Prepared(
            scene=scene,
            target=target,
            other_names=[o.name for o in others],
            lo=lo,
            hi=hi,
            extents=geometry.shape_half_extents(target, yaws),
            quats=_yaw_quaternions(target.orientation, yaws),
            target_extent=geometry.shape_half_extents(target),
            supports=geometry.Supports(scene, exclude=target_name),
            modelled=modelled,
            others=clearance.prisms(others),
            turned=turned,
            core=core,
            bodies={},
        )
        if self.config.native and self.config.broad_phase and turned is not None:
            packed = self._pack(prep)
            # sim/_native.c's arithmetic is the numpy path's for finite numbers; a scene with a
            # non-finite coordinate or size stays on the numpy path.
            if all(np.isfinite(a).all() for a in vars(packed).values()):
                prep.native = packed
        return prep

    def _pack(self, prep: _Prepared) -> _Packed:
        assert self.reach is not None and prep.turned is not None and prep.core is not None
        s = prep.supports
        kind = np.select([s.is_box, s.is_round], [0.0, 1.0], 2.0) if len(s.top) else np.zeros(0)
        faces = np.column_stack([kind, s.index, s.top, s.centre, s.half, s.radius2, s.rot.reshape(-1, 4), s.lo, s.hi])
        r = self.reach
        depth = min(self.config.grasp_depth, float(prep.target_extent[2]))
        reach = np.array([*np.asarray(prep.scene.robot_base, float), r.r[0], r.r[1] - r.r[0], r.r[-1], r.z[0],
                          r.z[1] - r.z[0], r.z[-1], r.azimuth[0], r.azimuth[1], arm.BASE_YAW, depth,
                          self.config.approach_height, len(r.r), len(r.z)], float)
        others = np.column_stack([prep.lo, prep.hi, prep.modelled, _columns(prep.others)])
        sx, sy = prep.scene.table_size
        scalars = np.array([sx / 2, sy / 2, *prep.target_extent, _EPS, 0.0, -2, self.config.margin, clearance.BAND,
                            -1, *prep.extents.max(axis=0)], float)
        return _Packed(*(np.ascontiguousarray(a, float) for a in (
            faces.reshape(-1, 16), reach, others.reshape(-1, 17), prep.extents.reshape(-1, 3),
            _columns(prep.turned), _columns(prep.core)[0], scalars)))

    def _activate(self, scene: Scene, target_name: str) -> _Prepared:
        """What checking against `scene` needs, prepared once per (scene, target) and found again
        by identity first (hashing a scene costs more than most checks)."""
        active = self._active
        if active is not None and active.target.name == target_name and (active.scene is scene or active.scene == scene):
            return active
        prep = self._by_id.get((id(scene), target_name))
        if prep is None or prep.scene is not scene:  # an id is trusted only while its scene is the one prepared
            key = (scene, target_name)
            prep = self._cache.get(key)
            if prep is None:
                prep = self._prepare(scene, target_name)
            if len(self._by_id) > 512:  # equal scenes of other identities add ids, not preparations
                self._cache.clear()
                self._by_id.clear()
            self._cache[key] = prep
            self._by_id[(id(scene), target_name)] = prep
        self._active = prep
        return prep

    def _show(self, prep: _Prepared) -> None:
        """Make the ghost bodies show `prep.scene` (reusing pooled bodies of the same shape and
        size); only pybullet's own distance queries need them, so most checks never do this."""
        used: dict[tuple[str, tuple[float, ...]], int] = {}
        prep.bodies = {}
        c = self.c
        assert c is not None  # setup() connected
        for obj in prep.scene.objects:
            k = _shape_key(obj)
            pool = self._pool.setdefault(k, [])
            i = used.get(k, 0)
            if i == len(pool):
                pool.append(bodies.create_object(c, obj, static=True, visual=False))
            body = pool[i]
            used[k] = i + 1
            c.resetBasePositionAndOrientation(body, list(obj.position), list(obj.orientation))
            prep.bodies[obj.name] = body
        self._shown = prep


def _columns(prisms: clearance.Prisms) -> np.ndarray:
    """(M, 10) the prisms' fields, in their order."""
    return np.column_stack([np.asarray(getattr(prisms, f), float) for f in clearance.Prisms.__dataclass_fields__])
