"""Candidate positions for feasibility tests: where the margin decides, around objects."""

import numpy as np


def around(rng: np.random.Generator, centres: np.ndarray, radius: tuple[float, float]) -> np.ndarray:
    """(N, 3) one point per (N, 3) centre, at a random azimuth and a distance in `radius`, at its height."""
    centres = np.atleast_2d(np.asarray(centres, float))
    n = len(centres)
    angle = rng.uniform(0, 2 * np.pi, n)
    return centres + np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n)]) * rng.uniform(*radius, (n, 1))
