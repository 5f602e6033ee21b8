"""Monte Carlo samples of the whole mission (end point ``level_flight``).

The compiled batch engine runs every phase of the mission plan with the same
hand-offs and the same compiled event functions as the scipy reference engine.  Tolerances:

* in calm air both take the same RK45 steps (the same tableau, error norm and step
  control; the batch engine is tested step for step against ``solve_ivp`` elsewhere),
  so the line stretch (a smooth distance) agrees to rounding, 1e-9 s; in turbulence the
  compiled steps end on the turbulence samples (``physics/turbulence_table.py``) and
  solve_ivp's do not, so it agrees as the other events, 1e-3 s (1.1e-7 s seen);
* the release and level events are located on each solver's own fourth-order dense
  output (scipy's RK45 interpolant vs the dopri5 continuous extension), and the
  release margin is a min() of criteria that the turbulence makes cross zero at a
  shallow slope: 1.2e-4 s seen (1e-15 s in calm air), so 1e-3 s and 2 cm at release
  and cut;
* after the cut the two engines' level-flight points differ by the release difference
  carried through the pull-up and by their own level-flight events: 0.2 mm (calm) and
  7.5 mm (moderate turbulence) at rtol = atol = 1e-6, measured when the scipy engine
  still carried the drifting canopy in the UAV's system (it is a segment of its own
  now, ``integrate/mission.py``), so 5 cm;
* the pull-up extremes come from the step ends (batch monitors) and from the output
  rows (``pullup_report``), two samplings of the same curves: the peak load factor
  agreed to 2e-4 relative, the largest angle of attack to 0.015 deg, the lowest height
  to 1.5 mm; so 1 %, 0.1 deg and 5 cm.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from airdropsim.analysis import montecarlo as mc
from airdropsim.integrate import batch
from airdropsim.integrate.events import EVENT_CRITERIA, EVENT_LINE_STRETCH
from airdropsim.integrate.handoffs import ejection_state, free_uav_params, line_stretch_state
from airdropsim.integrate.mission import run_mission
from airdropsim.models import criteria
from airdropsim.models import layout as L
from airdropsim.models.air import environment
from airdropsim.models.params import pack_params
from airdropsim.physics.rotation import quat_to_dcm
from airdropsim.results.campaign import read_samples_csv
from airdropsim.scenario.load import reference_scenario
from tests.reference.png import assert_png

from .test_montecarlo import assert_one_line_error, run_cli

EXACT_T = 1e-9  # s: line stretch, same steps (module docstring)
EVENT_T = 1e-3  # s: events on different dense outputs
EVENT_POINT = 0.02  # m
LEVEL_POINT = 0.05  # m: the flight phases' steps differ
LEVEL_TIME = 1e-3  # s

TURBULENT = [  # a headwind: a crosswind above 1 m/s breaks the release criteria
    "wind.speed=5",
    "wind.from_heading=0",
    'wind.turbulence="moderate"',
    "wind.turbulence_seed=3",
]


def _batch(scenarios, model="multibody"):
    """Mission samples on the compiled engine."""
    return mc.simulate_samples(list(scenarios), model, "batch", "level_flight")


def _scipy(s, model="multibody"):
    """A mission sample on the solve_ivp reference engine."""
    return mc.simulate_samples([s], model, "scipy", "level_flight")[0]


def _compare(a, b, line_stretch_tol=EXACT_T):
    assert a["status"] == b["status"] == "ok", (a["status"], b["status"])
    assert abs(a["line_stretch_t"] - b["line_stretch_t"]) <= line_stretch_tol
    for key in ("release_t", "cut_t"):
        assert abs(a[key] - b[key]) <= EVENT_T, (key, a[key], b[key])
    for key in ("release_x", "release_y", "release_z", "cut_x", "cut_y", "cut_z"):
        assert abs(a[key] - b[key]) <= EVENT_POINT, (key, a[key], b[key])
    d = math.dist(
        (a["level_x"], a["level_y"], a["level_z"]), (b["level_x"], b["level_y"], b["level_z"])
    )
    assert d <= LEVEL_POINT, d
    assert abs(a["level_t"] - b["level_t"]) <= LEVEL_TIME
    assert a["pullup_peak_load_factor"] == pytest.approx(b["pullup_peak_load_factor"], rel=0.01)
    assert abs(a["pullup_max_alpha"] - b["pullup_max_alpha"]) <= 0.1
    assert abs(a["pullup_min_height"] - b["pullup_min_height"]) <= LEVEL_POINT
    assert abs(a["altitude_loss"] - b["altitude_loss"]) <= LEVEL_POINT


@pytest.mark.parametrize("overrides", [[], TURBULENT], ids=["calm", "turbulent"])
def test_batch_mission_matches_run_mission(overrides):
    s = reference_scenario(overrides)
    a = _batch([s])[0]
    b = _scipy(s)
    # in turbulence the compiled steps end on the turbulence samples and solve_ivp's do
    # not, so the two take different steps: the line stretch agrees as the other events
    _compare(a, b, EVENT_T if overrides else EXACT_T)
    # the end point is the level-flight point; it lies ahead of the cut, lower
    assert (a["end_x"], a["end_z"]) == (a["level_x"], a["level_z"])
    assert a["level_x"] > a["cut_x"] and 0 < a["level_y"] < a["cut_y"]
    assert a["altitude_loss"] == pytest.approx(a["cut_y"] - a["pullup_min_height"])
    assert a["pullup_min_height"] <= a["level_y"] + 1e-9
    assert 1.0 < a["pullup_peak_load_factor"] <= s.flight.pullup.load_factor_limit
    # and it is the first row of run_mission's level-flight phase
    m = run_mission(s, engine="scipy")
    lv = m.phase("level_flight")
    assert abs(lv.start["x"] - b["level_x"]) < 1e-12 and m.outcome == "level_flight"


def test_samples_of_a_batch_do_not_interact():
    base = reference_scenario()
    others = [reference_scenario([f"uav.mass={m}"]) for m in (5.2, 6.0)]
    alone = _batch([base])[0]
    together = _batch([others[0], base, others[1]])[1]
    for key in ("release_t", "cut_t", "level_t", "level_x", "level_y", "level_z"):
        assert alone[key] == together[key], key  # to the bit


def test_release_event_is_located_at_the_analytic_time():
    """Point mass in vacuum: the descent rate reaches 20 m/s at t = (20 - v0) / g."""
    s = reference_scenario(['atmosphere.model="vacuum"'])
    p = pack_params(s)
    y0 = np.zeros(L.POINTMASS_STATE_SIZE)
    y0[L.M_R + 1] = 2000.0
    y0[L.M_V] = 10.0
    y0[L.M_V + 1] = -3.0
    # only the descent-rate floor binds
    ev = criteria.release_set(180.0, 0.0, 1e3, 1e3, 20.0, 1e3, False, 0.0)
    r = batch.integrate_batch(
        "pointmass", y0[None], p, environment(s, 60.0), 0.0, 60.0,
        event=EVENT_CRITERIA, event_direction=1, criteria_rows=ev,
    )  # fmt: skip
    g = p[L.P_GRAVITY]
    assert r.status[0] == batch.STATUS_EVENT
    assert r.t_final[0] == pytest.approx((20.0 - 3.0) / g, abs=1e-10)
    assert -r.y_final[0, L.M_V + 1] == pytest.approx(20.0, abs=1e-9)
    # the opposite direction ignores the upward crossing: the fall runs to the ground
    down = batch.integrate_batch(
        "pointmass", y0[None], p, environment(s, 60.0), 0.0, 60.0,
        event=EVENT_CRITERIA, event_direction=-1, criteria_rows=ev,
    )  # fmt: skip
    assert down.status[0] == batch.STATUS_GROUND


def test_line_stretch_event_is_located_where_the_lines_come_taut():
    s = reference_scenario()
    p = pack_params(s)
    p_stowed = free_uav_params(p, pack_mass=p[L.P_M_CHUTE])
    p_free = free_uav_params(p)
    ej = batch.integrate_batch(
        "rigid", ejection_state(s, p_stowed)[None], p_stowed, environment(s, 60.0), 0.0,
        s.mission.pack_release_delay,
    )  # fmt: skip
    y0 = line_stretch_state(s, ej.y_final[0], p_stowed, p_free)
    r = batch.integrate_batch(
        "pack", y0[None], p_free, environment(s, 60.0), ej.t_final, ej.t_final + 60.0,
        event=EVENT_LINE_STRETCH, event_direction=1,
    )  # fmt: skip
    assert r.status[0] == batch.STATUS_EVENT
    y = r.y_final[0]
    c = np.empty((3, 3))
    quat_to_dcm(y[L.R_Q : L.R_Q + 4], c)
    joint = y[L.R_R_CM : L.R_R_CM + 3] + (p_free[L.P_RB_X_UAV] - p_free[L.P_L_JOINT]) * c[:, 0]
    distance = np.linalg.norm(y[L.PK_R : L.PK_R + 3] - joint)
    assert distance == pytest.approx(p[L.P_L_ADDED], abs=1e-9)  # Brent to ~1e-12 s
    assert abs(r.t_final[0] - run_mission(s).events["line_stretch"]["t"]) <= EXACT_T


@pytest.mark.parametrize(
    "overrides, category",
    [
        (["deployment.altitude=60"], "ground_impact"),  # released, crashes in the pull-up
        (["deployment.altitude=25"], "no_release"),  # the ground before the criteria hold
        (["flight.pullup.duration=1.5"], "no_level_flight"),
        (["flight.pullup.min_height=420"], "pullup_limit"),  # bottoms out near 400 m
        # mission.t_end first: before line stretch, in the release dwell, in the level one
        (["mission.t_end=0.25"], "numerical"),
        (["release.dwell=0.5", "mission.t_end=4.2"], "no_release"),
        (["release.dwell=0.5", "mission.t_end=9.95"], "no_level_flight"),
        (["flight.pullup.duration=0.1"], "no_level_flight"),  # ends before the latch
        (["integrator.max_rhs_evaluations=1500"], "numerical"),  # the mission's budget
    ],
    ids=[
        "crash-in-pull-up",
        "ground-before-release",
        "short-pull-up",
        "below-safe-height",
        "t-end-before-line-stretch",
        "t-end-in-release-dwell",
        "t-end-in-level-dwell",
        "horizon-before-latch",
        "evaluation-budget",
    ],
)
def test_failures_agree_between_engines(overrides, category):
    s = reference_scenario(overrides)
    a = _batch([s])[0]
    b = _scipy(s)
    assert a["failure"] == b["failure"] == category, (a["status"], b["status"])
    if category != "numerical":  # (the two budgets word their step limits differently)
        assert a["status"] == b["status"]  # the same phase and time (4 digits)


def test_mission_campaign_is_reproducible_across_workers(tmp_path):
    s = reference_scenario()
    camp = mc.Campaign(s, 5, end_point="level_flight", chunk_size=4)
    one = mc.run_campaign(camp, 10, tmp_path / "one", workers=1)
    mc.run_campaign(
        mc.Campaign(s, 5, end_point="level_flight", chunk_size=3), 10, tmp_path / "two", workers=2
    )
    assert (tmp_path / "one" / "samples.csv").read_bytes() == (
        tmp_path / "two" / "samples.csv"
    ).read_bytes()
    sm = one.result.summary
    assert sm["end_point"] == "level_flight"
    cols = one.result.columns
    ok = cols["status"] == "ok"
    assert ok.sum() >= 8
    assert np.array_equal(cols["end_x"][ok], cols["level_x"][ok])
    assert np.all(cols["level_y"][ok] > 0)
    assert "level-flight point" in sm["success_definition"]
    pu = sm["pullup"]
    assert pu["samples"] == ok.sum()  # no pull-up limit broken here
    loss = cols["altitude_loss"][ok]
    assert pu["altitude_loss"]["max"] == loss.max() and pu["altitude_loss"]["min"] == loss.min()
    assert pu["altitude_loss"]["median"] == pytest.approx(np.median(loss), rel=1e-12)
    assert 1.0 < pu["peak_load_factor"]["median"] <= s.flight.pullup.load_factor_limit


def test_mission_campaign_cli_and_simulate_sample_reproduce_a_row(tmp_path):
    out = tmp_path / "mc"
    proc = run_cli(
        "montecarlo", "--samples", "6", "--chunk-size", "3", "--end-point", "level_flight",
        "--seed", "4", "--workers", "1", "--out", str(out),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "level-flight point" in proc.stdout and "pull-up (" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_point"] == "level_flight" and summary["samples"] == 6
    assert_png(out / "dispersion.png")
    # simulate --sample K --mission: the row to the bit, and the sample's mission files
    cols = read_samples_csv(out / "samples.csv")
    k = int(np.flatnonzero(cols["status"] == "ok")[-1])
    one = tmp_path / "one"
    proc = run_cli("simulate", "--sample", str(k), "--seed", "4", "--mission", "--out", str(one))
    assert proc.returncode == 0, proc.stderr
    row = json.loads((one / "sample.json").read_text())
    for key in ("release_t", "cut_t", "level_t", "level_x", "level_y", "level_z", "end_x"):
        assert row[key] == cols[key][k], key
    assert f"level_x = {row['level_x']!r}" in proc.stdout
    phases = np.genfromtxt(one / "trajectory.csv", delimiter=",", names=True)["phase"]
    assert phases.max() == 7  # the sample's own mission reached level flight


def test_unknown_end_point_is_one_line_error(tmp_path):
    proc = run_cli("montecarlo", "--samples", "2", "--end-point", "cruise", "--out", str(tmp_path))
    assert_one_line_error(proc, "--end-point")


def test_each_sample_flies_its_own_turbulence(tmp_path):
    """independent() turbulence seeds: the samples differ only by their gusts."""
    from airdropsim.scenario.load import validate

    data = reference_scenario(TURBULENT).to_dict()
    data["dispersion"] = {"wind.turbulence_seed": "independent()"}
    camp = mc.Campaign(validate(data), 9, end_point="level_flight", chunk_size=2)
    cols = mc.run_campaign(camp, 4, tmp_path, workers=1).result.columns
    seeds = cols["wind.turbulence_seed"]
    assert len(set(seeds)) == 4 and np.all(seeds == np.floor(seeds))
    released = np.isfinite(cols["release_t"])
    assert released.sum() >= 2 and len(set(cols["release_t"][released])) == released.sum()
    # and sample k replays alone with its own seed (to the bit)
    k = int(np.flatnonzero(released)[0])
    alone = _batch(
        [reference_scenario([*TURBULENT[:-1], f"wind.turbulence_seed={int(seeds[k])}"])]
    )[0]
    assert alone["release_t"] == cols["release_t"][k]


@pytest.mark.parametrize("model", ["rigid", "pointmass"])
def test_the_baselines_fly_mission_samples_too(model):
    s = reference_scenario()
    _compare(_batch([s], model)[0], _scipy(s, model))


def test_a_payload_scenario_has_no_level_flight_end_point():
    s = reference_scenario(['mission.end_point="ground"'])
    with pytest.raises(mc.CampaignError, match="mission.end_point"):
        mc.Campaign(s, 1, end_point="level_flight")
