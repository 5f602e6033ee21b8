"""The mission plan (``integrate/plans.py``) end to end on the reference vehicle.

* every phase appears, in order, and the UAV reaches level flight above the ground
  (the flight model ``models/flight.py`` after the cut);
* the phase boundaries are the events: line stretch at the line length, full inflation
  at ``t_ls + t_f``, the release criteria met at the start of the release phase, the
  cut ``release.mechanism_delay`` later, the wing latch at the flight model's deployment
  time, level flight by the ``[flight.pullup]`` criteria;
* the pull-up agrees with the flight engineer's own ``analysis.pullup.simulate_pullup``
  from the same cut state (time to level flight within 0.03 s, their 0.02-s sampling
  plus root finding; altitude loss within 0.2 m);
* failure and payload end points; with turbulence the mission still completes.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from airdropsim.analysis.mission import analyse_mission
from airdropsim.analysis.pullup import simulate_pullup
from airdropsim.integrate.mission import run_mission
from airdropsim.report.outputs import write_mission
from airdropsim.results.mission import GROUND_IMPACT, PHASE_CODES, PHASES
from airdropsim.results.trajectory import read_csv
from airdropsim.scenario.load import reference_scenario


@pytest.fixture(scope="module")
def reference():
    s = reference_scenario()
    return s, run_mission(s)


def test_every_phase_appears_in_order_and_level_flight_is_reached(reference):
    s, result = reference
    assert result.outcome == "level_flight"
    assert result.phase_names() == list(PHASES)
    code = result.trajectory["phase"]
    assert np.all(np.diff(code) >= 0)
    assert set(code.astype(int)) == set(range(len(PHASES)))
    level = result.phase("level_flight")
    assert level.start["y"] > s.flight.pullup.min_height
    assert abs(level.start["gamma"]) <= s.flight.pullup.level_gamma + 1e-6  # the event
    assert np.min(result.trajectory["y"]) > 0.0
    # consecutive phases share their boundary time
    for a, b in zip(result.phases[:-1], result.phases[1:], strict=True):
        assert a.t_end == pytest.approx(b.t_start, abs=1e-12)
        assert a.end_event == b.name


def test_phase_boundaries_are_the_events(reference):
    s, result = reference
    ev = result.events
    ls = ev["line_stretch"]
    assert result.phase("inflation").t_start == pytest.approx(ls["t"])
    assert result.phase("inflation").t_end == pytest.approx(ls["t"] + ev["inflation"]["fill_time"])
    assert result.phase("ejection").t_end == pytest.approx(s.mission.pack_release_delay)
    rel = result.phase("release")
    assert rel.t_start == pytest.approx(ev["criteria_met"]["t"])
    assert rel.t_end - rel.t_start == pytest.approx(s.release.mechanism_delay)
    r = s.release
    st = rel.start
    assert abs(st["pitch_deviation"]) <= r.pitch_max + 1e-6
    assert st["vx"] <= r.along_track_speed_max + 1e-6
    assert r.descent_rate_min - 1e-6 <= st["descent_rate"] <= r.descent_rate_max + 1e-6
    # riser force only between line stretch and the cut
    tr = result.trajectory
    loaded = tr["riser_force"] > 1.0
    assert np.all(tr["phase"][loaded] >= PHASE_CODES["inflation"])
    assert np.all(tr["phase"][loaded] <= PHASE_CODES["release"])


def test_pullup_agrees_with_the_flight_models_own_run(reference):
    s, result = reference
    cut = result.events["cut"]["state"]
    theirs = simulate_pullup(
        s, {k: np.asarray(v) if k != "t_release" else v for k, v in cut.items()}
    )
    ours = analyse_mission(result, s).pullup
    assert theirs.success and ours["success"]
    assert ours["time_to_level_flight"] == pytest.approx(theirs.time_to_level, abs=0.03)
    assert ours["altitude_loss"] == pytest.approx(theirs.altitude_loss, abs=0.2)
    assert ours["peak_load_factor"] == pytest.approx(theirs.peak_load_factor, rel=0.02)


def test_files_carry_the_phase_column_and_each_phase_state(reference, tmp_path):
    s, result = reference
    analysis = analyse_mission(result, s).to_dict()
    paths = write_mission(result.trajectory, tmp_path, analysis)
    cols = read_csv(paths["trajectory.csv"])
    assert "phase" in cols
    np.testing.assert_array_equal(cols["phase"], result.trajectory["phase"])
    summary = json.loads(paths["summary.json"].read_text())
    assert [ph["name"] for ph in summary["phases"]] == list(PHASES)
    for ph in summary["phases"]:
        assert {"t", "x", "y", "z", "vx", "vy", "vz", "pitch"} <= set(ph["start_state"])
        assert ph["end_state"]["t"] == pytest.approx(ph["t_end"])
    assert summary["phase_codes"]["0"] == "ejection"
    assert summary["mission_analysis"]["pullup"]["success"] is True
    assert paths["mission.png"].stat().st_size > 50_000


def test_payload_end_point_lands():
    s = reference_scenario(['mission.end_point="ground"'])
    result = run_mission(s, "pointmass")
    assert result.outcome == "landed"
    assert result.phase_names() == ["ejection", "line_stretch", "inflation", "descent"]
    assert result.trajectory["y"][-1] == pytest.approx(0.0, abs=1e-6)


def test_ground_impact_is_a_failure():
    s = reference_scenario(["deployment.altitude=60"])
    result = run_mission(s, "multibody")
    assert result.outcome == GROUND_IMPACT
    assert result.phases[-1].end_event == GROUND_IMPACT
    assert result.trajectory["y"][-1] == pytest.approx(0.0, abs=1e-6)
    rep = analyse_mission(result, s).pullup
    assert rep is None or not rep["success"]


@pytest.mark.parametrize("model", ["rigid", "pointmass"])
def test_the_baselines_fly_the_mission_too(model):
    result = run_mission(reference_scenario(), model)
    assert result.outcome == "level_flight"
    assert result.phase_names() == list(PHASES)


def test_mission_with_turbulence_and_gust_completes():
    s = reference_scenario(
        [
            "wind.speed=3",
            'wind.turbulence="light"',
            "wind.turbulence_seed=3",
            "wind.gust_amplitude=2",
            "wind.gust_start=1",
            "wind.gust_duration=2",
        ]
    )
    a = run_mission(s)
    b = run_mission(s)
    np.testing.assert_array_equal(a.trajectory["x"], b.trajectory["x"])  # seeded
    assert a.outcome in ("level_flight", "no_level_flight", GROUND_IMPACT)
    assert a.phase_names()[:4] == list(PHASES[:4])


@pytest.mark.parametrize(
    "overrides",
    [[], ["wind.speed=5", "wind.from_heading=0", 'wind.turbulence="moderate"']],
    ids=["calm", "turbulent"],
)
def test_compiled_and_scipy_engines_fly_the_same_mission(overrides):
    """The compiled RK45 (default) and solve_ivp take the same steps up to the cut; the
    events are located on different fourth-order dense outputs (scipy's RK45 interpolant vs the
    dopri5 extension), so phase times agree to 1e-3 s and positions to 5 cm (seen: 6e-6 s
    and 0.6 mm on a 54-s turbulent mission); every row count and column is shared."""
    s = reference_scenario(overrides)
    a = run_mission(s, engine="batch")
    b = run_mission(s, engine="scipy")
    assert a.trajectory.summary["engine"] == "batch" and b.trajectory.summary["engine"] == "scipy"
    assert a.outcome == b.outcome and a.phase_names() == b.phase_names()
    for pa, pb in zip(a.phases, b.phases, strict=True):
        assert abs(pa.t_start - pb.t_start) <= 1e-3, pa.name
        assert abs(pa.end["y"] - pb.end["y"]) <= 0.05, pa.name
    ta, tb = a.trajectory, b.trajectory
    assert len(ta) == len(tb)
    for col in ("x", "y", "z", "chute_x", "chute_y", "chute_z"):
        assert np.all(np.isfinite(ta[col])), col
        assert abs(ta[col][-1] - tb[col][-1]) <= 0.05, col
    assert run_mission(s).trajectory.summary["engine"] == "batch"  # auto: both RK45


def test_the_scipy_engine_serves_other_methods():
    s = reference_scenario(['integrator.method="DOP853"'])
    assert run_mission(s).trajectory.summary["engine"] == "scipy"
    with pytest.raises(ValueError, match="RK45 only"):
        run_mission(s, engine="batch")


@pytest.mark.parametrize("engine", ["batch", "scipy"])
def test_both_engines_keep_the_evaluation_budget(engine):
    from airdropsim.integrate.errors import SimulationError

    s = reference_scenario(["integrator.max_rhs_evaluations=1000"])
    with pytest.raises(SimulationError, match="step limit"):
        run_mission(s, engine=engine)


def test_a_dwell_cut_short_by_t_end_is_not_a_release():
    s = reference_scenario(["release.dwell=0.5", "mission.t_end=4.2"])
    for engine in ("batch", "scipy"):
        m = run_mission(s, engine=engine)
        assert m.outcome == "t_end" and "cut" not in m.events, engine
