"""Plotly traces and shapes shared by the pages: lines, phase colours, ellipses, circles.

Plain dictionaries (plotly's JSON schema), so the page needs only plotly's JavaScript.
Columns are read from the folder's CSV files as text and turned into floats here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from airdropsim.report.html.page import series

__all__ = [
    "PHASE_COLOURS",
    "circle",
    "column",
    "ellipse",
    "line",
    "phase_spans",
    "vband",
]

#: Colour of each mission phase (the hex values of the matplotlib ``tab:`` colours of
#: ``report/mission_plot.PHASE_COLORS``, so the page and mission.png agree).
PHASE_COLOURS = {
    "ejection": "#7f7f7f",
    "line_stretch": "#8c564b",
    "inflation": "#d62728",
    "descent": "#1f77b4",
    "release": "#9467bd",
    "wing_deployment": "#ff7f0e",
    "pull_up": "#2ca02c",
    "level_flight": "#bcbd22",
}


def column(table: dict[str, list[str]], name: str) -> np.ndarray:
    """A CSV column as floats (empty cells as NaN)."""
    return np.array(list(map(float, [v or "nan" for v in table[name]])), dtype=float)


def line(x: Any, y: Any, name: str, colour: str | None = None, **extra: Any) -> dict:
    """A line trace."""
    trace = {"type": "scatter", "mode": "lines", "x": series(x), "y": series(y), "name": name}
    if colour:
        trace["line"] = {"color": colour, "width": 2}
    trace.update(extra)
    return trace


def phase_spans(phase: np.ndarray, codes: dict[str, str]) -> list[tuple[str, int, int]]:
    """(phase name, first row, last row) of each run of equal phase codes."""
    names = {int(k): v for k, v in codes.items()}
    p = phase.astype(int)
    out: list[tuple[str, int, int]] = []
    start = 0
    for i in range(1, len(p) + 1):
        if i == len(p) or p[i] != p[start]:
            out.append((names.get(int(p[start]), str(p[start])), start, i - 1))
            start = i
    return out


def vband(t0: float, t1: float, colour: str, opacity: float = 0.12) -> dict:
    """A shaded vertical band between two times (a layout shape on the x axis)."""
    return {
        "type": "rect",
        "xref": "x",
        "yref": "paper",
        "x0": t0,
        "x1": t1,
        "y0": 0,
        "y1": 1,
        "fillcolor": colour,
        "opacity": opacity,
        "line": {"width": 0},
        "layer": "below",
    }


def ellipse(
    centre: tuple[float, float], semi_major: float, semi_minor: float, angle_deg: float
) -> tuple[list[float | None], list[float | None]]:
    """Points of an ellipse; ``angle_deg`` turns the major axis from +x toward +z."""
    s = np.linspace(0.0, 2.0 * math.pi, 97)
    a = math.radians(angle_deg)
    u, v = semi_major * np.cos(s), semi_minor * np.sin(s)
    x = centre[0] + u * math.cos(a) - v * math.sin(a)
    z = centre[1] + u * math.sin(a) + v * math.cos(a)
    return series(x), series(z)


def circle(centre: tuple[float, float], radius: float) -> tuple[list, list]:
    """Points of a circle of ``radius`` about ``centre``."""
    return ellipse(centre, radius, radius, 0.0)
