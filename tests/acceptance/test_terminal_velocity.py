"""Steady descent equals the analytic terminal velocity (docs/verification.md).

Where drag balances weight, ``v_t = sqrt(2 m g / (rho C_D S))``.  What is compared:

* ``m`` = uav.mass + bearing.mass + parachute.mass (the apparent mass is weightless
  and does not enter a steady state);
* ``C_D S`` = canopy ``C_D0 pi D0^2 / 4`` + the UAV's axial drag ``C_A pi d^2 / 4``.
  Both are in every model: the point-mass model sums them (``pointmass.drag_area``),
  and the rigid and multibody models feel the canopy drag plus the axial force of
  the UAV, which hangs nose down in the flow.  The UAV term is 0.6 % of the drag
  area, 0.3 % of the speed: leaving it out would eat most of the point-mass tolerance;
* ``rho`` = ISA density (``isa_density``) at the UAV's current altitude, row by row,
  because the density grows by ~5 % over the 500 m descent.

Modal coupling is off (``parachute.modes.enabled=false``): the modal drag terms would
change ``C_D`` by design.  Rows with t >= 20 s are compared (the ejection transient,
40 m/s along track, has decayed by then: its time scale is ~1 s).

Tolerances: point mass 0.5 %, rigid and multibody 3 % (the brief's values).  A
residual of ~0.1 % is expected and physical: the descent rate lags the local
terminal velocity, which falls as the density rises, by ``tau * dv_t/dt`` with
``tau = v_t / 2g`` and ``dv_t/dt / v_t = v_t / (2 H_rho)`` (``H_rho`` ~ 10 km), i.e.
``v_t^2 / (4 g H_rho)`` ~ 0.1 % for the 0.6 m canopy (v_t ~ 19.5 m/s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.integrate.simulate import simulate
from airdropsim.physics.atmosphere import isa_density
from airdropsim.scenario.load import reference_scenario

TOLERANCE = {"pointmass": 0.005, "rigid": 0.03, "multibody": 0.03}
T_STEADY = 20.0  # s


def analytic_descent_rate(scenario, height_agl: np.ndarray) -> np.ndarray:
    m = scenario.uav.mass + scenario.bearing.mass + scenario.parachute.mass
    cd_s = scenario.parachute.drag_coefficient * math.pi * scenario.parachute.diameter**2 / 4
    cd_s += scenario.uav.aero.axial_coefficient * math.pi * scenario.uav.diameter**2 / 4
    rho = np.array(
        [isa_density(float(h) + scenario.atmosphere.ground_elevation) for h in height_agl]
    )
    return np.sqrt(2.0 * m * scenario.atmosphere.gravity / (rho * cd_s))


@pytest.mark.parametrize("diameter", [0.6, 1.2])
@pytest.mark.parametrize("model", ["pointmass", "rigid", "multibody"])
def test_steady_descent_rate_matches_analytic(model, diameter):
    sc = reference_scenario(
        [
            "parachute.modes.enabled=false",
            f"parachute.diameter={diameter}",
            "integrator.t_end=60",
        ]
    )
    traj = simulate(sc, model)
    c = traj.columns
    steady = c["t"] >= T_STEADY
    assert np.count_nonzero(steady) > 50  # at least 2.5 s of steady descent compared
    v_analytic = analytic_descent_rate(sc, c["y"][steady])
    rel = np.abs(c["descent_rate"][steady] - v_analytic) / v_analytic
    assert np.max(rel) <= TOLERANCE[model]
    # the steady state is a vertical descent: the along-track speed has decayed
    assert np.max(np.abs(c["vx"][steady])) < 0.01 * np.min(v_analytic)
