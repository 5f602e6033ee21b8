"""The externally computed inflated state: ``scenario.mission.load_inflated_state``.

A file that encodes the scenario's own ejection state must reproduce the plain descent
(same model, same t0): the loader, the state mapping (UAV attitude chart, canopy
position, rates) and ``simulate(y0=, t0=)`` together.  Bad files give one-line
``ScenarioError`` messages naming the file and the field.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from airdropsim.integrate.handoffs import initial_state_from_inflated
from airdropsim.integrate.mission import run_mission
from airdropsim.integrate.simulate import descent_from_inflated_state, simulate
from airdropsim.models import layout as L
from airdropsim.models import multibody
from airdropsim.models.params import pack_params
from airdropsim.models.work import new_work
from airdropsim.scenario.inflated_state import load_inflated_state
from airdropsim.scenario.load import ScenarioError, reference_scenario

T0 = 0.25


def _reference_state(pitch=-30.0, chute_pitch=20.0):
    """JSON dict of a multibody state built from the scenario's ejection keys."""
    s = reference_scenario([f"deployment.pitch={pitch}", f"deployment.chute_pitch={chute_pitch}"])
    p = pack_params(s)
    y = s_model_initial(s, p)
    c_nb, c_nc, coords, v_uav, w_b, w_c, r_joint, r_can, v_can = multibody.kinematics(
        y, p, new_work()
    )
    chute = y[L.S_R_UAV : L.S_R_UAV + 3] + r_joint + r_can
    data = {
        "t": T0,
        "uav": {
            "position": y[L.S_R_UAV : L.S_R_UAV + 3].tolist(),
            "velocity": v_uav.tolist(),
            "attitude": [pitch, 0.0, 0.0],
            "angular_rate": [0.0, 0.0, 0.0],
        },
        "chute": {"position": chute.tolist(), "angular_rate": [0.0, 0.0, 0.0]},
        "modes": {
            "q": y[L.S_MODE_Q : L.S_MODE_Q + 6].tolist(),
            "qdot": [0.0] * 6,
        },
    }
    return s, p, y, data


def s_model_initial(s, p):
    from airdropsim.models.registry import get_model

    return get_model("multibody").initial_state(s, p)


def test_json_state_maps_back_to_the_same_multibody_state(tmp_path):
    s, p, y, data = _reference_state()
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    st = load_inflated_state(path)
    y2 = initial_state_from_inflated(s, "multibody", st, p)
    # the chute quaternion may differ by a roll about the chute axis only: compare frames
    c_nb, c_nc, *_ = multibody.kinematics(y, p, new_work())
    d_nb, d_nc, *_ = multibody.kinematics(y2, p, new_work())
    np.testing.assert_allclose(d_nb, c_nb, atol=1e-12)
    np.testing.assert_allclose(d_nc[:, 0], c_nc[:, 0], atol=1e-12)
    np.testing.assert_allclose(y2[L.S_R_UAV : L.S_R_UAV + 3], y[L.S_R_UAV : L.S_R_UAV + 3])
    np.testing.assert_allclose(
        y2[L.S_SPEEDS : L.S_SPEEDS + 10], y[L.S_SPEEDS : L.S_SPEEDS + 10], atol=1e-12
    )


def test_descent_from_the_file_equals_the_plain_descent(tmp_path):
    s, p, y, data = _reference_state(pitch=0.0, chute_pitch=0.0)
    data["t"] = 0.0
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    s_file = reference_scenario([f'inflation.external_state="{path}"'])
    a = simulate(s, "multibody")
    b = descent_from_inflated_state(s_file, "multibody")
    assert b.summary["initial_state_file"] == str(path)
    for col in ("x", "y", "z", "vx", "vy", "pitch"):
        np.testing.assert_allclose(b[col], a[col], rtol=1e-9, atol=1e-7)


def test_csv_time_history_hands_over_its_last_row(tmp_path):
    s, p, y, data = _reference_state()
    u = data["uav"]
    header = (
        "t,uav_x,uav_y,uav_z,uav_vx,uav_vy,uav_vz,uav_pitch,uav_yaw,uav_roll,"
        "uav_wx,uav_wy,uav_wz,chute_x,chute_y,chute_z"
    )
    row = [data["t"], *u["position"], *u["velocity"], *u["attitude"], *u["angular_rate"]]
    row += data["chute"]["position"]
    early = [0.0] * len(row)
    early[2] = 999.0
    text = "# exported by an inflation code\n" + header + "\n"
    text += ",".join(map(str, early)) + "\n" + ",".join(map(repr, row)) + "\n"
    path = tmp_path / "state.csv"
    path.write_text(text)
    st = load_inflated_state(path)
    assert st.t == T0
    np.testing.assert_allclose(st.uav_position, u["position"])
    assert st.modal_q is None and st.chute_angular_rate is None
    y2 = initial_state_from_inflated(s, "multibody", st, p)
    np.testing.assert_allclose(y2[L.S_R_UAV : L.S_R_UAV + 3], y[L.S_R_UAV : L.S_R_UAV + 3])


def test_mission_starts_its_descent_from_the_file(tmp_path):
    s, p, y, data = _reference_state()
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    s_file = reference_scenario([f'inflation.external_state="{path}"'])
    result = run_mission(s_file, "multibody")
    assert result.phase_names()[0] == "descent"
    assert result.trajectory["t"][0] == T0
    assert result.events["initial_state_file"] == str(path)


@pytest.mark.parametrize(
    ("content", "suffix", "fragment"),
    [
        ("{", ".json", "malformed JSON"),
        ("[1, 2]", ".json", "JSON object"),
        ('{"uav": {"position": [0, 1, 0]}}', ".json", "uav.velocity: missing"),
        (
            '{"uav": {"position": [0, 1], "velocity": [0,0,0], "attitude": [0,0,0], '
            '"angular_rate": [0,0,0]}}',
            ".json",
            "uav.position: expected a list of 3 numbers",
        ),
        (
            '{"uav": {"position": [0, 1, "a"], "velocity": [0,0,0], "attitude": [0,0,0], '
            '"angular_rate": [0,0,0]}}',
            ".json",
            "uav.position[2]: expected a number",
        ),
        ('{"uav": {}, "wind": 3}', ".json", "state.wind: unknown key"),
        ("t,uav_x\n0,1\n", ".csv", "missing column 'uav_y'"),
        ("t,foo\n0,1\n", ".csv", "column 'foo': unknown"),
        ("t\n", ".csv", "header row and at least one data row"),
        ("x", ".txt", "expected .json or .csv"),
    ],
)
def test_bad_files_give_one_line_errors(tmp_path, content, suffix, fragment):
    path = tmp_path / f"state{suffix}"
    path.write_text(content)
    with pytest.raises(ScenarioError) as err:
        load_inflated_state(path)
    message = str(err.value)
    assert fragment in message and "\n" not in message and str(path) in message


def test_missing_file_and_inconsistent_canopy(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_inflated_state(tmp_path / "nope.json")
    s, p, y, data = _reference_state()
    data["chute"]["position"][1] += 3.0
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioError, match="from the riser joint"):
        initial_state_from_inflated(s, "multibody", load_inflated_state(path), p)


def test_rigid_and_point_mass_take_the_uav_state(tmp_path):
    s, p, y, data = _reference_state()
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    st = load_inflated_state(path)
    y_pm = initial_state_from_inflated(s, "pointmass", st, p)
    np.testing.assert_allclose(y_pm[L.M_V : L.M_V + 3], data["uav"]["velocity"])
    y_rb = initial_state_from_inflated(s, "rigid", st, p)
    assert math.isclose(np.linalg.norm(y_rb[L.R_Q : L.R_Q + 4]), 1.0)
