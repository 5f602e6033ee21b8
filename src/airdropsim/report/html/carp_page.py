"""The page of the computed air release point (``airdropsim carp``).

Built from ``carp.json`` (the solution of ``analysis/carp.py``: the ejection point on
the carrier's track whose end point lands on the target, and the miss distance if the
wind differs) and ``carp_trajectory.csv`` (the path from that ejection point, target
frame).  The ground is a plain local grid (x north, z east with a geodetic site); with a
geodetic site a button adds OpenStreetMap tiles under the same points (network needed,
fetched only on request).
"""

from __future__ import annotations

import json
import math

import numpy as np

from airdropsim.report.html.common import get, kv, scenario_and_files, value
from airdropsim.report.html.folder import Folder
from airdropsim.report.html.page import Page, esc, series, table
from airdropsim.report.html.traces import PHASE_COLOURS, circle, column, phase_spans

__all__ = ["carp_page"]

C = "carp.json"
TRAJECTORY_FILE = "carp_trajectory.csv"

#: The optional map: built by the browser only when the reader asks for it.
_MAP_SCRIPT = """
<script>
function showOsmMap(btn) {
  const spec = JSON.parse(document.getElementById('osm-spec').textContent);
  const div = document.getElementById('osm-map');
  div.style.display = 'block';
  btn.disabled = true;
  Plotly.newPlot(div, spec.data, spec.layout, {responsive: true, displaylogo: false});
}
</script>
"""


def carp_page(folder: Folder) -> Page:
    """The page of ``carp``."""
    c = folder.json.get(C, {})
    page = Page(
        f"Computed air release point: {c.get('end_point', '?')} end point",
        "airdropsim carp: where on the carrier's track to eject so that the end point lands "
        "on the target.",
        kind="carp",
    )
    sec = page.section("Release point")
    items = [
        ("eject at x (north with a geodetic site)", value(folder, C, "ejection_x", "m")),
        ("eject at z (east with a geodetic site)", value(folder, C, "ejection_z", "m")),
        ("ejection height", value(folder, C, "ejection_height", "m", "{:.1f}")),
        (
            "along the track from the track point",
            value(folder, C, "along_track_distance", "m", "{:.1f}"),
        ),
        ("carrier heading", value(folder, C, "heading", "deg", "{:g}")),
        (
            "target x, z",
            value(folder, C, "target_x", "m") + ", " + value(folder, C, "target_z", "m"),
        ),
        ("miss distance", value(folder, C, "miss_distance", "m", "{:.3f}")),
        ("tolerance", value(folder, C, "tolerance", "m", "{:g}")),
        ("outcome", esc(c.get("outcome", "?"))),
    ]
    if "ejection_latitude" in c:
        items += [
            ("ejection latitude", value(folder, C, "ejection_latitude", "deg", "{:.7f}")),
            ("ejection longitude", value(folder, C, "ejection_longitude", "deg", "{:.7f}")),
            ("ejection altitude", value(folder, C, "ejection_altitude", "m", "{:.1f}")),
        ]
    sec.html(kv(items))
    _plan(page.section("Map"), folder, c)
    if _has_map(c):
        page.trace_types.add("scattermap")  # the map button's plot: the whole of plotly
    wsec = page.section("If the wind differs")
    rows = []
    for k in range(len(c.get("wind_sensitivity") or [])):
        p = f"wind_sensitivity.{k}"
        rows.append(
            [
                value(folder, C, f"{p}.wind_speed", "m/s", "{:.1f}"),
                value(folder, C, f"{p}.wind_from_heading", "deg", "{:.0f}"),
                value(folder, C, f"{p}.miss_distance", "m", "{:.1f}"),
                value(folder, C, f"{p}.miss_along_track", "m", "{:+.1f}"),
                value(folder, C, f"{p}.miss_cross_track", "m", "{:+.1f}"),
            ]
        )
    wsec.para("Miss distance of the end point from the target, from the same ejection point:")
    wsec.html(table(["wind speed", "wind from", "miss", "along track", "across track"], rows))
    scenario_and_files(page, folder)
    return page


def _plan(sec, folder: Folder, c: dict) -> None:
    data = []
    traj = folder.path / TRAJECTORY_FILE
    if traj.is_file():
        from airdropsim.report.html.folder import read_csv_columns

        t = read_csv_columns(traj)
        x, z, ph = column(t, "x"), column(t, "z"), column(t, "phase")
        codes = get(folder.json.get("summary.json"), "phase_codes") or _codes()
        for name, i, j in phase_spans(ph, codes):
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": series(z[i : j + 1]),
                    "y": series(x[i : j + 1]),
                    "name": name,
                    "legendgroup": name,
                    "line": {"color": PHASE_COLOURS.get(name, "#1f77b4"), "width": 2},
                }
            )
    h = math.radians(float(c.get("heading", 0.0)))
    tp = c.get("track_point") or [0.0, 0.0]
    ex, ez = c.get("ejection_x", 0.0), c.get("ejection_z", 0.0)
    span = max(200.0, 1.5 * math.hypot(ex - c.get("target_x", 0.0), ez - c.get("target_z", 0.0)))
    s = np.array([-span, span])
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "x": series(tp[1] + s * math.sin(h)),
            "y": series(tp[0] + s * math.cos(h)),
            "name": "carrier track",
            "line": {"color": "#6b7280", "dash": "dash", "width": 1},
        }
    )
    tol = c.get("tolerance")
    if tol:
        cx, cz = circle((c["target_x"], c["target_z"]), float(tol))
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": cz,
                "y": cx,
                "name": f"tolerance {tol:g} m",
                "line": {"color": "#111827", "dash": "dot"},
            }
        )
    for key, name, sym, colour in (
        (("ejection_x", "ejection_z"), "CARP (eject here)", "triangle-up", "#d62728"),
        (("target_x", "target_z"), "target", "x", "#111827"),
        (("predicted_end_x", "predicted_end_z"), "predicted end point", "circle-open", "#2ca02c"),
    ):
        if c.get(key[0]) is not None:
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": [c[key[1]]],
                    "y": [c[key[0]]],
                    "name": name,
                    "marker": {"symbol": sym, "size": 13, "color": colour},
                }
            )
    sec.figure(
        data,
        {
            "title": "CARP and target on the local ground grid",
            "xaxis": {"title": {"text": "z (m), east with a geodetic site"}},
            "yaxis": {"title": {"text": "x (m), north with a geodetic site"}, "scaleanchor": "x"},
        },
        f"Eject at x = {value(folder, C, 'ejection_x', 'm')}, z = "
        f"{value(folder, C, 'ejection_z', 'm')}; the {esc(c.get('end_point', ''))} end point "
        f"lands at x = {value(folder, C, 'predicted_end_x', 'm')}, z = "
        f"{value(folder, C, 'predicted_end_z', 'm')}, "
        f"{value(folder, C, 'miss_distance', 'm', '{:.3f}')} from the target.",
    )
    if _has_map(c):
        spec = {
            "data": [
                {
                    "type": "scattermap",
                    "mode": "markers",
                    "name": name,
                    "lat": [c[f"{k}_latitude"]],
                    "lon": [c[f"{k}_longitude"]],
                    "marker": {"size": 14, "color": colour},
                }
                for k, name, colour in (
                    ("ejection", "CARP", "#d62728"),
                    ("target", "target", "#111827"),
                )
            ],
            "layout": {
                "map": {
                    "style": "open-street-map",
                    "zoom": 15,
                    "center": {"lat": c["target_latitude"], "lon": c["target_longitude"]},
                },
                "margin": {"l": 0, "r": 0, "t": 0, "b": 0},
            },
        }
        sec.html(
            '<p><button type="button" onclick="showOsmMap(this)">Show on OpenStreetMap '
            "(needs a network: tiles © OpenStreetMap contributors)</button></p>"
            '<div id="osm-map" class="osm" style="display:none;width:100%;height:430px"></div>'
            '<script type="application/json" id="osm-spec">'
            + json.dumps(spec).replace("</", "<\\/")
            + "</script>"
            + _MAP_SCRIPT
        )


def _has_map(c: dict) -> bool:
    """A geodetic CARP: the page offers the map of the ejection point and the target."""
    return "ejection_latitude" in c and "target_latitude" in c


def _codes() -> dict[str, str]:
    from airdropsim.results.mission import PHASE_CODES

    return {str(v): k for k, v in PHASE_CODES.items()}
