"""The shell of a report page: one self-contained HTML file, plotly inlined once.

A page is a list of sections.  Each figure is a plotly specification (plain ``data`` and
``layout`` dictionaries, JSON inside the page) with a text summary beside it, each number
a ``<span class="num">`` that carries the exact value read from the result files
(``data-value``, the shortest text that reads back to the same float) and shows it
formatted with its unit.

plotly is gzip-compressed and base64-encoded into the page once and unpacked by the
browser's ``DecompressionStream``: a page whose plots are all cartesian (2-D) inlines
plotly's cartesian partial bundle (``vendor/plotly-cartesian.min.js``, 1.5 MB, about
0.6 MB packed), any other the whole ``plotly.min.js`` (4.8 MB, about 1.9 MB packed).
Nothing is fetched from the network.  The plots in the first window draw first (the page
sets ``<body data-first-view="drawn">``), the others as they scroll into view or when
the browser is idle, and all of them before the page prints.  When every plot has drawn,
the page sets ``<body data-plots="ready">`` (``"error"`` and a console error when one
fails).
"""

from __future__ import annotations

import base64
import contextlib
import gzip
import html
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = ["Page", "Section", "esc", "num", "series", "table"]

#: The trace types of the cartesian bundle (``vendor/README.md``).
CARTESIAN = frozenset(
    "bar box contour heatmap histogram histogram2d histogram2dcontour image pie scatter "
    "scatterternary violin".split()
)

CARTESIAN_JS = Path(__file__).with_name("vendor") / "plotly-cartesian.min.js"

#: Height of every plot, px (fits a phone screen and an A4 page at 100 % width).
PLOT_HEIGHT = 430

#: Width and height of every plot on paper, mm (A4 less 12 mm margins: 186 mm wide).
PRINT_MM = (180, 110)

_CSS = """
:root { --fg:#1b1f24; --muted:#57606a; --line:#d0d7de; --bg:#ffffff; --accent:#0b5cad; }
* { box-sizing: border-box; }
body { margin:0; font: 16px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color:var(--fg); background:var(--bg); }
main { max-width: 1200px; margin: 0 auto; padding: 0.8rem 1rem 3rem; }
h1 { font-size: 1.55rem; margin: 0.6rem 0 0.3rem; }
h2 { font-size: 1.2rem; margin: 1.8rem 0 0.5rem; border-bottom: 1px solid var(--line); }
p.lead { color: var(--muted); margin-top: 0; }
nav ul { display:flex; flex-wrap:wrap; gap:0.3rem 1rem; list-style:none; padding:0;
  margin:0.4rem 0; }
a { color: var(--accent); }
figure { margin: 0.8rem 0 1.4rem; break-inside: avoid; page-break-inside: avoid; }
.plot { width: 100%; height: %(h)dpx; border: 1px solid var(--line); border-radius: 4px; }
figcaption { color: var(--muted); font-size: 0.92rem; margin-top: 0.3rem; }
.tablewrap { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: 0.9rem; margin: 0.4rem 0 1rem; }
th, td { border: 1px solid var(--line); padding: 0.2rem 0.5rem; text-align: right; }
th { background: #f6f8fa; }
td.t, th.t { text-align: left; }
code, pre { font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: 0.88rem; }
pre { background: #f6f8fa; padding: 0.5rem; overflow-x: auto; white-space: pre-wrap;
  word-break: break-all; }
dl.kv { display: grid; grid-template-columns: max-content 1fr; gap: 0.15rem 1rem; }
dl.kv dt { color: var(--muted); }
dl.kv dd { margin: 0; }
.bad { color: #b42318; font-weight: 600; }
.good { color: #1a7f37; font-weight: 600; }
@media (max-width: 600px) {
  body { font-size: 15px; }
  main { padding: 0.5rem; }
  .plot { height: 560px; }
  dl.kv { grid-template-columns: 1fr; }
}
@media print {
  @page { size: A4; margin: 12mm; }
  main { max-width: none; padding: 0; }
  nav { display: none; }
  .plot { width: %(pw)dmm; height: %(ph)dmm; }
  .modebar-container { display: none; }
  h2 { break-after: avoid; page-break-after: avoid; }
}
""".replace("%(h)d", str(PLOT_HEIGHT))
_CSS = _CSS.replace("%(pw)d", str(PRINT_MM[0])).replace("%(ph)d", str(PRINT_MM[1]))

_BOOT = """
(async function () {
  // performance.now() counts from the start of the navigation
  const timing = { start: performance.now() };
  const b64 = document.getElementById('plotly-gz').textContent.trim();
  let bytes;
  if (Uint8Array.fromBase64) bytes = Uint8Array.fromBase64(b64);
  else {
    const text = atob(b64);
    bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  }
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  const code = await new Response(stream).blob();
  timing.unpacked = performance.now();
  const url = URL.createObjectURL(new Blob([code], { type: 'text/javascript' }));
  await new Promise((ok, fail) => {  // as a script file (a blob: address), not inline text
    const tag = document.createElement('script');
    tag.onload = ok;
    tag.onerror = () => fail(new Error('plotly did not load'));
    tag.src = url;
    document.head.appendChild(tag);
  });
  URL.revokeObjectURL(url);
  timing.plotly = performance.now();
  const narrow = window.matchMedia('(max-width: 600px)').matches;
  const config = { responsive: true, displaylogo: false, displayModeBar: !narrow };
  const figs = Array.from(document.querySelectorAll('script.fig-data'), (el) => ({
    el, div: document.getElementById(el.dataset.target), done: null }));
  const draw = (f) => {  // once per plot
    if (f.done) return f.done;
    const spec = JSON.parse(f.el.textContent);
    if (narrow && spec.layout.legend) {  // a phone: the legend in a box of its own below
      spec.layout.legend = { ...spec.layout.legend, y: -0.3, yanchor: 'top' };
      spec.layout.margin = { ...spec.layout.margin, b: 230, l: 50, r: 10 };
    }
    f.done = Plotly.newPlot(f.div, spec.data, spec.layout, config);
    return f.done;
  };
  const seen = (d) => {
    const r = d.getBoundingClientRect();
    return r.bottom > 0 && r.top < innerHeight && r.right > 0 && r.left < innerWidth;
  };
  // printing draws every plot first (a print is laid out at once, not scrolled into),
  // at the size of its box on paper at once (a resize would come after the print)
  const paper = { width: Math.floor(%(pw)d * 96 / 25.4), height: Math.floor(%(ph)d * 96 / 25.4) };
  window.addEventListener('beforeprint', () => figs.forEach((f) => {
    draw(f);
    Plotly.relayout(f.div, paper);
  }));
  window.addEventListener('afterprint', () => figs.forEach((f) => {
    Plotly.relayout(f.div, { width: null, height: null });
  }));
  // the plots in the window first; then a frame is painted and the page is usable
  await Promise.all(figs.filter((f) => seen(f.div)).map(draw));
  await new Promise((ok) => requestAnimationFrame(() => setTimeout(ok, 0)));
  timing.firstView = performance.now();
  document.body.dataset.firstView = 'drawn';
  // the others as they scroll into view, or one at a time when the browser is idle
  const look = new IntersectionObserver((seenNow) => seenNow.forEach((e) => {
    if (e.isIntersecting) draw(figs.find((f) => f.div === e.target));
  }), { rootMargin: '300px' });
  figs.forEach((f) => f.done || look.observe(f.div));
  const idle = () => new Promise((ok) => (window.requestIdleCallback
    ? requestIdleCallback(ok, { timeout: 250 }) : setTimeout(ok, 0)));
  for (const f of figs) {
    if (!f.done) await idle();
    await draw(f);
  }
  look.disconnect();
  timing.drawn = performance.now();
  window.airdropsimTiming = timing;
  document.body.dataset.plots = 'ready';
})().catch((err) => { document.body.dataset.plots = 'error'; console.error(err); });
""".replace("%(pw)d", str(PRINT_MM[0])).replace("%(ph)d", str(PRINT_MM[1]))


@lru_cache(maxsize=2)
def _plotly_packed(bundle: str = "full") -> str:
    """plotly's JavaScript, gzip-compressed (fixed mtime: the page is reproducible), base64.

    ``bundle`` is ``"full"`` (the installed plotly package's ``plotly.min.js``) or
    ``"cartesian"`` (``vendor/plotly-cartesian.min.js``).  Packing takes up to 0.6 s, so
    the text is kept in the user's cache folder, one file per bundle and version (written
    whole, then renamed into place; rebuilt when unreadable).
    """
    import hashlib
    import os

    import plotly

    if bundle == "full":
        name = f"plotly-{plotly.__version__}"
    else:
        digest = hashlib.sha256(CARTESIAN_JS.read_bytes()).hexdigest()[:16]
        name = f"plotly-cartesian-{digest}"
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "airdropsim"
    cached = base / f"{name}.min.js.gz.b64"
    try:
        text = cached.read_text(encoding="ascii")
        if gzip.decompress(base64.b64decode(text, validate=True)):  # whole: CRC checked
            return text
    except (OSError, ValueError, EOFError, gzip.BadGzipFile):
        pass
    if bundle == "full":
        from plotly.offline import get_plotlyjs

        raw = get_plotlyjs().encode()
    else:
        raw = CARTESIAN_JS.read_bytes()
    text = base64.b64encode(gzip.compress(raw, compresslevel=9, mtime=0)).decode("ascii")
    with contextlib.suppress(OSError):  # no cache folder: pack again next time
        base.mkdir(parents=True, exist_ok=True)
        tmp = cached.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text, encoding="ascii")
        tmp.replace(cached)
    return text


def esc(text: Any) -> str:
    """HTML-escaped text."""
    return html.escape(str(text), quote=True)


def _exact(value: float) -> str:
    return repr(float(value))


def num(value: Any, unit: str = "", fmt: str = "{:.2f}", key: str = "") -> str:
    """A number from a result file, formatted with its unit.

    ``data-value`` holds the exact value (``repr``), ``data-key`` the name it has in the
    file, so that a reader (or a test) can check the page against the files.  A missing
    or non-finite value shows as ``n/a``.
    """
    attrs = f' data-key="{esc(key)}"' if key else ""
    if value is None or isinstance(value, bool) or not math.isfinite(float(value)):
        return f'<span class="num"{attrs} data-value="">n/a</span>'
    text = fmt.format(value) + (f"\u2009{esc(unit)}" if unit and unit != "-" else "")
    return f'<span class="num"{attrs} data-value="{_exact(value)}">{text}</span>'


def table(header: list[str], rows: list[list[str]], *, caption: str = "") -> str:
    """A table; cells are HTML already (use :func:`esc` and :func:`num`)."""
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    head = "".join(
        f'<th scope="col" class="{"t" if i == 0 else ""}">{h}</th>' for i, h in enumerate(header)
    )
    body = "".join(
        "<tr>" + "".join(f"<td{_align(i, c)}>{c}</td>" for i, c in enumerate(r)) + "</tr>"
        for r in rows
    )
    return (
        f'<div class="tablewrap"><table>{cap}<thead><tr>{head}</tr></thead>'
        f"<tbody>{body}</tbody></table></div>"
    )


def _align(i: int, cell: str) -> str:
    """Numbers right, text left (the first column always left)."""
    return "" if i > 0 and cell.startswith('<span class="num"') else ' class="t"'


@dataclass
class Section:
    """One heading of the page: HTML paragraphs and tables, and figures."""

    title: str
    parts: list[str] = field(default_factory=list)

    def html(self, text: str) -> Section:
        self.parts.append(text)
        return self

    def para(self, text: str) -> Section:
        """A paragraph (``text`` is HTML)."""
        self.parts.append(f"<p>{text}</p>")
        return self

    def figure(self, data: list[dict], layout: dict, summary: str) -> Section:
        """A plot (plotly ``data`` and ``layout``) with its text summary (HTML)."""
        self.parts.append(("figure", data, layout, summary))  # type: ignore[arg-type]
        return self


@dataclass
class Page:
    """A whole report page."""

    title: str
    lead: str
    sections: list[Section] = field(default_factory=list)
    kind: str = ""
    #: Trace types the page's own scripts draw beside its figures (the CARP page's map).
    trace_types: set[str] = field(default_factory=set)

    def section(self, title: str) -> Section:
        s = Section(title)
        self.sections.append(s)
        return s

    def render(self) -> str:
        """The page as one HTML string (the same text for the same inputs)."""
        body: list[str] = []
        nav: list[str] = []
        n_fig = 0
        types = set(self.trace_types)
        for i, s in enumerate(self.sections):
            anchor = f"s{i + 1}"
            nav.append(f'<li><a href="#{anchor}">{esc(s.title)}</a></li>')
            body.append(
                f'<section aria-labelledby="{anchor}"><h2 id="{anchor}">{esc(s.title)}</h2>'
            )
            for part in s.parts:
                if isinstance(part, tuple):
                    _, data, layout, summary = part
                    types |= {t.get("type", "scatter") for t in data}
                    n_fig += 1
                    fid = f"fig{n_fig}"
                    spec = json.dumps(
                        {"data": data, "layout": _layout(layout)},
                        separators=(",", ":"),
                        allow_nan=False,
                        default=_jsonable,
                    ).replace("</", "<\\/")
                    body.append(
                        f'<figure aria-describedby="{fid}-text"><div class="plot" id="{fid}" '
                        f'role="img" aria-label="{esc(layout.get("title", "figure"))}"></div>'
                        f'<figcaption id="{fid}-text">{summary}</figcaption></figure>'
                        f'<script type="application/json" class="fig-data" data-target="{fid}">'
                        f"{spec}</script>"
                    )
                else:
                    body.append(part)
            body.append("</section>")
        packed = _plotly_packed("cartesian" if types <= CARTESIAN else "full")
        return (
            "<!DOCTYPE html>\n"
            '<html lang="en"><head><meta charset="utf-8">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f'<meta name="generator" content="airdropsim report ({esc(self.kind)})">'
            f"<title>{esc(self.title)}</title><style>{_CSS}</style></head>"
            f'<body data-plots="loading" data-kind="{esc(self.kind)}"><main>'
            f'<h1>{esc(self.title)}</h1><p class="lead">{self.lead}</p>'
            f'<nav aria-label="sections"><ul>{"".join(nav)}</ul></nav>' + "".join(body) + "</main>"
            f'<script id="plotly-gz" type="application/octet-stream">{packed}</script>'
            f"<script>{_BOOT}</script></body></html>\n"
        )


def _layout(layout: dict) -> dict:
    """Defaults of every plot: white template, legend below, margins for a phone."""
    title = layout.get("title")
    out = {
        "margin": {"l": 60, "r": 20, "t": 40, "b": 50},
        "legend": {"orientation": "h", "y": -0.18},
        "font": {"size": 12},
        "paper_bgcolor": "#ffffff",
        "plot_bgcolor": "#ffffff",
        **layout,
    }
    if "yaxis2" in layout and "margin" not in layout:  # room for the right-hand axis
        out["margin"] = {**out["margin"], "r": 70}
    if isinstance(title, str):
        out["title"] = {"text": title, "font": {"size": 14}}
    for axis in ("xaxis", "yaxis", "xaxis2", "yaxis2"):
        if axis in out:
            out[axis] = {"gridcolor": "#e5e7eb", "zeroline": False, **out[axis]}
    return out


def _jsonable(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def series(values: Any, digits: int = 6) -> list[float | None]:
    """A column for a plot: floats to ``digits`` significant digits, NaN as a gap (None).

    Six digits keep every plotted point within 1e-6 relative of the file's value (well
    below a pixel) and halve the page against ``repr``.
    """
    import numpy as np

    a = np.asarray(values, dtype=float).ravel()
    return [float(f"{v:.{digits}g}") if math.isfinite(v) else None for v in a.tolist()]
