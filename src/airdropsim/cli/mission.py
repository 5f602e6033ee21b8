"""Commands of the whole airdrop: ``simulate --mission``, ``stability`` and ``carp``.

Each command parses its options, calls one library function and prints; the logic is
in ``integrate/plans.py`` and ``integrate/mission.py``, ``analysis/{mission,linearize,carp}.py`` and
``report/{mission_plot,kml}.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from airdropsim.cli.common import (
    InputError,
    ModelOpt,
    OutOpt,
    ScenarioArg,
    SetOpt,
    app,
    check_model,
    console,
    err_console,
    guarded,
    print_stage_openings,
    scenario_from,
    watch_compilation,
    write_page,
)

if TYPE_CHECKING:
    from airdropsim.results.trajectory import Trajectory
    from airdropsim.scenario.schema import Scenario

__all__ = [
    "carp",
    "exit_if_failed",
    "print_cause",
    "simulate_external",
    "simulate_mission",
    "stability",
]


def simulate_mission(s: Scenario, model: str, out: Path, engine: str = "auto") -> Trajectory:
    """``simulate --mission``: run the phases, write the files, print the phase table.

    Returns the mission trajectory.  A mission that does not reach its end point prints
    its cause (``analysis.outcome``; also ``cause`` in summary.json); the caller exits
    with 1 (:func:`exit_if_failed`).
    """
    from airdropsim.report.outputs import prepare_figure, write_mission
    from airdropsim.report.paths import MISSION_FIGURE_NAME
    from airdropsim.scenario.inflated_state import load_inflated_state

    if s.inflation.external_state:
        load_inflated_state(s.inflation.external_state)  # bad file: one line, before the run
    with prepare_figure(MISSION_FIGURE_NAME) as figure:  # it loads matplotlib meanwhile
        from airdropsim.analysis.mission import analyse_mission
        from airdropsim.integrate.mission import resolve_engine, run_mission

        try:
            engine = resolve_engine(s, engine)
        except ValueError as err:
            raise InputError(str(err)) from None
        watch_compilation()
        result = run_mission(s, model, engine=engine)
        analysis = analyse_mission(result, s).to_dict()
        result.trajectory.summary["cause"] = analysis["cause"]
        paths = write_mission(result.trajectory, out, analysis, figure=figure)
    from rich.table import Table

    table = Table(title=f"mission ({model}): outcome {result.outcome}")
    for col in ("phase", "t start (s)", "t end (s)", "height (m)", "x (m)", "speed (m/s)"):
        table.add_column(col, justify="right" if col != "phase" else "left")
    for ph in result.phases:
        table.add_row(
            ph.name,
            f"{ph.t_start:.3f}",
            f"{ph.t_end:.3f}",
            f"{ph.end['y']:.1f}",
            f"{ph.end['x']:.1f}",
            f"{ph.end['speed']:.2f}",
        )
    console.print(table)
    infl = analysis.get("inflation")
    if infl and "peak_opening_force" in infl:
        line = (
            f"opening: peak riser force {infl['peak_opening_force']:.0f} N at "
            f"{infl['peak_opening_force_after_line_stretch']:.3f} s after line stretch "
            f"(t_f = {infl['fill_time']:.3f} s, V_ls = {infl['airspeed_line_stretch']:.1f} m/s)"
        )
        if infl.get("pflanz"):
            pf = infl["pflanz"]
            line += (
                f"; Pflanz {pf['force']:.0f} N (C_x {pf['cx']:g}, X1 {pf['x1']:.3f}, "
                f"A {pf['ballistic_parameter_A']:.2f})"
            )
        console.print(line, markup=False)
    print_stage_openings(analysis.get("stages"))
    pu = analysis.get("pullup")
    if pu:
        if pu["level_flight_reached"]:
            console.print(
                f"pull-up: altitude loss {pu['altitude_loss']:.1f} m, lowest {pu['min_height']:.1f}"
                f" m, peak load factor {pu['peak_load_factor']:.2f}, level flight "
                f"{pu['time_to_level_flight']:.2f} s after the cut; "
                f"{'success' if pu['success'] else 'FAILED: ' + '; '.join(pu['reasons'])}",
                markup=False,
            )
        else:
            console.print(f"pull-up: {'; '.join(pu['reasons'])}", markup=False)
    for p in paths.values():
        console.print(f"  wrote {p}")
    write_page(out, s)
    print_cause(result.trajectory)
    return result.trajectory


def print_cause(traj: Trajectory) -> None:
    """Say why a run fell short of its end point (``summary["cause"]``), on stderr."""
    cause = traj.summary.get("cause")
    if cause is not None:
        err_console.print(
            f"failed: {cause['message']}", markup=False, highlight=False, soft_wrap=True
        )


def exit_if_failed(traj: Trajectory) -> None:
    """Exit with status 1 when the run did not reach its end point (``summary["cause"]``)."""
    if traj.summary.get("cause") is not None:
        raise typer.Exit(1)


def simulate_external(s: Scenario, model: str, out: Path, engine: str = "auto") -> Trajectory:
    """``simulate`` from ``inflation.external_state`` (the descent-only hand-off).

    Returns the descent trajectory.
    """
    from airdropsim.report.outputs import prepare_figure, write_simulation
    from airdropsim.report.paths import DEFAULT_TRAJECTORY_NAME
    from airdropsim.scenario.inflated_state import load_inflated_state

    load_inflated_state(s.inflation.external_state)  # bad file: one line, before the run
    with prepare_figure(DEFAULT_TRAJECTORY_NAME) as figure:  # it loads matplotlib meanwhile
        from airdropsim.analysis.descent import analyse_descent
        from airdropsim.analysis.outcome import descent_cause
        from airdropsim.integrate.simulate import descent_from_inflated_state

        watch_compilation()
        traj = descent_from_inflated_state(s, model, engine)
        cause = descent_cause(traj, s)
        traj.summary["cause"] = None if cause is None else cause.to_dict()
        paths = write_simulation(traj, out, analysis=analyse_descent(traj, s), figure=figure)
    sm = traj.summary
    end = sm["end_state"]
    console.print(
        f"{model} (from {sm['initial_state_file']}): stopped by {sm['stop']} at "
        f"t = {end['t']:.2f} s, x = {end['x']:.1f} m, z = {end['z']:.1f} m",
        markup=False,
    )
    for p in paths.values():
        console.print(f"  wrote {p}")
    write_page(out, s)
    print_cause(traj)
    return traj


HeightOpt = Annotated[
    float | None,
    typer.Option(
        "--height",
        metavar="H",
        help="height of the steady descent above ground, m, in the range of "
        "deployment.altitude (default: the ejection altitude)",
    ),
]


@app.command()
@guarded
def stability(
    scenario: ScenarioArg = None,
    height: HeightOpt = None,
    out: OutOpt = Path("airdropsim-stability"),
    set_: SetOpt = None,
) -> None:
    """Linearise the multibody steady descent; modes (frequency, damping); stability.json."""
    from airdropsim.scenario.fields import check_in_range
    from airdropsim.scenario.schema import Deployment

    s = scenario_from(scenario, set_)
    if height is not None:
        check_in_range("--height", height, Deployment, "altitude")
    from rich.table import Table

    from airdropsim.analysis.linearize import linearize

    watch_compilation()
    try:
        lin = linearize(s, height)
    except ValueError as err:
        raise InputError(str(err)) from None
    table = Table(
        title=(
            f"modes of the steady descent at {lin.height:.0f} m "
            f"({lin.descent_rate:.2f} m/s, multibody)"
        )
    )
    for col in ("mode", "f_n (Hz)", "f_d (Hz)", "period (s)", "damping ratio", "tau (s)", "x"):
        table.add_column(col, justify="left" if col == "mode" else "right")
    for m in lin.modes:
        if m.name == "neutral":
            continue
        table.add_row(
            m.name,
            f"{m.natural_frequency:.3f}",
            f"{m.damped_frequency:.3f}" if m.period else "-",
            f"{m.period:.3f}" if m.period else "-",
            f"{m.damping_ratio:.3f}",
            f"{m.time_constant:.3f}" if m.time_constant else "-",
            str(m.multiplicity),
        )
    console.print(table)
    d = lin.to_dict()
    console.print("stable" if d["stable"] else "UNSTABLE: a mode grows", markup=False)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "stability.json"
    path.write_text(json.dumps(d, indent=2) + "\n")
    console.print(f"wrote {path}")


def _pair(name: str, text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"{name}: expected numbers separated by commas, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{name}: values must be finite")
    return values


@app.command()
@guarded
def carp(
    scenario: ScenarioArg = None,
    target: Annotated[
        str | None,
        typer.Option("--target", metavar="X,Z", help="target X,Z in the ground frame, m"),
    ] = None,
    target_geodetic: Annotated[
        str | None,
        typer.Option(
            "--target-geodetic",
            metavar="LAT,LON[,ALT]",
            help="target latitude, longitude (deg) and altitude (m) (needs [site] geodetic)",
        ),
    ] = None,
    heading: Annotated[
        float,
        typer.Option(
            "--heading", metavar="DEG", help="carrier track heading, deg clockwise from +x"
        ),
    ] = 0.0,
    track_point: Annotated[
        str,
        typer.Option("--track-point", metavar="X,Z", help="a point X,Z of the carrier's track, m"),
    ] = "0,0",
    end_point: Annotated[
        str | None,
        typer.Option(
            "--end-point",
            metavar="NAME",
            help="level_flight or ground (default: mission.end_point)",
        ),
    ] = None,
    tolerance: Annotated[
        float,
        typer.Option("--tolerance", metavar="M", help="largest acceptable miss distance, m (> 0)"),
    ] = 1.0,
    uncertainty: Annotated[
        int,
        typer.Option(
            "--uncertainty",
            metavar="N",
            help="solve in the nominal forecast, then fly N missions from the solution in "
            "perturbed ones ([wind.uncertainty]) for the end point's error ellipses (0: none)",
        ),
    ] = 0,
    seed: Annotated[
        int, typer.Option("--seed", metavar="S", help="seed of the --uncertainty draws")
    ] = 0,
    model: ModelOpt = "multibody",
    out: OutOpt = Path("airdropsim-carp"),
    set_: SetOpt = None,
) -> None:
    """Computed air release point: where to eject so the end point lands on the target.

    Writes DIR/carp.json (ejection_x, ejection_z, miss_distance, wind table, wind per
    height band, with --uncertainty the end point's ellipses), DIR/carp.png (the map)
    and, with a geodetic [site], DIR/carp.kml.  Exit 1 when the target cannot be reached.
    """
    s = scenario_from(scenario, set_)
    if (target is None) == (target_geodetic is None):
        raise InputError("give exactly one of --target X,Z and --target-geodetic LAT,LON")
    if not math.isfinite(heading):
        raise InputError("--heading must be finite")
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"--tolerance: must be a positive number of metres, got {tolerance:g}")
    tp = _pair("--track-point", track_point)
    if len(tp) != 2:
        raise InputError("--track-point: expected X,Z")
    check_model(model)
    if uncertainty < 0 or seed < 0:
        raise InputError("--uncertainty and --seed must be >= 0")
    from rich.table import Table

    from airdropsim.analysis.carp import (
        CarpBehind,
        CarpError,
        CarpUnreachable,
        geodetic_to_target,
        solve_carp,
    )
    from airdropsim.analysis.carp_uncertainty import carp_uncertainty, nominal_forecast
    from airdropsim.analysis.wind_bands import wind_bands
    from airdropsim.report.carp_plot import plot_carp
    from airdropsim.report.kml import write_carp_kml

    try:
        if target is not None:
            xz = _pair("--target", target)
            if len(xz) != 2:
                raise InputError("--target: expected X,Z")
        else:
            ll = _pair("--target-geodetic", target_geodetic or "")
            if len(ll) not in (2, 3):
                raise InputError("--target-geodetic: expected LAT,LON or LAT,LON,ALT")
            xz = geodetic_to_target(s, *ll)
        watch_compilation()
        if uncertainty:  # solved in the nominal forecast, then flown in perturbed ones
            spread_of, s = s, nominal_forecast(s)
        sol = solve_carp(
            s,
            (xz[0], xz[1]),
            heading,
            track_point=(tp[0], tp[1]),
            model=model,
            end_point=end_point,
            tolerance=tolerance,
        )
        spread = carp_uncertainty(spread_of, sol, uncertainty, seed, model) if uncertainty else None
    except CarpUnreachable as err:
        err_console.print(f"unreachable: {err}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None
    except (CarpBehind, CarpError) as err:
        raise InputError(str(err)) from None
    from airdropsim.report.outputs import write_carp

    bands = wind_bands(s, sol.trajectory, sol.heading)
    extra = {"wind_bands": bands, **({} if spread is None else {"uncertainty": spread})}
    paths = write_carp(sol, out, extra)
    png = plot_carp(sol, bands, out / "carp.png", uncertainty=spread, geodetic=s.site.geodetic)
    console.print(
        f"eject at x = {sol.ejection_x:.2f} m, z = {sol.ejection_z:.2f} m "
        f"({sol.along_track:.1f} m along the track from the track point, heading "
        f"{sol.heading:g} deg, {sol.ejection_height:g} m above ground); {sol.end_point} "
        f"end point lands {sol.miss_distance:.3f} m from the target",
        markup=False,
    )
    if sol.geodetic:
        g = sol.geodetic
        console.print(
            f"  ejection point {g['ejection_latitude']:.7f}, {g['ejection_longitude']:.7f}, "
            f"{g['ejection_altitude']:.1f} m",
            markup=False,
        )
    table = Table(title="miss distance from this ejection point if the wind differs")
    for col in ("wind (m/s)", "from (deg)", "miss (m)", "along (m)", "across (m)"):
        table.add_column(col, justify="right")
    for row in sol.wind_table:
        miss = row.get("miss_distance")
        table.add_row(
            f"{row['wind_speed']:.1f}",
            f"{row['wind_from_heading']:.0f}",
            "-" if miss is None else f"{miss:.1f}",
            "-" if miss is None else f"{row['miss_along_track']:+.1f}",
            "-" if miss is None else f"{row['miss_cross_track']:+.1f}",
        )
    console.print(table)
    for p in paths.values():
        console.print(f"wrote {p}", markup=False)
    if spread is not None:
        e1, e2 = spread["ellipses"][:2]
        console.print(
            f"in {spread['samples']} perturbed forecasts the end point lands "
            f"{spread['mean_miss']:.1f} m from the target on average; 1 sigma ellipse "
            f"{e1['semi_major']:.1f} x {e1['semi_minor']:.1f} m, 2 sigma "
            f"{e2['semi_major']:.1f} x {e2['semi_minor']:.1f} m",
            markup=False,
        )
    console.print(f"wrote {png}")
    if s.site.geodetic:
        kml = write_carp_kml(s, sol, out / "carp.kml", bands=bands, uncertainty=spread)
        console.print(f"wrote {kml}")
    write_page(out, s)
