"""The convergence figure of a live prediction (``predict``: ``prediction.png``).

Left: the predicted release time (median and 90 % interval, drawn up to the horizon
when it is open beyond it) against the time of the estimate it was made from, with the
line "release now", the late updates, the updates whose canopy check failed
(``predict/canopy_check.py``) and the floor probability on a second axis.
Right: the ground track of the estimates (x along the track, z to the
right) and the predicted end points, with the last prediction's 1-sigma and 2-sigma
ellipses (its prediction regions, widened for few samples: ``predict/prediction.py``).
Reads :class:`~airdropsim.predict.prediction.Prediction` s and estimate positions only;
recomputes nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from airdropsim.predict.prediction import Prediction, ellipse_axes, predictive_radius

__all__ = ["plot_predictions"]

DPI = 120


def plot_predictions(
    preds: Sequence[Prediction], track: np.ndarray, path: str | Path, title: str = ""
) -> Path:
    """Write the convergence figure of ``preds`` over the ground ``track`` (n, 3)."""
    fig = Figure(figsize=(13.0, 5.5))
    FigureCanvasAgg(fig)
    ax_t, ax_g = fig.subplots(1, 2)
    t = np.array([p.t for p in preds])

    def finite(values) -> np.ndarray:  # beyond the horizon (+inf) is left blank
        a = np.array(values, dtype=float)
        return np.where(np.isfinite(a), a, np.nan)

    horizon = np.array([p.horizon for p in preds])
    med = finite([p.release_t for p in preds])
    lo = finite([p.release_t_lo for p in preds])
    # an interval open beyond the horizon is drawn up to the horizon
    hi_raw = np.array([p.release_t_hi for p in preds], dtype=float)
    hi = np.where(np.isposinf(hi_raw), horizon, hi_raw)
    ax_t.fill_between(t, lo, hi, color="tab:blue", alpha=0.25,
                      label="90 % interval (up to the horizon when open)")  # fmt: skip
    ax_t.plot(t, horizon, color="0.5", lw=0.8, ls=":", label="horizon")
    ax_t.plot(t, med, color="tab:blue", lw=1.5, label="median release time")
    ax_t.plot(t, t, color="k", lw=0.8, ls="--", label="release now")
    late = np.array([p.late for p in preds])
    if late.any():
        ax_t.plot(t[late], med[late], "x", color="tab:red", ms=4, label="late update")
    odd = np.array([not p.canopy_consistent for p in preds])
    if odd.any():  # the stream contradicts the canopy flown: the advice is wait (an abort stays)
        ax_t.plot(t[odd], np.where(np.isfinite(med[odd]), med[odd], t[odd]), "s", mfc="none",
                  color="tab:orange", ms=5,
                  label="canopy inconsistent (advice: wait, or abort)")  # fmt: skip
    changes = [p for q, p in zip(preds, preds[1:], strict=False) if p.stage != q.stage]
    for i, p in enumerate(changes):  # the canopy stage flown changed at this update
        followed = p.stage_source == "stream"
        ax_t.axvline(
            p.t,
            color="tab:purple",
            lw=0.9,
            ls="-." if followed else ":",
            label=None if i else "stage flown changes (dash-dot: the stream's)",
        )
        ax_t.annotate(p.stage, (p.t, 0.02), xycoords=("data", "axes fraction"),
                      rotation=90, fontsize=7, color="tab:purple", ha="right")  # fmt: skip
    ax_t.set_xlabel("estimate time t, s")
    ax_t.set_ylabel("predicted release time, s")
    ax_t.set_ylim(float(t.min()) - 0.5, float(np.nanmax(hi)) + 0.5)
    ax_t.grid(True, alpha=0.3)
    ax_p = ax_t.twinx()
    ax_p.plot(t, [p.p_release_above_floor for p in preds], color="tab:green", lw=1.0)
    ax_p.set_ylim(0.0, 1.05)
    ax_p.set_ylabel("P(release above floor)", color="tab:green")
    ax_t.legend(loc="upper left", fontsize=8)

    ax_g.plot(track[:, 0], track[:, 2], color="0.4", lw=1.0, label="ground track (estimates)")
    ex = np.array([p.end_x for p in preds])
    ez = np.array([p.end_z for p in preds])
    ax_g.scatter(ex, ez, c=t, cmap="viridis", s=8, label="predicted end points (colour: t)")
    last = next((p for p in reversed(preds) if math.isfinite(p.end_sxx)), None)
    if last is not None:
        a, b, ang = ellipse_axes(last.end_covariance)
        for k, style in ((1, "-"), (2, "--")):
            c = predictive_radius(k, last.end_n)  # the prediction region of k sigma
            if not math.isfinite(c):
                continue
            ax_g.add_patch(
                Ellipse((last.end_x, last.end_z), 2 * c * a, 2 * c * b, angle=math.degrees(ang),
                        fill=False, ls=style, color="tab:red", label=f"{k}-sigma (last update)")
            )  # fmt: skip
        ax_g.plot(last.end_x, last.end_z, "+", color="tab:red", ms=10)
    ax_g.set_xlabel("x (along track), m")
    ax_g.set_ylabel("z (right of track), m")
    ax_g.set_aspect("equal", adjustable="datalim")
    ax_g.grid(True, alpha=0.3)
    ax_g.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path
