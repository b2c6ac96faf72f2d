"""The posterior predictive of a cylindrical distribution under a conjugate pseudo-observation.

The paper gives its first sample variance by adding two noisy copies (σ = 1e-3), so a
one-demonstration model proposes one point. Here the stored statistics stay the plain MLE of
the samples and a prior is applied at prediction time instead: one pseudo-observation
(`PriorConfig.weight`) of spread `sd_rh` for (r, h) and `sd_phi` for the azimuth (the radius's
and the azimuth's depend on the frame case), pooled with the samples' scatter, then widened by
the posterior-predictive factor (1 + 1/n) for the uncertainty of the mean. With many samples
the data win; with one the prior sets the spread.

    cov  = (M2 + w diag(sd_rh²)) / (n + w) · (1 + 1/n)
    1/κ  = (n/κ_mle + w sd_phi²) / (n + w) · (1 + 1/n)

Pure maths; takes its generator as an argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property, lru_cache
from typing import cast

import numpy as np

from agent.model.cylindrical import CylindricalDistribution, log_vonmises_norm
from agent.model.frame import wrap_angle


@lru_cache(maxsize=8)
def chi2_1(level: float) -> float:
    """The `level` quantile of chi-squared with 1 degree of freedom (the azimuth alone)."""
    from scipy import special

    return float(special.chdtri(1, 1.0 - level))


@lru_cache(maxsize=8)
def chi2_3(level: float) -> float:
    """The `level` quantile of chi-squared with 3 degrees of freedom ((r, h) and phi)."""
    from scipy import special  # at first use, not at import (start-up)

    return float(special.chdtri(3, 1.0 - level))  # chi2(3).ppf(level); scipy.stats costs ~2 s to import


def region_bound(level: float) -> float:
    """The bound on `squared_distance` of the `level` region (e.g. 12.84 at 0.995): χ²₃'s quantile."""
    return chi2_3(level)


@dataclass(frozen=True)
class PriorConfig:
    """One pseudo-observation per relation, in the units of its frame (agent.model.frame.frame_case)."""

    weight: float = 1.0
    """How many observations the prior counts for (0: the MLE alone, still widened)."""
    gap_sd: float = 0.02
    """Metres of gap: one reference (right of, close to, far from, ...)."""
    several_sd: float = 0.15
    """Units of the references' mean distance from their centroid (between, among)."""
    relative_sd: float = 0.1
    """Units of the target's initial distance (closer, farther, other side)."""
    stacked_sd: float = 0.15
    """Units of half the reference's diagonal (on top of)."""
    height_sd: float = 0.05
    """Units of the references' height."""
    azimuth_sd: float = 0.25
    """Radians."""
    several_azimuth_sd: float = 2.0
    """Radians, two or more references (between, among). Their demonstrations lie near the
    centroid, where a centimetre's offset swings the azimuth about it anywhere; so this prior
    is nearly uniform (one demonstration: κ ≈ 0.25), and the azimuth barely gates."""

    def __post_init__(self) -> None:
        for f in fields(self):  # every field is a weight or a spread
            if not getattr(self, f.name) >= 0:
                raise ValueError(f"{f.name} must be >= 0, got {getattr(self, f.name)!r}")

    def radius_sd(self, case: str) -> float:
        return {"gap": self.gap_sd, "several": self.several_sd, "relative": self.relative_sd,
                "stacked": self.stacked_sd}[case]

    def azimuth(self, case: str) -> float:
        return self.several_azimuth_sd if case == "several" else self.azimuth_sd


@dataclass(frozen=True, eq=False)
class Predictive:
    """N((r, h); mean, cov) x VonMises(phi; mu_phi, kappa): what the planner samples and ranks by."""

    mean: np.ndarray
    cov: np.ndarray
    mu_phi: float
    kappa: float
    open_side: int = 0
    """+1: a radius beyond the mean counts as at the mean ("far from": at least that far), -1: one
    below it does ("closer"), 0: both sides count (agent.core.relations.radius_side)."""
    shift: float = 0.0
    """The ranking density's mean moved this many radius standard deviations towards `open_side`."""
    closed_scale: float = 1.0
    """With `open_side`: the region's radius offsets on the other side count this many times (the
    demonstrations lie near the limit, so less than them is suspect sooner); not the ranking's."""

    @classmethod
    def of(cls, dist: CylindricalDistribution, prior: PriorConfig, case: str) -> Predictive:
        """The predictive of `dist` (n >= 1) under one pseudo-observation of `prior` (see module doc)."""
        if dist.n == 0:
            raise ValueError("an empty distribution has no predictive; add a sample first")
        return cls.of_statistics(float(dist.n), dist.mean, dist.m2, dist.mu_phi, dist.kappa, dist.kappa_max,
                                 prior, case)

    @classmethod
    def of_statistics(cls, n: float, mean: np.ndarray, m2: np.ndarray, mu_phi: float, kappa: float,
                      kappa_max: float, prior: PriorConfig, case: str) -> Predictive:
        """The predictive of n > 0 (possibly weighted, agent.model.robust) samples' statistics."""
        w = prior.weight
        widen = 1.0 + 1.0 / n
        prior_cov = np.diag([prior.radius_sd(case) ** 2, prior.height_sd**2])
        cov = (np.asarray(m2) + w * prior_cov) / (n + w) * widen + 1e-12 * np.eye(2)
        phi_var = (n / max(kappa, 1e-12) + w * prior.azimuth(case) ** 2) / (n + w) * widen
        return cls(np.asarray(mean, float), cov, mu_phi, 1.0 / max(phi_var, 1.0 / kappa_max))

    @cached_property
    def _precision(self) -> tuple[float, float, float, float]:
        """(a, b, c, log normaliser): the inverse covariance [[a, b], [b, c]] of (r, h) and the
        Gaussian's log normalising constant, worked out once (the planner asks thousands of times)."""
        (s00, s01), (_, s11) = np.asarray(self.cov, float)
        det = s00 * s11 - s01 * s01
        return s11 / det, -s01 / det, s00 / det, -0.5 * math.log(det) - math.log(2 * math.pi)

    def _quadratic(self, coords: np.ndarray, ranking: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(Mahalanobis distance² of (r, h), cos of the azimuth's offset from the mean); `ranking`:
        from the shifted mean (`shift`)."""
        c = np.atleast_2d(np.asarray(coords, float))
        a, b, cc, _ = self._precision
        r0 = self.mean[0]
        if ranking and self.shift and self.open_side:
            r0 = r0 + self.open_side * self.shift * math.sqrt(float(self.cov[0, 0]))
        dr, dh = c[:, 0] - r0, c[:, 2] - self.mean[1]
        if self.open_side:
            dr = np.where(self.open_side * dr > 0.0, 0.0, dr if ranking else dr * self.closed_scale)
        return a * dr * dr + 2.0 * b * dr * dh + cc * dh * dh, np.cos(c[:, 1] - self.mu_phi)

    def distance_parts(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N,) Mahalanobis distance² of (r, h) (~χ²₂) and (N,) 2κ(1 − cos Δφ) of the azimuth (~χ²₁)."""
        z2, cos = self._quadratic(coords)
        return z2, 2.0 * self.kappa * (1.0 - cos)

    def squared_distance(self, coords: np.ndarray) -> np.ndarray:
        """(N,) Mahalanobis distance² of (r, h) plus 2κ(1 − cos Δφ): ~χ²(3) under the predictive."""
        z2, cos = self._quadratic(coords)
        return cast(np.ndarray, z2 + 2.0 * self.kappa * (1.0 - cos))

    def typical(self, coords: np.ndarray, level: float) -> np.ndarray:
        """(N,) bool: inside the `level` (e.g. 0.99) region of the predictive."""
        return self.squared_distance(coords) <= chi2_3(level)

    def logpdf(self, coords: np.ndarray) -> np.ndarray:
        z2, cos = self._quadratic(coords, ranking=True)
        return self._log_density(z2, cos)

    def logpdf_and_typical(self, coords: np.ndarray, level: float | None) -> tuple[np.ndarray, np.ndarray]:
        """`logpdf` and `typical` from one pass (level None: all typical)."""
        z2, cos = self._quadratic(coords)
        typical = np.ones(len(z2), bool) if level is None else z2 + 2.0 * self.kappa * (1.0 - cos) <= chi2_3(level)
        if self.shift and self.open_side:
            z2 = self._quadratic(coords, ranking=True)[0]
        return self._log_density(z2, cos), typical

    def _log_density(self, z2: np.ndarray, cos: np.ndarray) -> np.ndarray:
        k = self.kappa
        return cast(np.ndarray, -0.5 * z2 + self._precision[3] + k * (cos - 1.0) - self._log_vm_norm)

    @cached_property
    def _log_vm_norm(self) -> float:
        return float(log_vonmises_norm(self.kappa))

    def sample_within(self, n: int, rng: np.random.Generator, level: float) -> np.ndarray:
        """(n, 3) samples of (r, phi, h) spread evenly over the `level` region (`typical`).

        Uniform in the whitened (r, h) disc times the azimuth's offset, kept where the two
        together stay inside (about 2/3 of the draws for a concentrated azimuth). The planner's
        redraws use it: an acceptable candidate must lie in this region, and a widened Gaussian
        spends most of its extra draws outside it and few near its edge.
        """
        c = chi2_3(level)
        chol = self._chol
        k = self.kappa
        widest = math.pi if 4.0 * k <= c else math.acos(1.0 - c / (2.0 * k))
        parts, have = [], 0
        while have < n:
            m = 2 * (n - have) + 16
            radius = np.sqrt(c * rng.random(m))
            angle = rng.uniform(-math.pi, math.pi, m)
            dphi = rng.uniform(-widest, widest, m)
            keep = radius**2 + 2.0 * k * (1.0 - np.cos(dphi)) <= c
            w = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)[keep]
            rh = self.mean + w @ chol.T
            parts.append(np.stack([rh[:, 0], wrap_angle(self.mu_phi + dphi[keep]), rh[:, 1]], axis=1))
            have += len(w)
        return np.vstack(parts)[:n]

    @cached_property
    def _chol(self) -> np.ndarray:
        return np.linalg.cholesky(self.cov)

    def sample(self, n: int, rng: np.random.Generator, spread: float = 1.0) -> np.ndarray:
        """(n, 3) samples of (r, phi, h), every standard deviation times `spread`."""
        chol = self._chol * spread
        rh = self.mean + rng.standard_normal((n, 2)) @ chol.T
        out = np.empty((n, 3))
        out[:, 0], out[:, 2] = rh[:, 0], rh[:, 1]
        out[:, 1] = wrap_angle(rng.vonmises(self.mu_phi, self.kappa / spread**2, n))
        return out
