"""The statistics of a prediction from sample rows, and the wind convention of the starts.

Synthetic sample rows with known answers: order-statistic quantiles (undecided samples
as +inf), the floor probability, the advice and the end-point ellipse; the content of
the release interval and of the predictive ellipse for few samples, checked by seeded
simulation against what they claim.  The wind written
into a sample's air is checked against the compiled wind evaluator itself, so a sign or
heading error in ``predict/start.py`` cannot pass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.physics.environment import calm_environment, wind_velocity
from airdropsim.physics.wind import pack_wind_params
from airdropsim.predict.prediction import (
    Prediction,
    ellipse_axes,
    interval_rank,
    predictive_radius,
    sigma_level,
    summarise,
)
from airdropsim.predict.settings import PredictorSettings, PredictorSettingsError
from airdropsim.predict.start import steady_wind, wind_speed_heading


def rows(release_t, release_y, end=None, failure="no_release"):
    end = end if end is not None else [(0.0, 0.0)] * len(release_t)
    return [
        {"release_t": t, "release_x": 1.0, "release_y": y, "release_z": 2.0, "end_x": e[0],
         "end_z": e[1], "failure": failure if not math.isfinite(t) else ""}
        for t, y, e in zip(release_t, release_y, end, strict=True)
    ]  # fmt: skip


def test_release_quantiles_are_order_statistics_with_undecided_as_infinite():
    t = [10.0 + 0.1 * k for k in range(16)] + [math.nan] * 4
    und = np.array([False] * 16 + [True] * 4)
    st = summarise(rows(t, [300.0] * 20), und, 9.0, 400.0, 20.0, PredictorSettings())
    # inverted CDF: the median is the ceil(n / 2)-th smallest of 20 values
    assert st["release_t"] == pytest.approx(10.9)  # 10th of 20
    # the interval of 20: r = floor(0.05 * 21) = 1, the 1st and the 20th
    assert st["release_t_lo"] == pytest.approx(10.0)
    assert st["release_t_hi"] == math.inf  # the 20th of 20 is undecided
    assert st["release_t_content"] == pytest.approx(19 / 21)
    assert (st["released"], st["undecided"], st["failed"]) == (16, 4, 0)
    assert st["p_release_above_floor"] == pytest.approx(16 / 20)
    assert st["recommendation"] == "wait"


def test_abort_when_even_the_undecided_could_not_lift_the_probability():
    t = [5.0] * 4 + [math.nan] * 6
    ys = [10.0] * 4 + [0.0] * 6  # the four releases are below the 20 m floor
    und = np.array([False] * 4 + [True] * 2 + [False] * 4)
    st = summarise(rows(t, ys, failure="no_release"), und, 4.0, 300.0, 20.0,
                   PredictorSettings(abort_probability=0.5))  # fmt: skip
    assert st["p_release_above_floor"] == 0.0
    assert st["recommendation"] == "abort"  # at most 2/10 < 0.5
    assert st["failed"] == 4


def test_cut_when_half_the_samples_release_within_the_lead():
    t = [4.05] * 6 + [6.0] * 4
    st = summarise(rows(t, [300.0] * 10), np.zeros(10, bool), 4.0, 310.0, 20.0,
                   PredictorSettings(cut_lead=0.1))  # fmt: skip
    assert st["recommendation"] == "cut"
    st = summarise(rows(t, [300.0] * 10), np.zeros(10, bool), 3.9, 310.0, 20.0,
                   PredictorSettings(cut_lead=0.1))  # fmt: skip
    assert st["recommendation"] == "wait"


def test_below_the_floor_is_abort_whatever_the_samples_say():
    st = summarise(rows([5.0] * 4, [300.0] * 4), np.zeros(4, bool), 4.0, 15.0, 20.0,
                   PredictorSettings())  # fmt: skip
    assert st["recommendation"] == "abort" and "below the floor" in st["reason"]


def test_end_point_ellipse_is_the_sample_covariance():
    rng = np.random.default_rng(4)
    cov = np.array([[9.0, 3.0], [3.0, 4.0]])
    e = rng.multivariate_normal([50.0, -10.0], cov, size=4000)
    st = summarise(rows([5.0] * 4000, [300.0] * 4000, list(map(tuple, e))),
                   np.zeros(4000, bool), 4.0, 310.0, 20.0, PredictorSettings())  # fmt: skip
    # 4000 draws: the sample covariance is within ~3 % (1/sqrt(2000)) of the truth
    got = np.array([[st["end_sxx"], st["end_sxz"]], [st["end_sxz"], st["end_szz"]]])
    np.testing.assert_allclose(got, cov, rtol=0.08)
    base = dict.fromkeys(Prediction.__dataclass_fields__, 0)
    base.update({k: st[k] for k in ("end_x", "end_z", "end_sxx", "end_sxz", "end_szz", "end_n")})
    p = Prediction(**base)
    d = np.array([p.mahalanobis(x, z) for x, z in e])
    # a bivariate normal lies within Mahalanobis 2 with probability 1 - exp(-2) = 0.865
    assert np.mean(d <= 2.0) == pytest.approx(1 - math.exp(-2.0), abs=0.02)
    assert st["end_n"] == 4000 and predictive_radius(2.0, 4000) == pytest.approx(2.0, rel=1e-3)
    a, b, ang = ellipse_axes(cov)
    assert a * b == pytest.approx(math.sqrt(np.linalg.det(cov)))
    assert a > b


REPS = 40_000  # simulated repetitions: a frequency's standard error <= 0.0025


@pytest.mark.parametrize("n", [3, 4, 8, 32])
def test_two_sigma_ellipse_holds_a_new_end_point_with_its_normal_content_for_any_count(n):
    rng = np.random.default_rng(n)
    pts = rng.multivariate_normal([0.0, 0.0], [[4.0, 1.5], [1.5, 1.0]], size=(REPS, n + 1))
    old, new = pts[:, :n], pts[:, n]
    mean = old.mean(axis=1)
    dev = old - mean[:, None, :]
    cov = np.einsum("rni,rnj->rij", dev, dev) / (n - 1)
    x = new - mean
    d2 = np.einsum("ri,rij,rj->r", x, np.linalg.inv(cov), x)
    k = np.array([sigma_level(math.sqrt(v), n) for v in d2])
    # 4 standard errors of a frequency over REPS draws (0.0017 at 0.865): 0.007
    assert np.mean(k <= 2.0) == pytest.approx(1 - math.exp(-2.0), abs=0.007)
    assert np.mean(k <= 1.0) == pytest.approx(1 - math.exp(-0.5), abs=0.01)
    if n <= 8:  # the plain sample ellipse under-covers: the reason for the widening
        assert np.mean(d2 <= 4.0) < 1 - math.exp(-2.0) - 0.05
    assert sigma_level(predictive_radius(2.0, n), n) == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("n", [4, 8, 9, 19, 30, 32, 36, 64, 256])
def test_release_interval_holds_a_new_sample_with_its_stated_content(n):
    rng = np.random.default_rng(100 + n)
    draws = rng.gamma(2.0, 1.0, size=(REPS // 4, n + 1))  # skewed: the content is free of it
    old = np.sort(draws[:, :n], axis=1)
    r, content = interval_rank(n)
    inside = (old[:, r - 1] <= draws[:, n]) & (draws[:, n] <= old[:, n - r])
    # 10,000 repetitions: 4 standard errors at most 0.02
    assert np.mean(inside) == pytest.approx(content, abs=0.02)
    if n >= 9:  # the content nearest 90 %: within half a rank step, 1 / (n + 1)
        assert abs(content - 0.9) <= 1.0 / (n + 1) + 1e-12
        assert all(abs(content - 0.9) <= abs((n + 1 - 2 * q) / (n + 1) - 0.9) + 1e-12
                   for q in range(1, n // 2 + 1))  # fmt: skip
    else:  # too few samples for 90 %: the range, with its lower content
        assert r == 1 and content == pytest.approx((n - 1) / (n + 1))


@pytest.mark.parametrize("speed, heading", [(3.0, 0.0), (5.0, 90.0), (2.0, -135.0)])
def test_steady_wind_is_what_the_compiled_evaluator_blows(speed, heading):
    env = calm_environment()._replace(wind=pack_wind_params(speed=speed, from_heading_deg=heading))
    w = np.asarray(wind_velocity(env, 0.0, 100.0))
    np.testing.assert_allclose(steady_wind(speed, heading)[0], w, atol=1e-12)
    s, h = wind_speed_heading(w[None, :])
    assert s[0] == pytest.approx(speed)
    assert math.remainder(h[0] - heading, 360.0) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    "kw, fragment",
    [({"deadline": 0.0}, "deadline"), ({"min_samples": 1}, "min_samples"),
     ({"max_samples": 4, "min_samples": 8}, "max_samples"), ({"horizon": math.nan}, "horizon"),
     ({"abort_probability": 1.5}, "abort_probability"), ({"min_samples": 2}, "min_samples"),
     ({"batch": 0}, "batch"), ({"follow_canopy": 1}, "follow_canopy: must be true or false")],
)  # fmt: skip
def test_bad_settings_name_the_setting(kw, fragment):
    with pytest.raises(PredictorSettingsError, match=fragment):
        PredictorSettings(**kw)
