"""The cylindrical distribution of a spatial relation (paper §4.1, §4.3).

(r, h) follow a joint Gaussian and phi an independent von Mises distribution. Both maximum
likelihood estimates depend on the samples only through sufficient statistics — the count n,
the (r, h) mean, Welford's sum of squared deviations M2, and the resultant vector
(sum cos phi, sum sin phi) — so a model can be updated from ONE new sample without the old
ones, and the result equals the batch fit over the whole stream (up to rounding).

Coordinates are (N, 3) float arrays of (r, phi, h) in the frame of agent.model.frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from agent.model.frame import wrap_angle

KAPPA_MAX = 1e6
"""Default cap on kappa: one sample (or identical angles) gives r_bar = 1, i.e. kappa = inf."""

VAR_FLOOR = 1e-12
"""Added to the (r, h) variances when evaluating or sampling, never stored: the MLE of one
sample (or of identical samples) has zero covariance, which has no density."""

_RBAR_UNDEFINED = 1e-12
"""Below this mean resultant length the angles cancel and the mean direction is noise; use 0."""


def log_vonmises_norm(kappa: float) -> float:
    """log(2 pi I0(kappa)) - kappa, the von Mises log normaliser less kappa (finite for any kappa)."""
    from scipy import special  # at first use, not at import (start-up)

    return math.log(2 * math.pi * float(special.i0e(kappa)))


def mean_resultant_kappa(rbar: float, kappa_max: float = KAPPA_MAX) -> float:
    """kappa solving A2(kappa) = I1(kappa) / I0(kappa) = rbar (von Mises MLE), in [0, kappa_max].

    Exponentially scaled Bessel functions (i1e/i0e) keep A2 finite for any kappa; the root is
    bracketed as scipy.stats.vonmises.fit does (Amos 1973: r/(1-r^2) <= kappa <= 2r/(1-r^2)).
    """
    if not rbar > 0.0:
        return 0.0
    if rbar >= 1.0:
        return float(kappa_max)
    lower = rbar / ((1.0 - rbar) * (1.0 + rbar))
    if lower >= kappa_max:
        return float(kappa_max)
    upper = min(2.0 * lower, float(kappa_max))

    from scipy import special  # here, not at import: scipy.special costs ~0.8 s of chat's start-up

    def gap(k: float) -> float:
        return float(special.i1e(k) / special.i0e(k)) - rbar

    if gap(lower) >= 0.0:  # bound violated by rounding in i1e/i0e: the bound is the better answer
        return float(lower)
    if gap(upper) <= 0.0:
        return float(upper)
    from scipy import optimize  # here, not at import: scipy.optimize costs a second of chat's start-up

    k = optimize.brentq(gap, lower, upper, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200)
    return float(min(max(k, 0.0), kappa_max))


@dataclass(frozen=True, eq=False)
class CylindricalDistribution:
    """p(r, phi, h) = N((r, h); mean, cov) * VonMises(phi; mu_phi, kappa), kept as sufficient statistics.

    Immutable: `update` returns a new distribution. `cov = M2 / n` is the MLE (divides by n).
    """

    n: int
    mean: np.ndarray
    """(2,) mean of (r, h)."""
    m2: np.ndarray
    """(2, 2) sum of outer products of deviations from the mean (Welford)."""
    resultant: np.ndarray
    """(2,) running resultant vector (sum cos phi, sum sin phi)."""
    kappa_max: float = KAPPA_MAX
    cov: np.ndarray = field(init=False)
    mu_phi: float = field(init=False)
    kappa: float = field(init=False)

    def __post_init__(self) -> None:
        mean = np.array(self.mean, float).reshape(2)
        m2 = np.array(self.m2, float).reshape(2, 2)
        resultant = np.array(self.resultant, float).reshape(2)
        if int(self.n) != self.n or self.n < 0:
            raise ValueError(f"n must be a non-negative integer, got {self.n!r}")
        if not (np.isfinite(mean).all() and np.isfinite(m2).all() and np.isfinite(resultant).all()):
            raise ValueError("distribution statistics must be finite")
        if not (self.kappa_max > 0 and math.isfinite(self.kappa_max)):
            raise ValueError(f"kappa_max must be positive and finite, got {self.kappa_max!r}")
        n = int(self.n)
        length = float(np.hypot(resultant[0], resultant[1]))
        rbar = length / n if n else 0.0
        mu_phi = float(np.arctan2(resultant[1], resultant[0])) if rbar >= _RBAR_UNDEFINED else 0.0
        if mu_phi >= math.pi:  # atan2 may return +pi; angles live in [-pi, pi)
            mu_phi -= 2 * math.pi
        for name, value in (
            ("n", n), ("mean", mean), ("m2", m2), ("resultant", resultant), ("kappa_max", float(self.kappa_max)),
            ("cov", m2 / n if n else np.zeros((2, 2))), ("mu_phi", mu_phi),
            ("kappa", mean_resultant_kappa(rbar, self.kappa_max) if n else 0.0),
        ):
            object.__setattr__(self, name, value)
        for a in (self.mean, self.m2, self.resultant, self.cov):
            a.flags.writeable = False

    # --- construction ---------------------------------------------------------------------

    @classmethod
    def empty(cls, kappa_max: float = KAPPA_MAX) -> CylindricalDistribution:
        """No samples yet: the start of an incremental stream (has no density)."""
        return cls(0, np.zeros(2), np.zeros((2, 2)), np.zeros(2), kappa_max)

    @classmethod
    def fit(cls, coords: np.ndarray, kappa_max: float = KAPPA_MAX) -> CylindricalDistribution:
        """Batch MLE from (N, 3) samples of (r, phi, h), N >= 1 (paper eq. mle-gaussian)."""
        c = _as_coords(coords)
        if len(c) == 0:
            raise ValueError("fit needs at least one sample")
        rh = c[:, [0, 2]]
        mean = rh.mean(axis=0)
        dev = rh - mean
        resultant = np.array([np.cos(c[:, 1]).sum(), np.sin(c[:, 1]).sum()])
        return cls(len(c), mean, dev.T @ dev, resultant, kappa_max)

    @classmethod
    def weighted(cls, coords: np.ndarray, weights: np.ndarray, kappa_max: float = KAPPA_MAX) -> CylindricalDistribution:
        """The weighted MLE of (N, 3) samples (non-negative weights, not all 0), kept as N samples whose mean,
        covariance and mean resultant are the weighted ones: what a blend of a relation's own
        samples with borrowed ones believes, to describe it (never stored, never updated)."""
        c = _as_coords(coords)
        w = np.asarray(weights, float).reshape(-1)
        if len(c) == 0 or len(w) != len(c) or not (w >= 0).all() or not w.sum() > 0:
            raise ValueError("weighted needs samples and as many non-negative weights, not all 0")
        share = w / w.sum()
        rh = c[:, [0, 2]]
        mean = share @ rh
        dev = rh - mean
        resultant = len(c) * np.array([share @ np.cos(c[:, 1]), share @ np.sin(c[:, 1])])
        return cls(len(c), mean, len(c) * ((share[:, None] * dev).T @ dev), resultant, kappa_max)

    def update(self, x: np.ndarray) -> CylindricalDistribution:
        """The MLE after one more sample x = (r, phi, h), from the statistics alone (Welford 1962)."""
        s = np.asarray(x, float).reshape(-1)
        if s.shape != (3,) or not np.isfinite(s).all():
            raise ValueError(f"a sample is three finite numbers (r, phi, h), got {x!r}")
        n = self.n + 1
        delta = s[[0, 2]] - self.mean
        mean = self.mean + delta / n
        # (n-1)/n * delta delta^T, written as one product so M2 stays exactly symmetric.
        m2 = self.m2 + ((n - 1) / n) * np.outer(delta, delta)
        resultant = self.resultant + np.array([math.cos(s[1]), math.sin(s[1])])
        return CylindricalDistribution(n, mean, m2, resultant, self.kappa_max)

    # --- density and sampling -------------------------------------------------------------

    def _cholesky(self) -> np.ndarray:
        if self.n == 0:
            raise ValueError("an empty distribution has no density; add a sample first")
        return np.linalg.cholesky(self.cov + VAR_FLOOR * np.eye(2))

    def logpdf(self, coords: np.ndarray) -> np.ndarray:
        """(N,) log density of (N, 3) (r, phi, h) points (the planner's ranking score)."""
        c = _as_coords(coords)
        chol = self._cholesky()
        z = np.linalg.solve(chol, (c[:, [0, 2]] - self.mean).T)
        log_gauss = -0.5 * np.sum(z * z, axis=0) - np.log(np.diag(chol)).sum() - math.log(2 * math.pi)
        # log I0(k) = log i0e(k) + k, so k cos(d) - log I0(k) = k (cos(d) - 1) - log i0e(k): finite for huge k.
        k = self.kappa
        log_vm = k * (np.cos(c[:, 1] - self.mu_phi) - 1.0) - log_vonmises_norm(k)
        return cast(np.ndarray, log_gauss + log_vm)

    def squared_distance(self, coords: np.ndarray) -> np.ndarray:
        """(N,) Mahalanobis distance² of (r, h) plus 2κ(1 − cos Δφ): ~χ²(3) under the distribution
        (the paper learner's acceptance region, agent.model.learning.LearnedModel.accepts)."""
        c = _as_coords(coords)
        z = np.linalg.solve(self._cholesky(), (c[:, [0, 2]] - self.mean).T)
        return cast(np.ndarray, np.sum(z * z, axis=0) + 2.0 * self.kappa * (1.0 - np.cos(c[:, 1] - self.mu_phi)))

    def pdf(self, coords: np.ndarray) -> np.ndarray:
        return cast(np.ndarray, np.exp(self.logpdf(coords)))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, 3) samples of (r, phi, h); phi in [-pi, pi). r may be negative (the Gaussian is not truncated)."""
        chol = self._cholesky()
        rh = self.mean + rng.standard_normal((n, 2)) @ chol.T
        phi = wrap_angle(rng.vonmises(self.mu_phi, self.kappa, n))
        return np.stack([rh[:, 0], phi, rh[:, 1]], axis=1)

    # --- persistence and reporting ----------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Exact JSON-able state (floats round-trip through json); derived parameters for readers."""
        return {
            "n": self.n,
            "mean": self.mean.tolist(),
            "m2": self.m2.tolist(),
            "resultant": self.resultant.tolist(),
            "kappa_max": self.kappa_max,
            "cov": self.cov.tolist(),
            "mu_phi": self.mu_phi,
            "kappa": self.kappa,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CylindricalDistribution:
        """Inverse of `to_dict`; the derived parameters are recomputed from the statistics."""
        try:
            return cls(int(d["n"]), np.array(d["mean"], float), np.array(d["m2"], float),
                       np.array(d["resultant"], float), float(d.get("kappa_max", KAPPA_MAX)))
        except (KeyError, TypeError) as e:
            raise ValueError(f"not a cylindrical distribution: {e}") from None

    def summary(self) -> dict[str, float]:
        """Flat, human-scale parameters: means, standard deviations, correlation, direction, concentration."""
        sd = np.sqrt(np.diag(self.cov))
        corr = float(self.cov[0, 1] / (sd[0] * sd[1])) if sd.min() > 0 else 0.0
        return {
            "n": float(self.n), "r_mean": float(self.mean[0]), "h_mean": float(self.mean[1]),
            "r_std": float(sd[0]), "h_std": float(sd[1]), "rh_corr": corr,
            "mu_phi": self.mu_phi, "kappa": self.kappa,
        }

    def __repr__(self) -> str:
        s = self.summary()
        return (f"CylindricalDistribution(n={self.n}, r={s['r_mean']:.4g}±{s['r_std']:.2g}, "
                f"h={s['h_mean']:.4g}±{s['h_std']:.2g}, mu_phi={self.mu_phi:.4g}, kappa={self.kappa:.4g})")


def _as_coords(coords: np.ndarray) -> np.ndarray:
    c = np.asarray(coords, float)
    if c.ndim == 1:
        c = c.reshape(1, -1)
    if c.ndim != 2 or c.shape[1] != 3:
        raise ValueError(f"expected (N, 3) coordinates (r, phi, h), got shape {np.shape(coords)}")
    return c
