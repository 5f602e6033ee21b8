"""The page of a Monte Carlo campaign (``airdropsim montecarlo``).

Built from ``summary.json``, ``samples.csv`` and ``campaign.json``: the end points with
the 1σ/2σ/3σ error ellipses, CEP50 and R95 (the statistics of
``analysis/dispersion_stats.py``: a bivariate normal's kσ ellipses, Wilson's score
interval, Wilson 1927, J. Am. Stat. Assoc. 22:209), the failures by cause with each
failing sample's seed and the command that replays it, and the pull-up spread.

Every sample is in the page: a 10,000-sample campaign is about 250 kB of points (six
digits each), well inside the 5 MB of the page.  Up to 2,000 end points of a kind are
drawn as a marker each (with the sample's index on hover); more, as the number of samples
per square bin, which draws in milliseconds instead of seconds.
"""

from __future__ import annotations

import math

import numpy as np

from airdropsim.report.html.common import kv, scenario_and_files, value
from airdropsim.report.html.folder import Folder
from airdropsim.report.html.page import Page, Section, esc, num, series, table
from airdropsim.report.html.scenario_table import scenario_unit
from airdropsim.report.html.traces import circle, column, ellipse

__all__ = ["campaign_page", "replay_command"]

S = "summary.json"

#: A kind of end point (within or outside the tolerance) with more samples than this is
#: drawn as the number of samples per square bin (a ``histogram2d``, one image) instead of
#: a marker per sample: 10,000 SVG markers take seconds to draw, a density a few ms.
DENSITY_POINTS = 2000

#: Bins across the wider side of the end points' box, for a density.
DENSITY_BINS = 60

#: Failing samples listed per cause on the page (all are in samples.csv).
MAX_LISTED = 50


def replay_command(sample: int, seed: int, model: str, end_point: str) -> str:
    """The command that reruns sample ``sample`` of the campaign alone.

    ``scenario.toml`` is the campaign's scenario, written beside the results.
    """
    mission = " --mission" if end_point == "level_flight" else ""
    return (
        f"airdropsim simulate scenario.toml --model {model} --sample {sample} "
        f"--seed {seed}{mission} --out sample-{sample}"
    )


def _scatter(sec: Section, folder: Folder, cols, sm) -> None:
    ok = np.array([s == "ok" for s in folder.tables["samples.csv"]["status"]])
    x, z = cols["end_x"], cols["end_z"]
    ref = sm.get("success_reference_point") or [math.nan, math.nan]
    tol = float(sm.get("tolerance_radius") or math.nan)
    inside = ok & (np.hypot(x - ref[0], z - ref[1]) <= tol)
    idx = cols["index"].astype(int)
    what = "level-flight point" if sm.get("end_point") == "level_flight" else "impact"
    big = x.size > DENSITY_POINTS
    bins = _bins(x[ok], z[ok])
    data = []
    for mask, name, rgb in (
        (inside, f"{what} within {tol:g} m", (44, 160, 44)),
        (ok & ~inside, f"{what} outside {tol:g} m", (214, 39, 40)),
    ):
        colour = "#{:02x}{:02x}{:02x}".format(*rgb)
        if mask.sum() > DENSITY_POINTS:
            data += _density(x[mask], z[mask], name, rgb, bins)
            continue
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": series(x[mask]),
                "y": series(z[mask]),
                "customdata": idx[mask].tolist(),
                "hovertemplate": "sample %{customdata}<br>x %{x} m<br>z %{y} m<extra></extra>",
                "name": name,
                "marker": {
                    "size": 3 if big else 6,
                    "color": colour,
                    "opacity": 0.35 if big else 0.6,
                },
            }
        )
    mean = sm.get("mean_impact_point") or [math.nan, math.nan]
    dashes = {"1sigma": "solid", "2sigma": "dash", "3sigma": "dot"}
    for key, e in (sm.get("ellipses") or {}).items():
        ex, ez = ellipse((mean[0], mean[1]), e["semi_major"], e["semi_minor"], e["orientation_deg"])
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": ex,
                "y": ez,
                "name": f"{key.replace('sigma', 'σ')} ellipse "
                f"({100 * e['probability_if_normal']:.1f} % if normal)",
                "line": {"color": "#1f3b99", "dash": dashes.get(key, "dashdot"), "width": 2.5},
            }
        )
    cep = sm.get("cep50")
    if cep is not None and math.isfinite(cep):
        cx, cz = circle((mean[0], mean[1]), cep)
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": cx,
                "y": cz,
                "name": f"CEP50 {cep:.1f} m",
                "line": {"color": "#9467bd", "width": 1.5},
            }
        )
    if all(math.isfinite(v) for v in ref) and math.isfinite(tol):
        tx, tz = circle((ref[0], ref[1]), tol)
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": tx,
                "y": tz,
                "name": f"tolerance {tol:g} m",
                "line": {"color": "#111827", "dash": "dash"},
            }
        )
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": [ref[0]],
                "y": [ref[1]],
                "name": "reference: " + str(sm.get("success_reference", "")).split(" (")[0],
                "marker": {"symbol": "star", "size": 14, "color": "#111827"},
            }
        )
    n = int(sm.get("samples", 0))
    sec.figure(
        data,
        {
            "title": f"{what.capitalize()} dispersion ({n} samples, seed {sm.get('seed')})",
            "xaxis": {"title": {"text": "end_x (m), along track"}},
            "yaxis": {
                "title": {"text": "end_z (m), cross track (view from above)"},
                "autorange": "reversed",
                "scaleanchor": "x",
            },
        },
        f"{int(ok.sum())} of {n} samples reached the end point; {int(inside.sum())} within "
        f"{num(tol, 'm', '{:g}')} of the reference. Mean point x = "
        f"{value(folder, S, 'mean_impact_point.0', 'm')}, z = "
        f"{value(folder, S, 'mean_impact_point.1', 'm')}; 1σ ellipse semi-axes "
        f"{value(folder, S, 'ellipses.1sigma.semi_major', 'm')} and "
        f"{value(folder, S, 'ellipses.1sigma.semi_minor', 'm')}, major axis at "
        f"{value(folder, S, 'ellipses.1sigma.orientation_deg', 'deg', '{:.1f}')} from +x; "
        f"CEP50 {value(folder, S, 'cep50', 'm')}, R95 {value(folder, S, 'r95', 'm')}."
        + (
            f" Where more than {DENSITY_POINTS} points are of one kind, the shade is the "
            f"number of samples in each {num(bins[2], 'm', '{:.3g}')} square."
            if any(t["type"] == "histogram2d" for t in data)
            else ""
        ),
    )


def _bins(x: np.ndarray, z: np.ndarray) -> tuple[float, float, float, float]:
    """(x start, z start, size, count): square bins over the end points' box, m."""
    if x.size == 0:
        return 0.0, 0.0, 1.0, 1.0
    span = max(float(np.ptp(x)), float(np.ptp(z)))
    size = float(f"{span / DENSITY_BINS:.3g}") if span > 0 else 1.0
    return float(x.min()) - size / 2, float(z.min()) - size / 2, size, DENSITY_BINS + 2


def _density(x, z, name: str, rgb: tuple[int, int, int], bins) -> list[dict]:
    """The end points as samples per bin (transparent where none), and its legend entry."""
    x0, z0, size, n = bins
    rgba = "rgba({},{},{},{{}})".format(*rgb)
    return [
        {
            "type": "histogram2d",
            "x": series(x),
            "y": series(z),
            "xbins": {"start": x0, "end": x0 + n * size, "size": size},
            "ybins": {"start": z0, "end": z0 + n * size, "size": size},
            "zmin": 0,
            "colorscale": [[0, rgba.format(0)], [1e-9, rgba.format(0.3)], [1, rgba.format(1)]],
            "showscale": False,
            "name": name,
            "hovertemplate": "x %{x} m<br>z %{y} m<br>%{z} samples<extra>" + name + "</extra>",
        },
        {  # a legend entry: a density has none of its own
            "type": "scatter",
            "mode": "markers",
            "x": [None],
            "y": [None],
            "name": f"{name} (samples per bin)",
            "marker": {"symbol": "square", "size": 10, "color": rgba.format(0.8)},
            "hoverinfo": "skip",
        },
    ]


def _failures(page: Page, folder: Folder, sm) -> None:
    cols = folder.tables["samples.csv"]
    seed, model = sm.get("seed"), sm.get("model")
    end_point = str(sm.get("end_point"))
    sec = page.section("Failures by cause")
    fails = {k: v for k, v in (sm.get("failures") or {}).items() if v}
    if not fails:
        sec.para("No sample failed.")
    else:
        rows = []
        for cat in fails:
            ks = [
                int(float(i))
                for i, f in zip(cols["index"], cols["failure"], strict=True)
                if f == cat
            ]
            links = ", ".join(f'<a href="#sample-{k}">{k}</a>' for k in ks[:MAX_LISTED])
            more = f" and {len(ks) - MAX_LISTED} more (samples.csv)" if len(ks) > MAX_LISTED else ""
            rows.append([esc(cat), value(folder, S, f"failures.{cat}", "-", "{:d}"), links + more])
        sec.html(table(["cause", "samples", "sample indices (seed " + esc(seed) + ")"], rows))
    sec.para(
        "To replay a sample alone, run from this folder (its row comes out in "
        "<code>sample-K/sample.json</code>, equal to the one of <code>samples.csv</code>):"
    )
    sec.html(
        "<pre>"
        + esc(replay_command(0, seed, model, end_point))
        .replace("--sample 0", "--sample K")
        .replace("sample-0", "sample-K")
        + "</pre>"
    )
    listed = []
    for i, st, f in zip(cols["index"], cols["status"], cols["failure"], strict=True):
        if f and sum(1 for x in listed if x[2] == f) < MAX_LISTED:
            listed.append((int(float(i)), st, f))
    if listed:
        sec.html(
            table(
                ["sample", "status", "replay"],
                [
                    [
                        f'<span id="sample-{k}">{k}</span>',
                        esc(st),
                        f"<code>{esc(replay_command(k, seed, model, end_point))}</code>",
                    ]
                    for k, st, _ in listed
                ],
            )
        )


def _pullup(page: Page, folder: Folder, cols, sm) -> None:
    pu = sm.get("pullup")
    if not pu:
        return
    sec = page.section("Pull-up spread")
    rows = []
    for name, unit in (
        ("altitude_loss", "m"),
        ("peak_load_factor", "-"),
        ("min_height", "m"),
        ("max_alpha", "deg"),
    ):
        rows.append(
            [esc(f"{name} ({unit})")]
            + [
                value(folder, S, f"pullup.{name}.{q}", unit)
                for q in ("min", "p5", "median", "p95", "max")
            ]
        )
    sec.para(
        f"Over the {value(folder, S, 'pullup.samples', '-', '{:d}')} samples that reached "
        "level flight (ok, and those that broke a limit on the way)."
    )
    sec.html(table(["quantity", "min", "5 %", "median", "95 %", "max"], rows))
    if "pullup_peak_load_factor" in cols:
        data = [
            {
                "type": "histogram",
                "x": series(cols[k]),
                "name": f"{k} ({u})",
                "opacity": 0.75,
                "xaxis": ax,
                "yaxis": ay,
            }
            for k, u, ax, ay in (
                ("altitude_loss", "m", "x", "y"),
                ("pullup_peak_load_factor", "-", "x2", "y2"),
            )
        ]
        sec.figure(
            data,
            {
                "title": "Altitude loss and peak load factor of the pull-up",
                "grid": {"rows": 1, "columns": 2, "pattern": "independent"},
                "xaxis": {"title": {"text": "altitude_loss (m)"}},
                "xaxis2": {"title": {"text": "pullup_peak_load_factor (-)"}},
                "yaxis": {"title": {"text": "samples"}},
            },
            f"Altitude loss median {value(folder, S, 'pullup.altitude_loss.median', 'm')}, 95 % "
            f"{value(folder, S, 'pullup.altitude_loss.p95', 'm')}; peak load factor median "
            f"{value(folder, S, 'pullup.peak_load_factor.median', '-')}, max "
            f"{value(folder, S, 'pullup.peak_load_factor.max', '-')}.",
        )


def campaign_page(folder: Folder) -> Page:
    """The page of ``montecarlo``."""
    sm = folder.json.get(S, {})
    t = folder.tables["samples.csv"]
    cols = {k: column(t, k) for k in t if k not in ("status", "failure")}
    what = "level-flight point" if sm.get("end_point") == "level_flight" else "impact point"
    page = Page(
        f"Monte Carlo campaign: {sm.get('samples')} samples "
        f"({sm.get('model')}, {sm.get('engine')})",
        f"airdropsim montecarlo, seed {esc(sm.get('seed'))}, end point "
        f"<b>{esc(sm.get('end_point'))}</b>: the dispersion of the {what}.",
        kind="montecarlo",
    )
    sec = page.section("Summary")
    sec.html(
        kv(
            [
                ("samples", value(folder, S, "samples", "-", "{:d}")),
                ("seed", value(folder, S, "seed", "-", "{:d}")),
                ("ok", value(folder, S, "ok", "-", "{:d}")),
                (
                    "P(success)",
                    value(folder, S, "success_probability", "-", "{:.4f}")
                    + " (95 % Wilson interval "
                    + value(folder, S, "success_wilson_95.0", "-", "{:.4f}")
                    + " – "
                    + value(folder, S, "success_wilson_95.1", "-", "{:.4f}")
                    + ")",
                ),
                ("success means", esc(sm.get("success_definition", ""))),
                ("tolerance radius", value(folder, S, "tolerance_radius", "m", "{:g}")),
                ("CEP50 (about the mean)", value(folder, S, "cep50", "m")),
                ("R95 (about the mean)", value(folder, S, "r95", "m")),
                ("CEP50 about the nominal", value(folder, S, "cep50_about_nominal", "m")),
                ("R95 about the nominal", value(folder, S, "r95_about_nominal", "m")),
                ("σ along track", value(folder, S, "std.0", "m")),
                ("σ cross track", value(folder, S, "std.1", "m")),
                ("nominal end x", value(folder, S, "nominal.end_x", "m")),
                ("nominal end z", value(folder, S, "nominal.end_z", "m")),
            ]
        )
    )
    _scatter(page.section("Dispersion"), folder, cols, sm)
    dsec = page.section("Dispersed inputs")
    disp = sm.get("dispersion") or {}
    dsec.html(
        table(
            ["scenario key", "distribution", "sample mean", "sample sd"],
            [
                [
                    f"<code>{esc(k)}</code>",
                    f"<code>{esc(v)}</code>",
                    num(np.nanmean(cols[k]) if k in cols else None, scenario_unit(k), "{:.4g}"),
                    num(np.nanstd(cols[k]) if k in cols else None, scenario_unit(k), "{:.3g}"),
                ]
                for k, v in disp.items()
            ],
        )
    )
    for note in sm.get("dispersion_notes") or []:
        dsec.para(esc(note))
    _failures(page, folder, sm)
    _pullup(page, folder, cols, sm)
    scenario_and_files(page, folder)
    return page
