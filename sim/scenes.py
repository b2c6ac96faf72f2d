"""Named scenes that ship with the project, scene validation, and a seeded generator of cluttered tables."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, cast

import numpy as np

from agent.core.catalogue import CATALOGUE, CatalogueEntry
from agent.core.errors import FormatError
from agent.core.formats import Where, parse_scene, read_json
from agent.core.world import DEFAULT_ROBOT_BASE, DEFAULT_TABLE_SIZE, Quat, Scene, SceneObject, Vec3, yaw_quat
from sim import geometry

SCENES_DIR = Path(__file__).resolve().parent / "scenes"
SCENE_NAMES: list[str] = sorted(p.stem for p in SCENES_DIR.glob("*.json"))

PENETRATION_TOLERANCE = 0.002
"""Objects may touch (stacked, side by side) but not sink into each other by more than this."""


def load_scene(name_or_path: str | Path) -> Scene:
    """A named scene ("breakfast") or a scene file, format-checked and physically validated."""
    path = Path(name_or_path)
    if str(name_or_path) in SCENE_NAMES:
        path = SCENES_DIR / f"{name_or_path}.json"
    elif not path.exists():
        raise FormatError(f"no such scene file, and not a named scene ({', '.join(SCENE_NAMES)})", str(name_or_path))
    data, where = read_json(path)  # the formats' guarded entry point: bad bytes, bad JSON, hostile sizes
    scene = parse_scene(data, where)
    validate_scene(scene, str(path), where.text)
    return scene


def validate_scene(scene: Scene, path: str | None = None, text: str | None = None) -> None:
    """Reject objects off the table, below its top, or sunk into each other, naming line and field."""
    sx, sy = scene.table_size
    where = Where(path, None, text)  # the line finder the format readers use: the object's name in the file

    def fail(i: int, field: str, message: str) -> FormatError:
        return where.error(f"objects[{i}].{field}", message, f'"{scene.objects[i].name}"')

    for i, obj in enumerate(scene.objects):
        x, y, _ = obj.position
        if abs(x) > sx / 2 or abs(y) > sy / 2:
            raise fail(i, "position", f"'{obj.name}' stands off the table (x, y must lie within ±{sx / 2}, ±{sy / 2})")
        lo, _ = geometry.aabb(obj)
        if lo[2] < -PENETRATION_TOLERANCE:
            raise fail(i, "position", f"'{obj.name}' reaches {-lo[2]:.3f} m below the table top (z must be at least size z / 2)")
    for i, a in enumerate(scene.objects):
        for b in scene.objects[i + 1 :]:
            if _penetration(a, b) > PENETRATION_TOLERANCE:
                raise fail(i, "position", f"'{a.name}' overlaps '{b.name}'")


def _penetration(a: SceneObject, b: SceneObject) -> float:
    """How deep two upright objects overlap (0 when apart or only touching); tilted ones are not judged."""
    if not (geometry.is_upright(a) and geometry.is_upright(b)):
        return 0.0
    if geometry.footprint_distance(a, b) > 0.0:
        return 0.0
    la, ha = geometry.aabb(a)
    lb, hb = geometry.aabb(b)
    return float(min(ha[2], hb[2]) - max(la[2], lb[2]))


# --- random cluttered tables -------------------------------------------------------------------

CLUTTER_GAP = 0.03
"""Minimum free space between objects of a generated scene, metres."""
EDGE = 0.03
"""Generated objects keep this far from the table's edge."""
ACTIVE_REACH = (0.30, 0.68)
"""Active objects stand within this range of horizontal distances from the robot base, where the
arm can pick them top-down (closer than about 0.27 m the Panda's joint limits forbid it)."""


SIZES = ("catalogue", "extreme")
"""Which objects a generated table holds: the catalogue's, or objects far smaller and larger."""

EXTREME_OBJECTS: dict[str, CatalogueEntry] = {
    e.name: e
    for e in (
        CatalogueEntry("marble", "sphere", (0.016, 0.016, 0.016), (0.3, 0.5, 0.9)),
        CatalogueEntry("die", "box", (0.018, 0.018, 0.018), (0.95, 0.95, 0.95)),
        CatalogueEntry("thimble", "cylinder", (0.022, 0.022, 0.024), (0.75, 0.75, 0.8)),
        CatalogueEntry("eraser", "box", (0.045, 0.022, 0.012), (0.95, 0.6, 0.7)),
        CatalogueEntry("espresso cup", "cylinder", (0.045, 0.045, 0.05), (0.9, 0.9, 0.85)),
        CatalogueEntry("big tray", "box", (0.56, 0.40, 0.025), (0.45, 0.3, 0.18)),
        CatalogueEntry("cutting board", "box", (0.45, 0.30, 0.025), (0.8, 0.65, 0.45)),
        CatalogueEntry("platter", "cylinder", (0.40, 0.40, 0.025), (0.95, 0.95, 0.92)),
        CatalogueEntry("basket", "box", (0.38, 0.28, 0.14), (0.6, 0.45, 0.25)),
        CatalogueEntry("big bowl", "cylinder", (0.30, 0.30, 0.10), (0.85, 0.55, 0.25)),
        CatalogueEntry("pot", "cylinder", (0.26, 0.26, 0.18), (0.35, 0.35, 0.38)),
    )
}
"""Objects well outside the catalogue's sizes (1.6 cm to 56 cm; formats.md allows any size): the
robot knows them only from the scene. `sizes = "extreme"` tables mix them with the catalogue."""

LARGE_FOOTPRINT = 0.06
"""An object whose footprint exceeds this (m²) is large; an extreme table holds at most MAX_LARGE."""
MAX_LARGE = 2
EXTREME_OBJECT_COUNT = (11, 14)
"""Objects on an extreme table: denser clutter than the catalogue's 4–10."""
LARGE_SIDE = 0.25
LARGE_TARGET_SHARE = 0.35
"""On extreme tables a task moves a large object (footprint side ≥ LARGE_SIDE, if one is active)
this often: otherwise the small ones, being many, are nearly always the target."""
EXTREME_ACTIVE_REACH = (ACTIVE_REACH[0], 0.77)
"""On extreme tables active objects may stand out to the arm's reach limit (about 0.78 m near the
table top, sim/reach_map.npz), so some references lie where little around them is reachable;
targets stay within ACTIVE_REACH (sim/demos.py make_task), where the arm can pick them."""


def random_scene(
    rng: np.random.Generator,
    n_objects: tuple[int, int] = (4, 10),
    *,
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE,
    robot_base: tuple[float, float, float] = DEFAULT_ROBOT_BASE,
    max_tries: int = 400,
) -> Scene:
    """A cluttered table: n ∈ n_objects distinct catalogue objects, upright, not overlapping.

    Between 1 and n // 2 of them are inactive clutter (anywhere on the table); the active ones
    stand within the arm's reach. Boxes get a random yaw. Same generator state, same scene.
    """
    return _random_table(rng, n_objects, table_size, robot_base, max_tries, CATALOGUE, _choose_any, ACTIVE_REACH)


def extreme_scene(
    rng: np.random.Generator,
    *,
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE,
    robot_base: tuple[float, float, float] = DEFAULT_ROBOT_BASE,
    max_tries: int = 400,
) -> Scene:
    """A dense table (11–14 objects) from the catalogue and EXTREME_OBJECTS, at most MAX_LARGE large
    ones, active objects out to the reach limit. Same generator state, same scene."""
    pool = {**CATALOGUE, **EXTREME_OBJECTS}
    return _random_table(rng, EXTREME_OBJECT_COUNT, table_size, robot_base, max_tries, pool, _choose_few_large,
                         EXTREME_ACTIVE_REACH)


SCENE_MAKERS: dict[str, Callable[[np.random.Generator], Scene]] = {"catalogue": random_scene, "extreme": extreme_scene}
"""The table generator for each `sizes` option."""


Chooser = Callable[[np.random.Generator, Mapping[str, CatalogueEntry], int], list[str]]


def _choose_any(rng: np.random.Generator, pool: Mapping[str, CatalogueEntry], n: int) -> list[str]:
    names = list(pool)
    return [names[i] for i in rng.permutation(len(names))[:n]]


def _choose_few_large(rng: np.random.Generator, pool: Mapping[str, CatalogueEntry], n: int) -> list[str]:
    """n names in random order, at most MAX_LARGE of them large (a table holds only so much)."""
    names = list(pool)
    chosen: list[str] = []
    large = 0
    for i in rng.permutation(len(names)):
        entry = pool[names[i]]
        if entry.size[0] * entry.size[1] > LARGE_FOOTPRINT:
            if large == MAX_LARGE:
                continue
            large += 1
        chosen.append(names[i])
        if len(chosen) == n:
            break
    return chosen


def _random_table(
    rng: np.random.Generator,
    n_objects: tuple[int, int],
    table_size: tuple[float, float],
    robot_base: tuple[float, float, float],
    max_tries: int,
    pool: Mapping[str, CatalogueEntry],
    choose: Chooser,
    active_reach: tuple[float, float],
) -> Scene:
    lo_n, hi_n = n_objects
    if not 3 <= lo_n <= hi_n <= len(pool):
        # At least two active objects and one piece of clutter; each object at most once.
        raise ValueError(f"n_objects must satisfy 3 <= low <= high <= {len(pool)}, got {n_objects}")
    for _ in range(1000):  # bounded: a table too small for the objects must not hang the caller
        scene = _try_random_scene(rng, n_objects, table_size, robot_base, max_tries, pool, choose, active_reach)
        n_active = sum(o.active for o in scene)
        if len(scene) >= n_objects[0] and n_active >= 2 and n_active < len(scene):
            return scene
    raise ValueError(f"could not place {n_objects} objects on a {table_size} table")


def _radii(obj: SceneObject) -> tuple[float, float]:
    """Radii of the discs inside and around an upright object's footprint (a sphere's is its diameter's)."""
    sx, sy = obj.size[0], obj.size[1]
    if obj.shape != "box":
        return max(sx, sy) / 2.0, max(sx, sy) / 2.0
    return min(sx, sy) / 2.0, float(np.hypot(sx, sy)) / 2.0


def _apart(a: SceneObject, b: SceneObject, gap: float) -> bool:
    """footprint_distance(a, b) >= gap for upright objects, settled by the discs when they clearly
    can (the exact distance lies between centre distance less the outer radii and less the inner
    ones): the same answer, several times faster on a dense table."""
    d = float(np.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1]))
    (in_a, out_a), (in_b, out_b) = _radii(a), _radii(b)
    if d - out_a - out_b >= gap + 1e-6:
        return True
    if d - in_a - in_b < gap - 1e-6:
        return False
    return geometry.footprint_distance(a, b) >= gap


def _try_random_scene(
    rng: np.random.Generator,
    n_objects: tuple[int, int],
    table_size: tuple[float, float],
    robot_base: tuple[float, float, float],
    max_tries: int,
    pool: Mapping[str, CatalogueEntry],
    choose: Chooser,
    active_reach: tuple[float, float],
) -> Scene:
    lo_n, hi_n = n_objects
    n = int(rng.integers(lo_n, hi_n + 1))
    chosen = choose(rng, pool, n)
    n_inactive = int(rng.integers(1, max(1, n // 2) + 1))
    inactive = set(chosen[n - n_inactive :])
    sx, sy = table_size
    base = np.asarray(robot_base[:2], float)
    placed: list[SceneObject] = []
    # The largest first, while the table is empty (a dense extreme table would drop them); the
    # catalogue's tables keep the chosen order.
    order = sorted(chosen, key=lambda k: -pool[k].size[0] * pool[k].size[1]) if choose is _choose_few_large else chosen
    for name in order:
        entry = pool[name]
        yaw = float(rng.uniform(-np.pi, np.pi)) if entry.shape == "box" else 0.0
        for _ in range(max_tries):
            # Rounded as a scene file would store them, so generated scenes round-trip exactly.
            x = round(float(rng.uniform(-sx / 2, sx / 2)), 4)
            y = round(float(rng.uniform(-sy / 2, sy / 2)), 4)
            orientation = cast(Quat, tuple(round(v, 8) for v in yaw_quat(yaw)))
            obj = SceneObject(
                name, entry.shape, entry.size, (x, y, round(entry.size[2] / 2.0, 6)), orientation,
                entry.color, name not in inactive,
            )
            lo, hi = geometry.aabb(obj)
            if lo[0] < -sx / 2 + EDGE or hi[0] > sx / 2 - EDGE or lo[1] < -sy / 2 + EDGE or hi[1] > sy / 2 - EDGE:
                continue
            if obj.active and not active_reach[0] <= np.hypot(x - base[0], y - base[1]) <= active_reach[1]:
                continue
            if all(_apart(obj, other, CLUTTER_GAP) for other in placed):
                placed.append(obj)
                break
    return Scene(tuple(placed), cast(tuple[float, float], tuple(table_size)), cast(Vec3, tuple(robot_base)))
