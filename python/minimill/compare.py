"""Two runs side by side: the report's figures with their differences, and overlaid plots.

``minimill compare RUN_A RUN_B`` reads two run folders (e.g. two machine files on
one program) with :func:`minimill.run_folder.load` and prints every figure the
two reports hold (dotted keys, as ``--fail-on`` names them) with ``B − A`` and
the relative change; ``--html`` writes the same as a page with the signals and
the XY path of both runs overlaid.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from minimill.run_folder import Run


def flatten(report: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The report's scalar figures by dotted key (lists by their length: ``faults.count``).
    The chatter advice's prose (``chatter.advice.text``) is left out, as the notes' are: its
    numbers are beside it."""
    out: dict[str, Any] = {}
    for k, v in report.items():
        key = f"{prefix}{k}"
        if key == "chatter.advice.text":
            continue
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, list):
            out[key + ".count"] = len(v)
        else:
            out[key] = v
    return out


@dataclass
class Row:
    """One figure of both runs."""

    key: str
    a: Any
    b: Any

    @property
    def numeric(self) -> bool:
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (self.a, self.b))

    @property
    def diff(self) -> float | None:
        """``b − a`` for numbers, else None."""
        return float(self.b) - float(self.a) if self.numeric else None

    @property
    def relative(self) -> float | None:
        """``(b − a) / |a|``; None when ``a`` is 0 or not a number."""
        d = self.diff
        if d is None or self.a == 0:
            return None
        return d / abs(float(self.a))

    @property
    def differs(self) -> bool:
        return self.a != self.b


@dataclass
class Comparison:
    """The figures of two runs (:attr:`rows`, in the reports' key order)."""

    a: Run
    b: Run
    rows: list[Row]

    def to_dict(self) -> dict[str, Any]:
        return {"a": str(self.a.folder), "b": str(self.b.folder),
                "figures": [{"key": r.key, "a": r.a, "b": r.b, "diff": r.diff,
                             "relative": r.relative} for r in self.rows]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"


#: Keys that name the run rather than measure it (shown, never differenced).
_LABELS = ("program", "machine", "worst_line_source", "chatter.start_line_source")


def compare(a: Run, b: Run) -> Comparison:
    """Every figure of either report, side by side (a key one report lacks shows as None)."""
    fa, fb = flatten(a.report), flatten(b.report)
    keys = list(fa) + [k for k in fb if k not in fa]
    return Comparison(a, b, [Row(k, fa.get(k), fb.get(k)) for k in keys])


def _cell(v: Any) -> str:
    from minimill.report_html import format_value

    return format_value(v, 6, ("false", "true"))


def _pct(r: Row) -> str:
    rel = r.relative
    return "" if rel is None else f"{100 * rel:+.1f} %"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def render_text(c: Comparison, console: Any = None, only_differences: bool = False) -> None:
    """The side-by-side table (rich; fits 80 columns: long keys and texts wrap, numbers never)."""
    from rich import box
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    # The reports' names and texts (a source line "F[#5/1.5]") escaped: rich reads [..] as markup.
    console = console or Console()
    rows = [r for r in c.rows if r.differs or not only_differences]
    cells = [(_cell(r.a), _cell(r.b)) for r in rows]
    # A column narrower than a number folds it ("0.51880" over a lone "4" at 80 columns),
    # and rich narrows the widest wrapping columns first, whatever their minimum: the A and
    # B columns get the width of their longest number and of their texts' words up to 12
    # characters (a G-code word; source lines fold at their spaces), and the keys, dotted
    # and readable when folded, give way.
    t = Table(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False)
    t.add_column("figure", overflow="fold")
    for i, run in enumerate((c.a, c.b)):
        numbers = [len(p[i]) for p in cells if _is_number(p[i])]
        words = [min(12, len(w)) for p in cells if not _is_number(p[i]) for w in p[i].split()]
        t.add_column(f"{'AB'[i]}: {escape(run.name)}", justify="right", overflow="fold",
                     width=max([8, *numbers, *words]))
    t.add_column("B − A", justify="right", no_wrap=True)
    t.add_column("%", justify="right", no_wrap=True)
    for r, (a, b) in zip(rows, cells, strict=True):
        diff = "" if r.diff is None or r.key in _LABELS else f"{r.diff:+.4g}"
        style = "bold" if r.differs else None
        t.add_row(escape(r.key), escape(a), escape(b), diff, _pct(r),
                  style=style)
    console.print(t)


def _overlay(c: Comparison) -> dict[str, Any]:
    """Following error per axis of both runs against time (A solid, B dotted)."""
    from minimill.report_html import envelope

    data = []
    layout: dict[str, Any] = {"height": 700, "template": "plotly_white", "hovermode": "x",
                              "title": {"text": "following error per axis: A solid, B dotted"},
                              "margin": {"l": 60, "r": 20, "t": 50, "b": 40}}
    for i, a in enumerate("xyz"):
        ax = "" if i == 0 else str(i + 1)
        layout[f"yaxis{ax}"] = {"title": {"text": f"{a.upper()} µm"},
                                "domain": [1 - (i + 1) / 3 + 0.03, 1 - i / 3]}
        layout[f"xaxis{ax}"] = {"anchor": f"y{ax}", **({"matches": "x"} if i else {}),
                                **({"title": {"text": "time s"}} if i == 2 else {})}
        for run, dash, tag in ((c.a, "solid", "A"), (c.b, "dot", "B")):
            s = run.signals
            e = (s["commanded"][:, i] - s["actual"][:, i]) * 1e6 if len(s["t"]) else np.zeros(0)
            idx = envelope(len(e), e)
            data.append({"type": "scatter", "mode": "lines", "name": f"{tag} {a.upper()}",
                         "x": [float(f"{v:.7g}") for v in s["t"][idx]],
                         "y": [float(f"{v:.4g}") for v in e[idx]],
                         "line": {"dash": dash, "width": 1}, "xaxis": f"x{ax}", "yaxis": f"y{ax}"})
    return {"data": data, "layout": layout}


def _xy(c: Comparison) -> dict[str, Any]:
    from minimill.report_html import PATH_POINTS, envelope

    data = []
    for run, tag, color in ((c.a, "A", "#1f77b4"), (c.b, "B", "#d62728")):
        s = run.signals
        idx = envelope(len(s["t"]), np.asarray(s["contour_error"]), PATH_POINTS)
        for sig, dash, what in (("commanded", "dot", "commanded"), ("actual", "solid", "actual")):
            p = s[sig][idx] * 1e3
            data.append({"type": "scatter", "mode": "lines", "name": f"{tag} {what}",
                         "x": [float(f"{v:.6g}") for v in p[:, 0]],
                         "y": [float(f"{v:.6g}") for v in p[:, 1]],
                         "line": {"color": color, "dash": dash, "width": 1}})
    return {"data": data, "layout": {
        "height": 600, "template": "plotly_white", "title": {"text": "XY path (mm)"},
        "xaxis": {"title": {"text": "X mm"}}, "yaxis": {"title": {"text": "Y mm"}, "scaleanchor": "x"}}}


def render_html(c: Comparison) -> str:
    """The comparison as one self-contained page (plotly.js inlined)."""
    from plotly.offline import get_plotlyjs

    rows = "".join(
        f"<tr class='{'d' if r.differs else ''}'><td>{html.escape(r.key)}</td>"
        f"<td>{html.escape(_cell(r.a))}</td><td>{html.escape(_cell(r.b))}</td>"
        f"<td>{'' if r.diff is None or r.key in _LABELS else f'{r.diff:+.4g}'}</td>"
        f"<td>{_pct(r)}</td></tr>" for r in c.rows)
    figs = {"fig-overlay": _overlay(c), "fig-xy": _xy(c)}
    data = (json.dumps(figs, separators=(",", ":"), allow_nan=False)
            .replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026"))
    a, b = html.escape(c.a.name), html.escape(c.b.name)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>minimill compare: {a} vs {b}</title>
<style>body{{font-family:system-ui,sans-serif;margin:1.5em;max-width:1400px}}
table{{border-collapse:collapse}}td,th{{padding:2px 8px;text-align:right}}
td:first-child,th:first-child{{text-align:left}}tr.d{{font-weight:bold}}
tr:nth-child(even){{background:#f4f4f4}}</style>
<script>{get_plotlyjs()}</script></head><body>
<h1>minimill compare: A = {a}, B = {b}</h1>
<table><tr><th>figure</th><th>A</th><th>B</th><th>B − A</th><th>%</th></tr>{rows}</table>
<div id="fig-overlay"></div><div id="fig-xy"></div>
<script type="application/json" id="mm-data">{data}</script>
<script>(function(){{const F=JSON.parse(document.getElementById('mm-data').textContent);
const p=[];for(const[id,f]of Object.entries(F))p.push(Plotly.newPlot(id,f.data,f.layout,{{responsive:true}}));
Promise.all(p).then(()=>{{document.body.dataset.plotsDrawn=String(p.length);}});}})();</script>
</body></html>
"""
