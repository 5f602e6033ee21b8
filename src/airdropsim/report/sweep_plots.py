"""PNG figures of a parameter sweep (Guo et al. 2026, Figs 8 and 16 and the range study).

The figures only read a :class:`~airdropsim.results.sweep.SweepResult` (its axes,
table rows and stored trajectories); nothing here recomputes physics or re-detects
stabilisation or release points.  Every figure is built on its own
:class:`matplotlib.figure.Figure` with an Agg canvas, so no pyplot global state is
touched.

The paper's sweep is ejection speed x canopy diameter; sweeps over other scenario
keys (``--vary``) get the same figures with the dotted key names as labels.
"""

from __future__ import annotations

import itertools
import math
import re
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from airdropsim.report.paths import output_path
from airdropsim.results.sweep import SWEEP_COLUMNS, SweepResult

#: Resolution of every PNG written here, dots per inch.
DPI = 150

#: Size of both sweep figures, inches.
FIGSIZE = (12.0, 9.0)

#: The trajectory window ends at this multiple of the latest release/stabilisation time.
WINDOW_FACTOR = 1.5

#: Trajectory window when no case has a release or stabilisation point, s.
DEFAULT_WINDOW = 15.0

#: Shortest trajectory window, s.
MIN_WINDOW = 3.0

DEFAULT_TRAJECTORIES_NAME = "sweep_trajectories.png"
DEFAULT_METRICS_NAME = "sweep_metrics.png"

SPEED_KEY = "deployment.horizontal_speed"
DIAMETER_KEY = "parachute.diameter"

#: Short names that may stand for the paper's two axes.
_ALIASES = {"horizontal_speed": SPEED_KEY, "diameter": DIAMETER_KEY}

#: Paper axes: (description, symbol, unit).
_KNOWN_AXES: dict[str, tuple[str, str, str]] = {
    SPEED_KEY: ("ejection speed", "v", "m/s"),
    DIAMETER_KEY: ("canopy diameter", "D", "m"),
}

#: Table columns drawn by the metrics figure: (axis label, panel title).
_METRICS: dict[str, tuple[str, str]] = {
    "stabilization_drop": ("stabilisation drop below ejection", "Stabilisation drop"),
    "stabilization_x": ("horizontal range x at stabilisation", "Horizontal range"),
    "stabilization_time": ("stabilisation time after ejection", "Stabilisation time"),
    "steady_descent_rate": ("steady descent rate", "Steady descent rate"),
}

_EXTRA_UNITS = {"steady_descent_rate": "m/s"}

#: Readable names of the release criteria used in the reasons of the release detector.
_CRITERION_NAMES = {
    "pitch": "pitch deviation",
    "along_track_speed": "along-track speed",
    "cross_track_speed": "cross-track speed",
    "descent_rate_min": "descent rate",
    "descent_rate_max": "descent rate",
    "dwell": "dwell",
}


# --------------------------------------------------------------------------- helpers


def _new_figure() -> Figure:
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, format="png", facecolor="white")
    return path


def _canonical(key: str) -> str:
    return _ALIASES.get(key, key)


def _axis_label(key: str) -> str:
    """Axis label of a swept key: ``"ejection speed v (m/s)"`` or the dotted key."""
    known = _KNOWN_AXES.get(_canonical(key))
    if known is None:
        return key
    text, symbol, unit = known
    return f"{text} {symbol} ({unit})"


def _value_label(key: str, value: float) -> str:
    """``"v = 30 m/s"`` for the paper's axes, ``"parachute.mass = 0.08"`` otherwise."""
    known = _KNOWN_AXES.get(_canonical(key))
    if known is None:
        return f"{key} = {value:g}"
    _text, symbol, unit = known
    return f"{symbol} = {value:g} {unit}"


def _combo_label(keys: Sequence[str], values: Sequence[float]) -> str:
    return ", ".join(_value_label(k, v) for k, v in zip(keys, values, strict=True))


def _values_label(key: str, values: Sequence[float]) -> str:
    """``"v = 30, 35 m/s"`` for several values of one key."""
    known = _KNOWN_AXES.get(_canonical(key))
    joined = ", ".join(f"{v:g}" for v in values)
    if known is None:
        return f"{key} = {joined}"
    return f"{known[1]} = {joined} {known[2]}"


def _metric_label(name: str) -> str:
    text = _METRICS.get(name, (name, name))[0]
    unit = SWEEP_COLUMNS.get(name) or _EXTRA_UNITS.get(name)
    return f"{text} ({unit})" if unit and unit != "-" else text


def _number(row: dict[str, Any], key: str) -> float | None:
    value = row.get(key)
    if value is None or isinstance(value, bool):
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _check(result: SweepResult) -> tuple[list[str], tuple[int, ...]]:
    keys = list(result.axes)
    if not keys:
        raise ValueError("sweep result has no axes")
    shape = tuple(len(v) for v in result.axes.values())
    if any(n == 0 for n in shape):
        raise ValueError("sweep result has an empty axis")
    if len(result.rows) != math.prod(shape):
        raise ValueError(
            f"sweep result has {len(result.rows)} rows for {math.prod(shape)} cases "
            f"(axes {dict(zip(keys, shape, strict=True))})"
        )
    return keys, shape


def _case_rows(result: SweepResult, shape: tuple[int, ...]) -> dict[tuple[int, ...], dict]:
    """Table row of every case index (first axis slowest, as the rows are stored)."""
    return dict(zip(np.ndindex(shape), result.rows, strict=True))


def _colors(n: int) -> list[str]:
    """Distinct colours for ``n`` series: tab10 for up to ten, else viridis."""
    if n <= 10:
        return [f"C{i}" for i in range(n)]
    return [to_hex(c) for c in colormaps["viridis"](np.linspace(0.0, 0.92, n))]


def _grid_shape(n: int) -> tuple[int, int]:
    """Rows and columns of a panel grid for ``n`` panels (2x2 for four)."""
    if n <= 3:
        return 1, n
    cols = math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def _pad(lo: float, hi: float, frac: float) -> tuple[float, float]:
    span = hi - lo
    pad = frac * span if span > 0 else max(1.0, 0.05 * abs(hi))
    return lo - pad, hi + pad


def abbreviate_reason(row: dict[str, Any]) -> str:
    """A short phrase saying why a case has no release point.

    Reads the ``status`` and ``release_reason`` texts of a sweep row (from the
    release detector) and keeps the decisive criterion, e.g. ``"descent rate
    below 10 m/s"``; unknown wording is cut to a few words.
    """
    status = str(row.get("status") or "")
    if status.startswith("numerical failure"):
        return "numerical failure"
    reason = str(row.get("release_reason") or "").strip()
    if not reason:
        return "release criteria not met"
    if reason.startswith("criteria never satisfied"):
        names = reason.split(":", 1)[1] if ":" in reason else ""
        readable = []
        for name in (n.strip() for n in names.split(",")):
            label = _CRITERION_NAMES.get(name, name)
            if name == "descent_rate_min":
                label = "descent rate high enough"
            elif name == "descent_rate_max":
                label = "descent rate low enough"
            if label and label not in readable:
                readable.append(label)
        return "never met: " + ", ".join(readable) if readable else "criteria never met"
    if reason.startswith("dwell"):
        m = re.search(r"at most ([-+\d.eE]+) s .*?the ([-+\d.eE]+) s dwell", reason)
        if m:
            return f"criteria held only {m.group(1)} s (dwell {m.group(2)} s)"
        return "criteria held too briefly"
    violated = reason.split("violated:", 1)[1] if "violated:" in reason else reason
    first = violated.split(";")[0]
    m = re.match(r"\s*(\w+):.*?(below|exceeds)\s+([-+\d.eE]+)\s*([^\s,;]*)", first)
    if m:
        name, relation, limit, unit = m.groups()
        word = "below" if relation == "below" else "above"
        return f"{_CRITERION_NAMES.get(name, name)} {word} {limit} {unit}".strip()
    return textwrap.shorten(reason, width=48, placeholder="...")


# --------------------------------------------------------------------------- trajectories


def _panel_key(keys: list[str]) -> str | None:
    """Swept key with one panel per value: the diameter, else the last axis; None for one."""
    if len(keys) < 2:
        return None
    canon = [_canonical(k) for k in keys]
    if DIAMETER_KEY in canon:
        return keys[canon.index(DIAMETER_KEY)]
    return keys[-1]


def _window_end(result: SweepResult) -> float:
    """End of the drawn part of the trajectories, s."""
    events = [
        v
        for row in result.rows
        for v in (_number(row, "release_t"), _number(row, "stabilization_time"))
        if v is not None
    ]
    t = np.asarray(result.t, dtype=float)
    end = WINDOW_FACTOR * max(events) if events else DEFAULT_WINDOW
    end = max(end, MIN_WINDOW)
    return float(min(end, t[-1])) if t.size else end


def _ejection_height(y: np.ndarray) -> float | None:
    """Common ejection height of all cases, or None if they differ or none ran."""
    first = y[..., 0].ravel()
    first = first[np.isfinite(first)]
    if first.size == 0 or np.ptp(first) > 1e-6 * max(1.0, abs(float(first[0]))):
        return None
    return float(first[0])


def _notes_text(notes: dict[str, list[tuple[float, ...]]], keys: list[str], width: int) -> str:
    """Grouped "no release point" notes: one line (wrapped) per distinct reason.

    ``notes`` maps a reason to the values of ``keys`` of its cases; with one key the
    values are listed once (``v = 30, 35 m/s``).
    """
    lines = []
    for reason, cases in notes.items():
        if not keys:
            which = ""
        elif len(keys) == 1:
            which = f" ({_values_label(keys[0], [c[0] for c in cases])})"
        else:
            which = f" ({'; '.join(_combo_label(keys, c) for c in cases)})"
        text = f"no release point{which}: {reason}"
        lines.append(textwrap.fill(text, width=width, subsequent_indent="   "))
    return "\n".join(lines)


def plot_sweep_trajectories(result: SweepResult, path: str | Path) -> Path:
    """Write the sweep's trajectories (paper Figs 8 and 16) as a PNG; return the file.

    One panel per canopy diameter (a grid for the values of the panel axis: the
    diameter when swept, else the last axis; a single panel for a one-axis sweep).
    Each panel shows the drop below the ejection point against the along-track
    range for every case of the panel, a colour per value of the other axes
    (ejection speed in the paper's sweep), over the first part of the descent
    (:data:`WINDOW_FACTOR` times the latest release or stabilisation time, or
    :data:`DEFAULT_WINDOW` s).  Release points are filled dots, stabilisation
    points open circles; extreme-regime cases are dashed; cases without a release
    point are listed in the panel with the decisive criterion.

    Parameters
    ----------
    result : SweepResult
        Sweep with stored trajectories ``x`` and ``y``.
    path : str or Path
        Output PNG file, or a directory to write ``sweep_trajectories.png`` into.

    Raises
    ------
    ValueError
        No axes, rows that do not match the axes, or no stored ``x``/``y`` trajectories.
    """
    keys, shape = _check(result)
    if "x" not in result.trajectories or "y" not in result.trajectories:
        raise ValueError("sweep result has no stored x/y trajectories")
    x_all = np.asarray(result.trajectories["x"], dtype=float)
    y_all = np.asarray(result.trajectories["y"], dtype=float)
    t = np.asarray(result.t, dtype=float)
    if x_all.shape != (*shape, t.size) or y_all.shape != x_all.shape:
        raise ValueError(
            f"trajectory shape {x_all.shape} does not match axes {shape} and {t.size} times"
        )
    out = output_path(path, DEFAULT_TRAJECTORIES_NAME)
    rows = _case_rows(result, shape)
    t_end = _window_end(result)
    keep = t <= t_end + 1e-9
    y0 = _ejection_height(y_all)

    panel_key = _panel_key(keys)
    panel_axis = keys.index(panel_key) if panel_key is not None else None
    line_keys = [k for k in keys if k != panel_key]
    line_axes = [keys.index(k) for k in line_keys]
    line_combos = list(itertools.product(*(range(shape[a]) for a in line_axes)))
    colors = _colors(len(line_combos))
    n_panels = shape[panel_axis] if panel_axis is not None else 1

    fig = _new_figure()
    nrows, ncols = _grid_shape(n_panels)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    for ax in axes.flat[n_panels:]:
        ax.set_visible(False)
    wrap = max(40, int(110 / ncols))

    xs, ds = [], []
    any_extreme = False
    for p in range(n_panels):
        ax: Axes = axes.flat[p]
        notes: dict[str, list[str]] = {}
        panel_extreme = False
        for li, combo in enumerate(line_combos):
            idx = [0] * len(shape)
            for a, v in zip(line_axes, combo, strict=True):
                idx[a] = v
            if panel_axis is not None:
                idx[panel_axis] = p
            case = tuple(idx)
            row = rows[case]
            color = colors[li]
            combo_values = tuple(result.axes[k][i] for k, i in zip(line_keys, combo, strict=True))
            extreme = bool(row.get("extreme_regime"))
            panel_extreme |= extreme
            xc = x_all[case][keep]
            yc = y_all[case][keep]
            ok = np.isfinite(xc) & np.isfinite(yc)
            if ok.any():
                drop = yc[0] - yc if np.isfinite(yc[0]) else np.full_like(yc, np.nan)
                ax.plot(
                    xc[ok],
                    drop[ok],
                    color=color,
                    linewidth=2.2 if extreme else 1.7,
                    linestyle="--" if extreme else "-",
                    zorder=3,
                )
                xs.append(xc[ok])
                ds.append(drop[ok])
            sx, sd = _number(row, "stabilization_x"), _number(row, "stabilization_drop")
            if sx is not None and sd is not None:
                ax.plot(
                    sx,
                    sd,
                    marker="o",
                    markersize=11,
                    markerfacecolor="none",
                    markeredgecolor=color,
                    markeredgewidth=1.8,
                    linestyle="none",
                    zorder=5,
                )
            rx, rd = _number(row, "release_x"), _number(row, "release_drop")
            if row.get("release_found") and rx is not None and rd is not None:
                ax.plot(
                    rx,
                    rd,
                    marker="o",
                    markersize=6,
                    markerfacecolor=color,
                    markeredgecolor="black",
                    markeredgewidth=0.7,
                    linestyle="none",
                    zorder=6,
                )
            else:
                notes.setdefault(abbreviate_reason(row), []).append(combo_values)
        any_extreme |= panel_extreme

        if panel_key is not None:
            title = _value_label(panel_key, result.axes[panel_key][p])
        else:
            title = _values_label(keys[0], result.axes[keys[0]])
        if panel_extreme:
            title += "  (dashed: extreme regime)"
        ax.set_title(title, fontsize=11)
        if notes:
            ax.text(
                0.02,
                0.03,
                _notes_text(notes, line_keys, wrap),
                transform=ax.transAxes,
                ha="left",
                va="bottom",
                fontsize=8,
                zorder=7,
                bbox={"boxstyle": "round,pad=0.4", "facecolor": "white", "alpha": 0.9},
            )
        ax.grid(True, alpha=0.3)

    # shared limits (the axes are shared): range from 0, drop increasing downwards
    ax0: Axes = axes.flat[0]
    if xs:
        xlo, xhi = _pad(
            min(0.0, *(float(a.min()) for a in xs)), max(float(a.max()) for a in xs), 0.05
        )
        dlo, dhi = _pad(
            min(0.0, *(float(a.min()) for a in ds)), max(float(a.max()) for a in ds), 0.04
        )
        ax0.set_xlim(xlo, xhi)
        ax0.set_ylim(dhi, dlo)
    else:
        ax0.invert_yaxis()
    for i, ax in enumerate(axes.flat[:n_panels]):
        r, c = divmod(i, ncols)
        if r == nrows - 1 or i + ncols >= n_panels:
            ax.set_xlabel("along-track range x (m)")
            ax.xaxis.set_tick_params(labelbottom=True)
        if c == 0:
            ax.set_ylabel("drop below ejection point (m)")
        if y0 is not None and (c == ncols - 1 or i == n_panels - 1):
            sec = ax.secondary_yaxis(
                "right", functions=(lambda d, h=y0: h - d, lambda a, h=y0: h - a)
            )
            sec.set_ylabel("altitude above ground (m)")
        if not xs:
            ax.text(0.5, 0.5, "no trajectory data", transform=ax.transAxes, ha="center")

    handles = [
        Line2D(
            [],
            [],
            color=colors[li],
            linewidth=1.7,
            label=_combo_label(
                line_keys, [result.axes[k][i] for k, i in zip(line_keys, combo, strict=True)]
            )
            or "trajectory",
        )
        for li, combo in enumerate(line_combos)
    ]
    handles += [
        Line2D(
            [],
            [],
            marker="o",
            markersize=6,
            markerfacecolor="0.4",
            markeredgecolor="black",
            markeredgewidth=0.7,
            linestyle="none",
            label="release point",
        ),
        Line2D(
            [],
            [],
            marker="o",
            markersize=11,
            markerfacecolor="none",
            markeredgecolor="0.4",
            markeredgewidth=1.8,
            linestyle="none",
            label="stabilisation point",
        ),
    ]
    if any_extreme:
        handles.append(
            Line2D([], [], color="0.4", linestyle="--", linewidth=2.2, label="extreme regime")
        )
    longest = max(len(h.get_label()) for h in handles)
    fit = max(1, int(FIGSIZE[0] * 72.0 // (5.5 * longest + 45.0)))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=min(len(handles), fit, 8),
        fontsize=9,
    )
    if panel_key is not None and line_keys:
        what = f"per {_axis_label(panel_key)}, one line per " + " x ".join(
            _axis_label(k) for k in line_keys
        )
    else:
        what = f"one line per {_axis_label(keys[0])}"
    fig.suptitle(
        f"Parachute-UAV trajectories of the sweep ({result.model} model)\n"
        f"{what}; first {t_end:.1f} s after ejection",
        fontsize=12,
    )
    return _save(fig, out)


# --------------------------------------------------------------------------- metrics
