"""The ``airdropsim`` command line (typer).

The library is imported inside each command, not here (``cli/common.py``): the help and
bad-input errors need none of it.
"""

from __future__ import annotations

import gc
import sys
from pathlib import Path
from typing import Annotated

import typer

from airdropsim.cli import common
from airdropsim.cli.common import (
    InputError,
    ModelOpt,
    OutOpt,
    ScenarioArg,
    SetOpt,
    WorkersOpt,
    app,
    check_model,
    console,
    guarded,
    out_option,
    print_stage_openings,
    progress_bar,
    scenario_from,
    warn,
    watch_compilation,
    write_page,
)
from airdropsim.cli.telemetry import (
    DEFAULT_RATE,
    TelemetryNoiseOpt,
    TelemetryOpt,
    TelemetryRateOpt,
    TelemetrySeedOpt,
    check_telemetry_options,
    write_flight_telemetry,
)
from airdropsim.cli.validation import (
    AlignOpt,
    EventTimeOpt,
    MaxGapOpt,
    ModelsOpt,
    OriginOpt,
    ReferenceOpt,
    compare_with_reference,
    reject_reference_options,
    selected_models,
)

#: Integrators of ``simulate`` (``--engine``); without ``--mission`` it runs solve_ivp.
ENGINE_CHOICES = ("auto", "batch", "scipy")


def _cell(row: dict, key: str, fmt: str = "{:.2f}") -> str:
    """A table cell: ``row[key]`` formatted, or ``-`` when missing."""
    v = row.get(key)
    return "-" if v is None else fmt.format(v)


@app.command()
@guarded
def example(scenario: ScenarioArg = None, set_: SetOpt = None) -> None:
    """Print the full (reference) scenario as commented TOML."""
    from airdropsim.scenario.load import example_toml

    s = scenario_from(scenario, set_)
    typer.echo(example_toml(s), nl=False)


@app.command()
@guarded
def simulate(
    scenario: ScenarioArg = None,
    model: ModelOpt = "multibody",
    out: OutOpt = Path("airdropsim-out"),
    set_: SetOpt = None,
    sample: Annotated[
        int | None,
        typer.Option(
            "--sample",
            metavar="K",
            help="rerun Monte Carlo sample K of the scenario's [dispersion] (with --seed): "
            "its samples.csv row, in DIR/sample.json (with --mission: of a level_flight "
            "campaign)",
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", metavar="S", help="Monte Carlo seed (with --sample)")
    ] = 0,
    mission: Annotated[
        bool,
        typer.Option(
            "--mission",
            help="the whole airdrop: ejection, line stretch, inflation, descent, release, "
            "wing deployment, pull-up, level flight (trajectory.csv gets a phase column)",
        ),
    ] = False,
    engine: Annotated[
        str,
        typer.Option(
            "--engine",
            metavar="NAME",
            help="integrator: auto (the compiled RK45 when integrator.method, and with "
            "--mission flight.pullup.method, are RK45), batch (the compiled RK45), or scipy "
            "(solve_ivp, the reference; any method)",
        ),
    ] = "auto",
    telemetry: TelemetryOpt = None,
    telemetry_rate: TelemetryRateOpt = DEFAULT_RATE,
    telemetry_seed: TelemetrySeedOpt = 0,
    telemetry_noise: TelemetryNoiseOpt = True,
) -> None:
    """Simulate the descent and write trajectory.csv, summary.json and trajectory.png.

    With --mission, simulate the whole airdrop phase by phase (mission.png); with
    inflation.external_state set, the descent starts from that state.  With --telemetry
    DIR, also write the flight controller's log of the flight (docs/telemetry.md).
    """
    s = scenario_from(scenario, set_)
    if engine not in ENGINE_CHOICES:
        raise InputError(f"--engine {engine!r}: unknown (choose {', '.join(ENGINE_CHOICES)})")
    check_model(model)
    check_telemetry_options(telemetry, telemetry_rate, sample)
    if sample is None and seed != 0:
        warn(f"--seed {seed} is ignored without --sample K (the run is the scenario's own)")
    if sample is not None:
        from airdropsim.cli.montecarlo import simulate_sample

        if engine != "auto":
            warn(
                f"--engine {engine} is ignored with --sample: the sample's row is the one of "
                "a batch-engine campaign"
            )
        simulate_sample(s, model, sample, seed, out, mission=mission)
        return
    if mission or s.inflation.external_state:
        from airdropsim.cli.mission import exit_if_failed, simulate_external, simulate_mission

        if mission:
            traj = simulate_mission(s, model, out, engine=engine)
        else:
            traj = simulate_external(s, model, out, engine=engine)
        if telemetry is not None:
            write_flight_telemetry(
                traj, s, telemetry, telemetry_rate, telemetry_seed, telemetry_noise
            )
        exit_if_failed(traj)
        return
    from airdropsim.report.outputs import prepare_figure, write_simulation
    from airdropsim.report.paths import DEFAULT_TRAJECTORY_NAME

    with prepare_figure(DEFAULT_TRAJECTORY_NAME) as figure:  # it loads matplotlib meanwhile
        from airdropsim.analysis.descent import analyse_descent
        from airdropsim.analysis.outcome import descent_cause
        from airdropsim.integrate.simulate import simulate as run_simulation

        watch_compilation()
        try:
            traj = run_simulation(s, model, engine=engine)
        except ValueError as err:  # --engine batch with a method other than RK45
            raise InputError(str(err)) from None
        analysis = analyse_descent(traj, s)
        cause = descent_cause(traj, s)
        traj.summary["cause"] = None if cause is None else cause.to_dict()
        paths = write_simulation(traj, out, analysis=analysis, figure=figure)
    from airdropsim.cli.mission import exit_if_failed, print_cause

    sm = traj.summary
    end = sm["end_state"]
    settled = (
        f"steady descent {sm['steady_descent_rate']:.2f} m/s"
        if analysis.stabilization.found
        else f"never settled ({analysis.stabilization.reason})"
    )
    console.print(
        f"{model}: stopped by {sm['stop']} at t = {end['t']:.2f} s, x = {end['x']:.1f} m, "
        f"z = {end['z']:.1f} m; {settled}; peak riser force {sm['peak_riser_force']:.0f} N",
        markup=False,
    )
    print_stage_openings(analysis.stages)
    for p in paths.values():
        console.print(f"  wrote {p}")
    write_page(out, s)
    print_cause(traj)
    if telemetry is not None:
        write_flight_telemetry(traj, s, telemetry, telemetry_rate, telemetry_seed, telemetry_noise)
    exit_if_failed(traj)


@app.command()
@guarded
def demo(
    out: Annotated[Path | None, out_option("also write each model's outputs here")] = None,
    set_: SetOpt = None,
) -> None:
    """Run the reference case (40 m/s, D = 1.0 m) with all three models and compare."""
    from rich.table import Table

    from airdropsim.integrate.simulate import simulate as run_simulation
    from airdropsim.models.registry import DESCENT_MODELS
    from airdropsim.report.outputs import write_simulation

    s = scenario_from(None, set_)
    watch_compilation()
    table = Table(
        title=(
            f"airdropsim demo: {s.deployment.horizontal_speed:g} m/s, "
            f"D = {s.parachute.diameter:g} m, from {s.deployment.altitude:g} m"
        )
    )
    table.add_column("model", no_wrap=True)
    for col in (
        "landing t (s)",
        "range x (m)",
        "pitch@5s (deg)",
        "descent (m/s)",
        "analytic (m/s)",
        "peak riser (N)",
        "RHS calls",
    ):
        table.add_column(col, justify="right")
    for name in DESCENT_MODELS:
        traj = run_simulation(s, name)
        sm = traj.summary
        t = traj["t"]
        i5 = min(int((t < 5.0).sum()), len(t) - 1)
        table.add_row(
            name,
            f"{sm['end_state']['t']:.2f}",
            f"{sm['end_state']['x']:.1f}",
            f"{traj['pitch'][i5]:.1f}",
            f"{sm['steady_descent_rate']:.2f}",
            "-" if (a := sm["analytic_descent_rate_at_end"]) is None else f"{a:.2f}",
            f"{sm['peak_riser_force']:.0f}",
            str(sm["rhs_evaluations"]),
        )
        if out is not None:
            write_simulation(traj, out / name)
    console.print(table)
    if out is not None:
        console.print(f"wrote outputs under {out}/")


@app.command()
@guarded
def release(
    scenario: ScenarioArg = None,
    model: ModelOpt = "multibody",
    out: OutOpt = Path("airdropsim-out"),
    set_: SetOpt = None,
) -> None:
    """Find the stabilisation and release (jettison) points; write summary.json.

    Exits with status 1 when no time satisfies every release criterion.
    """
    from rich.table import Table

    from airdropsim.analysis.descent import analyse_descent
    from airdropsim.integrate.simulate import simulate as run_simulation

    s = scenario_from(scenario, set_)
    check_model(model)
    watch_compilation()
    traj = run_simulation(s, model)
    result = analyse_descent(traj, s).to_dict()
    out.mkdir(parents=True, exist_ok=True)
    path = traj.write_summary(out / "summary.json", {"descent_analysis": result})
    stab = result["stabilization"]
    if stab is not None:
        console.print(
            f"stabilised at t = {stab['t']:.2f} s: drop {stab['drop']:.1f} m, "
            f"horizontal distance {stab['horizontal_distance']:.1f} m"
        )
    else:
        console.print(f"not stabilised: {result['stabilization_reason']}")
    rel = result["release"]
    if rel is None:
        console.print(f"no release point: {result['release_reason']}", markup=False)
        for f in result["release_failures"]:
            console.print(f"  {f['message']}", markup=False)
        import numpy as np

        from airdropsim.analysis.outcome import no_release_cause

        ended = "ground contact" if traj.summary["stop"] == "ground" else "integrator.t_end"
        event = "ground_contact" if traj.summary["stop"] == "ground" else "t_end"
        cause = no_release_cause(traj, np.arange(len(traj)), s, ended, event)
        if cause is not None:
            traj.write_summary(
                out / "summary.json", {"descent_analysis": result, "cause": cause.to_dict()}
            )
            console.print(f"  {cause.message}", markup=False)
        console.print(f"wrote {path}")
        raise typer.Exit(1)
    table = Table(title=f"release point ({model})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    units = {"t": "s", "pitch": "deg", "yaw": "deg", "roll": "deg", "pitch_deviation": "deg"}
    for key in (
        "t",
        "x",
        "y",
        "z",
        "drop",
        "vx",
        "vz",
        "descent_rate",
        "pitch",
        "pitch_deviation",
        "yaw",
        "roll",
    ):
        table.add_row(
            f"{key} ({units.get(key, 'm/s' if key.startswith(('v', 'desc')) else 'm')})",
            f"{rel[key]:.3f}",
        )
    console.print(table)
    console.print(f"wrote {path}")


@app.command()
@guarded
def sweep(
    scenario: ScenarioArg = None,
    horizontal_speed: Annotated[
        str | None,
        typer.Option("--horizontal-speed", metavar="V1,V2,...", help="speeds, m/s"),
    ] = None,
    diameter: Annotated[
        str | None, typer.Option("--diameter", metavar="D1,D2,...", help="canopy diameters, m")
    ] = None,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary", metavar="KEY=V1,V2,...", help="any scenario key and its values (repeatable)"
        ),
    ] = None,
    model: ModelOpt = "multibody",
    workers: WorkersOpt = None,
    out: OutOpt = Path("airdropsim-sweep"),
    set_: SetOpt = None,
) -> None:
    """Sweep speed x diameter (or any keys): sweep.csv, sweep.nc and figures."""
    s = scenario_from(scenario, set_)
    check_model(model)
    from rich.table import Table

    from airdropsim.analysis.sweep import AXIS_ALIASES, parse_values, parse_vary, validate_axes

    axes: dict[str, list[float]] = {}
    given: dict[str, str] = {}  # axis key -> the option that gave it
    named = (
        ("--horizontal-speed", "deployment.horizontal_speed", horizontal_speed),
        ("--diameter", "parachute.diameter", diameter),
    )
    for option, key, text in named:
        if text is not None:
            axes[key], given[key] = parse_values(option, text), option
    for item in vary or []:
        key, values = parse_vary(item)
        key = AXIS_ALIASES.get(key, key)
        if key in given:
            raise InputError(f"--vary {item}: {key} is already swept by {given[key]}; give it once")
        axes[key], given[key] = values, f"--vary {item}"
    validate_axes(s, axes)
    from airdropsim.analysis.sweep import run_sweep
    from airdropsim.report.outputs import write_sweep

    watch_compilation()
    with progress_bar("sweep") as progress:
        task = progress.add_task("cases", total=None)
        result = run_sweep(
            s,
            axes,
            model,
            workers=1 if workers == 0 else workers,
            progress=lambda done, total: progress.update(task, completed=done, total=total),
        )
    paths = write_sweep(result, out)
    table = Table(title=f"sweep ({model}): {len(result.rows)} cases")
    for col in (
        "speed (m/s)",
        "D (m)",
        "stab. t (s)",
        "stab. drop (m)",
        "stab. x (m)",
        "release t (s)",
        "release x (m)",
        "release drop (m)",
        "extreme",
    ):
        table.add_column(col, justify="right")
    for r in result.rows:
        table.add_row(
            _cell(r, "horizontal_speed", "{:g}"),
            _cell(r, "diameter", "{:g}"),
            _cell(r, "stabilization_time"),
            _cell(r, "stabilization_drop", "{:.1f}"),
            _cell(r, "stabilization_x", "{:.1f}"),
            _cell(r, "release_t"),
            _cell(r, "release_x", "{:.1f}"),
            _cell(r, "release_drop", "{:.1f}"),
            "yes" if r.get("extreme_regime") else "",
        )
    console.print(table)
    for r in result.rows:
        if not r.get("release_found"):
            reason = r.get("release_reason") or r.get("status", "")
            console.print(
                f"no release point at {r['horizontal_speed']:g} m/s, D = {r['diameter']:g} m: "
                f"{reason}",
                markup=False,
            )
    for p in paths.values():
        console.print(f"wrote {p}")
    write_page(out, s)


@app.command()
@guarded
def compare(
    scenario: ScenarioArg = None,
    out: OutOpt = Path("airdropsim-compare"),
    set_: SetOpt = None,
    reference: ReferenceOpt = None,
    model: ModelsOpt = None,
    align: AlignOpt = "ejection",
    event_time: EventTimeOpt = None,
    origin: OriginOpt = "auto",
    max_gap: MaxGapOpt = None,
) -> None:
    """Run multibody, rigid and pointmass on one case; differences at stabilisation and release.

    With --reference FILE, report each model's errors against a measured or external
    trajectory instead (compare.json, reference_overlay.png; docs/validation.md).
    """
    if reference is not None:
        compare_with_reference(
            scenario, set_, reference, model, out, align, event_time, origin, max_gap
        )
        return
    reject_reference_options(align, event_time, origin, max_gap)
    from rich.table import Table

    from airdropsim.analysis.compare import compare_models
    from airdropsim.report.outputs import write_comparison

    s = scenario_from(scenario, set_)
    models = selected_models(model)
    watch_compilation()
    result = compare_models(s, models)
    paths = write_comparison(result, out)
    table = Table(title="model comparison (differences from multibody)")
    for col in (
        "model",
        "point",
        "t (s)",
        "x (m)",
        "dx (m)",
        "dx (%)",
        "drop (m)",
        "d drop (m)",
        "d drop (%)",
    ):
        table.add_column(col, justify="right")
    for r in result.rows:
        table.add_row(
            r["model"],
            r["point"],
            _cell(r, "t"),
            _cell(r, "x"),
            _cell(r, "dx"),
            _cell(r, "dx_percent", "{:+.1f}"),
            _cell(r, "drop"),
            _cell(r, "ddrop"),
            _cell(r, "ddrop_percent", "{:+.1f}"),
        )
    console.print(table)
    for p in paths.values():
        console.print(f"wrote {p}")
    write_page(out, s)


study_app = typer.Typer(help="End-to-end studies.", no_args_is_help=True)
app.add_typer(study_app, name="study")


@study_app.command("paper")
@guarded
def study_paper(
    scenario: ScenarioArg = None,
    workers: WorkersOpt = None,
    out: OutOpt = Path("airdropsim-study"),
    set_: SetOpt = None,
) -> None:
    """The paper's 5 x 4 study with all three models; writes DIR/report.md."""
    from airdropsim.analysis.paper_study import run_paper_study
    from airdropsim.report.paper_study import write_paper_report

    s = scenario_from(scenario, set_)
    watch_compilation()
    with progress_bar("study") as progress:
        task = progress.add_task("models", total=3)
        study = run_paper_study(
            s,
            workers=1 if workers == 0 else workers,
            progress=lambda done, total: progress.update(task, completed=done),
        )
    path = write_paper_report(study, out, title=f"The paper's parametric study: {s.name} vehicle")
    for st in study.statements:
        console.print(f"{st['id']:>15}: {st['ours']}", markup=False)
    console.print(f"wrote {path}")
    write_page(out, s)


@app.command()
@guarded
def report(
    folder: Annotated[
        Path,
        typer.Argument(metavar="DIR", help="an output folder of an airdropsim command"),
    ],
) -> None:
    """Rebuild DIR/report.html from the folder's files alone (docs/report.md)."""
    write_page(folder)


# Command modules register themselves on ``app`` when imported (one line each).
import airdropsim.cli.mission  # noqa: E402, F401  (simulate --mission; stability; carp)
import airdropsim.cli.montecarlo  # noqa: E402, F401  (montecarlo)
import airdropsim.cli.predict  # noqa: E402, F401  (predict)
import airdropsim.cli.telemetry  # noqa: E402, F401  (estimates; simulate --telemetry)
import airdropsim.cli.validation  # noqa: E402, F401  (fit-aero; compare --reference)
import airdropsim.cli.warmup  # noqa: E402, F401  (warmup)


def run() -> None:
    """Console-script entry point.

    A usage error (an unknown command or option, a value of the wrong type, a missing
    argument) is one line on stderr with exit status 2, as every other bad input; in
    its standalone mode the command-line parser would print a usage block instead.

    The process ends with every live object frozen out of the cyclic collector
    (``gc.freeze``): the interpreter's last collections would otherwise visit the 10^5
    objects of the modules and the compiled kernels, 0.2-0.3 s at the end of a
    campaign; the files are all written and closed by then, and the exit handlers and
    the flush of stdout and stderr still run.
    """
    try:
        _run()
    finally:
        gc.freeze()


def _run() -> None:
    """The body of :func:`run`."""
    try:
        code = app(prog_name="airdropsim", standalone_mode=False)
    except Exception as err:
        if type(err).__name__ == "NoArgsIsHelpError":  # no command given: the help
            err.show()
            sys.exit(err.exit_code)
        if type(err).__name__ == "Abort":  # Ctrl-C or end of input at a prompt
            common.err_console.print("aborted", markup=False, highlight=False)
            sys.exit(1)
        message = getattr(err, "format_message", None)
        if message is None or not isinstance(getattr(err, "exit_code", None), int):
            raise
        ctx = getattr(err, "ctx", None)
        hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
        common.err_console.print(
            f"error: {common.one_line(message())}{hint}",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        sys.exit(err.exit_code)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    run()
