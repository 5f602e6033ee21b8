"""``airdropsim predict``: live release prediction from a telemetry replay or stream.

``predict --replay FILE`` (an estimates ``.csv`` with its ``#`` header, a MAVLink
``.tlog``, a PX4 ``.ulg``) or ``predict --mavlink udpin:127.0.0.1:PORT`` runs every
estimate through a :class:`~airdropsim.predict.predictor.Predictor` and writes
``DIR/predictions.csv`` (one row per update, flushed as it is made) and
``DIR/prediction.png`` (the convergence figure).  A file is read whole first (a bad file
is one line, exit 2); a live stream skips bad messages with a warning and ends after
``--timeout`` s without an estimate, with the last prediction written (exit 2 if nothing came).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from airdropsim.cli.common import (
    InputError,
    ModelOpt,
    OutOpt,
    SetOpt,
    app,
    console,
    err_console,
    guarded,
    scenario_from,
)

__all__ = ["predict"]

#: The option of each predictor setting whose option is not ``--`` + its name.
_OPTIONS = {
    "floor_height": "--floor",
    "assimilate": "--filter/--no-filter",
    "line_stretch_time": "--line-stretch-time",
    "follow_canopy": "--follow-canopy/--no-follow-canopy",
}


@app.command()
@guarded
def predict(
    replay: Annotated[
        Path | None,
        typer.Option(
            "--replay", metavar="FILE", help="telemetry file: estimates .csv, MAVLink .tlog, .ulg"
        ),
    ] = None,
    mavlink: Annotated[
        str | None,
        typer.Option(
            "--mavlink", metavar="ADDRESS", help="live MAVLink stream, e.g. udpin:127.0.0.1:14550"
        ),
    ] = None,
    scenario: Annotated[
        Path | None,
        typer.Option(
            "--scenario",
            metavar="FILE",
            help="scenario TOML with its [dispersion] (default: the embedded reference, in "
            "calm air: give wind.turbulence for a flight in turbulence)",
        ),
    ] = None,
    model: ModelOpt = "multibody",
    end_point: Annotated[
        str, typer.Option("--end-point", metavar="NAME", help="folded_fall or level_flight")
    ] = "folded_fall",
    seed: Annotated[int, typer.Option("--seed", metavar="N", help="seed of every draw")] = 0,
    deadline: Annotated[
        float, typer.Option("--deadline", metavar="MS", help="wall time per update, ms")
    ] = 200.0,
    samples: Annotated[
        int | None,
        typer.Option(
            "--samples", metavar="N", help="fixed sample count (reproducible on any machine)"
        ),
    ] = None,
    min_samples: Annotated[
        int, typer.Option("--min-samples", metavar="N", help="floor of the sample count")
    ] = 4,
    max_samples: Annotated[
        int, typer.Option("--max-samples", metavar="N", help="most samples per update")
    ] = 256,
    floor: Annotated[
        float | None,
        typer.Option(
            "--floor", metavar="M", help="floor height, m (default flight.pullup.min_height)"
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout", metavar="S", help="live stream: seconds without an estimate that end it"
        ),
    ] = 5.0,
    threads: Annotated[
        int | None, typer.Option("--threads", metavar="N", help="compiled-engine threads")
    ] = None,
    use_filter: Annotated[
        bool,
        typer.Option(
            "--filter/--no-filter",
            help="estimate the canopy and the air from the history with an ensemble filter",
        ),
    ] = True,
    ensemble: Annotated[
        int, typer.Option("--ensemble-size", metavar="N", help="ensemble filter members")
    ] = 64,
    time_origin: Annotated[
        float,
        typer.Option(
            "--time-origin",
            metavar="S",
            help="the scenario's t = 0 (the deployment) on the stream's clock, s (0: the "
            "simulator's telemetry; a flight controller's time since boot needs its time)",
        ),
    ] = 0.0,
    line_stretch: Annotated[
        float,
        typer.Option(
            "--line-stretch-time",
            metavar="S",
            help="line stretch on the scenario's clock, s: the origin of timed canopy-stage "
            "triggers (0: a descent from the deployment)",
        ),
    ] = 0.0,
    canopy_sigmas: Annotated[
        float,
        typer.Option(
            "--canopy-sigmas",
            metavar="K",
            help="the canopy check: the stream's drag area more than K sd from the stage "
            "flown is inconsistent (followed to a stage it fits, else advise wait; inf: no "
            "check)",
        ),
    ] = 3.0,
    follow_canopy: Annotated[
        bool,
        typer.Option(
            "--follow-canopy/--no-follow-canopy",
            help="fly the canopy stage the stream's drag area fits when it is not the stage "
            "of the trigger rules (--no-follow-canopy: keep the rules' stage, advise wait)",
        ),
    ] = True,
    out: OutOpt = Path("airdropsim-predict"),
    set_: SetOpt = None,
) -> None:
    """Predict when and where to cut from telemetry: DIR/predictions.csv, DIR/prediction.png.

    Each estimate is one update: a short Monte Carlo from it to the release criteria and
    on to the end point, within --deadline (the sample count adapts; --samples fixes it).
    """
    if (replay is None) == (mavlink is None):
        raise InputError("give exactly one of --replay FILE and --mavlink ADDRESS")
    if mavlink is not None:
        from airdropsim.telemetry.live import check_stream_options

        check_stream_options(mavlink, timeout)  # before the predictor, the folder, the port
    if samples is not None:
        min_samples = max_samples = samples
    if not (math.isfinite(deadline) and deadline > 0):  # in the option's ms, not in s
        raise InputError(f"--deadline: must be a positive number of milliseconds, got {deadline!r}")
    from airdropsim.predict.settings import PredictorSettings, PredictorSettingsError

    try:
        settings = PredictorSettings(
            seed=seed,
            model=model,
            end_point=end_point,
            deadline=deadline / 1000.0,
            min_samples=min_samples,
            max_samples=max_samples,
            floor_height=floor,
            threads=threads,
            assimilate=use_filter,
            ensemble_size=ensemble,
            time_origin=time_origin,
            line_stretch_time=line_stretch,
            canopy_sigmas=canopy_sigmas,
            follow_canopy=follow_canopy,
        )
    except PredictorSettingsError as err:
        name, _, rule = str(err).partition(": ")
        if samples is not None and name in ("min_samples", "max_samples"):
            option = "--samples"
        else:
            option = _OPTIONS.get(name, "--" + name.replace("_", "-"))
        raise InputError(f"{option}: {rule}") from None
    s = scenario_from(scenario, set_)
    from airdropsim.cli.telemetry import read_any
    from airdropsim.telemetry.estimate import TelemetryFrame

    frame = TelemetryFrame.from_scenario(s)
    series = read_any(replay, frame) if replay is not None else None
    from airdropsim.predict.predictor import Predictor
    from airdropsim.predict.stream import run_stream
    from airdropsim.report.prediction_plot import plot_predictions

    try:
        predictor = Predictor(s, settings)
    except (PredictorSettingsError, ValueError) as err:
        raise InputError(str(err)) from None
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "predictions.csv"
    if series is not None:
        preds, seen = run_stream(predictor, series, csv_path)
        source = str(series.source)
    else:
        from airdropsim.telemetry.live import LiveMavlink

        def warn(text: str) -> None:
            err_console.print(f"warning: {text}", markup=False, highlight=False, soft_wrap=True)

        with LiveMavlink(mavlink, frame, timeout=timeout, warn=warn) as live:
            preds, seen = run_stream(predictor, live, csv_path)
        if not preds:
            raise InputError(str(live.end_reason))
        err_console.print(live.end_reason, markup=False, highlight=False, soft_wrap=True)
        source = mavlink
    import numpy as np

    track = np.array([e.position for e in seen])
    png = plot_predictions(preds, track, out / "prediction.png", f"predict: {source}")
    last = preds[-1]
    late = sum(p.late for p in preds)
    console.print(
        f"{len(preds)} updates from {source}; samples per update "
        f"{min(p.samples for p in preds)}..{max(p.samples for p in preds)}; "
        f"{late} late (deadline {deadline:g} ms)",
        markup=False,
    )
    console.print(
        f"last (t = {last.t:.2f} s): {last.recommendation}: {last.reason}; release at "
        f"{last.release_t:.2f} s (90 %: {last.release_t_lo:.2f} .. {last.release_t_hi:.2f}); "
        f"end point ({last.end_x:.1f}, {last.end_z:.1f}) m",
        markup=False,
    )
    inconsistent = sum(not p.canopy_consistent for p in preds)
    followed = sum(p.stage_source == "stream" for p in preds)
    if (inconsistent or followed) and predictor.calm_air:
        what = [f"found the canopy inconsistent at {inconsistent}"] if inconsistent else []
        if followed:
            what.append(f"flew a stage the stream measured at {followed}")  # of the updates
        err_console.print(
            f"note: in calm air the canopy check {' and '.join(what)} of {len(preds)} "
            "updates: the scenario has no turbulence, so a vertical gust reads as another "
            "canopy; if the flight was in turbulence, replay it with "
            "--set wind.turbulence=light|moderate|severe (docs/prediction.md)",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
    from airdropsim.report.html import write_prediction_report

    page = write_prediction_report(csv_path, out, s)
    console.print(f"  wrote {csv_path}\n  wrote {png}\n  wrote {page}", markup=False)
