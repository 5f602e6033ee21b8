"""The HTML report builder without a browser: numbers, scenario table, folder kinds,
one inlined plotly, reproducible pages, the predictions page."""

from __future__ import annotations

import base64
import gzip
import json
import re

import pytest

from airdropsim.report.html import NotAnOutputFolder, build_page, write_prediction_report
from airdropsim.report.html.campaign_page import DENSITY_BINS, _bins, _density
from airdropsim.report.html.folder import read_folder
from airdropsim.report.html.page import CARTESIAN_JS, Page, num
from airdropsim.report.html.scenario_table import scenario_differences, scenario_unit
from airdropsim.scenario.schema import Scenario


def test_a_number_carries_its_exact_value_its_file_key_and_its_unit():
    html = num(0.1 + 0.2, "m/s", "{:.2f}", key="summary.json#a.b")
    assert 'data-value="0.30000000000000004"' in html  # repr: reads back to the same bits
    assert 'data-key="summary.json#a.b"' in html
    assert ">0.30\u2009m/s<" in html


@pytest.mark.parametrize("bad", [None, float("nan"), float("inf")])
def test_a_missing_number_shows_as_not_available(bad):
    assert ">n/a<" in num(bad, "m")


def test_the_scenario_table_lists_exactly_the_changed_values_with_their_units():
    data = Scenario().to_dict()
    data["uav"]["mass"] = 7.25
    data["parachute"]["diameter"] = 1.2
    rows = {k: (v, r, u) for k, v, r, u in scenario_differences(data)}
    assert set(rows) == {"uav.mass", "parachute.diameter"}
    assert rows["uav.mass"] == (7.25, Scenario().uav.mass, "kg")
    assert rows["parachute.diameter"][2] == "m"
    # a dispersed element of a list field (samples.csv's column name) has the field's unit
    assert scenario_unit("uav.inertia[1]") == "kg m^2"
    assert scenario_unit("wind.from_heading") == "deg"
    assert scenario_unit("parachute.stages[1].drag_area") == "m^2"  # a table in a list
    assert scenario_unit("parachute.stages[0].trigger_value") == "s | m | m/s"


def test_a_folder_without_command_files_is_refused_in_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(NotAnOutputFolder) as err:
        build_page(tmp_path)
    assert str(tmp_path) in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(NotAnOutputFolder, match="not a folder"):
        read_folder(tmp_path / "missing")


def _bundle(text: str) -> bytes:
    """The plotly JavaScript inlined in a page (unpacked)."""
    assert text.count('id="plotly-gz"') == 1
    assert "<script src=" not in text and "http://" not in text.split('id="plotly-gz"')[0]
    packed = re.search(r'id="plotly-gz"[^>]*>([^<]+)<', text).group(1)
    return gzip.decompress(base64.b64decode(packed))


def test_a_page_of_2d_plots_inlines_plotlys_cartesian_bundle_once():
    page = Page("t", "lead", kind="test")
    page.section("s").figure([{"type": "scatter", "x": [0, 1], "y": [1, 2]}], {}, "a line")
    page.section("u").figure([{"type": "histogram", "x": [0, 1, 1]}], {}, "a histogram")
    text = page.render()
    assert _bundle(text) == CARTESIAN_JS.read_bytes()
    assert page.render() == text  # no clock, no randomness: the same page twice


@pytest.mark.parametrize("other", [[{"type": "scatter3d", "x": [0], "y": [0], "z": [0]}], []])
def test_a_page_with_a_3d_plot_or_a_map_inlines_the_whole_of_plotly(other):
    from plotly.offline import get_plotlyjs

    page = Page("t", "lead", kind="test")
    page.section("s").figure([{"type": "scatter", "x": [0, 1], "y": [1, 2]}, *other], {}, "x")
    if not other:
        page.trace_types.add("scattermap")  # drawn by the page's own script (the CARP map)
    assert _bundle(page.render()).decode() == get_plotlyjs()


def _predictions(path):
    rows = ["t [s],end_x [m],end_z [m],p_success [-]"]
    for k in range(11):
        t = 0.5 * k
        rows.append(f"{t!r},{300.0 + 10.0 / (1 + k)!r},{-2.0 + 0.1 * k!r},{0.5 + 0.04 * k!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_the_prediction_page_shows_the_last_prediction_of_each_column(tmp_path):
    src = _predictions(tmp_path / "my_predictions.csv")
    out = write_prediction_report(src, tmp_path / "out")
    text = out.read_text()
    keys = dict(re.findall(r'data-key="predictions.csv#10\.([^"]+)" data-value="([^"]*)"', text))
    assert float(keys["end_x [m]"]) == 300.0 + 10.0 / 11
    assert float(keys["p_success [-]"]) == 0.5 + 0.04 * 10
    # one convergence plot per unit of the predicted columns (m and -; t is the x axis)
    assert text.count('class="fig-data"') == 2
    assert (
        json.loads(re.search(r'class="fig-data" data-target="fig1">(.+?)</script>', text).group(1))[
            "data"
        ][0]["name"]
        == "end_x"
    )


def test_a_damaged_cached_bundle_is_packed_again(tmp_path, monkeypatch):
    import plotly
    from plotly.offline import get_plotlyjs

    from airdropsim.report.html.page import _plotly_packed

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    cached = tmp_path / "airdropsim" / f"plotly-{plotly.__version__}.min.js.gz.b64"
    cached.parent.mkdir(parents=True)
    good = _plotly_packed.__wrapped__()  # no file yet: packed and written
    assert cached.read_text() == good
    cached.write_text(good[: len(good) // 2])  # a write cut short
    assert _plotly_packed.__wrapped__() == good
    assert gzip.decompress(base64.b64decode(cached.read_text())).decode() == get_plotlyjs()
    # the cartesian bundle's cache file: its name changes with the bundle's contents
    cart = _plotly_packed.__wrapped__("cartesian")
    (named,) = (tmp_path / "airdropsim").glob("plotly-cartesian-*.min.js.gz.b64")
    named.write_text(cart[:100])
    assert _plotly_packed.__wrapped__("cartesian") == cart
    assert gzip.decompress(base64.b64decode(named.read_text())) == CARTESIAN_JS.read_bytes()


def test_a_density_of_end_points_has_square_bins_that_hold_every_point():
    import numpy as np

    rng = np.random.default_rng(5)
    x, z = 40.0 + 3.0 * rng.standard_normal(5000), 8.0 * rng.standard_normal(5000)
    hist, legend = _density(x, z, "impact", (44, 160, 44), _bins(x, z))
    xb, zb = hist["xbins"], hist["ybins"]
    assert hist["type"] == "histogram2d" and len(hist["x"]) == x.size
    assert xb["size"] == zb["size"]  # square on the equal-scale plot
    # plotly drops a point outside the bins without a word: every one must be inside
    assert xb["start"] < x.min() and xb["end"] > x.max()
    assert zb["start"] < z.min() and zb["end"] > z.max()
    assert (zb["end"] - zb["start"]) / zb["size"] <= DENSITY_BINS + 2
    assert legend["x"] == [None] and "samples per bin" in legend["name"]
