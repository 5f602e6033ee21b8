"""The sweep's metrics figure: drop to stabilise, time to stabilise, release point and
settling per case (Guo et al. 2026, Figs 8 and 16).

It only reads a :class:`~airdropsim.results.sweep.SweepResult`, with the labels and styles
of :mod:`airdropsim.report.sweep_plots`.
"""

from __future__ import annotations

import itertools
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from airdropsim.report.paths import output_path
from airdropsim.report.sweep_plots import (
    _METRICS,
    DEFAULT_METRICS_NAME,
    DIAMETER_KEY,
    SPEED_KEY,
    _axis_label,
    _canonical,
    _case_rows,
    _check,
    _colors,
    _combo_label,
    _metric_label,
    _new_figure,
    _number,
    _save,
)
from airdropsim.results.sweep import SweepResult


def _metric_panels(keys: list[str]) -> list[tuple[str, str]]:
    """``(swept key on the x axis, table column)`` of the four metric panels."""
    canon = [_canonical(k) for k in keys]
    if len(keys) == 1:
        k = keys[0]
        return [
            (k, "stabilization_drop"),
            (k, "stabilization_x"),
            (k, "stabilization_time"),
            (k, "steady_descent_rate"),
        ]
    if SPEED_KEY in canon and DIAMETER_KEY in canon:
        first, second = keys[canon.index(DIAMETER_KEY)], keys[canon.index(SPEED_KEY)]
    else:
        first, second = keys[-1], keys[0]
    return [
        (first, "stabilization_drop"),
        (first, "stabilization_x"),
        (second, "stabilization_time"),
        (second, "stabilization_x"),
    ]


def _panel_metric(
    ax: Axes,
    result: SweepResult,
    keys: list[str],
    shape: tuple[int, ...],
    rows: dict[tuple[int, ...], dict],
    x_key: str,
    metric: str,
) -> tuple[list[Line2D], bool]:
    """Draw ``metric`` against ``x_key``, a line per combination of the other axes.

    Returns legend handles of the lines and whether any case drawn lacks a release
    point (drawn as an open marker).
    """
    x_axis = keys.index(x_key)
    other = [k for k in keys if k != x_key]
    other_axes = [keys.index(k) for k in other]
    combos = list(itertools.product(*(range(shape[a]) for a in other_axes)))
    colors = _colors(len(combos))
    xv = np.asarray(result.axes[x_key], dtype=float)
    values = result.grid(metric)
    order = np.argsort(xv)
    any_open = False
    handles: list[Line2D] = []
    for ci, combo in enumerate(combos):
        idx: list[Any] = [0] * len(shape)
        for a, v in zip(other_axes, combo, strict=True):
            idx[a] = v
        yv = np.empty(len(xv))
        released = np.empty(len(xv), dtype=bool)
        for j in range(len(xv)):
            idx[x_axis] = j
            yv[j] = values[tuple(idx)]
            released[j] = bool(rows[tuple(idx)].get("release_found"))
        xs, ys, rel = xv[order], yv[order], released[order]
        ok = np.isfinite(ys)
        color = colors[ci]
        label = _combo_label(other, [result.axes[k][i] for k, i in zip(other, combo, strict=True)])
        handles.append(
            Line2D([], [], color=color, linewidth=1.6, marker="o", markersize=6, label=label)
        )
        if not ok.any():
            continue
        # NaN (no stabilisation point) breaks the line: those cases are omitted
        ax.plot(xs, ys, color=color, linewidth=1.6, zorder=3)
        ax.plot(
            xs[ok & rel],
            ys[ok & rel],
            marker="o",
            markersize=6,
            color=color,
            linestyle="none",
            zorder=4,
        )
        if (ok & ~rel).any():
            any_open = True
            ax.plot(
                xs[ok & ~rel],
                ys[ok & ~rel],
                marker="o",
                markersize=7,
                markerfacecolor="white",
                markeredgecolor=color,
                markeredgewidth=1.6,
                linestyle="none",
                zorder=4,
            )
    ax.set_xticks(xv)
    ax.set_xticklabels([f"{v:g}" for v in xv])
    ax.set_xlabel(_axis_label(x_key))
    ax.set_ylabel(_metric_label(metric))
    title = _METRICS.get(metric, (metric, metric))[1]
    ax.set_title(f"{title} against {_axis_label(x_key).split(' (')[0]}", fontsize=11)
    ax.grid(True, alpha=0.3)
    if not np.isfinite(values).any():
        ax.text(
            0.5,
            0.5,
            "no case has a value",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="0.4",
        )
    return (handles if other else []), any_open


def _marker_handles(any_open: bool) -> list[Line2D]:
    marks = [
        Line2D(
            [],
            [],
            marker="o",
            markersize=6,
            color="0.4",
            linestyle="none",
            label="release point found",
        )
    ]
    if any_open:
        marks.append(
            Line2D(
                [],
                [],
                marker="o",
                markersize=7,
                markerfacecolor="white",
                markeredgecolor="0.4",
                markeredgewidth=1.6,
                linestyle="none",
                label="no release point",
            )
        )
    return marks


def plot_sweep_metrics(result: SweepResult, path: str | Path) -> Path:
    """Write the sweep's stabilisation metrics as a four-panel PNG; return the file.

    Paper sweep: stabilisation drop and horizontal range (``stabilization_x``)
    against canopy diameter, a line per ejection speed (top row); stabilisation
    time and range against speed, a line per diameter (bottom row).  Other
    two-or-more-axis sweeps use the last axis for the top row and the first for
    the bottom; a one-axis sweep shows drop, range, time and steady descent rate
    against its key.  Cases without a stabilisation point are omitted (listed under
    the figure); cases with a stabilisation but no release point are open markers.

    Parameters
    ----------
    result : SweepResult
        The sweep (only its axes and table rows are read).
    path : str or Path
        Output PNG file, or a directory to write ``sweep_metrics.png`` into.

    Raises
    ------
    ValueError
        No axes or rows that do not match the axes.
    """
    keys, shape = _check(result)
    out = output_path(path, DEFAULT_METRICS_NAME)
    rows = _case_rows(result, shape)

    fig = _new_figure()
    axes = fig.subplots(2, 2, squeeze=False)
    panels = _metric_panels(keys)
    drawn = [
        _panel_metric(ax, result, keys, shape, rows, x_key, metric)
        for ax, (x_key, metric) in zip(axes.flat, panels, strict=True)
    ]
    any_open = any(o for _h, o in drawn)
    # one legend per row, right of the row: the lines of its panels (same x key)
    for r in range(2):
        handles = drawn[2 * r + 1][0] or drawn[2 * r][0]
        others = [k for k in keys if k != panels[2 * r + 1][0]]
        if not handles and not any_open:
            continue
        handles = handles + _marker_handles(any_open)
        axes[r, 1].legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            borderaxespad=0.0,
            fontsize=9,
            title=" x ".join(_axis_label(k) for k in others) if others else None,
            title_fontsize=9,
        )

    missing = [
        _combo_label(keys, [result.axes[k][i] for k, i in zip(keys, case, strict=True)])
        for case, row in rows.items()
        if _number(row, "stabilization_time") is None
    ]
    if missing:
        shown = "; ".join(missing[:8])
        if len(missing) > 8:
            shown += f"; ... ({len(missing)} in all)"
        fig.text(
            0.5,
            0.0,
            textwrap.fill(f"omitted (no stabilisation point): {shown}", width=150),
            ha="center",
            va="bottom",
            fontsize=9,
            color="0.25",
        )
        fig.get_layout_engine().set(rect=(0.0, 0.035, 1.0, 0.965))
    what = " x ".join(_axis_label(k) for k in keys)
    definitions = sorted({r.get("stabilization_definition") for r in result.rows} - {None})
    defined = f", definition '{', '.join(definitions)}'" if definitions else ""
    fig.suptitle(
        f"Stabilisation point of the sweep ({result.model} model{defined})\nswept: {what}",
        fontsize=12,
    )
    return _save(fig, out)
