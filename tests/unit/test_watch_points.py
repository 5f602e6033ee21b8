"""How often a criteria event is tested inside a step (``integrate.events.watch_points``).

A step longer than the interval (``release.watch_interval``, default
``models.criteria.WATCH_INTERVAL``) is tested at ``n`` equally spaced interior points,
``t + h j/(n+1)``, so that no two tests (the step ends included) are more than
the interval apart, and with the fewest points that achieve it.
"""

from __future__ import annotations

import pytest

from airdropsim.integrate.events import watch_points
from airdropsim.models.criteria import WATCH_INTERVAL


@pytest.mark.parametrize("h", [0.0, 1e-6, 0.5 * WATCH_INTERVAL, WATCH_INTERVAL])
def test_a_step_no_longer_than_the_interval_is_tested_at_its_ends_only(h):
    assert watch_points(h, +1, 0.0, WATCH_INTERVAL) == 0


@pytest.mark.parametrize(
    "h", [1.0001 * WATCH_INTERVAL, 0.025, 2 * WATCH_INTERVAL, 0.0301, 0.1, 0.37, 1.0, 7.3]
)
def test_interior_points_are_at_most_the_interval_apart_and_no_more_than_needed(h):
    n = watch_points(h, +1, 0.0, WATCH_INTERVAL)
    assert watch_points(h, -1, 5.0, WATCH_INTERVAL) == n  # a loss during a dwell: always tested
    assert n >= 1
    assert h / (n + 1) <= WATCH_INTERVAL * (1 + 1e-12)  # close enough
    assert h / n > WATCH_INTERVAL * (1 - 1e-12)  # one fewer would leave a longer gap


def test_an_interval_of_zero_tests_at_the_step_ends_only():
    assert watch_points(0.5, +1, 0.0, 0.0) == 0
    assert watch_points(0.5, -1, 0.0, 0.0) == 0
    assert watch_points(0.5, +1, 0.0, 0.1) == 4  # and a coarser interval, fewer points


def test_a_nan_step_has_no_interior_points():
    assert watch_points(float("nan"), +1, 0.0, WATCH_INTERVAL) == 0


def test_the_start_of_a_watch_with_a_dwell_as_long_as_the_step_is_not_tested_inside():
    # a window inside such a step is shorter than the dwell: it could not release
    assert watch_points(0.2, +1, 0.2, WATCH_INTERVAL) == 0
    assert watch_points(0.2, +1, 1.0, WATCH_INTERVAL) == 0
    assert (
        watch_points(0.2, +1, 0.19, WATCH_INTERVAL)
        == watch_points(0.2, +1, 0.0, WATCH_INTERVAL)
        == 19
    )


def _one_step_solution():
    """A real ``OdeSolution`` of ``y' = 1`` over [0, 1] in a single RK45 step."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda t, y: [1.0], (0.0, 1.0), [0.0], dense_output=True, first_step=1.0)
    assert len(sol.t) == 2  # one step: its ends are 1 s apart
    return sol.sol


#: a 22.6-ms window inside the step, its edges off the test points (every 0.01 s)
OPENS, CLOSES = 0.4937, 0.5163


def _window_value(t, y):
    """Positive only on (OPENS, CLOSES)."""
    half, mid = 0.5 * (CLOSES - OPENS), 0.5 * (CLOSES + OPENS)
    return half * half - (float(y[0]) - mid) ** 2


def test_the_reference_engine_finds_a_window_inside_one_step():
    from airdropsim.integrate.engines import _crossing_inside_steps

    dense = _one_step_solution()
    t_up = _crossing_inside_steps(dense, _window_value, +1, 0.0, WATCH_INTERVAL, 1.0, False)
    assert t_up == pytest.approx(OPENS, abs=1e-12)
    # the window's end, for a watch of the criteria being lost
    shifted = _crossing_inside_steps(
        dense, lambda t, y: -_window_value(t, y) + 2e-4, -1, 0.0, WATCH_INTERVAL, 1.0, False
    )
    assert shifted is None  # never lost: -(...) + 2e-4 > 0 throughout
    t_down = _crossing_inside_steps(
        dense, lambda t, y: -_window_value(t, y), -1, 0.0, WATCH_INTERVAL, 1.0, False
    )
    assert t_down == pytest.approx(OPENS, abs=1e-12)


def test_the_reference_engine_keeps_the_solvers_own_crossing_and_ignores_one_after_the_stop():
    from airdropsim.integrate.engines import _crossing_inside_steps

    dense = _one_step_solution()
    # the first test point inside the window is 0.50: the part of the step (0.49, 0.50]
    # holds the opening; a solver's own crossing there is the same one, kept as it is
    t_solver = OPENS + 1e-13
    assert (
        _crossing_inside_steps(dense, _window_value, +1, 0.0, WATCH_INTERVAL, t_solver, True)
        is None
    )
    # the same stop time without a crossing of the solver's (a failure, the end): located
    t_found = _crossing_inside_steps(dense, _window_value, +1, 0.0, WATCH_INTERVAL, t_solver, False)
    assert t_found == pytest.approx(OPENS, abs=1e-12)
    # a crossing of the solver's later than the window's part: the window comes first
    t_later = _crossing_inside_steps(dense, _window_value, +1, 0.0, WATCH_INTERVAL, 0.8, True)
    assert t_later == pytest.approx(OPENS, abs=1e-12)
    # the run ended before the window opens
    assert _crossing_inside_steps(dense, _window_value, +1, 0.0, WATCH_INTERVAL, 0.3, False) is None


def test_a_watch_interval_finer_than_the_floor_is_refused_by_name():
    from airdropsim.scenario.load import reference_scenario

    with pytest.raises(Exception, match=r"release\.watch_interval.*0 \(the step ends only\)"):
        reference_scenario(["release.watch_interval=1e-9"])
    assert reference_scenario(["release.watch_interval=0"]).release.watch_interval == 0.0
