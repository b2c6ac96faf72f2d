"""The reachability map is read from a file keyed by everything it depends on, never recomputed at start-up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim import arm


def test_the_shipped_map_is_the_one_real_ik_computes_today() -> None:
    shipped = arm._read_reach_map(arm.REACH_MAP_FILE, arm.reach_map_key())
    assert shipped is not None, "sim/reach_map.npz is stale: regenerate it with sim.arm.write_reach_map()"
    fresh = arm.compute_reach_map()
    assert np.array_equal(shipped.ok, fresh.ok) and np.allclose(shipped.r, fresh.r) and np.allclose(shipped.z, fresh.z)
    assert shipped.azimuth == pytest.approx(fresh.azimuth)


def test_a_map_stored_under_another_key_is_not_used(tmp_path: Path) -> None:
    path = tmp_path / "map.npz"
    arm._write_reach_map(arm.reach_map(), "another-arm", path)
    assert arm._read_reach_map(path, arm.reach_map_key()) is None


def test_a_changed_grid_has_another_key() -> None:
    assert arm.reach_map_key(dr=0.03) != arm.reach_map_key()


def test_an_unreadable_map_file_is_ignored(tmp_path: Path) -> None:
    path = tmp_path / "map.npz"
    path.write_bytes(b"not a map")
    assert arm._read_reach_map(path, arm.reach_map_key()) is None


def test_without_a_stored_map_it_is_computed_and_cached_for_the_user(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(arm, "REACH_MAP_FILE", tmp_path / "absent.npz")
    grid = dict(dr=0.1, dz=0.2)  # a coarse grid: quick to compute, and not cached by lru_cache before
    computed = arm.reach_map(**grid)
    cached = arm._user_cache(arm.reach_map_key(**grid))
    again = arm._read_reach_map(cached, arm.reach_map_key(**grid))
    assert again is not None and np.array_equal(again.ok, computed.ok)
