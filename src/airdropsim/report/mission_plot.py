"""The figure of a whole mission (``mission.png`` of ``simulate --mission``).

:func:`plot_mission` reads a mission :class:`~airdropsim.results.trajectory.Trajectory`
(its ``phase`` column and summary) and, optionally, the mission analysis dictionary;
it recomputes no physics.  ``report.outputs.write_mission`` writes it beside the files.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from airdropsim.report.paths import MISSION_FIGURE_NAME, output_path
from airdropsim.results.mission import AFTER_CUT_PHASES, in_phases
from airdropsim.results.trajectory import Trajectory

__all__ = ["PHASE_COLORS", "plot_mission"]

DPI = 150
FIGSIZE = (13.0, 15.0)

#: Colour of each phase (same order as ``results.mission.PHASES``).
PHASE_COLORS = {
    "ejection": "tab:gray",
    "line_stretch": "tab:brown",
    "inflation": "tab:red",
    "descent": "tab:blue",
    "release": "tab:purple",
    "wing_deployment": "tab:orange",
    "pull_up": "tab:green",
    "level_flight": "tab:olive",
}


def _phase_names(traj: Trajectory) -> dict[int, str]:
    codes = traj.summary.get("phase_codes") or {}
    return {int(k): v for k, v in codes.items()}


def _spans(traj: Trajectory) -> list[tuple[str, int, int]]:
    """(name, first row, last row) of each run of equal phase codes."""
    names = _phase_names(traj)
    phase = traj["phase"].astype(int)
    out: list[tuple[str, int, int]] = []
    start = 0
    for i in range(1, len(phase) + 1):
        if i == len(phase) or phase[i] != phase[start]:
            out.append((names.get(int(phase[start]), str(phase[start])), start, i - 1))
            start = i
    return out


def _bands(ax: Axes, traj: Trajectory, spans) -> None:
    t = traj["t"]
    for name, i, j in spans:
        ax.axvspan(t[i], t[j], color=PHASE_COLORS.get(name, "white"), alpha=0.08, lw=0)


def _by_phase(ax: Axes, traj: Trajectory, spans, x: np.ndarray, y: np.ndarray, **kw) -> None:
    for name, i, j in spans:
        ax.plot(x[i : j + 1], y[i : j + 1], color=PHASE_COLORS.get(name, "k"), **kw)


def _new_figure() -> Figure:
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_mission(
    traj: Trajectory, path: str | Path, analysis: Mapping[str, Any] | None = None
) -> Path:
    """Eight panels of the whole airdrop, coloured by phase; returns the PNG path.

    Side view (height against along-track distance) and plan view of the UAV and the
    canopy, a phase timeline, height against time, the opening shock (riser force and
    load factor after line stretch, with the Pflanz estimate when ``analysis`` has it),
    speeds, attitude with the angle of attack and flight-path angle, and the load
    factors of the whole mission.
    """
    path = output_path(path, MISSION_FIGURE_NAME)
    spans = _spans(traj)
    t = traj["t"]
    fig = _new_figure()
    axes = fig.subplots(4, 2, height_ratios=[1.2, 1.0, 1.0, 1.0])
    sm = traj.summary
    fig.suptitle(
        f"airdrop mission ({traj.model}): outcome {sm.get('outcome', '?')}, "
        f"{len(spans)} phases, {t[-1]:.1f} s"
    )

    ax = axes[0, 0]
    ax.plot(traj["chute_x"], traj["chute_y"], color="0.6", ls="--", lw=0.8)
    _by_phase(ax, traj, spans, traj["x"], traj["y"], lw=1.8)
    for name, i, _ in spans:
        ax.plot(traj["x"][i], traj["y"][i], "o", ms=4, color=PHASE_COLORS.get(name, "k"))
    ax.set_xlabel("along track x (m)")
    ax.set_ylabel("height y (m)")
    ax.set_title("side view (dots: phase starts; canopy dashed)")
    ax.grid(alpha=0.3)

    ax = axes[0, 1]
    ax.plot(traj["chute_x"], traj["chute_z"], color="0.6", ls="--", lw=0.8)
    _by_phase(ax, traj, spans, traj["x"], traj["z"], lw=1.8)
    ax.plot(traj["x"][0], traj["z"][0], "k^", ms=6)
    ax.set_xlabel("along track x (m)")
    ax.set_ylabel("cross track z (m)")
    ax.set_title("plan view (triangle: ejection)")
    ax.grid(alpha=0.3)

    ax = axes[1, 0]
    _bands(ax, traj, spans)
    _by_phase(ax, traj, spans, t, traj["y"], lw=1.6)
    for name, i, j in spans:
        if t[j] - t[i] > 0.04 * (t[-1] - t[0]):
            ax.annotate(
                name,
                (0.5 * (t[i] + t[j]), 1.0),
                xycoords=("data", "axes fraction"),
                ha="center",
                va="top",
                fontsize=7,
                color=PHASE_COLORS.get(name, "k"),
            )
    ax.set_xlabel("t (s)")
    ax.set_ylabel("height y (m)")
    ax.set_title("height (bands: phases)")
    ax.grid(alpha=0.3)

    ax = axes[1, 1]
    infl = (analysis or {}).get("inflation") or {}
    t_ls = infl.get("t_line_stretch")
    t0 = 0.0 if t_ls is None else max(0.0, t_ls - 0.2)
    t1 = t0 + (1.5 if t_ls is None else max(1.0, 4 * infl.get("fill_time", 0.25) + 0.4))
    zoom = (t >= t0) & (t <= t1)
    _bands(ax, traj, [sp for sp in spans if t[sp[2]] >= t0 and t[sp[1]] <= t1])
    ax.plot(t[zoom], traj["riser_force"][zoom], color="tab:red", label="riser force")
    pf = infl.get("pflanz") or {}
    if pf.get("force"):
        ax.axhline(pf["force"], color="k", ls="--", lw=0.9, label=f"Pflanz {pf['force']:.0f} N")
        ax.axhline(
            pf["force_cx_1"],
            color="0.4",
            ls=":",
            lw=0.9,
            label=f"Pflanz, C_x = 1: {pf['force_cx_1']:.0f} N",
        )
    if "peak_opening_force" in infl:
        ax.plot(
            infl["peak_opening_force_time"],
            infl["peak_opening_force"],
            "v",
            color="tab:red",
            label=f"peak {infl['peak_opening_force']:.0f} N",
        )
    ax.set_xlim(t0, t1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("riser force (N)")
    ax.set_title("opening shock (load factor dash-dot, right)")
    ax.grid(alpha=0.3)
    axn = ax.twinx()
    axn.plot(t[zoom], traj["load_factor"][zoom], color="tab:blue", lw=0.9, ls="-.")
    axn.set_ylabel("|a - g| / g")
    ax.legend(loc="upper right", fontsize=7)

    ax = axes[2, 0]
    _bands(ax, traj, spans)
    ax.plot(t, traj["speed"], color="k", lw=1.0, label="ground speed")
    ax.plot(t, traj["airspeed"], color="tab:cyan", lw=1.0, label="airspeed")
    ax.plot(t, traj["descent_rate"], color="tab:blue", lw=1.0, ls="--", label="descent rate")
    ax.plot(t, traj["vx"], color="tab:green", lw=0.8, ls=":", label="vx (along track)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("m/s")
    ax.set_title("speeds")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)

    ax = axes[2, 1]
    _bands(ax, traj, spans)
    ax.plot(t, traj["pitch"], color="k", lw=1.0, label="pitch")
    ax.plot(t, traj["gamma"], color="tab:blue", lw=0.8, ls="--", label="flight path (air)")
    ax.plot(t, traj["roll"], color="tab:gray", lw=0.7, ls=":", label="roll")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("deg")
    ax.set_ylim(-100, 100)
    ax.set_title("UAV attitude (-90: nose down)")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    flying = in_phases(traj["phase"], AFTER_CUT_PHASES)
    if np.any(flying):
        axa = ax.inset_axes([0.3, 0.58, 0.3, 0.3])
        axa.plot(t[flying], traj["alpha"][flying], color="tab:red", lw=0.8)
        axa.set_title("alpha after the cut (deg)", fontsize=7)
        axa.tick_params(labelsize=6)
        stall = (analysis or {}).get("pullup", {}) or {}
        if stall.get("alpha_stall") is not None:
            axa.axhline(stall["alpha_stall"], color="k", ls=":", lw=0.7)

    ax = axes[3, 0]
    _bands(ax, traj, spans)
    _by_phase(ax, traj, spans, t, traj["load_factor"], lw=1.2)
    ax.plot(t, traj["normal_load_factor"], color="k", lw=0.6, ls=":", label="along the top axis")
    ax.set_yscale("symlog", linthresh=2.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("load factor")
    ax.set_title("UAV load factor |a - g| / g (dotted: along the UAV top axis)")
    ax.grid(alpha=0.3)

    ax = axes[3, 1]
    _bands(ax, traj, spans)
    ax.plot(t, traj["riser_force"], color="tab:red", lw=0.9)
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("riser force (N)")
    ax.set_title("riser force (0 before line stretch and after the cut)")
    ax.grid(alpha=0.3)

    handles = [
        Patch(color=PHASE_COLORS.get(name, "k"), label=name)
        for name in dict.fromkeys(sp[0] for sp in spans)
    ]
    handles.append(Line2D([], [], color="0.6", ls="--", label="canopy"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    fig.savefig(path)
    return path
