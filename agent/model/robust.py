"""Which demonstrations the default learner believes: one that contradicts the others must not
decide where the robot places (issue 25).

The stored statistics stay the paper's (agent.model.cylindrical: Welford + resultant, batch =
incremental). The memory keeps every sample, so when it builds a model it also hands over the
relation's samples, and this module works out, once per model, a weight per sample from how well
it agrees with the rest, read in the same posterior predictive the planner gates with
(agent.model.predictive: prior pseudo-observation, (1 + 1/n) widening):

- "vote" (the default; docs/model.md "Imperfect teachers" says why): samples vote in pairs. Two
  conflict when one lies beyond the conflict limits (below) of the other's one-sample
  predictive; the believed samples are those in a largest group without a conflict (if several
  tie, those in all of them: the ones that agree with every side), and the model agrees when
  that group is a strict majority and someone is believed. A mirrored "right of" conflicts with
  every honest one, however sloppy they are among themselves, where the pooled methods below
  read it against their (wide) spread. `yardstick` adds such a pooled check (not the default).
- "loo": leave-one-out consistency. With n >= `min_samples`, the sample farthest outside the
  predictive of the others (squared distance beyond the χ²₃ `level` quantile) is set aside, and
  again, while a majority remains. Weights are 0 or 1.
- "huber": an M-estimator: weight min(1, c / d²) from each sample's distance to the weighted
  predictive of the others, iterated.
- "student": a heavy-tailed (Student-t, ν dof) likelihood fitted by EM: weight (ν + 3) / (ν + d²)
  from each sample's distance to the weighted fit of all (the weights' sum stands for n); the
  first step measures each against the others, so that a gross outlier cannot mask itself.
- "mixture": the predictive plus a broad outlier component (EM): weight = the responsibility
  1 / (1 + exp((d² − c) / 2)) of the relation's component, c the χ²₃ `level` quantile; started
  as "student" is.

With `conflict`, two demonstrations that contradict each other (one's azimuth or its (r, h) far
outside the predictive of the other, beyond `conflict_azimuth` or `conflict_rh`) leave the model
without consensus (for the pooled methods, only with two samples; for the vote, whenever no
strict majority agrees): neither can be outvoted, so it does not place; the planner reports
"untypical" and the robot asks for another, which decides. The two parts are tested apart because the
azimuth's part is bounded (at most 4κ, for the opposite direction) and the radius's is not: a
mirrored "right of" would drown in the sum's threshold that careful "far from" pairs need.

Pure maths, deterministic (no random draws).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from agent.model.cylindrical import mean_resultant_kappa
from agent.model.predictive import Predictive, PriorConfig, chi2_1, chi2_3

ROBUST_METHODS = ("loo", "vote", "huber", "student", "mixture")

VOTE_LIMIT = 12
"""Above this many samples "vote" falls back to "loo": it looks at groups of samples, up to 2^12 of them."""


@dataclass(frozen=True)
class RobustConfig:
    """How the default learner weighs its samples (module doc); None in ModelConfig: every sample counts."""

    method: str = "vote"
    level: float = 0.9999
    """The χ²₃ quantile beyond which a sample disagrees with the rest (loo, huber, mixture and the conflict test)."""
    min_samples: int = 3
    """Fewer samples than this: none is set aside (loo) or down-weighted (the others)."""
    conflict: bool = True
    """Two samples that contradict each other (neither can be outvoted) leave the model without consensus."""
    conflict_azimuth: float = 1.0 - 1e-8
    """Two samples contradict each other when the azimuth of one lies beyond this χ²₁ quantile of the
    other's predictive (1 − 1e-8: about 90° off a one-demonstration model of a direction)..."""
    conflict_rh: float = 1.0 - 1e-16
    """... or its (r, h) beyond this χ²₂ quantile (1 − 1e-16: 8.6 prior spreads). Both far beyond
    `level`, because with one sample the predictive's spread is the prior's, narrower than careful
    teachers' own (on top of, far from: docs/model.md); a gross mistake lies farther still."""
    nu: float = 3.0
    """Degrees of freedom of the Student-t ("student")."""
    iterations: int = 20
    yardstick: bool = False
    """"vote" with three or more samples: a sample the vote leaves out is set aside only if it also
    lies beyond `level` of the believed samples' own (pooled) predictive, azimuth and (r, h) read
    apart; and samples that all conflict with each other (no two agree: a wide spread, not two
    camps) are all believed. False (the default: it did not help on the sets chosen on,
    docs/model.md): the vote alone."""
    ties: str = "intersection"
    """"vote", when several largest groups without a conflict tie: believe the samples in all of
    them ("intersection": those that agree with every side) or in any ("union")."""

    def __post_init__(self) -> None:
        if self.method not in ROBUST_METHODS:
            raise ValueError(f"method must be one of {ROBUST_METHODS}, got {self.method!r}")
        for name in ("level", "conflict_azimuth", "conflict_rh"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise ValueError(f"{name} must be in (0, 1), got {getattr(self, name)!r}")
        if self.ties not in ("intersection", "union"):
            raise ValueError(f"ties must be 'intersection' or 'union', got {self.ties!r}")
        if self.min_samples < 2 or self.iterations < 1 or not self.nu > 0:
            raise ValueError("min_samples must be >= 2, iterations >= 1, nu > 0")


@dataclass(frozen=True, eq=False)
class Consensus:
    """Per-sample weights (1: believed, 0: set aside) and whether what is believed agrees."""

    weights: np.ndarray
    agreed: bool

    @property
    def unanimous(self) -> bool:
        """Every sample counts fully: the model is the plain predictive of the stored statistics."""
        return self.agreed and bool(np.all(self.weights == 1.0))


def weighted_predictive(samples: np.ndarray, weights: np.ndarray, prior: PriorConfig, case: str,
                        kappa_max: float) -> Predictive:
    """The predictive of weighted (r, phi, h) samples (weights summing to > 0): the weighted mean,
    scatter and resultant in place of the stored statistics, the sum of weights in place of n."""
    x = np.asarray(samples, float).reshape(-1, 3)
    w = np.asarray(weights, float).reshape(-1)
    total = float(w.sum())
    rh = x[:, [0, 2]]
    mean = (w[:, None] * rh).sum(axis=0) / total
    dev = rh - mean
    m2 = (w[:, None] * dev).T @ dev
    resultant = np.array([(w * np.cos(x[:, 1])).sum(), (w * np.sin(x[:, 1])).sum()])
    length = float(np.hypot(*resultant))
    rbar = min(length / total, 1.0)
    mu_phi = float(np.arctan2(resultant[1], resultant[0])) if rbar >= 1e-12 else 0.0
    kappa = mean_resultant_kappa(rbar, kappa_max)
    return Predictive.of_statistics(total, mean, m2, mu_phi, kappa, kappa_max, prior, case)


def consensus(samples: np.ndarray, prior: PriorConfig, case: str, kappa_max: float,
              config: RobustConfig, azimuth: bool = True) -> Consensus:
    """The weight of each sample, and whether the believed ones agree (module doc).

    `azimuth` False: two samples never conflict in azimuth alone, for a relation whose azimuth a
    careful person leaves free (close to and far from measure it from where the target started;
    on top of, across the reference's top)."""
    x = np.asarray(samples, float).reshape(-1, 3)
    n = len(x)
    if n < 2:
        return Consensus(np.ones(n), True)
    limit = chi2_3(config.level)
    if config.method == "vote" and n <= VOTE_LIMIT:
        conflicts = _conflicts(x, prior, case, kappa_max, config, azimuth)
        if config.yardstick and n >= 3:
            weights, agreed = _vote_measured(x, conflicts, prior, case, kappa_max, config, azimuth)
        else:
            weights, agreed = _vote(conflicts, config.ties == "union")
        return Consensus(weights, agreed or not config.conflict)
    if n < config.min_samples:
        weights = np.ones(n)
    elif config.method in ("loo", "vote"):
        weights = _leave_out(x, prior, case, kappa_max, limit)
    else:
        weights = _reweighted(x, prior, case, kappa_max, config, limit)
    agreed = not (config.conflict and n == 2) or _agree(x, prior, case, kappa_max, config, azimuth)
    return Consensus(weights, agreed)


def _loo_distances(x: np.ndarray, weights: np.ndarray, prior: PriorConfig, case: str, kappa_max: float,
                   among: np.ndarray) -> np.ndarray:
    """Squared distance of each sample in `among` to the weighted predictive of all the others."""
    out = np.full(len(x), np.nan)
    for i in among:
        w = weights.copy()
        w[i] = 0.0
        if w.sum() <= 0.0:
            continue
        out[i] = float(weighted_predictive(x, w, prior, case, kappa_max).squared_distance(x[i:i + 1])[0])
    return out


def _leave_out(x: np.ndarray, prior: PriorConfig, case: str, kappa_max: float, limit: float) -> np.ndarray:
    """0/1 weights: set aside the worst sample beyond `limit` of the others, while a majority remains."""
    n = len(x)
    weights = np.ones(n)
    for _ in range((n - 1) // 2):
        active = np.flatnonzero(weights > 0)
        d = _loo_distances(x, weights, prior, case, kappa_max, active)
        worst = int(active[int(np.nanargmax(d[active]))])
        if not d[worst] > limit:
            break
        weights[worst] = 0.0
    return weights


def _reweighted(x: np.ndarray, prior: PriorConfig, case: str, kappa_max: float, config: RobustConfig,
                limit: float) -> np.ndarray:
    """Iteratively reweighted fit: huber (leave-one-out distances), student and mixture (EM on all,
    from a first step of leave-one-out distances, so that a gross outlier cannot mask itself)."""
    n = len(x)
    weights = np.ones(n)
    everyone = np.arange(n)
    for k in range(config.iterations):
        if config.method == "huber" or k == 0:
            d = _loo_distances(x, weights, prior, case, kappa_max, everyone)
        else:
            d = weighted_predictive(x, weights, prior, case, kappa_max).squared_distance(x)
        if config.method == "huber":
            new = np.minimum(1.0, limit / np.maximum(d, 1e-300))
        elif config.method == "student":  # the EM weight of a t-distribution; above 1 near the mode
            new = (config.nu + 3.0) / (config.nu + d)
        else:
            new = 1.0 / (1.0 + np.exp(np.clip((d - limit) / 2.0, -700.0, 700.0)))
        new = np.maximum(new, 0.0)
        if np.allclose(new, weights, atol=1e-6, rtol=0.0):
            weights = new
            break
        weights = new
    if weights.sum() <= 1e-9:  # everything an outlier: nobody is believed more than another
        weights = np.ones(n)
    return weights


def contradicts(predictive: Predictive, x: np.ndarray, config: RobustConfig, azimuth: bool = True) -> np.ndarray:
    """(N,) bool: the (r, phi, h) samples x lie beyond the conflict limits of `predictive`: the
    azimuth beyond `conflict_azimuth`'s χ²₁ quantile (only if `azimuth`), or (r, h) beyond
    `conflict_rh`'s χ²₂ quantile."""
    rh_limit = -2.0 * math.log1p(-config.conflict_rh)  # the χ²₂ quantile, in closed form
    az_limit = chi2_1(config.conflict_azimuth) if azimuth else math.inf
    rh, az = predictive.distance_parts(np.asarray(x, float).reshape(-1, 3))
    return np.asarray((rh > rh_limit) | (az > az_limit), bool)


def _conflicts(x: np.ndarray, prior: PriorConfig, case: str, kappa_max: float, config: RobustConfig,
               azimuth: bool) -> np.ndarray:
    """(N, N) bool: sample i lies beyond the conflict limits of sample j's one-sample predictive, or j of i's."""
    n = len(x)
    out = np.zeros((n, n), bool)
    for j in range(n):
        out[:, j] = contradicts(weighted_predictive(x[j:j + 1], np.ones(1), prior, case, kappa_max), x, config, azimuth)
    return out | out.T


def _vote(conflicts: np.ndarray, union: bool) -> tuple[np.ndarray, bool]:
    """Weights 1 for the samples of the largest groups that contain no conflict (in all of them, or
    with `union` in any), 0 for the rest; agreed when such a group is a strict majority and someone
    is believed (one against one, two against two: undecided)."""
    n = len(conflicts)
    groups = _largest_groups(conflicts)
    believed = set().union(*groups) if union else set.intersection(*groups)
    if not believed:
        return np.ones(n), False
    weights = np.zeros(n)
    weights[sorted(believed)] = 1.0
    return weights, 2 * len(groups[0]) > n


def _largest_groups(conflicts: np.ndarray) -> list[set[int]]:
    """The largest groups of samples with no conflict among them."""
    n = len(conflicts)
    for size in range(n, 0, -1):
        groups = [set(g) for g in itertools.combinations(range(n), size) if not conflicts[np.ix_(g, g)].any()]
        if groups:
            return groups
    return []


def _vote_measured(x: np.ndarray, conflicts: np.ndarray, prior: PriorConfig, case: str, kappa_max: float,
                   config: RobustConfig, azimuth: bool) -> tuple[np.ndarray, bool]:
    """The vote, with the believed samples' own spread as the yardstick for those it leaves out
    (RobustConfig.yardstick)."""
    n = len(x)
    groups = _largest_groups(conflicts)
    size = len(groups[0])
    if size == 1:  # nobody agrees with anybody: a spread wider than the prior, not a contradiction
        return np.ones(n), True
    believed = set.intersection(*groups)
    if not believed or 2 * size <= n:  # two camps of equal size: undecided
        return np.ones(n), False
    weights = np.zeros(n)
    weights[sorted(believed)] = 1.0
    pooled = weighted_predictive(x, weights, prior, case, kappa_max)
    rh, az = pooled.distance_parts(x)
    outside = (rh > -2.0 * math.log1p(-config.level)) | ((az > chi2_1(config.level)) if azimuth else False)
    return np.where((weights > 0) | ~outside, 1.0, 0.0), True


def _agree(x: np.ndarray, prior: PriorConfig, case: str, kappa_max: float, config: RobustConfig,
           azimuth: bool) -> bool:
    """Does each of two samples lie within the conflict limits of the other's predictive?"""
    for i in (0, 1):
        other = weighted_predictive(x[1 - i:2 - i], np.ones(1), prior, case, kappa_max)
        if contradicts(other, x[i:i + 1], config, azimuth)[0]:
            return False
    return True
