"""Types of the compiled feasibility pass (sim/_native.c), which mypy cannot read from the .so.

The C code takes any contiguous buffer; the callers pass numpy arrays (on Python 3.11 numpy's
stubs do not declare them buffers, so the parameters say ndarray).
"""

from typing import TypeVar

import numpy as np

T = TypeVar("T")

def check(scalars: np.ndarray, faces: np.ndarray, reach: np.ndarray, reach_ok: np.ndarray, others: np.ndarray,
          extents: np.ndarray, turned: np.ndarray, core: np.ndarray, positions: np.ndarray, codes: np.ndarray,
          rest: np.ndarray) -> list[tuple[int, int, int]]:
    """Verdict codes (int32) into `codes` and resting positions (N x 3 float64) into `rest`; the
    (candidate, yaw, object) pairs pybullet must judge, for candidates whose code is OK."""

def lookup(codes: np.ndarray, table: tuple[T, ...]) -> list[T]:
    """[table[c] for c in codes], codes int32."""
