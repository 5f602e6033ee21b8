"""Canopy stage changes as events of the phase plans, on both engines.

A staged scenario (``[[parachute.stages]]``) flies its stages one after another: each
trigger is an event of the plan, the parameter vector switches to the stage's and its
filling starts there.  The point-mass model keeps these runs short; the stage logic is
the runner's and the same for every model (the multibody is in
``tests/acceptance/test_stage_descent.py``).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from airdropsim.integrate.mission import run_mission
from airdropsim.integrate.simulate import simulate
from airdropsim.models import layout as L
from airdropsim.models.stages import stage_params
from airdropsim.scenario.load import validate
from airdropsim.scenario.schema import Scenario

DROGUE = {"name": "drogue", "drag_area": 0.4378, "fill_time": 1.0}
REEFED = {"name": "main reefed", "trigger": "time", "trigger_value": 6.0, "drag_area": 1.0}
DISREEF = {"name": "main", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 3.0}
LOW = {"name": "reserve", "trigger": "height", "trigger_value": 150.0, "drag_area": 4.0}


def staged(*stages, **sections):
    d = Scenario().to_dict()
    d["parachute"]["stages"] = [dict(s) for s in stages]
    d["deployment"]["altitude"] = 400.0
    d["integrator"]["t_end"] = 200.0
    for section, values in sections.items():
        d[section].update(values)
    return validate(d)


def test_stage_events_fire_in_list_order_with_their_triggers():
    s = staged(DROGUE, REEFED, DISREEF, LOW)
    traj = simulate(s, "pointmass", engine="scipy")
    st = traj.summary["stages"]
    assert [r["name"] for r in st] == ["drogue", "main reefed", "main", "reserve"]
    t = [r["t"] for r in st]
    assert t == sorted(t) and len(set(t)) == 4
    # time after the start (the descent's line stretch), disreef after the stage before:
    # both are segment ends, so exact to rounding
    assert t[1] == pytest.approx(6.0, abs=1e-12)
    assert t[2] == pytest.approx(t[1] + 3.0, abs=1e-12)
    # the height trigger is located on the dense output (Brent, 1e-12 s): the height
    # there is the trigger value within 1e-12 s x 15 m/s, and on the side where it holds
    assert 150.0 - 1e-9 <= st[3]["height"] <= 150.0
    # each stage flies its own drag area after its event: the last row's parameters
    p_last = stage_params(s, 3)
    assert traj.summary["analytic_descent_rate_at_end"] == pytest.approx(
        np.sqrt(
            2
            * p_last[L.P_M_TOTAL]
            * p_last[L.P_GRAVITY]
            / (1.225 * (4.0 + p_last[L.P_UAV_CA] * np.pi * p_last[L.P_UAV_DIAMETER] ** 2 / 4))
        ),
        rel=0.01,  # ISA density at the ground vs 1.225: the ground is at 0 m, rel 1e-4
    )


def test_one_stage_list_is_the_single_canopy_to_the_bit():
    plain = staged()
    one = staged({})
    for model in ("pointmass", "multibody"):
        a = run_mission(plain, model, engine="batch").trajectory
        b = run_mission(one, model, engine="batch").trajectory
        for k in a.columns:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    a = simulate(
        plain.model_copy(update={"integrator": plain.integrator.model_copy(update={"t_end": 5.0})}),
        "multibody",
    )
    b = simulate(
        one.model_copy(update={"integrator": one.integrator.model_copy(update={"t_end": 5.0})}),
        "multibody",
    )
    for k in a.columns:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("end_point", ["ground", "level_flight"])
def test_both_engines_agree_on_the_stage_event_times(end_point):
    s = staged(
        {"name": "drogue", "drag_area": 0.4378},
        {"name": "main", "trigger": "descent_rate", "trigger_value": 16.0, "drag_area": 2.0},
        dict(LOW, trigger_value=200.0, drag_area=3.0),
        mission={"end_point": end_point},
    )
    runs = {e: run_mission(s, "pointmass", engine=e) for e in ("scipy", "batch")}
    stages = {e: r.events["stages"] for e, r in runs.items()}
    assert [r["name"] for r in stages["batch"]] == ["drogue", "main", "reserve"]
    # Up to the cut both engines take the same RK45 steps to rounding and locate the
    # events on their own dense outputs by Brent's method (1e-12 s): 1e-9 s leaves a
    # factor of 1000 for the rounding of a 30 s flight's steps
    for a, b in zip(stages["scipy"], stages["batch"], strict=True):
        assert a["t"] == pytest.approx(b["t"], abs=1e-9)
        assert a["height"] == pytest.approx(b["height"], abs=1e-7)  # 1e-9 s x 20 m/s x 5
    # the mission summary reports each stage's peak opening force against Pflanz
    from airdropsim.analysis.mission import analyse_mission

    rows = analyse_mission(runs["batch"], s).to_dict()["stages"]
    assert [r["stage"] for r in rows] == ["drogue", "main", "reserve"]
    for r in rows:
        assert r["peak_opening_force"] > 0 and r["pflanz_force"] > 0


def test_a_stage_trigger_out_of_order_is_one_line_and_exit_2(tmp_path):
    toml = tmp_path / "bad.toml"
    toml.write_text(
        "[[parachute.stages]]\nname = 'drogue'\ndrag_area = 0.4\n"
        "[[parachute.stages]]\ntrigger = 'height'\ntrigger_value = 100.0\ndrag_area = 2.0\n"
        "[[parachute.stages]]\ntrigger = 'height'\ntrigger_value = 200.0\ndrag_area = 3.0\n"
    )
    r = subprocess.run(
        [sys.executable, "-m", "airdropsim.cli.main", "simulate", str(toml), "--out",
         str(tmp_path / "out")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 2
    err = r.stderr.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "parachute.stages" in err and "stages[2] is out of order" in err


def test_a_dispersed_stage_drag_area_sets_each_samples_descent_rate():
    """``parachute.stages[1].drag_area`` dispersed (sd 12 %): each campaign sample flies
    its own full canopy, so its descent rate at the release is its own terminal velocity
    sqrt(2 m g / (rho C_D S)) under the drawn area.  Tolerance 4 %: the criteria release
    while the system still settles (1-2.5 % above terminal here), against a spread of the
    terminal velocities of about +-15 % over the draws; if the samples all flew the
    nominal stage, the drawn areas would miss their descent rates by up to that much."""
    from airdropsim.analysis.montecarlo.chunks import sample_scenarios
    from airdropsim.analysis.montecarlo.samples import simulate_samples
    from airdropsim.models import pointmass
    from airdropsim.physics.atmosphere import isa_density

    d = Scenario().to_dict()
    d["parachute"]["stages"] = [
        {"name": "reefed", "drag_area": 0.3},
        {"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676},
    ]
    d["dispersion"] = {"parachute.stages[1].drag_area": "normal(sd=0.08)"}
    draws, scenarios, reasons = sample_scenarios(validate(d), 5, range(16))
    assert not any(reasons)
    rows = simulate_samples(scenarios, end_point="folded_fall", threads=1)
    terminal = []
    for s, row, drawn in zip(scenarios, rows, draws, strict=True):
        assert s.parachute.stages[1].drag_area == drawn[0]
        p = stage_params(s, 1)
        rho = float(isa_density(row["release_y"] + s.atmosphere.ground_elevation))
        v = np.sqrt(2.0 * p[L.P_M_TOTAL] * p[L.P_GRAVITY] / (rho * pointmass.drag_area(p)))
        assert row["release_descent_rate"] == pytest.approx(v, rel=0.04), (drawn, row)
        terminal.append(v)
    assert max(terminal) / min(terminal) > 1.2  # the draws reached the physics
