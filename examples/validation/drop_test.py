"""A synthetic drop test: make the data, then validate and calibrate airdropsim against it.

Run it as ``python examples/validation/drop_test.py --out DIR`` (about 20 s).  It

1. simulates a drop with the multibody model and *known* canopy coefficients that
   differ from the reference values (``TRUTH`` below);
2. turns that run into two data sets, as a flight test and an FSI study would give:
   - ``gps_drop_test.csv``: GPS fixes at 5 Hz on the GPS clock (latitude, longitude,
     height in feet, east-north-up velocity), from 2 s before ejection (the UAV still
     in the carrier) to landing, with Gauss-Markov position noise, white velocity noise
     and a 3-s dropout; the header maps the columns and gives the origin, the track
     heading and the ejection time;
   - ``fsi_loads.csv``: the canopy's forces and moments in chute axes, the relative
     velocity, the density and the six modal coordinates and rates at 100 Hz over the
     first 25 s, computed with ``physics.canopy.canopy_loads`` along the states, with
     white noise on the loads;
3. runs the command line on them, as a user would:
   - ``airdropsim compare --reference gps_drop_test.csv flight.toml --max-gap 4``:
     the uncalibrated models (reference coefficients) against the flight;
   - ``airdropsim fit-aero fsi_loads.csv flight.toml``: the fit (``flight.toml`` has
     no coefficient of TRUTH; it supplies only the canopy geometry and mode shapes);
   - ``airdropsim compare ... --set <the fitted coefficients>``: the calibrated models;
   - the same with ``--set inflation.external_state=fsi_inflated_state.json``: the
     calibrated multibody descent started from the truth state at 1 s, as an external
     (LS-DYNA/FSI) solver would hand it over (issue 5's ``load_inflated_state``);
4. checks the round trip and writes ``report.md`` and ``coefficients.png``.

The checks (tolerances stated in docs/validation.md):

- every identifiable coefficient lies inside its simultaneous 95 % interval (Bonferroni
  over the coefficients of its fit), and at most ``MAX_OUTSIDE_95`` lie outside their
  individual 95 % intervals (about 1 in 20 is expected to);
- C_D0, C_Na and C_m0 are recovered to within 1 % of the known values;
- the calibrated multibody model's RMS position error per axis is at most
  ``RMS_NOISE_FACTOR`` times the GPS noise on that axis, and smaller than the
  uncalibrated model's along the height axis.

Exit status 0 when every check holds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymap3d

from airdropsim.analysis.aero_fit import canopy_history, scenario_coefficients
from airdropsim.analysis.reference import ground_to_enu
from airdropsim.integrate.simulate import integrate, output_columns
from airdropsim.models.params import pack_params
from airdropsim.models.registry import get_model
from airdropsim.scenario.load import load_scenario

HERE = Path(__file__).resolve().parent

#: The drop-test conditions: everything but the canopy coefficients.
FLIGHT_TOML = """\
# Synthetic drop test: conditions of the flight (the canopy coefficients are not here).
name = "synthetic drop test"

[deployment]
altitude = 500.0
horizontal_speed = 40.0
descent_rate = 10.0
chute_pitch = 20.0
chute_yaw = -12.0

[wind]
speed = 1.5
from_heading = 150.0

[atmosphere]
ground_elevation = 420.0

# The canopy leaves its pack undeformed and the modes ring up: at their static
# equilibrium the breathing modes keep one deflection at every dynamic pressure (the
# membrane law of docs/model.md section 8), and a constant q_1 could not be told apart
# from C_D0 in the fit.
[parachute.modes]
initial = "undeformed"
"""

#: The known ("true") canopy coefficients of the synthetic vehicle.
TRUTH = [
    "parachute.drag_coefficient=0.80",
    "parachute.normal_force_slope=0.90",
    "parachute.moment_coefficient=-0.04",
    "parachute.modes.drag_coupling=[0.6, 0.0, 0.0, 0.25, 0.0, 0.0]",
    "parachute.modes.drag_rate_coupling=[0.006, 0.0, 0.0, 0.003, 0.0, 0.0]",
    "parachute.modes.lift_coupling=[0.0, 0.35, 0.35, 0.0, 0.12, 0.12]",
    "parachute.modes.moment_coupling=[0.0, 0.06, 0.06, 0.0, 0.015, 0.015]",
]

#: Geodetic origin (the ground below the ejection point) and the carrier's heading.
ORIGIN = (47.3977, 8.5456, 420.0)  # deg, deg, m (ellipsoidal height of the ground)
TRACK_HEADING = 62.0  # deg clockwise from north
#: GPS clock: time of week at ejection, s, and the receiver's rate.
GPS_EJECTION_TIME = 302441.37
GPS_RATE = 5.0  # Hz
GPS_PHASE = 0.083  # s: the first fix after ejection comes this late
PRE_EJECTION = 2.0  # s of carrier flight logged before ejection
#: Time of the "external solver's" inflated state that seeds the hand-off run, s.
HANDOFF_TIME = 1.0
#: GPS noise: Gauss-Markov position error (std, correlation time) and velocity noise.
SIGMA_HORIZONTAL = 0.8  # m
SIGMA_VERTICAL = 1.5  # m
NOISE_TIME = 2.0  # s
SIGMA_VELOCITY = 0.1  # m/s
#: The dropout: no fix in this interval after ejection, s.
DROPOUT = (12.0, 15.0)
#: FSI load data: rate, span and noise.
LOADS_DT = 0.01  # s
LOADS_SPAN = 25.0  # s
SIGMA_FORCE = 0.5  # N
SIGMA_MOMENT = 0.02  # N m

SEED = 20260331
MAX_OUTSIDE_95 = 4
RMS_NOISE_FACTOR = 1.5
HEADLINE_RTOL = 0.01


def _truth_run(flight: Path):
    scenario = load_scenario(flight, [*TRUTH, "integrator.output_dt=0.01"])
    model = get_model("multibody")
    raw = integrate(scenario, model)
    cols = output_columns(model, scenario, raw.t, raw.y, pack_params(scenario))
    return scenario, raw, cols


def _gauss_markov(rng, n, dt, sigma, tau):
    phi = math.exp(-dt / tau)
    out = np.empty(n)
    out[0] = rng.normal(0.0, sigma)
    w = rng.normal(0.0, sigma * math.sqrt(1.0 - phi * phi), n)
    for i in range(1, n):
        out[i] = phi * out[i - 1] + w[i]
    return out


def write_gps(path: Path, cols, rng) -> dict:
    """GPS-style reference of the truth run (see the module docstring)."""
    t_sim = cols["t"]
    dt = 1.0 / GPS_RATE
    t_rel = np.arange(-PRE_EJECTION + GPS_PHASE, t_sim[-1], dt)
    t_rel = t_rel[~((t_rel > DROPOUT[0]) & (t_rel < DROPOUT[1]))]
    before = t_rel < 0
    h0 = cols["y"][0]
    v0 = np.array([cols["vx"][0], 0.0, cols["vz"][0]])
    pos = np.empty((t_rel.size, 3))
    vel = np.empty((t_rel.size, 3))
    pos[before] = np.column_stack(
        [v0[0] * t_rel[before], np.full(before.sum(), h0), v0[2] * t_rel[before]]
    )
    vel[before] = [v0[0], 0.0, v0[2]]
    for k, (p, v) in enumerate((("x", "vx"), ("y", "vy"), ("z", "vz"))):
        pos[~before, k] = np.interp(t_rel[~before], t_sim, cols[p])
        vel[~before, k] = np.interp(t_rel[~before], t_sim, cols[v])
    n = t_rel.size
    noise = np.column_stack(
        [
            _gauss_markov(rng, n, dt, SIGMA_HORIZONTAL, NOISE_TIME),
            _gauss_markov(rng, n, dt, SIGMA_VERTICAL, NOISE_TIME),
            _gauss_markov(rng, n, dt, SIGMA_HORIZONTAL, NOISE_TIME),
        ]
    )
    meas = pos + noise
    e, nn, u = ground_to_enu(meas[:, 0], meas[:, 1], meas[:, 2], TRACK_HEADING)
    lat, lon, alt = pymap3d.enu2geodetic(e, nn, u, *ORIGIN)
    ve, vn, vu = ground_to_enu(vel[:, 0], vel[:, 1], vel[:, 2], TRACK_HEADING)
    vnoise = rng.normal(0.0, SIGMA_VELOCITY, (n, 3))
    lines = [
        "# Synthetic GPS log of a drop test (airdropsim examples/validation/drop_test.py).",
        "# Note: heights are ellipsoidal, in feet; velocities east-north-up in m/s.",
        "# column: t = gps_tow [s]",
        "# column: latitude = lat_deg [deg]",
        "# column: longitude = lon_deg [deg]",
        "# column: altitude = height_ft [ft]",
        "# column: v_east = ve",
        "# column: v_north = vn",
        "# column: v_up = vu",
        "# units: v_east=m/s, v_north=m/s, v_up=m/s",
        f"# origin: latitude={ORIGIN[0]}, longitude={ORIGIN[1]}, altitude={ORIGIN[2]}",
        f"# track: {TRACK_HEADING}",
        f"# event: ejection={GPS_EJECTION_TIME}",
        "gps_tow,lat_deg,lon_deg,height_ft,ve,vn,vu,fix",
    ]
    for i in range(n):
        lines.append(
            f"{GPS_EJECTION_TIME + t_rel[i]:.3f},{lat[i]:.9f},{lon[i]:.9f},"
            f"{alt[i] / 0.3048:.3f},{ve[i] + vnoise[i, 0]:.3f},{vn[i] + vnoise[i, 1]:.3f},"
            f"{vu[i] + vnoise[i, 2]:.3f},3D"
        )
    path.write_text("\n".join(lines) + "\n")
    return {"samples": n, "gap": list(DROPOUT), "first_fix": float(t_rel[0])}


def write_loads(path: Path, scenario, raw, rng) -> dict:
    """FSI-style canopy load histories of the truth run, with noise on the loads."""
    keep = raw.t <= LOADS_SPAN + 1e-9
    # the truth run's output grid is 0.01 s; keep every LOADS_DT step
    step = max(1, round(LOADS_DT / 0.01))
    idx = np.flatnonzero(keep)[::step]
    h = canopy_history(scenario, raw.t[idx], raw.y[idx])
    n = idx.size
    for k in ("fx", "fy", "fz"):
        h[k] = h[k] + rng.normal(0.0, SIGMA_FORCE, n)
    for k in ("my", "mz"):
        h[k] = h[k] + rng.normal(0.0, SIGMA_MOMENT, n)
    names = ["t", "vrel_x", "vrel_y", "vrel_z", "rho", "fx", "fy", "fz", "my", "mz"]
    names += [f"q{i}" for i in range(1, 7)] + [f"qd{i}" for i in range(1, 7)]
    lines = [
        "# Synthetic FSI canopy loads (airdropsim examples/validation/drop_test.py).",
        "# Chute axes: x from the canopy toward the payload; loads at the canopy centre.",
        "# units: fx=N, fy=N, fz=N, my=N m, mz=N m, rho=kg/m^3",
        ",".join(names),
    ]
    for i in range(n):
        lines.append(",".join(f"{h[k][i]:.10g}" for k in names))
    path.write_text("\n".join(lines) + "\n")
    return {"samples": n, "span": [float(h["t"][0]), float(h["t"][-1])]}


def write_inflated_state(path: Path, scenario, raw, cols, t_handoff: float) -> dict:
    """The truth state at ``t_handoff`` as an external solver's inflated state (JSON).

    The format is that of ``scenario.mission.load_inflated_state`` (docs/mission.md).
    """
    from airdropsim.models import layout as L
    from airdropsim.models import multibody
    from airdropsim.models.work import new_work

    i = int(np.argmin(np.abs(raw.t - t_handoff)))
    y = np.ascontiguousarray(raw.y[i])
    w_chute = multibody.kinematics(y, pack_params(scenario), new_work())[5].copy()  # ground, rad/s

    def vec(*names):
        return [float(cols[n][i]) for n in names]

    state = {
        "t": float(raw.t[i]),
        "uav": {
            "position": vec("x", "y", "z"),
            "velocity": vec("vx", "vy", "vz"),
            "attitude": vec("pitch", "yaw", "roll"),
            "angular_rate": np.degrees(y[L.S_W_UAV : L.S_W_UAV + 3]).tolist(),
        },
        "chute": {
            "position": vec("chute_x", "chute_y", "chute_z"),
            "angular_rate": np.degrees(w_chute).tolist(),
        },
        "bearing": {
            "angle": float(np.degrees(y[L.S_BEARING_ANGLE])),
            "rate": float(np.degrees(y[L.S_BEARING_RATE])),
        },
        "modes": {
            "q": y[L.S_MODE_Q : L.S_MODE_Q + 6].tolist(),
            "qdot": y[L.S_MODE_QD : L.S_MODE_QD + 6].tolist(),
        },
    }
    path.write_text(json.dumps(state, indent=2) + "\n")
    return {"t": state["t"]}


def _cli(*args: str) -> str:
    """Run an ``airdropsim`` command; return what it printed.

    By default in this process (the same code as the console script, without a new
    interpreter); with ``AIRDROPSIM_EXAMPLE_SUBPROCESS=1`` as a real subprocess.
    """
    if os.environ.get("AIRDROPSIM_EXAMPLE_SUBPROCESS") == "1":
        proc = subprocess.run(
            [sys.executable, "-m", "airdropsim.cli.main", *args],
            capture_output=True,
            text=True,
            timeout=600,
        )
        if proc.returncode != 0:
            raise SystemExit(
                f"airdropsim {' '.join(args)} failed ({proc.returncode}): {proc.stderr}"
            )
        return proc.stdout
    from airdropsim.cli.common import console
    from airdropsim.cli.main import app

    with console.capture() as captured:
        code = app(list(args), standalone_mode=False)
    text = captured.get()
    print(text, end="")
    if code not in (None, 0):
        raise SystemExit(f"airdropsim {' '.join(args)} failed ({code})")
    return text


def _coefficient_plot(rows, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 5.5), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    y = np.arange(len(rows))[::-1]
    for yi, r in zip(y, rows, strict=True):
        z = (r["fitted"] - r["truth"]) / r["stderr"]
        ax.plot([-r["t_simultaneous"], r["t_simultaneous"]], [yi, yi], color="0.85", lw=9,
                solid_capstyle="butt", zorder=0)  # fmt: skip
        ax.plot([-r["t95"], r["t95"]], [yi, yi], color="lightsteelblue", lw=9,
                solid_capstyle="butt", zorder=1)  # fmt: skip
        ax.plot(z, yi, "o", color="tab:blue" if r["inside_95"] else "tab:red", zorder=2)
    ax.axvline(0.0, color="black", lw=1)
    ax.set_yticks(y, [r["name"] for r in rows])
    ax.set_xlabel(
        "(fitted - known) / standard error.  Blue band: the known value is inside the 95 % "
        "interval; grey: inside the simultaneous (Bonferroni) 95 % interval"
    )
    ax.set_title("fit-aero on the synthetic FSI loads: recovery of the known coefficients")
    ax.grid(alpha=0.3, axis="x")
    fig.savefig(path, dpi=150, facecolor="white")


def run(out: Path, seed: int = SEED) -> dict:
    """Make the data, run compare and fit-aero, check the round trip; return a summary."""
    from scipy import stats

    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    flight = out / "flight.toml"
    flight.write_text(FLIGHT_TOML)
    scenario, raw, cols = _truth_run(flight)
    gps = out / "gps_drop_test.csv"
    loads = out / "fsi_loads.csv"
    gps_info = write_gps(gps, cols, rng)
    loads_info = write_loads(loads, scenario, raw, rng)
    state = out / "fsi_inflated_state.json"
    state_info = write_inflated_state(state, scenario, raw, cols, HANDOFF_TIME)

    common = ["--reference", str(gps), str(flight), "--max-gap", "4"]
    _cli("compare", *common, "--out", str(out / "compare_uncalibrated"))
    fit_stdout = _cli("fit-aero", str(loads), str(flight), "--out", str(out / "fit"))
    fit = json.loads((out / "fit" / "aero_fit.json").read_text())
    sets = [a for s in fit["set"] for a in ("--set", s)]
    _cli("compare", *common, *sets, "--out", str(out / "compare_calibrated"))
    handoff = [*sets, "--set", f"inflation.external_state={json.dumps(str(state.resolve()))}"]
    _cli(
        "compare", *common, *handoff, "--model", "multibody", "--out", str(out / "compare_handoff")
    )
    unc = json.loads((out / "compare_uncalibrated" / "compare.json").read_text())
    cal = json.loads((out / "compare_calibrated" / "compare.json").read_text())
    hand = json.loads((out / "compare_handoff" / "compare.json").read_text())

    truth = scenario_coefficients(scenario)
    rows = []
    per_fit = {
        k: sum(1 for c in fit["coefficients"] if c["fit"] == k and c["identifiable"])
        for k in ("force", "moment")
    }
    dof = {k: fit[f"{k}_fit"]["dof"] for k in ("force", "moment")}
    for c in fit["coefficients"]:
        if not c["identifiable"]:
            rows.append({"name": c["name"], "identifiable": False})
            continue
        t95 = float(stats.t.ppf(0.975, dof[c["fit"]]))
        t_sim = float(stats.t.ppf(1.0 - 0.025 / per_fit[c["fit"]], dof[c["fit"]]))
        z = (c["value"] - truth[c["name"]]) / c["stderr"]
        rows.append(
            {
                "name": c["name"],
                "identifiable": True,
                "truth": truth[c["name"]],
                "fitted": c["value"],
                "stderr": c["stderr"],
                "ci95": c["ci95"],
                "z": z,
                "t95": t95,
                "t_simultaneous": t_sim,
                "inside_95": c["ci95"][0] <= truth[c["name"]] <= c["ci95"][1],
                "inside_simultaneous": abs(z) <= t_sim,
            }
        )
    ident = [r for r in rows if r["identifiable"]]
    outside = [r["name"] for r in ident if not r["inside_95"]]
    checks = {
        "all identifiable": len(ident) == len(rows),
        "all inside the simultaneous 95 % intervals": all(r["inside_simultaneous"] for r in ident),
        f"at most {MAX_OUTSIDE_95} outside their 95 % intervals": len(outside) <= MAX_OUTSIDE_95,
    }
    for name in ("C_D0", "C_Na", "C_m0"):
        r = next(r for r in ident if r["name"] == name)
        checks[f"{name} within {HEADLINE_RTOL:.0%}"] = abs(
            r["fitted"] - r["truth"]
        ) <= HEADLINE_RTOL * abs(r["truth"])
    sigma = {"x": SIGMA_HORIZONTAL, "y": SIGMA_VERTICAL, "z": SIGMA_HORIZONTAL}
    mb = cal["models"]["multibody"]
    for a in "xyz":
        checks[f"calibrated multibody rms_{a} <= {RMS_NOISE_FACTOR} x GPS noise"] = (
            mb[f"rms_{a}"] <= RMS_NOISE_FACTOR * sigma[a]
        )
    checks["calibration lowers the multibody height error"] = (
        mb["rms_y"] < unc["models"]["multibody"]["rms_y"]
    )
    hb = hand["models"]["multibody"]
    for a in "xyz":
        checks[f"hand-off multibody rms_{a} <= {RMS_NOISE_FACTOR} x GPS noise"] = (
            hb[f"rms_{a}"] <= RMS_NOISE_FACTOR * sigma[a]
        )

    _coefficient_plot(ident, out / "coefficients.png")
    summary = {
        "seed": seed,
        "gps": gps_info,
        "loads": loads_info,
        "noise": {
            "gps_horizontal": SIGMA_HORIZONTAL,
            "gps_vertical": SIGMA_VERTICAL,
            "force": SIGMA_FORCE,
            "moment": SIGMA_MOMENT,
        },
        "coefficients": rows,
        "outside_95": outside,
        "fit_warnings": fit["warnings"],
        "force_r2": fit["force_fit"]["r2"],
        "moment_r2": fit["moment_fit"]["r2"],
        "uncalibrated": {
            m: {k: e[k] for k in ("rms_x", "rms_y", "rms_z", "max_abs")}
            for m, e in unc["models"].items()
        },
        "calibrated": {
            m: {k: e[k] for k in ("rms_x", "rms_y", "rms_z", "max_abs")}
            for m, e in cal["models"].items()
        },
        "handoff": {
            "state": state_info,
            **{k: hb[k] for k in ("rms_x", "rms_y", "rms_z", "max_abs", "n_samples")},
        },
        "checks": checks,
        "passed": all(checks.values()),
        "fit_stdout": fit_stdout,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "report.md").write_text(_report(summary))
    return summary


def _report(s: dict) -> str:
    lines = [
        "# Synthetic drop test: validation and calibration round trip",
        "",
        f"Seed {s['seed']}. GPS: {s['gps']['samples']} fixes at {GPS_RATE:g} Hz, noise "
        f"{SIGMA_HORIZONTAL} m horizontal and {SIGMA_VERTICAL} m vertical (Gauss-Markov, "
        f"{NOISE_TIME} s), dropout {DROPOUT[0]}-{DROPOUT[1]} s after ejection. Loads: "
        f"{s['loads']['samples']} samples, noise {SIGMA_FORCE} N and {SIGMA_MOMENT} N m.",
        "",
        "## Position errors against the GPS track (m)",
        "",
        "| model | uncalibrated rms x | rms y | rms z | max "
        "| calibrated rms x | rms y | rms z | max |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m in s["uncalibrated"]:
        u, c = s["uncalibrated"][m], s["calibrated"][m]
        lines.append(
            f"| {m} | {u['rms_x']:.2f} | {u['rms_y']:.2f} | {u['rms_z']:.2f} | {u['max_abs']:.2f} "
            f"| {c['rms_x']:.2f} | {c['rms_y']:.2f} | {c['rms_z']:.2f} | {c['max_abs']:.2f} |"
        )
    h = s["handoff"]
    lines += [
        "",
        f"Hand-off: the calibrated multibody descent started from the inflated state at "
        f"t = {h['state']['t']:g} s (`fsi_inflated_state.json`, read by "
        "`scenario.mission.load_inflated_state`): RMS x, y, z = "
        f"{h['rms_x']:.2f}, {h['rms_y']:.2f}, {h['rms_z']:.2f} m, max {h['max_abs']:.2f} m "
        f"over {h['n_samples']} fixes.",
    ]
    lines += [
        "",
        f"## Fitted coefficients (force fit R^2 = {s['force_r2']:.6f}, "
        f"moment fit R^2 = {s['moment_r2']:.6f})",
        "",
        "| coefficient | known | fitted | std. error | 95 % interval | (fit-known)/SE | inside |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in s["coefficients"]:
        if not r["identifiable"]:
            lines.append(f"| {r['name']} | - | unidentifiable | | | | |")
            continue
        lines.append(
            f"| {r['name']} | {r['truth']:.6g} | {r['fitted']:.6g} | {r['stderr']:.2g} | "
            f"{r['ci95'][0]:.6g} .. {r['ci95'][1]:.6g} | {r['z']:+.2f} | "
            f"{'yes' if r['inside_95'] else 'no'} |"
        )
    lines += ["", "## Warnings of the fit", ""]
    lines += [f"- {w}" for w in s["fit_warnings"]] or ["- none"]
    lines += ["", "## Checks", ""]
    lines += [f"- {'PASS' if ok else 'FAIL'}: {name}" for name, ok in s["checks"].items()]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("validation-example"))
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    summary = run(args.out, args.seed)
    for name, ok in summary["checks"].items():
        print(f"{'PASS' if ok else 'FAIL'}: {name}")
    outside = summary["outside_95"]
    print(f"coefficients outside their 95 % interval: {', '.join(outside) or 'none'}")
    print(f"wrote {args.out / 'report.md'}")
    return 0 if summary["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
