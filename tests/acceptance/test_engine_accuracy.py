"""The compiled engine at the scenario tolerances against solve_ivp DOP853 at rtol 1e-10.

The compiled Dormand-Prince propagates the canopy modes exactly (``integrate/lawson.py``)
and, where a canopy's apparent mass reads the air's acceleration, ends its steps on the
turbulence samples (the folded UAV's fall steps across them); this checks that neither
gives up accuracy.  Over 200 dispersed samples of the reference campaign (calm, and 40 in moderate
turbulence), the impact point agrees within 0.05 m and the release time within one
output step (``integrator.output_dt``); along dispersed descents the canopy's modal
coordinates agree within 1 % of their excursion (their range, or their largest value for
the breathing modes, which the membrane law holds at their equilibrium).  The
thresholds are those of the speed issue; the engines in fact agree to about 1e-4 m and
1e-5 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.analysis.montecarlo.chunks import sample_scenario
from airdropsim.analysis.montecarlo.samples import simulate_samples
from airdropsim.integrate.simulate import simulate
from airdropsim.scenario.load import reference_scenario

REFERENCE = ['integrator.method="DOP853"', "integrator.rtol=1e-10", "integrator.atol=1e-10"]
SEED = 11


def _pairs(n, extra):
    fast = reference_scenario(extra)
    ref = reference_scenario([*extra, *REFERENCE])
    return (
        [sample_scenario(fast, SEED, i)[1] for i in range(n)],
        [sample_scenario(ref, SEED, i)[1] for i in range(n)],
    )


@pytest.mark.slow
@pytest.mark.parametrize(("n", "extra"), [(160, []), (40, ['wind.turbulence="moderate"'])])
def test_impact_and_release_agree_with_dop853(n, extra):
    fast, ref = _pairs(n, extra)
    a = simulate_samples(fast, engine="batch")
    b = simulate_samples(ref, engine="scipy")
    released = 0
    for ra, rb in zip(a, b, strict=True):
        assert ra["failure"] == rb["failure"]
        if ra["status"] != "ok":
            continue
        released += 1
        miss = np.hypot(ra["impact_x"] - rb["impact_x"], ra["impact_z"] - rb["impact_z"])
        assert miss < 0.05
        assert abs(ra["release_t"] - rb["release_t"]) <= fast[0].integrator.output_dt
    assert released >= 0.7 * n


@pytest.mark.slow
@pytest.mark.parametrize("extra", [[], ['wind.turbulence="moderate"']])
def test_modal_coordinates_agree_with_dop853(extra):
    fast, ref = _pairs(4, [*extra, "integrator.t_end=15"])
    for sa, sb in zip(fast, ref, strict=True):
        a = simulate(sa, "multibody", engine="batch")
        b = simulate(sb, "multibody", engine="scipy")
        assert a["t"].shape == b["t"].shape
        for k in range(1, 7):
            qa, qb = a[f"q{k}"], b[f"q{k}"]
            excursion = max(np.ptp(qb), np.max(np.abs(qb)))
            assert np.max(np.abs(qa - qb)) <= 0.01 * excursion, f"q{k}"
