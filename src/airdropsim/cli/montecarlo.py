"""``airdropsim montecarlo``: the dispersion campaign; and ``simulate --sample K``.

The command parses its options, calls ``analysis.montecarlo.run_campaign`` and
``report.dispersion_plot.plot_dispersion``, and prints the summary.  Every bad input
(an unknown dispersed key, ``sd < 0``, ``lo >= hi``, ``--samples 0``, conflicting
executors) is a one-line error with exit status 2.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from airdropsim.cli.common import (
    InputError,
    ModelOpt,
    ScenarioArg,
    SetOpt,
    WorkersOpt,
    app,
    check_model,
    console,
    err_console,
    guarded,
    note,
    out_option,
    scenario_from,
    watch_compilation,
    write_page,
)

#: The figure's module (matplotlib: 0.4 s), imported while the campaign's workers run.
FIGURE_MODULE = "airdropsim.report.dispersion_plot"
#: The help texts' names of ``analysis.montecarlo.ENGINES`` and ``END_POINTS`` and its
#: default chunk size (the module is imported only when a campaign runs; a test keeps
#: these equal to the library's).
ENGINE_HELP = "integrator: batch (compiled RK45) or scipy (solve_ivp, the reference)"
END_POINT_HELP = (
    "folded_fall (the descent from the deployment state and the folded UAV's impact) or "
    "level_flight (the whole mission, ejection to level flight)"
)
CHUNK_HELP = "samples per chunk (one batch, one task; default 256)"

__all__ = ["montecarlo", "simulate_sample"]


def _progress(quiet: bool):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        "[bold]samples",
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
        disable=quiet,
    )


def _stop_bar(bar) -> None:
    """Stop the progress bar and wait for its refresh thread to end (rich's ``stop`` only
    asks it to), so that the figure's fork finds no other thread; should rich keep the
    thread elsewhere, the figure is drawn in line, after the files."""
    thread = getattr(getattr(bar, "live", None), "_refresh_thread", None)
    bar.stop()
    if thread is not None:
        thread.join(timeout=1.0)


def _figure_job(out: Path):
    """The dispersion figure of a campaign's result into ``out`` (drawn beside its files,
    and written as they are: ``results.campaign.atomic_write``, so a run ended while it
    draws leaves no part of it under its name)."""

    def draw(result) -> None:
        from airdropsim.report.dispersion_plot import DEFAULT_NAME, plot_dispersion
        from airdropsim.results.campaign import atomic_write

        atomic_write(out / DEFAULT_NAME, lambda fh: plot_dispersion(result, fh))

    return draw


@app.command()
@guarded
def montecarlo(
    scenario: ScenarioArg = None,
    samples: Annotated[
        int, typer.Option("--samples", metavar="N", help="number of samples N")
    ] = 1000,
    seed: Annotated[
        int,
        typer.Option(
            "--seed", metavar="S", help="seed S: sample k draws from SeedSequence(S) child k"
        ),
    ] = 0,
    workers: WorkersOpt = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            metavar="ADDR",
            help="dask.distributed scheduler address, tcp://host:port",
        ),
    ] = None,
    cluster: Annotated[
        str | None,
        typer.Option(
            "--cluster",
            metavar="local:K",
            help="start a dask LocalCluster of K workers on 127.0.0.1",
        ),
    ] = None,
    model: ModelOpt = "multibody",
    engine: Annotated[str, typer.Option("--engine", metavar="NAME", help=ENGINE_HELP)] = "batch",
    end_point: Annotated[
        str, typer.Option("--end-point", metavar="NAME", help=END_POINT_HELP)
    ] = "folded_fall",
    chunk_size: Annotated[
        int | None, typer.Option("--chunk-size", metavar="N", help=CHUNK_HELP)
    ] = None,
    out: Annotated[Path, out_option()] = Path("airdropsim-montecarlo"),
    resume: Annotated[
        bool, typer.Option("--resume", help="skip the chunks already written in --out")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="no progress bar or notes")] = False,
    until_ci: Annotated[
        float | None,
        typer.Option(
            "--until-ci",
            metavar="H",
            help="stop once the 95 % Wilson half-width of P(success) is below H",
        ),
    ] = None,
    tolerance: Annotated[
        float,
        typer.Option("--tolerance", metavar="M", help="success radius about the nominal impact, m"),
    ] = 10.0,
    set_: SetOpt = None,
) -> None:
    """Monte Carlo dispersion of the impact point after release (samples.csv, summary.json).

    Also writes montecarlo.nc, dispersion.png and the chunk files that --resume reuses.
    Ctrl-C (or SIGTERM) ends the workers and exits with 130 (143), saying how many
    chunks are on disk for --resume.
    """
    import signal

    def terminated(signum, frame):  # SIGTERM: stop as Ctrl-C does, workers included
        stopped["by"] = "terminated"
        raise KeyboardInterrupt

    stopped = {"by": "interrupted"}
    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        _montecarlo(
            scenario, samples, seed, workers, scheduler, cluster, model, engine, end_point,
            chunk_size, out, resume, quiet, until_ci, tolerance, set_,
        )  # fmt: skip
    except KeyboardInterrupt as err:
        done = getattr(err, "done", None)
        total = getattr(err, "total", None)
        if done is None:
            size = chunk_size or 256
            done = len(list((out / "chunks").glob("chunk_*.npz")))
            total = (max(samples, 1) + size - 1) // size
        err_console.print(
            f"{stopped['by']} after {done} of {total} chunks; rerun with --resume",
            markup=False,
            highlight=False,
        )
        raise typer.Exit(130 if stopped["by"] == "interrupted" else 143) from None
    finally:
        signal.signal(signal.SIGTERM, previous)


def _montecarlo(
    scenario, samples, seed, workers, scheduler, cluster, model, engine, end_point,
    chunk_size, out, resume, quiet, until_ci, tolerance, set_,
) -> None:  # fmt: skip
    """The body of :func:`montecarlo` (a :class:`CampaignInterrupted` is re-raised as a
    ``KeyboardInterrupt`` carrying its counts)."""
    s = scenario_from(scenario, set_)
    check_model(model)
    from airdropsim.analysis.montecarlo import (
        DEFAULT_CHUNK_SIZE,
        Campaign,
        CampaignError,
        CampaignInterrupted,
        check_options,
        run_campaign,
    )
    from airdropsim.scenario.dispersion import nominal_notes

    if chunk_size is None:
        chunk_size = DEFAULT_CHUNK_SIZE
    try:
        check_options(
            samples, workers=workers, scheduler=scheduler, cluster=cluster, until_ci=until_ci
        )
        if not s.dispersion:
            raise CampaignError(
                "dispersion: the scenario disperses nothing (an empty [dispersion] table)"
            )
        campaign = Campaign(s, seed, model, engine, end_point, chunk_size, tolerance)
        if not quiet:
            for line in nominal_notes(s):
                note(f"note: {line}")
            watch_compilation()
        with _progress(quiet) as bar:
            task = bar.add_task("samples", total=samples, rate="")
            start: dict[str, Any] = {}

            def progress(done: int, total: int) -> None:
                import time

                now = time.perf_counter()
                if "t" not in start:
                    start.update(t=now, n=done)
                dt = now - start["t"]
                rate = (done - start["n"]) / dt if dt > 0 else 0.0
                bar.update(task, completed=done, total=total, rate=f"{rate:.0f}/s" if rate else "")

            run = run_campaign(
                campaign,
                samples,
                out,
                workers=workers,
                scheduler=scheduler,
                cluster=cluster,
                resume=resume,
                until_ci=until_ci,
                progress=progress,
                notify=None if quiet else note,
                prefetch=(FIGURE_MODULE,),
                beside=("the dispersion figure", _figure_job(out)),
                workers_done=lambda: _stop_bar(bar),
            )
    except CampaignError as err:
        raise InputError(str(err)) from None
    except CampaignInterrupted as err:
        stop = KeyboardInterrupt()
        stop.done, stop.total = err.done, err.total  # type: ignore[attr-defined]
        raise stop from None
    from airdropsim.report.dispersion_plot import DEFAULT_NAME

    paths = {**run.paths, "figure": out / DEFAULT_NAME}
    sm = run.result.summary
    lo, hi = sm["success_wilson_95"]
    what = "level-flight point" if sm.get("end_point") == "level_flight" else "impact"
    console.print(
        f"{sm['samples']} samples ({model}, {engine}, seed {seed}, end point "
        f"{sm.get('end_point')}): {sm['ok']} ok; "
        f"P(success within {tolerance:g} m) = {_pct(sm['success_probability'])} "
        f"[95 % Wilson {_pct(lo)} - {_pct(hi)}]"
        + ("; stopped early by --until-ci" if sm["stopped_early"] else ""),
        markup=False,
    )
    mean = sm["mean_impact_point"]
    console.print(
        f"mean {what} x = {_f(mean[0])} m, z = {_f(mean[1])} m; CEP50 {_f(sm['cep50'])} m, "
        f"R95 {_f(sm['r95'])} m (about the mean); nominal {what} x = "
        f"{_f(sm['nominal'].get('end_x'))} m, z = {_f(sm['nominal'].get('end_z'))} m",
        markup=False,
    )
    pu = sm.get("pullup")
    if pu and pu["samples"]:
        al, n, mh = pu["altitude_loss"], pu["peak_load_factor"], pu["min_height"]
        console.print(
            f"pull-up ({pu['samples']} reached level flight): altitude loss median "
            f"{_f(al['median'])} m, 95 % {_f(al['p95'])} m; peak load factor median "
            f"{_f(n['median'])}, max {_f(n['max'])}; lowest height min {_f(mh['min'])} m",
            markup=False,
        )
    failures = {k: v for k, v in sm["failures"].items() if v}
    if failures:
        console.print(
            "failures: " + ", ".join(f"{k} {v}" for k, v in failures.items()), markup=False
        )
    console.print(
        f"{run.computed_chunks} chunks computed, {run.reused_chunks} reused, "
        f"{run.wall_time:.1f} s ({sm['samples'] / max(run.wall_time, 1e-9):.0f} samples/s)",
        markup=False,
    )
    for p in paths.values():
        console.print(f"wrote {p}", markup=False)
    write_page(out, s)


def simulate_sample(
    scenario, model: str, index: int, seed: int, out: Path, *, mission: bool = False
) -> None:
    """``simulate --sample K --seed S [--mission]``: rerun sample K alone, print its row.

    The row (``DIR/sample.json``) is the one of ``samples.csv`` of a batch-engine
    campaign with the same scenario and seed (end point ``level_flight`` with
    ``mission``), to the bit.  The sample's descent (or, with ``mission``, its whole
    mission, as ``simulate --mission``) is also written as usual.  Exits with 1 when the
    sample failed.
    """
    from airdropsim.analysis.descent import analyse_descent
    from airdropsim.analysis.montecarlo import run_one, sample_scenario
    from airdropsim.integrate.simulate import simulate as run_simulation
    from airdropsim.report.html import write_report
    from airdropsim.report.outputs import prepare_figure, write_simulation
    from airdropsim.report.paths import DEFAULT_TRAJECTORY_NAME
    from airdropsim.results.campaign import write_json
    from airdropsim.scenario.dispersion import check_spec

    if index < 0:
        raise InputError(f"--sample: must be a non-negative index, got {index}")
    if seed < 0:
        raise InputError(f"--seed: must be non-negative, got {seed}")
    if not scenario.dispersion:
        raise InputError("--sample: the scenario has no [dispersion] table to draw from")
    check_spec(scenario)
    watch_compilation()
    end_point = "level_flight" if mission else "folded_fall"
    row = run_one(scenario, seed, index, model, end_point=end_point)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"sample": write_json(out / "sample.json", row)}
    _, sc, _reason = sample_scenario(scenario, seed, index)
    if sc is not None and mission:
        from airdropsim.cli.mission import simulate_mission

        simulate_mission(sc, model, out)
    elif sc is not None:
        with prepare_figure(DEFAULT_TRAJECTORY_NAME) as figure:  # it loads matplotlib meanwhile
            traj = run_simulation(sc, model)
            analysis = analyse_descent(traj, sc)
            paths.update(write_simulation(traj, out, analysis=analysis, figure=figure))
        paths["report"] = write_report(out, sc)
    console.print(f"sample {index} (seed {seed}, {model}): {row['status']}", markup=False)
    for key in scenario.dispersion:
        console.print(f"  {key} = {row[key]!r}", markup=False)
    for key in (
        "release_t",
        "release_x",
        "release_y",
        "release_z",
        "release_descent_rate",
        "cut_t",
        *(
            ("level_t", "level_x", "level_y", "level_z", "altitude_loss")
            if mission
            else ("impact_t", "impact_x", "impact_z", "impact_speed")
        ),
    ):
        console.print(f"  {key} = {row[key]!r}", markup=False)
    for p in paths.values():
        console.print(f"  wrote {p}", markup=False)
    if row["status"] != "ok":
        raise typer.Exit(1)


def _pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.1f} %"


def _f(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.2f}"
