"""Dispersion statistics on synthetic data with known answers, and the Wilson interval.

The sampling errors used (asymptotic standard errors, n = 20,000 draws of a fixed seed;
every check is at 4 standard errors, a chance failure probability below 1e-4 each):

* mean: ``sigma / sqrt(n)`` per axis;
* variance: ``sigma^2 sqrt(2 / (n - 1))``; covariance: ``sqrt((sx^2 sz^2 + c^2) / (n - 1))``;
* semi-axis ``k sqrt(lambda)``: ``k sqrt(lambda) / sqrt(2 (n - 1))`` (from the variance
  of a sample eigenvalue, ``2 lambda^2 / (n - 1)``, for distinct eigenvalues);
* major-axis orientation: ``sqrt(l1 l2 / (n - 1)) / (l1 - l2)`` rad (Anderson 1963);
* radial quantile ``r_p`` (CEP50: p = 0.5, R95: p = 0.95):
  ``sqrt(p (1 - p) / n) / f(r_p)``, ``f`` the radial density (Serfling 1980, 2.3.3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.analysis.dispersion_stats import (
    ellipse_probability,
    error_ellipses,
    gaussian_radial_cdf,
    gaussian_radius,
    impact_statistics,
    wilson_interval,
)

N = 20_000
MEAN = np.array([30.0, -5.0])
SX, SZ, RHO = 8.0, 3.0, 0.5
COV = np.array([[SX**2, RHO * SX * SZ], [RHO * SX * SZ, SZ**2]])


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(20260413)
    p = rng.multivariate_normal(MEAN, COV, size=N)
    return p[:, 0], p[:, 1]


@pytest.fixture(scope="module")
def stats(points):
    return impact_statistics(*points)


def test_mean_and_covariance(stats):
    assert abs(stats["mean"][0] - MEAN[0]) < 4 * SX / math.sqrt(N)
    assert abs(stats["mean"][1] - MEAN[1]) < 4 * SZ / math.sqrt(N)
    c = np.array(stats["covariance"])
    assert abs(c[0, 0] - SX**2) < 4 * SX**2 * math.sqrt(2 / (N - 1))
    assert abs(c[1, 1] - SZ**2) < 4 * SZ**2 * math.sqrt(2 / (N - 1))
    se_c = math.sqrt((SX**2 * SZ**2 + COV[0, 1] ** 2) / (N - 1))
    assert abs(c[0, 1] - COV[0, 1]) < 4 * se_c


def test_ellipses(stats):
    lam, vec = np.linalg.eigh(COV)
    true_angle = math.degrees(math.atan2(vec[1, 1], vec[0, 1]))
    true_angle = (true_angle + 90.0) % 180.0 - 90.0
    se_angle = math.degrees(math.sqrt(lam[0] * lam[1] / (N - 1)) / (lam[1] - lam[0]))
    exact = error_ellipses(COV)
    for got, ref in zip(stats["ellipses"], exact, strict=True):
        k = got["k"]
        assert ref["semi_major"] == pytest.approx(k * math.sqrt(lam[1]), rel=1e-12)
        assert abs(got["semi_major"] - ref["semi_major"]) < 4 * ref["semi_major"] / math.sqrt(
            2 * (N - 1)
        )
        assert abs(got["semi_minor"] - ref["semi_minor"]) < 4 * ref["semi_minor"] / math.sqrt(
            2 * (N - 1)
        )
        assert abs(got["orientation_deg"] - true_angle) < 4 * se_angle
        assert got["probability_if_normal"] == pytest.approx(1 - math.exp(-(k**2) / 2))


def test_ellipse_contents(points, stats):
    x, z = points
    c = np.array(stats["covariance"])
    d = np.column_stack([x - stats["mean"][0], z - stats["mean"][1]])
    m2 = np.einsum("ni,ij,nj->n", d, np.linalg.inv(c), d)
    for k in (1, 2, 3):
        p = ellipse_probability(k)
        frac = float(np.mean(m2 <= k * k))
        assert abs(frac - p) < 4 * math.sqrt(p * (1 - p) / N)


def _radial_density(r: float, cov) -> float:
    h = 1e-4 * r
    return (gaussian_radial_cdf(r + h, cov) - gaussian_radial_cdf(r - h, cov)) / (2 * h)


@pytest.mark.parametrize(("key", "p"), [("cep50", 0.5), ("r95", 0.95)])
def test_cep_and_r95_recovered_within_sampling_error(stats, key, p):
    true = gaussian_radius(p, COV)
    se = math.sqrt(p * (1 - p) / N) / _radial_density(true, COV)
    assert abs(stats[key] - true) < 4 * se, (stats[key], true, se)
    # the parametric (Gaussian) radius from the sample covariance agrees as well
    assert abs(stats[f"{key}_gaussian"] - true) < 4 * se


def test_gaussian_radius_closed_forms():
    # circular: Rayleigh, r_p = sigma sqrt(-2 ln(1 - p)); CEP50 = 1.1774 sigma
    for p in (0.5, 0.95):
        assert gaussian_radius(p, 4.0 * np.eye(2)) == pytest.approx(
            2.0 * math.sqrt(-2 * math.log(1 - p)), rel=1e-9
        )
    # degenerate (a line): the quantile of |N(0, s^2)|, s = 3: CEP50 = 0.6745 s
    assert gaussian_radius(0.5, np.diag([9.0, 1e-18])) == pytest.approx(3 * 0.6744897502, rel=1e-6)


def test_radii_about_the_nominal(points):
    x, z = points
    st = impact_statistics(x, z, nominal=(30.0, -5.0))
    assert st["cep50_about_nominal"] == pytest.approx(st["cep50"], rel=0.02)
    st2 = impact_statistics(x, z, nominal=(130.0, -5.0))
    assert st2["cep50_about_nominal"] > 95.0
    assert st2["mean_offset_from_nominal"] == pytest.approx(100.0, abs=0.5)


@pytest.mark.parametrize(
    ("s", "n", "lo", "hi"),
    [
        # Newcombe (1998), Statistics in Medicine 17:857, Table II, method 3 (Wilson score)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0000, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_interval_textbook_values(s, n, lo, hi):
    a, b = wilson_interval(s, n)
    assert round(a, 4) == lo
    assert round(b, 4) == hi


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(100, 100)
    assert hi == 1.0 and lo == pytest.approx(0.9630, abs=1e-4)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
