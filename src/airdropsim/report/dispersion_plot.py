"""The impact-dispersion figure of a Monte Carlo campaign (in the style of the paper's Fig 15).

A map view from above of the ground plane: along-track ``x`` to the right, cross-track
``z`` downward (``z`` points to the right of the track, so seen from above it is down
the page in a right-handed ground frame with ``y`` up).  It shows every impact point
(inside or outside the tolerance circle), the 1σ, 2σ and 3σ error ellipses about the
mean point of impact, the nominal impact point with its tolerance circle, the CEP50
circle, and a box with the statistics.  Samples without an impact (failures) are
counted in the title.  Reads a :class:`~airdropsim.results.campaign.CampaignResult`
only; the figure is built on its own Agg canvas (no pyplot state).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import BinaryIO

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse

from airdropsim.results.campaign import CampaignResult

__all__ = ["DEFAULT_NAME", "plot_dispersion"]

DEFAULT_NAME = "dispersion.png"
DPI = 150
ELLIPSE_STYLES = {1: ("tab:blue", "-"), 2: ("tab:blue", "--"), 3: ("tab:blue", ":")}


def plot_dispersion(result: CampaignResult, path: str | Path | BinaryIO) -> Path | BinaryIO:
    """Write the dispersion figure of ``result`` to ``path`` (PNG), or into a binary file
    open for writing; return where it went."""
    path = path if hasattr(path, "write") else Path(path)
    sm = result.summary
    cols = result.columns
    ok = result.ok()
    # the campaign's end point: the impact point, or the level-flight point of a mission
    x = np.asarray(cols["end_x"], dtype=float)[ok]
    z = np.asarray(cols["end_z"], dtype=float)[ok]
    what = "level flight" if sm.get("end_point") == "level_flight" else "impact"
    ref = sm.get("success_reference_point") or [math.nan, math.nan]
    tol = float(sm.get("tolerance_radius", 10.0))
    inside = np.hypot(x - ref[0], z - ref[1]) <= tol if np.all(np.isfinite(ref)) else ~ok[ok]

    fig = Figure(figsize=(9.0, 8.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    size = 14 if x.size < 2000 else 5
    ax.scatter(
        x[inside], z[inside], s=size, c="tab:green", alpha=0.6, lw=0, label=f"{what} (in tolerance)"
    )
    ax.scatter(
        x[~inside], z[~inside], s=size, c="tab:red", alpha=0.6, lw=0, label=f"{what} (outside)"
    )
    mean = sm.get("mean_impact_point") or [math.nan, math.nan]
    for e in (sm.get("ellipses") or {}).values():
        k = int(e["k"])
        colour, style = ELLIPSE_STYLES.get(k, ("tab:blue", "-."))
        ax.add_patch(
            Ellipse(
                (mean[0], mean[1]),
                2 * e["semi_major"],
                2 * e["semi_minor"],
                angle=e["orientation_deg"],
                fill=False,
                ec=colour,
                ls=style,
                lw=1.6,
                label=f"{k}\u03c3 ellipse ({100 * e['probability_if_normal']:.1f} % if normal)",
            )
        )
    if np.all(np.isfinite(mean)):
        ax.plot(*mean, marker="+", ms=14, mew=2, c="tab:blue", ls="none", label=f"mean {what}")
        cep = sm.get("cep50")
        if cep is not None and math.isfinite(cep):
            ax.add_patch(
                Circle(
                    (mean[0], mean[1]),
                    cep,
                    fill=False,
                    ec="tab:purple",
                    lw=1.2,
                    label=f"CEP50 {cep:.1f} m",
                )
            )
    if np.all(np.isfinite(ref)):
        nominal_is_ref = sm.get("success_reference", "").startswith("nominal")
        ax.plot(
            *ref,
            marker="*",
            ms=16,
            c="black",
            ls="none",
            label=f"nominal {what}" if nominal_is_ref else "reference (mean)",
        )
        ax.add_patch(
            Circle(
                (ref[0], ref[1]),
                tol,
                fill=False,
                ec="black",
                ls="--",
                lw=1.2,
                label=f"tolerance {tol:g} m",
            )
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.invert_yaxis()  # map view from above: +z (right of track) down the page
    ax.set_xlabel("along track x (m)")
    ax.set_ylabel("cross track z (m, right of track; view from above)")
    ax.grid(True, alpha=0.3)
    n = int(sm.get("samples", len(cols.get("index", []))))
    n_fail = n - int(ok.sum())
    ax.set_title(
        f"{what.capitalize()} dispersion: {n} samples, {int(ok.sum())} ok, {n_fail} failed "
        f"({sm.get('model', '')}, seed {sm.get('seed', '')})",
        fontsize=11,
    )
    lo, hi = sm.get("success_wilson_95", [math.nan, math.nan])
    p = sm.get("success_probability", math.nan)
    lines = [
        f"P(success) = {_pct(p)}  [95 % Wilson {_pct(lo)} - {_pct(hi)}]",
        f"CEP50 = {_m(sm.get('cep50'))}, R95 = {_m(sm.get('r95'))} (about the mean)",
        f"about nominal: CEP50 {_m(sm.get('cep50_about_nominal'))}, "
        f"R95 {_m(sm.get('r95_about_nominal'))}",
        f"sigma x = {_m((sm.get('std') or [None])[0])}, sigma z = "
        f"{_m((sm.get('std') or [None, None])[1])}",
    ]
    failures = {k: v for k, v in (sm.get("failures") or {}).items() if v}
    if failures:
        lines.append("failures: " + ", ".join(f"{k} {v}" for k, v in failures.items()))
    ax.text(
        0.01,
        0.01,
        "\n".join(lines),
        transform=ax.transAxes,
        fontsize=8.5,
        va="bottom",
        ha="left",
        bbox={"boxstyle": "round", "fc": "white", "alpha": 0.85},
    )
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.1f} %"


def _m(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.1f} m"
