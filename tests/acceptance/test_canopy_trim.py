"""Static stability in flight: a flat circular canopy glides at its trim angle, a stable
canopy settles to zero incidence (docs/model.md section 7).

The multibody model (modes off, so the incidence is the canopy's own) descends for
120 s from 3 km after a small initial tilt of the canopy.  Over the last third of the
record the canopy's total angle of attack (chute axis against the canopy centre's
velocity through the air) is taken from the states.

* Flat circular (trim 15 deg and 25 deg): within 1 deg of the trim angle at every sample
  (the chute's own weight and the UAV's drag move the force balance of the canopy by a
  few tenths of a degree), and the system glides: a horizontal speed above
  1 m/s, about ``V tan(alpha_t)``.
* Stable: the incidence is below 0.1 deg and the horizontal speed below 0.05 m/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.integrate.simulate import integrate
from airdropsim.models import multibody
from airdropsim.models.params import pack_params
from airdropsim.models.work import new_work
from airdropsim.scenario.load import reference_scenario

BASE = [
    "parachute.modes.enabled=false",
    "deployment.altitude=3000",
    "integrator.t_end=120",
    "deployment.chute_pitch=5",
    "deployment.chute_yaw=3",
]


def _late_incidence_and_glide(overrides):
    s = reference_scenario([*BASE, *overrides])
    raw = integrate(s, "multibody")
    p = pack_params(s)
    late = raw.t > raw.t[-1] - 40.0
    alpha, glide = [], []
    for y in raw.y[late]:
        _, c_nc, _, v_uav, _, _, _, _, v_can = multibody.kinematics(
            np.ascontiguousarray(y), p, new_work()
        )
        v_rel = c_nc.T @ v_can  # calm air
        alpha.append(math.degrees(math.acos(v_rel[0] / np.linalg.norm(v_rel))))
        glide.append(math.hypot(v_uav[0], v_uav[2]))
    return np.array(alpha), np.array(glide)


@pytest.mark.slow
@pytest.mark.parametrize("trim", [15.0, 25.0])
def test_flat_circular_canopy_glides_at_its_trim_angle(trim):
    alpha, glide = _late_incidence_and_glide(
        ['parachute.stability="flat_circular"', f"parachute.trim_angle={trim}"]
    )
    assert np.all(np.abs(alpha - trim) < 1.0), (alpha.min(), alpha.max())
    assert np.min(glide) > 1.0


@pytest.mark.slow
def test_stable_canopy_settles_to_zero_incidence():
    alpha, glide = _late_incidence_and_glide(['parachute.stability="stable"'])
    assert np.max(alpha) < 0.1
    assert np.max(glide) < 0.05
