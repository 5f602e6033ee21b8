"""The figure of several models' trajectories side by side (``compare``, ``simulate --model all``).

It only reads :class:`~airdropsim.results.trajectory.Trajectory` objects, with the panels,
markers and styles of :mod:`airdropsim.report.plots`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from airdropsim.report.paths import output_path
from airdropsim.report.plots import (
    COMPARISON_FIGSIZE,
    DEFAULT_COMPARISON_NAME,
    EXTRA_COLORS,
    EXTRA_STYLES,
    MODEL_COLORS,
    MODEL_STYLES,
    ZOOM_WINDOW,
    _angle_axis,
    _check,
    _col,
    _finite_range,
    _has,
    _label,
    _new_figure,
    _pad_limits,
    _save,
    _summary_number,
    _time_axis,
)
from airdropsim.results.trajectory import Trajectory


def _model_styles(trajs: Mapping[str, Trajectory]) -> list[tuple[Any, str]]:
    """``(linestyle, colour)`` per trajectory: the model's own style, unless already taken."""
    used: set[tuple[str, str]] = set()
    out = []
    extra = 0
    for label, traj in trajs.items():
        key = traj.model if traj.model in MODEL_STYLES else label
        style, color = MODEL_STYLES.get(key), MODEL_COLORS.get(key)
        if style is None or color is None or (str(style), color) in used:
            style = EXTRA_STYLES[extra % len(EXTRA_STYLES)]
            color = EXTRA_COLORS[extra % len(EXTRA_COLORS)]
            extra += 1
        used.add((str(style), color))
        out.append((style, color))
    return out


def plot_model_comparison(trajs: Mapping[str, Trajectory], path: str | Path) -> Path:
    """Write a PNG overlaying several models; return the file written.

    Panels: altitude against range; the same zoomed on the first seconds after
    ejection (a dot each second); descent rate against time; pitch against time.
    ``multibody`` is drawn solid, ``rigid`` dashed, ``pointmass`` dotted; other
    names, or a model repeated, get further styles.

    Parameters
    ----------
    trajs : mapping of str to Trajectory
        Label (usually the model name) to trajectory, in drawing order.
    path : str or Path
        Output PNG file, or a directory to write ``model_comparison.png`` into.

    Raises
    ------
    ValueError
        No trajectories, or one with fewer than two samples.
    """
    if not trajs:
        raise ValueError("plot_model_comparison needs at least one trajectory")
    for traj in trajs.values():
        _check(traj)
    out = output_path(path, DEFAULT_COMPARISON_NAME)

    fig = _new_figure(COMPARISON_FIGSIZE)
    axes = fig.subplots(2, 2)
    ax_alt, ax_zoom = axes[0, 0], axes[0, 1]
    ax_rate, ax_pitch = axes[1, 0], axes[1, 1]

    t0 = min(float(_col(tr, "t")[0]) for tr in trajs.values())
    t1 = max(float(_col(tr, "t")[-1]) for tr in trajs.values())
    t_zoom = min(t0 + ZOOM_WINDOW, t1)
    zoom_x: list[np.ndarray] = []
    zoom_y: list[np.ndarray] = []
    all_y: list[np.ndarray] = []
    pitches: list[np.ndarray] = []

    handles = []
    for (label, traj), (style, color) in zip(trajs.items(), _model_styles(trajs), strict=True):
        kw = {"linestyle": style, "color": color, "linewidth": 2.0}
        t, x, y = _col(traj, "t"), _col(traj, "x"), _col(traj, "y")
        ax_alt.plot(x, y, **kw)
        ax_alt.plot(x[-1], y[-1], marker="v", color=color, linestyle="none")
        keep = t <= t_zoom
        ax_zoom.plot(x[keep], y[keep], **kw)
        ticks = np.arange(math.ceil(t[0]), min(t_zoom, t[-1]) + 1e-9, 1.0)
        ax_zoom.plot(
            np.interp(ticks, t, x),
            np.interp(ticks, t, y),
            marker="o",
            markersize=4,
            color=color,
            markeredgecolor="white",
            markeredgewidth=0.6,
            linestyle="none",
        )
        zoom_x.append(x[keep])
        zoom_y.append(y[keep])
        all_y.append(y)
        if _has(traj, "descent_rate"):
            ax_rate.plot(t, _col(traj, "descent_rate"), **kw)
        if _has(traj, "pitch"):
            ax_pitch.plot(t, _col(traj, "pitch"), **kw)
            pitches.append(_col(traj, "pitch"))

        extra = []
        v = _summary_number(traj.summary or {}, "steady_descent_rate")
        if v is not None:
            extra.append(f"steady {v:.2f} m/s")
        extra.append(f"end x = {x[-1]:.1f} m at t = {t[-1]:.1f} s")
        name = label if label == traj.model else f"{label} ({traj.model})"
        handles.append(Line2D([], [], label=f"{name}: {', '.join(extra)}", **kw))

    ylo, yhi = _finite_range(*all_y)
    _pad_limits(ax_alt, min(ylo, 0.0), yhi, "y", 0.03)
    ax_alt.set_xlabel(_label("range x, along track", "x"))
    ax_alt.set_ylabel(_label("altitude y above ground", "y"))
    ax_alt.set_title("Altitude against range (triangle: end point)")

    xlo, xhi = _finite_range(*zoom_x)
    _pad_limits(ax_zoom, xlo, xhi, "x", 0.06)
    ylo, yhi = _finite_range(*zoom_y)
    _pad_limits(ax_zoom, ylo, yhi, "y", 0.05)
    ax_zoom.set_xlabel(_label("range x, along track", "x"))
    ax_zoom.set_ylabel(_label("altitude y above ground", "y"))
    ax_zoom.set_title(f"Zoom: first {t_zoom - t0:.0f} s after ejection (dots: each second)")

    ax_rate.set_ylabel(_label("descent rate (-vy)", "descent_rate"))
    ax_rate.set_title("Descent rate")
    ax_pitch.set_ylabel(_label("pitch", "pitch"))
    ax_pitch.set_title("Pitch (-90 deg: nose straight down)")
    if pitches:
        _angle_axis(ax_pitch, *_finite_range(*pitches))
    for ax in (ax_rate, ax_pitch):
        _time_axis(ax, t0, t1, t_zoom)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)

    fig.suptitle(f"Model comparison: {', '.join(trajs)}", fontsize=12)
    # columns that fit the figure width: ~5 pt a character at 9 pt, plus the handle
    longest = max(len(h.get_label()) for h in handles)
    fit = int(COMPARISON_FIGSIZE[0] * 72.0 // (5.2 * longest + 60.0))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=max(1, min(len(handles), 3, fit)),
        fontsize=9,
    )
    return _save(fig, out)
