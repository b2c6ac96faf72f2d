"""The cylindrical distribution: batch MLE, exact incremental updates, kappa, density, sampling, persistence."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from scipy import special, stats

from agent.model.cylindrical import KAPPA_MAX, CylindricalDistribution, mean_resultant_kappa
from tests.strategies import streams


def incremental(stream: np.ndarray, kappa_max: float = KAPPA_MAX) -> CylindricalDistribution:
    d = CylindricalDistribution.empty(kappa_max)
    for x in stream:
        d = d.update(x)
    return d


def circular_gap(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def slow_logpdf(d: CylindricalDistribution, c: np.ndarray) -> np.ndarray:
    """Reference: scipy's densities, point by point."""
    gauss = stats.multivariate_normal(d.mean, d.cov + 1e-12 * np.eye(2))
    return np.array([gauss.logpdf([r, h]) + stats.vonmises.logpdf(phi, d.kappa, loc=d.mu_phi) for r, phi, h in c])


RNG_STREAM = np.stack([np.random.default_rng(1).normal(1.0, 0.2, 400), np.random.default_rng(2).vonmises(3.0, 4.0, 400),
                       np.random.default_rng(3).normal(0.5, 0.1, 400)], axis=1)


@settings(max_examples=150, deadline=None)
@given(streams())
@example(np.array([[0.5, math.pi - 1e-12, 0.1]]))  # n = 1, at the seam
@example(np.array([[0.5, -math.pi, 0.1]] * 7))  # one sample, repeated
@example(np.array([[1.0, math.pi - 1e-4, 0.0], [1.0, -math.pi + 1e-4, 0.0], [1.0, math.pi, 0.0]]))  # across +-pi
def test_incremental_updates_equal_the_batch_fit_on_the_same_stream(stream):
    batch, inc = CylindricalDistribution.fit(stream), incremental(stream)
    assert inc.n == batch.n == len(stream)
    np.testing.assert_allclose(inc.mean, batch.mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(inc.cov, batch.cov, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(inc.resultant, batch.resultant, rtol=1e-9, atol=1e-12)
    assert inc.kappa == pytest.approx(batch.kappa, rel=1e-9, abs=1e-9)
    rbar = float(np.hypot(*batch.resultant)) / batch.n
    assert circular_gap(inc.mu_phi, batch.mu_phi) * rbar <= 1e-9


@settings(max_examples=150, deadline=None)
@given(streams())
def test_stored_parameters_are_always_finite(stream):
    d = incremental(stream)
    assert all(np.isfinite(v).all() for v in (d.mean, d.cov, d.m2, d.resultant, d.mu_phi, d.kappa))
    assert 0.0 <= d.kappa <= KAPPA_MAX and -math.pi <= d.mu_phi < math.pi
    assert np.isfinite(d.logpdf(stream)).all()


# Derandomized: scipy's fit does not converge for many streams (assume() drops them), so which
# ones a random run draws decided whether the filter health check passed.
@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(streams(min_size=2))
def test_von_mises_parameters_agree_with_scipy_where_its_fit_converges(stream):
    phi = stream[:, 1]
    kappa, loc, _ = stats.vonmises.fit(phi, fscale=1)
    assume(0.0 < kappa < KAPPA_MAX / 10)  # scipy returns 1e16 for (numerically) identical angles
    d = CylindricalDistribution.fit(stream)
    assert d.kappa == pytest.approx(kappa, rel=1e-6)
    rbar = float(np.hypot(*d.resultant)) / d.n
    assert circular_gap(d.mu_phi, loc) * rbar <= 1e-9


def test_von_mises_parameters_agree_with_scipy_on_a_von_mises_sample():
    kappa, loc, _ = stats.vonmises.fit(RNG_STREAM[:, 1], fscale=1)
    d = incremental(RNG_STREAM)
    assert (d.kappa, d.mu_phi) == pytest.approx((kappa, loc), rel=1e-9)


def test_gaussian_parameters_are_the_maximum_likelihood_estimates_dividing_by_n():
    d = CylindricalDistribution.fit(RNG_STREAM)
    np.testing.assert_allclose(d.cov, np.cov(RNG_STREAM[:, [0, 2]].T, bias=True), rtol=1e-12)
    np.testing.assert_allclose(d.mean, RNG_STREAM[:, [0, 2]].mean(axis=0), rtol=1e-12)


@pytest.mark.parametrize("rbar", [1e-9, 1e-4, 0.1, 0.5, 0.87, 0.99, 0.9999, 0.999999])
def test_kappa_solves_a2_of_kappa_equals_rbar(rbar):
    k = mean_resultant_kappa(rbar)
    assert special.i1e(k) / special.i0e(k) == pytest.approx(rbar, rel=1e-10)


def test_kappa_is_capped_as_rbar_tends_to_one_and_vanishes_as_it_tends_to_zero():
    assert mean_resultant_kappa(1.0) == KAPPA_MAX and mean_resultant_kappa(1 - 1e-9) == KAPPA_MAX
    assert mean_resultant_kappa(1.0, kappa_max=50.0) == 50.0
    assert mean_resultant_kappa(0.0) == 0.0 and mean_resultant_kappa(1e-7) == pytest.approx(2e-7)


def test_kappa_grows_with_rbar():
    ks = [mean_resultant_kappa(r) for r in np.linspace(0.0, 0.999, 200)]
    assert np.all(np.diff(ks) > 0)


def test_one_sample_gives_its_own_mean_zero_covariance_and_the_kappa_cap():
    d = CylindricalDistribution.empty().update([0.7, 2.0, 0.3])
    assert d.n == 1 and d.mean.tolist() == [0.7, 0.3] and d.cov.tolist() == [[0.0, 0.0], [0.0, 0.0]]
    assert d.mu_phi == pytest.approx(2.0) and d.kappa == KAPPA_MAX
    assert np.isfinite(d.logpdf(np.array([[0.7, 2.0, 0.3], [5.0, -1.0, 9.0]]))).all()


def test_opposite_angles_cancel_to_a_uniform_direction():
    d = CylindricalDistribution.fit(np.array([[1.0, 0.0, 0.0], [1.0, math.pi, 0.0]]))
    assert d.kappa == pytest.approx(0.0, abs=1e-12) and d.mu_phi == 0.0


def test_mean_direction_handles_angles_on_both_sides_of_pi():
    d = CylindricalDistribution.fit(np.array([[1.0, math.pi - 0.01, 0.0], [1.0, -math.pi + 0.01, 0.0]]))
    assert circular_gap(d.mu_phi, math.pi) < 1e-12 and -math.pi <= d.mu_phi < math.pi


def test_logpdf_matches_scipy_densities():
    d = CylindricalDistribution.fit(RNG_STREAM)
    c = RNG_STREAM[:20] + 0.05
    np.testing.assert_allclose(d.logpdf(c), slow_logpdf(d, c), rtol=1e-9)
    np.testing.assert_allclose(d.pdf(c), np.exp(slow_logpdf(d, c)), rtol=1e-9)


def test_logpdf_stays_finite_at_the_kappa_cap():
    d = CylindricalDistribution.fit(np.array([[1.0, 0.5, 0.0], [1.1, 0.5, 0.1], [0.9, 0.5, -0.1]]))
    assert d.kappa == KAPPA_MAX
    lp = d.logpdf(np.array([[1.0, 0.5, 0.0], [1.0, -2.6, 0.0]]))
    assert np.isfinite(lp).all() and lp[0] > lp[1]


def test_samples_follow_the_parameters():
    d = CylindricalDistribution.fit(RNG_STREAM)
    s = d.sample(20000, np.random.default_rng(7))
    fitted = CylindricalDistribution.fit(s)
    np.testing.assert_allclose(fitted.mean, d.mean, atol=0.01)
    np.testing.assert_allclose(fitted.cov, d.cov, atol=0.003)
    assert circular_gap(fitted.mu_phi, d.mu_phi) < 0.03 and fitted.kappa == pytest.approx(d.kappa, rel=0.05)
    assert s[:, 1].min() >= -math.pi and s[:, 1].max() < math.pi


def test_sampling_is_determined_by_the_generator():
    d = CylindricalDistribution.fit(RNG_STREAM)
    a, b = d.sample(5, np.random.default_rng(3)), d.sample(5, np.random.default_rng(3))
    assert a.shape == (5, 3) and np.array_equal(a, b)
    assert not np.array_equal(a, d.sample(5, np.random.default_rng(4)))


def test_an_empty_distribution_has_no_density():
    with pytest.raises(ValueError, match="empty"):
        CylindricalDistribution.empty().logpdf(np.zeros((1, 3)))


def test_fit_rejects_anything_but_n_by_3_samples():
    with pytest.raises(ValueError):
        CylindricalDistribution.fit(np.zeros((0, 3)))
    with pytest.raises(ValueError):
        CylindricalDistribution.fit(np.zeros((4, 2)))
    with pytest.raises(ValueError):
        CylindricalDistribution.empty().update([1.0, float("nan"), 0.0])


def test_update_returns_a_new_distribution_and_leaves_the_old_one_alone():
    d = CylindricalDistribution.fit(RNG_STREAM[:10])
    before = d.to_dict()
    e = d.update(RNG_STREAM[10])
    assert d.to_dict() == before and e.n == 11
    with pytest.raises(ValueError):
        d.mean[0] = 3.0  # read-only arrays: a stored model cannot drift


@settings(max_examples=50, deadline=None)
@given(streams())
def test_to_dict_round_trips_exactly_through_json(stream):
    d = incremental(stream)
    back = CylindricalDistribution.from_dict(json.loads(json.dumps(d.to_dict())))
    assert back.to_dict() == d.to_dict()


def test_from_dict_rejects_a_foreign_dict():
    with pytest.raises(ValueError):
        CylindricalDistribution.from_dict({"mean": [0, 0]})


def test_summary_speaks_in_means_and_standard_deviations():
    s = CylindricalDistribution.fit(RNG_STREAM).summary()
    assert s["r_std"] == pytest.approx(RNG_STREAM[:, 0].std()) and s["n"] == 400
    assert set(s) == {"n", "r_mean", "h_mean", "r_std", "h_std", "rh_corr", "mu_phi", "kappa"}


@given(st.integers(1, 5))
def test_repeated_identical_samples_keep_zero_covariance(n):
    d = incremental(np.array([[0.3, -3.1, 0.2]] * n))
    assert d.cov.tolist() == [[0.0, 0.0], [0.0, 0.0]] and d.kappa == KAPPA_MAX


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams(min_size=1))
def test_equal_weights_describe_exactly_what_the_batch_fit_does(stream):
    batch, weighted = CylindricalDistribution.fit(stream), CylindricalDistribution.weighted(stream, np.full(len(stream), 0.3))
    assert np.allclose(weighted.mean, batch.mean) and np.allclose(weighted.cov, batch.cov, atol=1e-12)
    assert weighted.kappa == pytest.approx(batch.kappa, rel=1e-9)


def test_a_weight_pulls_the_weighted_mean_towards_its_sample():
    x = np.array([[0.1, 0.0, 0.0], [0.3, 0.5, 0.0]])
    d = CylindricalDistribution.weighted(x, np.array([3.0, 1.0]))
    assert d.mean[0] == pytest.approx(0.15) and 0.0 < d.mu_phi < 0.25
