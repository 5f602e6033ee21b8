"""Where a compiled step must end: the pieces of the wind's time history.

``physics.environment.next_wind_knot`` gives the next time after ``t + min_gap`` where
the wind's history changes piece: a turbulence-table sample (one cubic between two of
them) or the discrete gust's start or end (the 1-cosine pulse's acceleration has a kink
there, ``physics/wind.py``).  A model that reads the air's acceleration ends its steps
there (``segment.StopRule.knots``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.physics.environment import Environment, next_wind_knot
from airdropsim.physics.wind import pack_wind_params, wind_acceleration_at
from airdropsim.physics.wind_profile import N_PROFILE_COLUMNS


def _env(*, gust=None, turbulence_rows=0, t0=0.0, dt=0.1) -> Environment:
    g = gust or {}
    params = pack_wind_params(turbulence=turbulence_rows > 0, **g)
    table = np.zeros((max(turbulence_rows, 1), 3))
    return Environment(params, 0.0, 0.0, t0, dt, table, np.zeros((1, N_PROFILE_COLUMNS)), 0.0)


GUST = {"gust_amplitude": 6.0, "gust_start_time": 1.234, "gust_duration": 1.5}


def test_calm_air_has_no_knot():
    assert next_wind_knot(_env(), 0.0, 1e-12) == math.inf


def test_a_gust_gives_its_start_then_its_end_then_none():
    env = _env(gust=GUST)
    assert next_wind_knot(env, 0.0, 1e-12) == 1.234
    assert next_wind_knot(env, 1.234, 1e-12) == 1.234 + 1.5  # at the start: the end next
    assert next_wind_knot(env, 2.0, 1e-12) == 1.234 + 1.5
    assert next_wind_knot(env, 2.734, 1e-12) == math.inf  # at the end: nothing left
    # within min_gap of the start: the start is passed over, the end comes next
    assert next_wind_knot(env, 1.234 - 1e-9, 1e-8) == 1.234 + 1.5


@pytest.mark.parametrize("gust", [{"gust_amplitude": 0.0, "gust_start_time": 1.0,
                                   "gust_duration": 2.0},
                                  {"gust_amplitude": 5.0, "gust_start_time": 1.0,
                                   "gust_duration": 0.0}])  # fmt: skip
def test_a_gust_that_is_off_gives_no_knot(gust):
    assert next_wind_knot(_env(gust=gust), 0.0, 1e-12) == math.inf


def test_the_earlier_of_the_table_sample_and_the_gust_end_comes_first():
    env = _env(gust=GUST, turbulence_rows=100)
    assert next_wind_knot(env, 1.15, 1e-12) == pytest.approx(1.2, abs=1e-12)  # sample
    assert next_wind_knot(env, 1.21, 1e-12) == 1.234  # the gust's start is before 1.3
    assert next_wind_knot(env, 2.71, 1e-12) == 2.734  # its end is before 2.8
    assert next_wind_knot(env, 2.75, 1e-12) == pytest.approx(2.8, abs=1e-12)


def test_the_gust_acceleration_is_smooth_between_its_knots_and_kinked_at_them():
    # what makes the start and the end knots: the air's acceleration is continuous there,
    # its rate of change jumps (from 0 to 2 pi^2 A / T^2 at the start), and it is smooth
    # at the peak, which is no knot
    p = pack_wind_params(gust_direction=(0.0, 1.0, 0.0), **GUST)
    a, t_on, t_end = GUST["gust_amplitude"], GUST["gust_start_time"], GUST["gust_duration"]
    h = 1e-6

    def ay(t):
        return wind_acceleration_at(t, 100.0, p, 0.0, 1.0, np.zeros((1, 3)))[1]

    jerk_after = (ay(t_on + 2 * h) - ay(t_on + h)) / h
    jerk_before = (ay(t_on - h) - ay(t_on - 2 * h)) / h
    assert abs(ay(t_on + h) - ay(t_on - h)) < 1e-4  # continuous
    assert jerk_before == 0.0
    assert jerk_after == pytest.approx(2 * math.pi**2 * a / t_end**2, rel=1e-4)
    peak = t_on + 0.5 * t_end
    left = (ay(peak) - ay(peak - h)) / h
    right = (ay(peak + h) - ay(peak)) / h
    assert right == pytest.approx(left, rel=1e-4)  # smooth at the peak
