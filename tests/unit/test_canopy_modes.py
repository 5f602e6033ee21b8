"""Canopy modes under the membrane law (``physics/canopy_modes.py``, docs/model.md §8).

* Small deformation: at the modal equilibrium of the ejection state, for each of the
  paper's four diameters at 30 and 50 m/s, the modal drag change ``sum C_D,i q_i`` is
  below 3 % of ``C_D0`` (the law gives 1.3 % for the defaults), and over a whole descent
  at 50 m/s, rates included, below 5 %.
* Geometric similarity: the breathing deflection is the same fraction of ``D0`` in all
  eight cases, to 1e-9 relative (the fixed-point iteration of the equilibrium converges
  to round-off), although the dynamic pressure differs by a factor 2.8 and the size by 2.
* Frequencies scale as ``sqrt(q) / D`` and masses as ``D^3`` (exact factors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from airdropsim.integrate.simulate import integrate
from airdropsim.models import layout as L
from airdropsim.models.params import ejection_dynamic_pressure, pack_params
from airdropsim.models.registry import get_model
from airdropsim.physics.canopy_modes import modal_scale_factors
from airdropsim.scenario.load import reference_scenario

CASES = [(d, v) for d in (0.6, 0.8, 1.0, 1.2) for v in (30.0, 50.0)]


def _scenario(d, v, *extra):
    return reference_scenario(
        [f"parachute.diameter={d}", f"deployment.horizontal_speed={v}", *extra]
    )


def _drag_change(p, q, qd=None):
    cd = p[L.P_CD_I : L.P_CD_I + 6] @ q
    if qd is not None:
        cd = cd + p[L.P_CDR_I : L.P_CDR_I + 6] @ qd
    return cd / p[L.P_CH_CD0]


def _equilibrium(d, v):
    s = _scenario(d, v)
    p = pack_params(s)
    y = get_model("multibody").initial_state(s, p)
    return s, p, y[L.S_MODE_Q : L.S_MODE_Q + 6]


@pytest.mark.parametrize("d,v", CASES)
def test_steady_modal_drag_change_is_a_few_per_cent(d, v):
    _, p, q = _equilibrium(d, v)
    assert 0.0 < _drag_change(p, q) < 0.03


def test_breathing_deflection_is_the_same_fraction_of_the_diameter():
    ratios = []
    for d, v in CASES:
        _, _, q = _equilibrium(d, v)
        ratios.append(q[0] / d)
    assert np.ptp(ratios) <= 1e-9 * abs(ratios[0])
    assert 0.005 < ratios[0] < 0.05  # a small deformation: 2 % of the diameter


def test_frequencies_and_masses_follow_the_membrane_law():
    k = modal_scale_factors(0.6, 1.0, 4 * 85.0, 85.0)
    assert k["frequency"] == pytest.approx(2.0 / 0.6, rel=1e-15)
    assert k["mass"] == pytest.approx(0.6**3, rel=1e-15)
    assert k["coupling"] == pytest.approx(1.0 / 0.6, rel=1e-15)
    s = _scenario(0.8, 40.0)
    p = pack_params(s)
    modes = s.parachute.modes
    qbar = ejection_dynamic_pressure(s)
    assert p[L.P_MODE_QBAR] == qbar
    f = p[L.P_OMEGA_N : L.P_OMEGA_N + 6] / (2 * math.pi)
    expected = (1.0 / 0.8) * math.sqrt(qbar / modes.reference_dynamic_pressure)
    np.testing.assert_allclose(f, expected * np.asarray(modes.frequency), rtol=1e-14)


@pytest.mark.parametrize("d", [0.6, 1.2])
def test_modal_drag_change_stays_small_over_a_descent(d):
    s = _scenario(d, 50.0, "integrator.t_end=15")
    p = pack_params(s)
    raw = integrate(s, "multibody")
    q = raw.y[:, L.S_MODE_Q : L.S_MODE_Q + 6]
    qd = raw.y[:, L.S_MODE_QD : L.S_MODE_QD + 6]
    change = np.abs(_drag_change(p, q.T, qd.T))
    assert np.max(change) < 0.05


@pytest.mark.parametrize("factor", [0.3, 1.0, 2.5])
def test_the_modal_equilibrium_holds_at_any_dynamic_pressure(factor):
    """The membrane law's load and stiffness both scale with the dynamic pressure, so the
    static deflection does not depend on it (the test above, across a factor 2.8).  From
    the ejection state with the airspeed scaled by 0.3 (a settled canopy: a tenth of the
    ejection's pressure, where a prediction starts), 1 and 2.5 (six times it), the
    equilibrium is the ejection's to 1e-9 relative and the modal accelerations vanish to
    round-off (1e-9 of the stiffness term).  An iteration on the reference stiffness
    alone stopped at 44 % of it at 0.3 and diverged at 2.5."""
    from airdropsim.models import multibody
    from airdropsim.models.air import environment
    from airdropsim.models.work import new_work

    s = reference_scenario()
    p = pack_params(s)
    env = environment(s, 1.0)
    y0 = get_model("multibody").initial_state(s, p)
    y = y0.copy()
    y[L.S_V_UAV : L.S_V_UAV + 3] *= factor
    y[L.S_MODE_Q : L.S_MODE_Q + 6] = 0.0
    multibody.modal_equilibrium(y, p, env)
    q, q0 = y[L.S_MODE_Q : L.S_MODE_Q + 6], y0[L.S_MODE_Q : L.S_MODE_Q + 6]
    assert q == pytest.approx(q0, rel=1e-9, abs=1e-12)
    d = np.empty_like(y)
    multibody.rhs(0.0, y, p, env, d, new_work())
    stiffness = (p[L.P_OMEGA_N : L.P_OMEGA_N + 6] * factor) ** 2 * np.abs(q)
    assert np.all(np.abs(d[L.S_MODE_QD : L.S_MODE_QD + 6]) <= 1e-9 * stiffness.max())
