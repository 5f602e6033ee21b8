"""PNG figures of one trajectory and of several models side by side.

The figures only read :class:`~airdropsim.results.trajectory.Trajectory` objects
(columns and summary); nothing here recomputes physics.  Every figure is built on
its own :class:`matplotlib.figure.Figure` with an Agg canvas, so no pyplot global
state is touched and figures can be rendered from several threads at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

from airdropsim.report.paths import DEFAULT_TRAJECTORY_NAME, output_path
from airdropsim.results.trajectory import COLUMNS, Trajectory

#: Resolution of every PNG written here, dots per inch.
DPI = 150

#: Size of the single-trajectory figure, inches.
TRAJECTORY_FIGSIZE = (12.0, 9.0)

#: Size of the model-comparison figure, inches.
COMPARISON_FIGSIZE = (12.0, 8.0)

#: Length of the early-descent zoom window, s (extended to cover every marker).
ZOOM_WINDOW = 10.0

#: Time panels compress the steady tail after the zoom window into this share of the width
#: when the tail is longer than the window (the interesting motion is early).
TAIL_WIDTH = 0.3

#: The riser force goes on a log axis when its peak exceeds its median by this factor.
LOG_FORCE_RATIO = 5.0

#: Line style of each known model in comparisons; other models cycle through EXTRA_STYLES.
MODEL_STYLES: dict[str, str] = {"multibody": "-", "rigid": "--", "pointmass": ":"}
EXTRA_STYLES = ("-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))

#: Colour of each known model in comparisons.
MODEL_COLORS: dict[str, str] = {
    "multibody": "tab:blue",
    "rigid": "tab:orange",
    "pointmass": "tab:green",
}
EXTRA_COLORS = ("tab:red", "tab:purple", "tab:brown", "tab:pink")

#: Colours of event markers: chosen apart from the first tab10 colours used by the series.
MARKER_COLORS = ("black", "tab:pink", "tab:olive", "tab:cyan", "dimgray", "darkgoldenrod")

DEFAULT_COMPARISON_NAME = "model_comparison.png"


# --------------------------------------------------------------------------- helpers


def _new_figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, format="png", facecolor="white")
    return path


def _unit(name: str) -> str:
    return COLUMNS.get(name, ("", ""))[0]


def _label(text: str, name: str) -> str:
    """Axis label ``text (unit)`` with the unit of column ``name``."""
    unit = _unit(name)
    return f"{text} ({unit})" if unit else text


def _has(traj: Trajectory, name: str) -> bool:
    return name in traj.columns and np.asarray(traj.columns[name]).size == len(traj)


def _col(traj: Trajectory, name: str) -> np.ndarray:
    return np.asarray(traj.columns[name], dtype=float)


def _summary_number(summary: Mapping[str, Any], key: str) -> float | None:
    value = summary.get(key)
    if value is None:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _check(traj: Trajectory) -> None:
    if "t" not in traj.columns:
        raise ValueError(f"trajectory of model {traj.model!r} has no time column 't'")
    if len(traj) < 2:
        raise ValueError(f"trajectory of model {traj.model!r} has fewer than two samples")


def _summary_line(traj: Trajectory) -> str:
    """Key numbers of the summary (those present), for titles."""
    s = traj.summary or {}
    parts = []
    v = _summary_number(s, "steady_descent_rate")
    if v is not None:
        parts.append(f"steady descent rate {v:.2f} m/s")
    f = _summary_number(s, "peak_riser_force")
    if f is not None:
        ft = _summary_number(s, "peak_riser_force_time")
        at = f" at t = {ft:.2f} s" if ft is not None else ""
        parts.append(f"peak riser force {f:.0f} N{at}")
    end = s.get("end_state")
    if isinstance(end, Mapping):
        t_end = _summary_number(end, "t")
        x_end = _summary_number(end, "x")
        if t_end is not None and x_end is not None:
            how = "landed" if s.get("stop") == "ground" else "ended"
            parts.append(f"{how} at t = {t_end:.1f} s, x = {x_end:.1f} m")
    return ", ".join(parts)


def _normalise_markers(markers: Mapping[str, float] | None) -> list[tuple[str, float, str]]:
    """``(name, time, colour)`` for each marker, in time order."""
    if not markers:
        return []
    out = []
    for name, time in markers.items():
        try:
            t = float(time)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"marker {name!r}: time {time!r} is not a number") from exc
        if not math.isfinite(t):
            raise ValueError(f"marker {name!r}: time {time!r} is not finite")
        out.append((str(name), t))
    out.sort(key=lambda item: item[1])
    return [(n, t, MARKER_COLORS[i % len(MARKER_COLORS)]) for i, (n, t) in enumerate(out)]


def _in_range(t: float, times: np.ndarray) -> bool:
    return bool(times[0] <= t <= times[-1])


def _draw_time_markers(ax: Axes, markers, times: np.ndarray) -> None:
    for _name, t, color in markers:
        if _in_range(t, times):
            ax.axvline(t, color=color, linestyle="--", linewidth=1.2, alpha=0.85, zorder=1)


def _draw_space_markers(ax: Axes, markers, traj: Trajectory) -> None:
    t = _col(traj, "t")
    x = _col(traj, "x")
    y = _col(traj, "y")
    for _name, tm, color in markers:
        if _in_range(tm, t):
            ax.plot(
                np.interp(tm, t, x),
                np.interp(tm, t, y),
                marker="D",
                markersize=7,
                markerfacecolor=color,
                markeredgecolor="white",
                linestyle="none",
                zorder=5,
            )


def _marker_handles(markers, times: np.ndarray) -> list[Line2D]:
    handles = []
    for name, t, color in markers:
        label = f"{name}: t = {t:.2f} s"
        if not _in_range(t, times):
            label += " (outside run)"
        handles.append(
            Line2D(
                [],
                [],
                color=color,
                linestyle="--",
                marker="D",
                markerfacecolor=color,
                markeredgecolor="white",
                label=label,
            )
        )
    return handles


def _pad_limits(ax: Axes, lo: float, hi: float, axis: str, frac: float = 0.05) -> None:
    """Set ``axis`` limits to [lo, hi] padded by ``frac``; a flat range gets +-1."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return
    span = hi - lo
    pad = frac * span if span > 0 else 1.0
    setter = ax.set_xlim if axis == "x" else ax.set_ylim
    setter(lo - pad, hi + pad)


def _finite_range(*arrays: np.ndarray) -> tuple[float, float]:
    values = np.concatenate([np.ravel(a) for a in arrays])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return (math.nan, math.nan)
    return (float(values.min()), float(values.max()))


def _series_label(label: str, values: np.ndarray) -> str:
    finite = values[np.isfinite(values)]
    if finite.size and np.all(finite == 0.0):
        return f"{label} (identically 0)"
    return label


def _time_axis(ax: Axes, t0: float, t1: float, t_break: float) -> None:
    """Time x axis over [t0, t1]; compress the tail after ``t_break`` when it is long.

    The tail gets :data:`TAIL_WIDTH` of the width, is shaded, and the label says so.
    """
    label = _label("time since ejection t", "t")
    early, tail = t_break - t0, t1 - t_break
    k = (TAIL_WIDTH / (1.0 - TAIL_WIDTH)) * early / tail if early > 0 and tail > 0 else 1.0
    if k >= 0.75:
        ax.set_xlim(t0, t1)
        ax.set_xlabel(label)
        return

    def forward(t):
        t = np.asarray(t, dtype=float)
        return np.where(t <= t_break, t, t_break + (t - t_break) * k)

    def inverse(u):
        u = np.asarray(u, dtype=float)
        return np.where(u <= t_break, u, t_break + (u - t_break) / k)

    ax.set_xscale("function", functions=(forward, inverse))
    ax.set_xlim(t0, t1)
    early_ticks = MaxNLocator(nbins=6, steps=[1, 2, 5, 10]).tick_values(t0, t_break)
    tail_ticks = MaxNLocator(nbins=4, steps=[1, 2, 5, 10]).tick_values(t_break, t1)
    tail_step = tail_ticks[1] - tail_ticks[0] if tail_ticks.size > 1 else tail
    early_ticks = early_ticks[(early_ticks >= t0) & (early_ticks <= t_break + 1e-9)]
    tail_ticks = tail_ticks[(tail_ticks > t_break + 0.4 * tail_step) & (tail_ticks <= t1)]
    ax.set_xticks(np.concatenate([early_ticks, tail_ticks]))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.axvspan(t_break, t1, color="0.93", zorder=0, linewidth=0)
    ax.set_xlabel(f"{label}; compressed after {t_break:g} s (grey)")


def _angle_axis(ax: Axes, lo: float, hi: float) -> None:
    """Padded y limits over [lo, hi] deg with ticks on round angles for wide ranges."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return
    span = hi - lo
    if span > 45.0:
        step = 15.0 if span <= 120.0 else (30.0 if span <= 240.0 else 90.0)
        ax.set_yticks(np.arange(math.floor(lo / step) * step, hi + 0.5 * step, step))
    _pad_limits(ax, lo, hi, "y", 0.06)


def _zoom_end(times: np.ndarray, markers) -> float:
    """End of the early-descent window: ZOOM_WINDOW, stretched to the last marker."""
    span = ZOOM_WINDOW
    in_run = [t for _n, t, _c in markers if _in_range(t, times)]
    if in_run:
        span = max(span, float(math.ceil(max(in_run) - times[0] + 1.0)))
    return float(min(times[0] + span, times[-1]))


# --------------------------------------------------------------------------- panels


def _panel_altitude(ax: Axes, traj: Trajectory, markers) -> None:
    x, y = _col(traj, "x"), _col(traj, "y")
    ax.plot(x, y, color="tab:blue", linewidth=1.8, label="UAV mass centre")
    ax.plot(x[0], y[0], marker="o", color="tab:green", linestyle="none", label="ejection")
    ax.plot(x[-1], y[-1], marker="v", color="tab:red", linestyle="none", label="end")
    _draw_space_markers(ax, markers, traj)
    xl, xh = _finite_range(x)
    _pad_limits(ax, xl, xh, "x", 0.08)
    yl, yh = _finite_range(y)
    _pad_limits(ax, min(yl, 0.0), yh, "y", 0.03)
    ax.set_xlabel(_label("range x, along track", "x"))
    ax.set_ylabel(_label("altitude y above ground", "y"))
    ax.set_title("Trajectory: altitude against range")
    ax.legend(loc="lower left", fontsize=8)


def _panel_zoom(ax: Axes, traj: Trajectory, markers, t_zoom: float) -> None:
    t, x, y = _col(traj, "t"), _col(traj, "x"), _col(traj, "y")
    keep = t <= t_zoom
    ax.plot(x[keep], y[keep], color="tab:blue", linewidth=1.8)
    # a dot each whole second, labelled with the time
    step = 1.0 if t_zoom - t[0] <= 15.0 else 2.0
    ticks = np.arange(math.ceil(t[0]), t_zoom + 1e-9, step)
    xs, ys = np.interp(ticks, t, x), np.interp(ticks, t, y)
    ax.plot(xs, ys, marker="o", markersize=4, color="tab:blue", linestyle="none")
    _draw_space_markers(ax, markers, traj)
    xl, xh = _finite_range(x[keep])
    _pad_limits(ax, xl, xh, "x", 0.12)
    yl, yh = _finite_range(y[keep])
    _pad_limits(ax, yl, yh, "y", 0.05)
    _label_times(ax, ticks, t, x, y)
    ax.set_xlabel(_label("range x, along track", "x"))
    ax.set_ylabel(_label("altitude y above ground", "y"))
    ax.set_title(f"Zoom: first {t_zoom - t[0]:.0f} s after ejection")


def _label_times(ax: Axes, ticks, t, x, y) -> None:
    """Label the points at ``ticks`` with their time, beside the path (not on it)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    sx, sy = (x1 - x0) or 1.0, (y1 - y0) or 1.0
    dt = 0.05 * max(float(t[-1] - t[0]), 1e-9)
    for tk in ticks:
        ta, tb = max(tk - dt, t[0]), min(tk + dt, t[-1])
        # path direction in axes fractions, turned a quarter to its up/right side
        dx = (np.interp(tb, t, x) - np.interp(ta, t, x)) / sx
        dy = (np.interp(tb, t, y) - np.interp(ta, t, y)) / sy
        norm = math.hypot(dx, dy)
        nx, ny = (-dy / norm, dx / norm) if norm > 0 else (0.0, 1.0)
        if nx + ny < 0:
            nx, ny = -nx, -ny
        ax.annotate(
            f"{tk:g} s",
            (np.interp(tk, t, x), np.interp(tk, t, y)),
            xytext=(7 * nx, 7 * ny),
            textcoords="offset points",
            fontsize=7,
            ha="left" if nx > 0.4 else ("right" if nx < -0.4 else "center"),
            va="bottom" if ny > 0.4 else ("top" if ny < -0.4 else "center"),
            color="0.25",
        )


def _panel_velocity(ax: Axes, traj: Trajectory, markers) -> None:
    t = _col(traj, "t")
    series = [
        ("vx", "vx, along track", "tab:blue"),
        ("vz", "vz, cross track", "tab:orange"),
        ("descent_rate", "descent rate (-vy)", "tab:green"),
    ]
    for name, label, color in series:
        if _has(traj, name):
            values = _col(traj, name)
            ax.plot(t, values, color=color, linewidth=1.5, label=_series_label(label, values))
    v_ss = _summary_number(traj.summary or {}, "steady_descent_rate")
    if v_ss is not None:
        ax.axhline(
            v_ss,
            color="tab:green",
            linestyle=(0, (1, 2)),
            linewidth=1.0,
            label=f"steady descent rate {v_ss:.2f} m/s",
        )
    _draw_time_markers(ax, markers, t)
    ax.set_ylabel("velocity (m/s)")
    ax.set_title("Velocities")
    ax.legend(loc="upper right", fontsize=8)


def _panel_attitude(ax: Axes, traj: Trajectory, markers) -> None:
    t = _col(traj, "t")
    series = [
        ("pitch", "pitch", "tab:blue"),
        ("yaw", "yaw", "tab:orange"),
        ("roll", "roll", "tab:purple"),
        ("pitch_deviation", "pitch deviation from hanging", "tab:red"),
    ]
    plotted = []
    for name, label, color in series:
        if _has(traj, name):
            values = _col(traj, name)
            plotted.append(values)
            ax.plot(t, values, color=color, linewidth=1.5, label=_series_label(label, values))
    _draw_time_markers(ax, markers, t)
    if plotted:
        _angle_axis(ax, *_finite_range(*plotted))
    ax.set_ylabel("angle (deg)")
    ax.set_title("Attitude (pitch -90 deg: nose straight down)")
    ax.legend(loc="center right", fontsize=8)


def _panel_riser(ax: Axes, traj: Trajectory, markers) -> None:
    t = _col(traj, "t")
    ax.set_ylabel(_label("riser force", "riser_force"))
    ax.set_title("Riser force")
    if not _has(traj, "riser_force"):
        ax.text(0.5, 0.5, "no riser force column", transform=ax.transAxes, ha="center")
        _draw_time_markers(ax, markers, t)
        return
    force = _col(traj, "riser_force")
    ax.plot(t, force, color="tab:blue", linewidth=1.5, label="riser force")
    s = traj.summary or {}
    peak = _summary_number(s, "peak_riser_force")
    peak_t = _summary_number(s, "peak_riser_force_time")
    if peak is not None and peak_t is not None:
        ax.plot(
            peak_t,
            peak,
            marker="*",
            markersize=11,
            color="tab:red",
            linestyle="none",
            label=f"peak {peak:.0f} N at {peak_t:.2f} s",
            clip_on=False,
            zorder=6,
        )
    _draw_time_markers(ax, markers, t)
    finite = force[np.isfinite(force)]
    candidates = [*finite.tolist(), *([peak] if peak is not None else [])]
    if finite.size and min(candidates) > 0.0:
        top = max(candidates)
        if top > LOG_FORCE_RATIO * float(np.median(finite)):
            ax.set_yscale("log")
            ax.set_ylim(min(candidates) / 1.3, top * 1.5)
            ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_ylabel(_label("riser force, log scale", "riser_force"))
        else:
            _pad_limits(ax, 0.0, top, "y", 0.06)
    ax.legend(loc="upper right", fontsize=8)


def _panel_modes(ax: Axes, traj: Trajectory, markers) -> None:
    t = _col(traj, "t")
    names = [f"q{i}" for i in range(1, 7) if _has(traj, f"q{i}")]
    for i, name in enumerate(names):
        values = _col(traj, name)
        label = name
        if np.all(values[np.isfinite(values)] == 0.0):
            label += " (identically 0)"
        ax.plot(t, values, color=f"C{i}", linewidth=1.3, label=label)
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    _draw_time_markers(ax, markers, t)
    ax.set_ylabel(_label("modal coordinate", "q1"))
    ax.set_title("Canopy modal coordinates")
    ax.legend(loc="upper right", fontsize=8, ncols=2)


def _panel_rates(ax: Axes, traj: Trajectory, markers) -> None:
    """Fallback last panel for models without canopy modes."""
    t = _col(traj, "t")
    plotted = False
    if _has(traj, "angular_rate"):
        ax.plot(t, _col(traj, "angular_rate"), color="tab:blue", label="angular rate (deg/s)")
        plotted = True
    if _has(traj, "tilt"):
        ax.plot(t, _col(traj, "tilt"), color="tab:orange", label="tilt from vertical (deg)")
        plotted = True
    _draw_time_markers(ax, markers, t)
    ax.set_ylabel("deg/s  |  deg")
    ax.set_title("Angular rate and tilt")
    if plotted:
        ax.legend(loc="upper right", fontsize=8)


# --------------------------------------------------------------------------- public


def plot_trajectory(
    traj: Trajectory,
    path: str | Path,
    *,
    title: str | None = None,
    markers: Mapping[str, float] | None = None,
) -> Path:
    """Write a six-panel PNG of one trajectory; return the file written.

    Panels: altitude against range; a zoom on the first seconds after ejection
    (dots each second); velocities; attitude; riser force (log axis when the
    opening peak dwarfs the rest); canopy modal coordinates ``q1..q6`` when the
    trajectory has them (multibody), else angular rate and tilt.

    Parameters
    ----------
    traj : Trajectory
        The simulated trajectory (only its columns and summary are read).
    path : str or Path
        Output PNG file, or a directory to write ``trajectory.png`` into.
    title : str, optional
        First title line; defaults to ``"<model> model"``.  Key summary numbers
        (steady descent rate, peak riser force, end point) follow on a second line.
    markers : mapping of str to float, optional
        Named event times, s (e.g. ``{"stabilised": 7.2, "release": 9.1}``), drawn
        as dashed vertical lines on every time panel and as diamonds on the
        trajectory panels, with a legend.

    Raises
    ------
    ValueError
        Fewer than two samples, no time column, or a marker time that is not a
        finite number.
    """
    _check(traj)
    marks = _normalise_markers(markers)
    out = output_path(path, DEFAULT_TRAJECTORY_NAME)
    times = _col(traj, "t")

    fig = _new_figure(TRAJECTORY_FIGSIZE)
    axes = fig.subplots(3, 2)
    t_zoom = _zoom_end(times, marks)
    _panel_altitude(axes[0, 0], traj, marks)
    _panel_zoom(axes[0, 1], traj, marks, t_zoom)
    _panel_velocity(axes[1, 0], traj, marks)
    _panel_attitude(axes[1, 1], traj, marks)
    _panel_riser(axes[2, 0], traj, marks)
    if any(_has(traj, f"q{i}") for i in range(1, 7)):
        _panel_modes(axes[2, 1], traj, marks)
    else:
        _panel_rates(axes[2, 1], traj, marks)
    for ax in axes[1:].flat:
        _time_axis(ax, float(times[0]), float(times[-1]), t_zoom)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)

    heading = title if title is not None else f"{traj.model} model"
    line = _summary_line(traj)
    fig.suptitle(f"{heading}\n{line}" if line else heading, fontsize=12)
    if marks:
        fig.legend(
            handles=_marker_handles(marks, times),
            loc="outside lower center",
            ncols=min(len(marks), 4),
            fontsize=9,
            title="events",
            title_fontsize=9,
        )
    return _save(fig, out)
