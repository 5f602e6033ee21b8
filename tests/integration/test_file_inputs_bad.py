"""Bad input files: one line on stderr naming the file and the rule, no traceback.

Bad input exits 2; a numerical failure (a fit whose statistics overflow) exits 3 with
its cause; nothing is written from bad data.  Every input is made here, in ``tmp_path``:
an output folder's damaged ``trajectory.csv`` (``airdropsim report``), fit data with an
overflowing load (``fit-aero``), unreadable GRIB files and a CSV wind profile with
impossible winds (``wind.profile``), and externally computed inflated states that no
UAV under a canopy can be in (``inflation.external_state``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

CLI = [sys.executable, "-m", "airdropsim.cli.main"]
DATA = Path(__file__).resolve().parents[1] / "data"


def run(*args, cwd=None):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=900)


def one_line_error(proc, code: int, *fragments: str) -> str:
    """The single stderr line of a failed command, checked: exit ``code``, no traceback,
    every fragment in it."""
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


# ----------------------------------------------------------------- report DIR (1, 2)


def write_output_folder(folder: Path, n: int = 41) -> Path:
    """A simulate output folder written by the project's own writers (a steady descent)."""
    from airdropsim.results.trajectory import COLUMNS, Trajectory

    t = np.linspace(0.0, 10.0, n)
    cols = {name: np.zeros(n) for name in COLUMNS}
    cols.update(t=t, x=3.0 * t, y=150.0 - 12.0 * t, vx=np.full(n, 3.0), vy=np.full(n, -12.0))
    cols["descent_rate"] = np.full(n, 12.0)
    folder.mkdir(parents=True, exist_ok=True)
    traj = Trajectory("pointmass", cols, {"model": "pointmass", "stop": "ground"})
    traj.write_csv(folder / "trajectory.csv")
    traj.write_summary(folder / "summary.json")
    return folder


def test_report_rebuilds_a_sound_folder(tmp_path):
    folder = write_output_folder(tmp_path / "run")
    proc = run("report", str(folder))
    assert proc.returncode == 0, proc.stderr
    assert (folder / "report.html").is_file()


def test_report_on_a_trajectory_of_random_bytes_names_the_file(tmp_path):
    folder = write_output_folder(tmp_path / "run")
    rng = np.random.default_rng(1)
    # not UTF-8: a continuation byte first, then random bytes
    (folder / "trajectory.csv").write_bytes(b"\xd1\xff" + rng.bytes(2000))
    line = one_line_error(run("report", str(folder)), 2, "trajectory.csv", "not a readable CSV")
    assert str(folder) in line
    assert not (folder / "report.html").exists()


def test_report_refuses_a_trajectory_cut_mid_row(tmp_path):
    folder = write_output_folder(tmp_path / "run")
    path = folder / "trajectory.csv"
    text = path.read_text()
    lines = text.splitlines()
    cut = len("\n".join(lines[:16])) + 1 + len(lines[16]) // 2  # mid line 17
    path.write_text(text[:cut])
    n_fields = lines[16][: len(lines[16]) // 2].count(",") + 1
    one_line_error(run("report", str(folder)), 2, "trajectory.csv", "line 17", f"{n_fields} fields")
    assert not (folder / "report.html").exists()


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf", "", "abc"])
def test_report_refuses_a_non_finite_trajectory_cell(tmp_path, cell):
    folder = write_output_folder(tmp_path / "run")
    path = folder / "trajectory.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    row = lines[5].split(",")
    row[header.index("y")] = cell
    lines[5] = ",".join(row)
    path.write_text("\n".join(lines) + "\n")
    one_line_error(
        run("report", str(folder)), 2, "trajectory.csv", "line 6", "column 'y'", "finite"
    )
    assert not (folder / "report.html").exists()


def test_files_that_may_hold_empty_or_nan_cells_are_still_read(tmp_path):
    """samples.csv (empty cells of a failed sample), predictions.csv (NaN before its
    window fills) and sweep.csv keep their cells as text; only ragged rows are refused."""
    from airdropsim.report.html.folder import NotAnOutputFolder, read_csv_columns

    samples = tmp_path / "samples.csv"
    samples.write_text("index,status,x\n0,ok,1.5\n1,failed,\n")
    assert read_csv_columns(samples)["x"] == ["1.5", ""]
    predictions = tmp_path / "predictions.csv"
    predictions.write_text("t,drag_area_measured\n0.0,nan\n0.5,0.61\n")
    assert read_csv_columns(predictions)["drag_area_measured"] == ["nan", "0.61"]
    samples.write_text("index,status,x\n0,ok,1.5\n1,failed\n")
    with pytest.raises(NotAnOutputFolder, match=r"samples\.csv: line 3: 2 fields"):
        read_csv_columns(samples)


# ----------------------------------------------------------------------- fit-aero (3)


def fit_columns(n: int = 40, seed: int = 3) -> dict[str, np.ndarray]:
    """Canopy loads of a drag and normal-force law with noise (chute axes, SI)."""
    rng = np.random.default_rng(seed)
    v = np.column_stack([rng.uniform(8, 12, n), rng.normal(0, 2, n), rng.normal(0, 2, n)])
    rho = np.full(n, 1.2)
    speed = np.linalg.norm(v, axis=1)
    qs = 0.5 * rho * speed**2 * math.pi * 1.0**2 / 4
    vhat = v / speed[:, None]
    return {
        "vrel_x": v[:, 0],
        "vrel_y": v[:, 1],
        "vrel_z": v[:, 2],
        "rho": rho,
        "fx": -0.8 * qs * vhat[:, 0] + rng.normal(0, 0.5, n),
        "fy": -0.9 * qs * vhat[:, 1] + rng.normal(0, 0.5, n),
        "fz": -0.9 * qs * vhat[:, 2] + rng.normal(0, 0.5, n),
        "my": -0.05 * qs * vhat[:, 2] + rng.normal(0, 0.05, n),
        "mz": 0.05 * qs * vhat[:, 1] + rng.normal(0, 0.05, n),
    }


UNITS = {"vrel": "m/s", "rho": "kg/m^3", "f": "N", "m": "N m"}


def write_fit_csv(path: Path, cols: dict[str, np.ndarray]) -> Path:
    names = list(cols)

    def unit(name: str) -> str:
        return next(u for k, u in UNITS.items() if name.startswith(k))

    rows = [",".join(f"{c} [{unit(c)}]" for c in names)]
    for i in range(len(cols[names[0]])):
        rows.append(",".join(repr(float(cols[c][i])) for c in names))
    path.write_text("\n".join(rows) + "\n")
    return path


def test_fit_aero_with_an_overflowing_load_fails_in_one_line_and_writes_nothing(tmp_path):
    cols = fit_columns()
    cols["fx"][3] = 1e308
    data = write_fit_csv(tmp_path / "huge.csv", cols)
    out = tmp_path / "fit"
    line = one_line_error(
        run("fit-aero", str(data), "--out", str(out)), 3, "fit failed", "huge.csv", "sample 3"
    )
    assert "fx = 1e+308" in line
    assert not out.exists() or not any(out.iterdir())


def test_fit_aero_on_sound_data_still_writes_its_files(tmp_path):
    data = write_fit_csv(tmp_path / "good.csv", fit_columns())
    out = tmp_path / "fit"
    proc = run("fit-aero", str(data), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    fit = json.loads((out / "aero_fit.json").read_text())
    assert all(c["ci95"] is not None for c in fit["coefficients"] if c["identifiable"])
    assert (out / "aero_fit.toml").is_file()


def test_toml_fragment_of_a_coefficient_without_interval():
    from airdropsim.analysis.aero_fit import aero_data_from_columns, fit_aero, fit_toml_fragment

    fit = fit_aero(aero_data_from_columns(fit_columns(), "synthetic"))
    j = next(i for i, c in enumerate(fit.coefficients) if c.identifiable and not c.fixed)
    fit.coefficients[j] = dataclasses.replace(fit.coefficients[j], stderr=None, ci95=None)
    text = fit_toml_fragment(fit)
    assert f"{fit.coefficients[j].name} = " in text and "no standard error" in text


def test_fit_aero_refuses_overflow_before_any_statistic():
    from airdropsim.analysis.aero_fit import FitFailed, aero_data_from_columns, fit_aero

    cols = fit_columns()
    cols["my"][7] = -1e200
    with pytest.raises(FitFailed, match=r"moment fit.*sample 7 .*measured my = -1e\+200"):
        fit_aero(aero_data_from_columns(cols, "synthetic"))


# ------------------------------------------------------------------ GRIB profiles (4)

SITE = ["--set", "site.geodetic=true", "--set", "site.latitude=47", "--set", "site.longitude=9"]


def profile_args(path: Path, *more: str) -> list[str]:
    return ["example", "--set", f'wind.profile="{path}"', *more]


@pytest.mark.parametrize(
    "content",
    [b"GRIB", b"GRIB\x00\x00\x10\x02" + bytes(range(256)) * 4, bytes(range(255, -1, -1)) * 8],
    ids=["truncated", "damaged", "garbage"],
)
def test_unreadable_grib_profile_is_one_line(tmp_path, content):
    pytest.importorskip("cfgrib", reason="GRIB needs cfgrib (pip install 'airdropsim[grib]')")
    path = tmp_path / "profile.grib"
    path.write_bytes(content)
    one_line_error(run(*profile_args(path), *SITE), 2, "wind.profile", str(path), "GRIB")


def test_a_netcdf_read_as_grib_is_one_line(tmp_path):
    """A netCDF-4 ERA5 file of the current CDS layout carries ``GRIB_*`` attributes: cfgrib
    takes each "GRIB" in it for a message and logs a traceback for every one."""
    pytest.importorskip("cfgrib", reason="GRIB needs cfgrib (pip install 'airdropsim[grib]')")
    import xarray as xr

    with xr.open_dataset(DATA / "era5_kaltbrunn_2020-02-22_old_layout.nc") as ds:
        ds = ds.load()
    for name in ds.data_vars:
        ds[name].attrs.update(GRIB_paramId=131, GRIB_dataType="an", GRIB_gridType="regular_ll")
    ds.attrs["GRIB_centre"] = "ecmf"
    path = tmp_path / "era5.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    args = profile_args(path, "--set", 'wind.profile_format="grib"', *SITE)
    one_line_error(run(*args), 2, "wind.profile", "cannot read as GRIB")


def test_grib_loggers_are_restored_after_a_bad_file(tmp_path):
    pytest.importorskip("cfgrib", reason="GRIB needs cfgrib (pip install 'airdropsim[grib]')")
    from airdropsim.scenario.errors import ScenarioError
    from airdropsim.scenario.profiles.load import load_wind_profile

    path = tmp_path / "bad.grib"
    path.write_bytes(b"GRIB")
    logger = logging.getLogger("cfgrib")
    before = logger.level
    with pytest.raises(ScenarioError, match="cannot read as GRIB"):
        load_wind_profile(str(path), site=(47.0, 9.0))
    assert logger.level == before
    assert logging.getLogger("cfgrib.messages").level == logging.NOTSET


# ------------------------------------------------------------- CSV wind profiles (5)


def test_csv_profile_of_a_jet_stream_is_accepted(tmp_path):
    # 110 m/s, a jet-stream core, at 10 km: real upper-air data above any drop height
    path = tmp_path / "wind.csv"
    path.write_text("height [m AGL],speed,direction\n0,5,270\n300,60,280\n10000,110,290\n")
    proc = run(*profile_args(path))
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        (
            "height [m AGL],speed,direction\n0,5,270\n300,1e6,280\n600,7,290\n",
            ("line 3", "column 'speed'", "1e+06 m/s", "above 150 m/s"),
        ),
        (
            "# a profile\nheight [m AGL],wind_speed [kn],direction\n0,5,270\n300,320,280\n",
            ("line 4", "column 'wind_speed'", "164.6", "above 150 m/s"),
        ),
        (
            "height [m AGL],u,v\n0,1,2\n300,120,100\n",
            ("line 3", "columns 'u', 'v'", "156.2", "above 150 m/s"),
        ),
        (
            "height [m AGL],speed,direction\n0,5,270\n300,-1,280\n",
            ("line 3", "column 'speed'", "negative wind speed"),
        ),
    ],
    ids=["1e6", "knots", "uv", "negative"],
)
def test_csv_profile_wind_beyond_any_measured_wind_is_refused(tmp_path, text, fragments):
    path = tmp_path / "wind.csv"
    path.write_text(text)
    one_line_error(run(*profile_args(path)), 2, "wind.profile", str(path), *fragments)


def test_every_profile_format_refuses_a_wind_beyond_any_measured():
    from airdropsim.scenario.errors import ScenarioError
    from airdropsim.scenario.profiles.data import WindProfile

    with pytest.raises(ScenarioError, match=r"level 1 \(300 m\): wind 200 m/s, above 150"):
        WindProfile(np.array([0.0, 300.0]), np.array([1.0, 200.0]), np.zeros(2), source="x")


# --------------------------------------------------------------- inflated states (6, 7)


def state_json(**changes) -> dict:
    """A sound inflated state (the reviewer's good.json), with ``changes`` applied to
    the UAV table (or ``t``, ``chute``, ``bearing``, ``modes``)."""
    uav = {
        "position": [20.0, 480.0, 0.0],
        "velocity": [30.0, -12.0, 0.0],
        "attitude": [-20.0, 0.0, 0.0],
        "angular_rate": [0.0, 0.0, 0.0],
    }
    data: dict = {"t": 0.5, "uav": uav}
    for key, value in changes.items():
        if key in uav:
            uav[key] = value
        else:
            data[key] = value
    return data


def simulate_state(path: Path, tmp_path: Path):
    return run(
        "simulate",
        "--model",
        "pointmass",
        "--out",
        str(tmp_path / "out"),
        "--set",
        f'inflation.external_state="{path}"',
    )


@pytest.mark.parametrize(
    ("changes", "fragments"),
    [
        ({"position": [20.0, -50.0, 0.0]}, ("uav.position[1]", "-50 m", "below the ground")),
        ({"velocity": [1e6, -12.0, 0.0]}, ("uav.velocity", "1e+06 m/s", "above 340 m/s")),
    ],
    ids=["below-ground", "fast"],
)
def test_impossible_json_state_is_refused_by_field(tmp_path, changes, fragments):
    path = tmp_path / "state.json"
    path.write_text(json.dumps(state_json(**changes)))
    one_line_error(simulate_state(path, tmp_path), 2, str(path), *fragments)
    assert not (tmp_path / "out" / "trajectory.csv").exists()


@pytest.mark.parametrize(
    ("changes", "fragment"),
    [
        ({"angular_rate": [0.0, 0.0, 1e7]}, "uav.angular_rate: angular rate 1e+07 deg/s"),
        ({"chute": {"position": [20.0, -1.0, 0.0]}}, "chute.position[1]: canopy height -1 m"),
        ({"chute": {"angular_rate": [0, 4000, 0]}}, "chute.angular_rate: angular rate 4000"),
        ({"bearing": {"rate": -5000}}, "bearing.rate: angular rate 5000 deg/s"),
        ({"modes": {"qdot": [0, 0, 400, 0, 0, 0]}}, "modes.qdot[2]: modal rate 400 m/s"),
        ({"velocity": [300.0, -200.0, 0.0]}, "uav.velocity: speed 360.555 m/s"),
        ({"t": 10**400}, "t: must be a finite number"),
        ({"position": [0, 1e999, 0]}, "uav.position[1]: must be a finite number"),
    ],
)
def test_other_impossible_states_are_refused_by_field(tmp_path, changes, fragment):
    from airdropsim.scenario.errors import ScenarioError
    from airdropsim.scenario.inflated_state import load_inflated_state

    path = tmp_path / "state.json"
    path.write_text(json.dumps(state_json(**changes)).replace("Infinity", "1e999"))
    with pytest.raises(ScenarioError) as err:
        load_inflated_state(path)
    assert fragment in str(err.value) and str(path) in str(err.value)


def test_limits_of_a_possible_state_are_accepted(tmp_path):
    from airdropsim.scenario.inflated_state import load_inflated_state

    changes = {
        "position": [0.0, 0.0, 0.0],
        "velocity": [340.0, 0.0, 0.0],
        "angular_rate": [0.0, 0.0, 3600.0],
        "bearing": {"rate": 3600.0},
    }
    path = tmp_path / "state.json"
    path.write_text(json.dumps(state_json(**changes)))
    st = load_inflated_state(path)
    assert st.uav_velocity[0] == 340.0 and st.bearing_rate == 3600.0


def test_json_state_with_a_duplicate_key_names_it(tmp_path):
    path = tmp_path / "state.json"
    text = json.dumps(state_json())
    path.write_text(text.replace('{"t": 0.5,', '{"t": 0.5, "t": 0.7,', 1))
    one_line_error(simulate_state(path, tmp_path), 2, str(path), "t: duplicate key")
    nested = text.replace('"velocity":', '"velocity": [1, 2, 3], "velocity":', 1)
    path.write_text(nested)
    one_line_error(simulate_state(path, tmp_path), 2, str(path), "velocity: duplicate key")


CSV_HEADER = (
    "t,uav_x,uav_y,uav_z,uav_vx,uav_vy,uav_vz,uav_pitch,uav_yaw,uav_roll,uav_wx,uav_wy,uav_wz"
)


def csv_row(t: float, extra: str = "") -> str:
    return f"{t},20,480,0,30,-12,0,-20,0,0,0,0,0{extra}"


@pytest.mark.parametrize(
    ("rows", "fragments"),
    [
        ([csv_row(0.5, ",1"), csv_row(0.6)], ("line 2", "14 values for 13 columns")),
        ([csv_row(0.4), csv_row(0.5)[:-2], csv_row(0.6)], ("line 3", "12 values")),
        ([csv_row(0.5), csv_row(0.3)], ("line 3", "column 't'", "0.3 s after 0.5 s")),
        ([csv_row(0.5), csv_row(0.5)], ("line 3", "column 't'", "0.5 s after 0.5 s")),
        (["# from LS-DYNA", csv_row(0.4), csv_row(0.5).replace("480", "x")], ("line 4", "'x'")),
        ([csv_row(0.4), csv_row(0.5).replace("480", "-3")], ("line 3", "'uav_y'", "below")),
    ],
    ids=["long-middle", "short-middle", "backwards", "repeated", "text", "below-ground"],
)
def test_csv_state_checks_every_row(tmp_path, rows, fragments):
    path = tmp_path / "state.csv"
    lines = [CSV_HEADER, *rows]
    if rows[0].startswith("#"):
        lines = [rows[0], CSV_HEADER, *rows[1:]]
    path.write_text("\n".join(lines) + "\n")
    one_line_error(simulate_state(path, tmp_path), 2, str(path), *fragments)


def test_csv_time_history_in_order_is_accepted(tmp_path):
    from airdropsim.scenario.inflated_state import load_inflated_state

    path = tmp_path / "state.csv"
    path.write_text("\n".join([CSV_HEADER, csv_row(0.1), csv_row(0.3), csv_row(0.5)]) + "\n")
    st = load_inflated_state(path)
    assert st.t == 0.5 and st.uav_position[1] == 480.0
