"""A release window shorter than a step is seen, by both engines (``events.watch_points``).

Under a discrete gust the release criteria can hold for a few tens of milliseconds and
be lost again, long before the steady descent meets them.  The continuous watch tests
its smallest margin at the step ends (as ``solve_ivp`` tests its events) and at
interior points no more than ``release.watch_interval`` (10 ms) apart.  Without the interior
points, on the two gusts below (the reference scenario, nominal values), the compiled
RK45 at the default tolerance released at 4.09 s instead of 1.120 s, and DOP853 at
1e-10 at 3.86 s instead of 1.708 s (measured 2026-12-18 with the code before the
change; ``docs/mission.md``, "Event functions").
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.analysis.montecarlo.samples import simulate_samples
from airdropsim.analysis.release import criteria_margins
from airdropsim.integrate.simulate import simulate
from airdropsim.models.criteria import WATCH_INTERVAL
from airdropsim.scenario.load import reference_scenario

GUSTS = {
    "12 m/s up and along track": (
        ["wind.gust_amplitude=12.0", "wind.gust_start=0.7", "wind.gust_duration=0.7",
         "wind.gust_direction=[0.6,0.8,0.0]"],
        1.1202,
    ),
    "7 m/s along track": (
        ["wind.gust_amplitude=7.0", "wind.gust_start=1.2", "wind.gust_duration=0.7",
         "wind.gust_direction=[1.0,0.0,0.0]"],
        1.7077,
    ),
}  # fmt: skip


def _window(settings: list[str], around: float) -> float:
    """How long the release criteria hold from ``around`` on, from a 0.5-ms output grid
    (the air-relative speeds: the scenario's ``release.velocity_frame``)."""
    s = reference_scenario([*settings, "integrator.t_end=2.5", "integrator.output_dt=0.0005"])
    c = simulate(s, "multibody", engine="batch").columns
    margins = criteria_margins(c["pitch_deviation"], c["vx_air"], c["vz_air"], -c["vy_air"])
    holds = np.min(np.vstack(list(margins.values())), axis=0) > 0.0
    t = c["t"]
    inside = holds & (t > around - 0.005) & (t < around + 0.1)
    return float(np.ptp(t[inside])) if inside.any() else 0.0


@pytest.mark.parametrize("name", list(GUSTS))
def test_a_release_window_of_tens_of_milliseconds_releases_both_engines_there(name):
    settings, t_window = GUSTS[name]
    scenario = reference_scenario(settings)
    batch = simulate_samples([scenario], engine="batch")[0]
    scipy = simulate_samples([scenario], engine="scipy")[0]
    # both at the window's start (to the 1e-4 s of the fine grid it was read from);
    # with each other within 1e-5 s: the same crossing on each engine's dense output
    # (the accuracy test's release differences are ~4e-6 s)
    assert batch["release_t"] == pytest.approx(t_window, abs=2e-4)
    assert scipy["release_t"] == pytest.approx(batch["release_t"], abs=1e-5)
    # the window is longer than the watch's interval and shorter than the steps of a
    # default run under the canopy (~30 ms), which the step ends alone can miss
    held = _window(settings, t_window)
    assert WATCH_INTERVAL <= held < 0.025


def test_the_scenarios_interval_reaches_both_watches_packed_criteria():
    # release.watch_interval is the spacing the engines read from each packed set
    # (criteria.ST_INTERVAL): the release criteria and the level-flight criteria
    from types import SimpleNamespace

    from airdropsim.integrate.plans import release_rows
    from airdropsim.models import criteria

    s = reference_scenario(["release.watch_interval=0.004"])
    rows = release_rows(SimpleNamespace(scenarios=[s]), [0])
    assert rows[0, criteria.ST_INTERVAL] == 0.004
    assert reference_scenario().release.watch_interval == criteria.WATCH_INTERVAL
    level = criteria.level_set(2.0, 5.0, 1.0, 1.0, s.release.watch_interval)
    assert level[criteria.ST_INTERVAL] == 0.004


#: five gusts in the canopy phase (start s, duration s, amplitude m/s, direction)
CROSS_CHECK_GUSTS = [
    (0.7, 0.7, 12.0, "[0.6,0.8,0.0]"),
    (1.2, 0.7, 7.0, "[1.0,0.0,0.0]"),
    (1.2, 0.5, 9.0, "[0.8,0.6,0.0]"),
    (2.5, 0.4, 6.0, "[1.0,0.0,0.0]"),
    (3.0, 0.6, 5.0, "[0.0,1.0,0.0]"),
]


@pytest.mark.parametrize("dwell", [0.0, 0.05])
@pytest.mark.parametrize("gust", CROSS_CHECK_GUSTS)
def test_both_engines_release_at_the_same_time_under_a_gust_with_or_without_a_dwell(gust, dwell):
    # the two engines step differently (the compiled RK45 and solve_ivp's); with the watch
    # inside the steps they agree on every release here, early windows and dwells
    # included (the whole grid of 5 gusts x 4 dwells also agreed with DOP853 at 1e-10
    # within 1e-5 s, 2026-12-18); 1e-4 s: ten times the largest difference seen
    start, duration, amplitude, direction = gust
    scenario = reference_scenario(
        [
            f"wind.gust_amplitude={amplitude}",
            f"wind.gust_start={start}",
            f"wind.gust_duration={duration}",
            f"wind.gust_direction={direction}",
            f"release.dwell={dwell}",
        ]
    )
    batch = simulate_samples([scenario], engine="batch")[0]
    scipy = simulate_samples([scenario], engine="scipy")[0]
    assert batch["status"] == scipy["status"] == "ok"
    assert batch["release_t"] == pytest.approx(scipy["release_t"], abs=1e-4)
