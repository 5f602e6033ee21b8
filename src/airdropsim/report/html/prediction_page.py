"""The page of a prediction (the ``predict`` command): how the prediction converges.

Built from ``predictions.csv``: one row per prediction, a time column (``t``, or the
first column; s) and any numeric columns predicted at that time.  A column's unit is
given in brackets in its header (``end_x [m]``, the convention of the estimates CSV,
docs/telemetry.md) or as a ``_unit`` suffix known here; the page shows each column
against time and its distance from its last value (the converged prediction).
The columns of ``predict`` (``predict/prediction.py``) carry no brackets; their units are
:data:`PREDICT_UNITS`.  Text columns (the recommendation and its reason, the wind's
source, the late flag) are shown as text: their last value, and every change of the
recommendation with its time.
"""

from __future__ import annotations

import re

import numpy as np

from airdropsim.report.html.common import cell, scenario_and_files
from airdropsim.report.html.folder import Folder, NotAnOutputFolder
from airdropsim.report.html.page import Page, esc, num, table
from airdropsim.report.html.traces import column, line

__all__ = ["prediction_page"]

P = "predictions.csv"
_BRACKET = re.compile(r"^\s*(.*?)\s*\[(.+)\]\s*$")
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


#: Units of the columns ``predict`` writes (``predict.prediction.Prediction``).
PREDICT_UNITS = {
    "t": "s",
    "height": "m",
    "release_t": "s",
    "release_t_lo": "s",
    "release_t_hi": "s",
    "horizon": "s",
    "release_x": "m",
    "release_y": "m",
    "release_z": "m",
    "floor_height": "m",
    "end_x": "m",
    "end_z": "m",
    "end_sxx": "m^2",
    "end_sxz": "m^2",
    "end_szz": "m^2",
    "wind_x": "m/s",
    "wind_z": "m/s",
    "drag_area_measured": "m^2",
    "drag_area_expected": "m^2",
    "latency": "s",
    "deadline": "s",
}
#: Columns that are bookkeeping, not predictions: in the table, not plotted.
NOT_PLOTTED = (
    "update", "samples", "released", "undecided", "failed", "deadline", "end_n",
    "canopy_consistent", "stage", "stage_source",
)  # fmt: skip


def _name_unit(header: str) -> tuple[str, str]:
    m = _BRACKET.match(header)
    return (m.group(1), m.group(2)) if m else (header, PREDICT_UNITS.get(header, "-"))


def _numeric(t: dict, name: str) -> np.ndarray | None:
    try:
        return column(t, name)
    except ValueError:
        return None


def prediction_page(folder: Folder) -> Page:
    """The page of a predictions CSV."""
    t = folder.tables[P]
    names = list(t)
    time_col = next((n for n in names if _name_unit(n)[0] == "t"), names[0])
    tt = _numeric(t, time_col)
    if tt is None:
        raise NotAnOutputFolder(f"{folder.path / P}: its time column holds text") from None
    numeric = {n: _numeric(t, n) for n in names if n != time_col}
    cols = {n: v for n, v in numeric.items() if v is not None}
    texts = [n for n, v in numeric.items() if v is None]
    if tt.size == 0:
        raise NotAnOutputFolder(f"{folder.path / P}: no prediction rows")
    page = Page(
        f"Prediction: {len(tt)} predictions",
        "The predictions made along the flight, and how they converge.",
        kind="predict",
    )
    sec = page.section("Final prediction")
    last = len(tt) - 1
    rows = [[esc(_name_unit(time_col)[0]), cell(folder, P, last, time_col, "s", "{:.3f}")]]
    for n in (*cols, *texts):
        name, unit = _name_unit(n)
        rows.append([esc(name), cell(folder, P, last, n, unit, "{:.4g}")])
    sec.html(table(["quantity", "last value"], rows))
    if "recommendation" in texts:
        rec = t["recommendation"]
        why = t.get("reason", [""] * len(rec))
        changes = [
            [cell(folder, P, i, time_col, "s", "{:.2f}"), esc(rec[i]), esc(why[i])]
            for i in range(len(rec))
            if i == 0 or rec[i] != rec[i - 1]
        ]
        page.section("Recommendations").html(table(["from t", "recommendation", "reason"], changes))
    csec = page.section("Convergence")
    by_unit: dict[str, list[str]] = {}
    for n in cols:
        if n in NOT_PLOTTED:
            continue
        by_unit.setdefault(_name_unit(n)[1], []).append(n)
    for unit, group in by_unit.items():
        data = [
            line(tt, cols[n], _name_unit(n)[0], PALETTE[i % len(PALETTE)])
            for i, n in enumerate(group)
        ]
        spread = []
        for n in group:
            v = cols[n]
            d = np.abs(v - v[-1])
            half = d[len(d) // 2 :]
            half = half[np.isfinite(half)]
            spread.append(
                f"{esc(_name_unit(n)[0])}: last {num(v[-1], unit, '{:.4g}')}, largest distance "
                "from it over the second half "
                + num(np.nanmax(half) if half.size else None, unit, "{:.3g}")
            )
        csec.figure(
            data,
            {
                "title": f"Predictions against time ({unit})",
                "xaxis": {"title": {"text": f"{_name_unit(time_col)[0]} (s)"}},
                "yaxis": {"title": {"text": unit}},
            },
            "; ".join(spread) + ".",
        )
    scenario_and_files(page, folder)
    return page
