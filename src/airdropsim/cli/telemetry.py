"""Telemetry on the command line: ``simulate --telemetry DIR`` and ``estimates``.

``simulate --telemetry DIR`` writes what a flight controller would have logged during
the simulated flight (``telemetry/flight_log.py``); ``estimates`` reads telemetry (an
estimates CSV, a MAVLink ``.tlog``, a PX4 ``.ulg`` or a live MAVLink stream) into a
normalised ``estimates.csv`` and prints the wind estimated from its last window.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from airdropsim.cli.common import (
    EXIT_BAD_INPUT,
    InputError,
    OutOpt,
    SetOpt,
    app,
    console,
    err_console,
    fail,
    folder_problem,
    guarded,
    scenario_from,
    warn,
)

if TYPE_CHECKING:
    from airdropsim.results.trajectory import Trajectory
    from airdropsim.scenario.schema import Scenario
    from airdropsim.telemetry.estimate import EstimateSeries, TelemetryFrame

__all__ = ["TelemetryOpt", "check_telemetry_options", "estimates", "write_flight_telemetry"]

TelemetryOpt = Annotated[
    Path | None,
    typer.Option(
        "--telemetry",
        metavar="DIR",
        help="also write what a flight controller would have logged: DIR/telemetry.csv, "
        "DIR/telemetry.tlog (MAVLink), DIR/telemetry.json (noise model and draw)",
    ),
]
TelemetryRateOpt = Annotated[
    float,
    typer.Option("--telemetry-rate", metavar="HZ", help="telemetry rate, Hz (with --telemetry)"),
]


def _check_seed(value: int) -> int:
    """``--telemetry-seed N``: 0 or more (numpy's seeds), refused while parsing (exit 2)."""
    if value is not None and value < 0:
        fail(f"--telemetry-seed: must be 0 or more, got {value}", EXIT_BAD_INPUT)
    return value


TelemetrySeedOpt = Annotated[
    int,
    typer.Option(
        "--telemetry-seed",
        metavar="N",
        help="seed of the telemetry noise, 0 or more (with --telemetry)",
        callback=_check_seed,
    ),
]
TelemetryNoiseOpt = Annotated[
    bool,
    typer.Option(
        "--telemetry-noise/--no-telemetry-noise",
        help="add the documented GNSS and IMU noise (docs/telemetry.md) or write the truth",
    ),
]

#: Highest telemetry rate accepted, Hz (a flight controller streams at most a few hundred).
MAX_RATE = 1000.0
#: Estimates per second of ``--telemetry`` (a flight controller's usual log rate), Hz.
DEFAULT_RATE = 10.0


def check_telemetry_options(telemetry: Path | None, rate: float, sample: int | None) -> None:
    """Refuse bad telemetry options before any integration (exit 2)."""
    if telemetry is None:
        if rate != DEFAULT_RATE:
            warn(f"--telemetry-rate {rate:g} is ignored without --telemetry DIR")
        return
    if not (math.isfinite(rate) and 0 < rate <= MAX_RATE):
        raise InputError(f"--telemetry-rate: must be in (0, {MAX_RATE:g}] Hz, got {rate:g}")
    if sample is not None:
        raise InputError(
            "--telemetry works with simulate and simulate --mission, not with --sample"
        )
    problem = folder_problem("--telemetry", telemetry)
    if problem is not None:
        raise InputError(problem)


def write_flight_telemetry(
    traj: Trajectory, s: Scenario, out: Path, rate: float, seed: int, noise: bool
) -> None:
    """Write the telemetry files of ``traj`` and list them."""
    from airdropsim.telemetry.estimate import TelemetryFrame
    from airdropsim.telemetry.flight_log import simulated_telemetry, write_telemetry
    from airdropsim.telemetry.noise import NoiseModel

    tel = simulated_telemetry(traj.columns, rate, None if noise else NoiseModel.off(), seed)
    paths = write_telemetry(out, tel, TelemetryFrame.from_scenario(s))
    console.print(
        f"telemetry: {len(tel.estimates)} estimates at {rate:g} Hz, "
        + (f"noise seed {seed}" if noise else "no noise"),
        markup=False,
    )
    for p in paths.values():
        console.print(f"  wrote {p}")


def read_any(source: Path, frame: TelemetryFrame) -> EstimateSeries:
    """Read an estimates CSV, a ``.tlog`` or a ``.ulg`` by its extension."""
    from airdropsim.telemetry.csv_io import read_estimates_csv
    from airdropsim.telemetry.tlog_io import read_tlog
    from airdropsim.telemetry.ulog_io import read_ulog

    readers = {".csv": read_estimates_csv, ".tlog": read_tlog, ".ulg": read_ulog}
    reader = readers.get(source.suffix.lower())
    if reader is None:
        raise InputError(f"{source}: unknown telemetry format (known: {', '.join(readers)})")
    series = reader(source, frame)
    for line in series.warnings:
        warn(line)
    return series


@app.command()
@guarded
def estimates(
    source: Annotated[
        Path | None,
        typer.Argument(
            metavar="FILE", help="telemetry file: estimates .csv, MAVLink .tlog, PX4 .ulg"
        ),
    ] = None,
    scenario: Annotated[
        Path | None,
        typer.Option("--scenario", metavar="FILE", help="scenario TOML (track heading, [site])"),
    ] = None,
    mavlink: Annotated[
        str | None,
        typer.Option(
            "--mavlink",
            metavar="ADDRESS",
            help="live MAVLink stream, a network address: udpin:, udpout:, udp:, tcp: or "
            "tcpin:HOST:PORT, e.g. udpin:127.0.0.1:14550",
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            metavar="S",
            help="live stream: seconds without an estimate that end it (finite, > 0)",
        ),
    ] = 5.0,
    window: Annotated[
        float, typer.Option("--window", metavar="S", help="wind-estimate window, s")
    ] = 5.0,
    out: OutOpt = Path("airdropsim-estimates"),
    set_: SetOpt = None,
) -> None:
    """Read telemetry into DIR/estimates.csv and print the wind estimated from its end.

    Files are read whole: a bad message or row refuses the file with one line (exit 2).
    A live stream (a network address: udpin:, udpout:, udp:, tcp:, tcpin:) skips bad
    messages with a warning and ends once --timeout seconds have passed without an
    estimate (heartbeats alone do not keep it going).
    """
    from airdropsim.telemetry.csv_io import write_estimates_csv
    from airdropsim.telemetry.estimate import EstimateSeries, TelemetryFrame
    from airdropsim.telemetry.wind_estimate import estimate_wind

    if (source is None) == (mavlink is None):
        raise InputError("give exactly one of a telemetry FILE and --mavlink ADDRESS")
    if not (math.isfinite(window) and window > 0):
        raise InputError(f"--window: must be a finite number of seconds > 0, got {window!r}")
    if mavlink is not None:
        from airdropsim.telemetry.live import check_stream_options

        check_stream_options(mavlink, timeout)  # before the scenario, the port or any work
    s = scenario_from(scenario, set_)
    frame = TelemetryFrame.from_scenario(s)
    if mavlink is not None:
        from airdropsim.telemetry.live import LiveMavlink

        def warn(text: str) -> None:
            err_console.print(f"warning: {text}", markup=False, highlight=False, soft_wrap=True)

        with LiveMavlink(mavlink, frame, timeout=timeout, warn=warn) as live:
            received = list(live)
        if not received:
            raise InputError(str(live.end_reason))
        err_console.print(live.end_reason, markup=False, highlight=False, soft_wrap=True)
        series = EstimateSeries.from_estimates(received, source=mavlink)
    else:
        series = read_any(source, frame)
    out.mkdir(parents=True, exist_ok=True)
    path = write_estimates_csv(out / "estimates.csv", series, frame, f"read from {series.source}")
    console.print(
        f"{len(series)} estimates from {series.source}, t = {series.t[0]:.3f} .. "
        f"{series.t[-1]:.3f} s",
        markup=False,
    )
    if len(series) >= 3:
        try:
            wind = estimate_wind(series.t, series.velocity, window)
        except ValueError as err:
            raise InputError(str(err)) from None
        sx, sz = wind.sigma
        console.print(
            f"wind over the last {window:g} s ({wind.n} estimates): x {wind.wind[0]:.2f} "
            f"+- {sx:.2f} m/s, z {wind.wind[2]:.2f} +- {sz:.2f} m/s; {wind.speed:.2f} m/s from "
            f"{wind.from_heading(frame.track_heading):.0f} deg (valid under a settled canopy)",
            markup=False,
        )
    console.print(f"  wrote {path}")
