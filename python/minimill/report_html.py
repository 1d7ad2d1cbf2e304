"""``report.html``: the run as one self-contained page that works offline.

plotly.js (its offline bundle, from the ``plotly`` package) is inlined once and
every figure is drawn from JSON embedded in the page; nothing is fetched. The
page holds:

- the 3-D tool path (actual, coloured by contour error; commanded in grey) over
  the stock's final surface (the height map);
- the machine (three sleds and the spindle as boxes, a gantry: the Y bridge, the
  X carriage riding on it, the Z head on the carriage; seed Fig. 5) moving as
  simulated, with a time slider, play button and the current G-code line;
- the signals against time per axis (following error, current, voltage, cutting
  force) with the G-code line under the cursor;
- the per-line table, worst contour error first, and where the job's cuts sit on
  the tool's stability-lobe diagram (when the machine has a tool mode).

Size: every signal trace is decimated to at most :data:`MAX_POINTS` points
(min/max per bucket, so peaks survive), the animation to :data:`FRAMES` frames,
the height map to 300 cells a side (``run_folder``): the page stays below
:data:`MAX_BYTES` whatever the length of the job (plotly.js itself is ~4.6 MB).
"""

from __future__ import annotations

import html
import json
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill.report import (
    NOT_JUDGED,
    drives_contour_text,
    no_cut_text,
    not_judged_reason,
    rapid_contour_text,
    removed_text,
    servo_loops_text,
)

if TYPE_CHECKING:
    from minimill.program import Tool
    from minimill.run_folder import Run

#: Points per signal trace at most (2 per bucket: its min and max).
MAX_POINTS = 2000
#: Points of the 3-D path at most.
PATH_POINTS = 4000
#: Frames of the machine animation.
FRAMES = 150
#: Rows of the per-line table.
TABLE_ROWS = 40
#: Height-map cells a side in the 3-D view at most.
SURFACE_CELLS = 120
#: The page's size bound, bytes (tests/test_report_html.py holds it).
MAX_BYTES = 9 << 20

_AXES = ("x", "y", "z")
_COLORS = ("#1f77b4", "#d62728", "#2ca02c")


# -- data reduction ------------------------------------------------------------


def envelope(n: int, y: np.ndarray, points: int = MAX_POINTS) -> np.ndarray:
    """Sample indices that keep each bucket's min and max of ``y`` (sorted, ≤ ``points``)."""
    if n <= points:
        return np.arange(n)
    y = np.asarray(y)[:n]
    buckets = max(1, points // 2)
    starts = np.unique(np.linspace(0, n, buckets + 1).astype(np.int64)[:-1])
    # Without a Python loop over the buckets (the PNGs draw 3000 a trace, seven traces
    # for the 3-D path): each bucket's min and max (reduceat), then the first sample
    # equal to it, the one argmin/argmax picks.
    bucket = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, n]))
    idx = []
    for extreme in (np.minimum, np.maximum):
        hits = np.flatnonzero(y == extreme.reduceat(y, starts)[bucket])
        idx.append(hits[np.r_[True, bucket[hits][1:] != bucket[hits][:-1]]])
    return np.unique(np.concatenate(idx))


def _round(a: np.ndarray, digits: int = 5) -> list[Any]:
    """A list of floats with ``digits`` significant digits (keeps the JSON small)."""
    a = np.asarray(a, dtype=np.float64)
    return [float(f"{v:.{digits}g}") for v in a.ravel()]


def per_line(run: Run) -> list[dict[str, Any]]:
    """Per source line from the recorded signals: samples' time span, max contour error (µm),
    max |following error| over the axes (µm), peak |current| (A) and |cutting force| (N),
    with the core's per-line cutting figures (chip, removal rate, power, chatter:
    ``minimill.cutting_table``) where the run has them; worst contour error first."""
    s = run.signals
    line = np.asarray(s["line"], dtype=np.int64)
    if len(line) == 0:
        return []
    order = np.argsort(line, kind="stable")
    ls = line[order]
    starts = np.flatnonzero(np.r_[True, ls[1:] != ls[:-1]])
    ends = np.r_[starts[1:], len(ls)]
    fe = np.abs(s["commanded"] - s["actual"]).max(axis=1)
    cur = np.abs(s["current"]).max(axis=1)
    force = np.linalg.norm(s["cutting_force"], axis=1) if "cutting_force" in s else None
    texts = run.line_texts()
    cutting = run.cutting_lines()
    rows: list[dict[str, Any]] = []
    for a, b in zip(starts, ends, strict=True):
        sel = order[a:b]
        n = int(ls[a])
        rows.append({
            "line": n,
            "source": texts.get(n, ""),
            "t_start_s": float(s["t"][sel].min()),
            "t_end_s": float(s["t"][sel].max()),
            "max_contour_error_um": float(s["contour_error"][sel].max() * 1e6),
            "max_following_error_um": float(fe[sel].max() * 1e6),
            "peak_current_a": float(cur[sel].max()),
            "peak_force_n": None if force is None else float(force[sel].max()),
            **{k: cutting.get(n, {}).get(k) for k in ("max_chip_um", "mrr_mm3_per_s",
                                                      "peak_power_w", "chatter")},
        })
    rows.sort(key=lambda r: -r["max_contour_error_um"])
    return rows


# -- figures (plotly JSON specs) -------------------------------------------------


def _layout(**kw: Any) -> dict[str, Any]:
    return {"margin": {"l": 60, "r": 20, "t": 40, "b": 40}, "template": "plotly_white", **kw}


def path_figure(run: Run) -> dict[str, Any]:
    """3-D tool path, actual coloured by contour error, commanded in grey, over the stock."""
    s = run.signals
    n = len(s["t"])
    idx = envelope(n, np.asarray(s["contour_error"]), PATH_POINTS)
    cmd, act = s["commanded"][idx] * 1e3, s["actual"][idx] * 1e3
    ce = s["contour_error"][idx] * 1e6
    data: list[dict[str, Any]] = []
    stock = run.stock()
    if stock is not None:
        top = np.asarray(stock["top_m"], dtype=np.float64)
        k = max(1, -(-max(top.shape) // SURFACE_CELLS))
        top = top[::k, ::k] * 1e3
        ox, oy = stock["origin_m"] * 1e3
        cx, cy = stock["cell_m"] * 1e3 * k
        xs = ox + (np.arange(top.shape[1]) + 0.5) * cx
        ys = oy + (np.arange(top.shape[0]) + 0.5) * cy
        data.append({"type": "surface", "name": "stock (final)", "x": _round(xs), "y": _round(ys),
                     "z": [_round(r) for r in top],
                     "colorscale": [[0, "#6b7785"], [1, "#d5dbe1"]],
                     "showscale": False, "opacity": 0.85, "hoverinfo": "skip"})
    data.append({"type": "scatter3d", "mode": "lines", "name": "commanded",
                 "x": _round(cmd[:, 0]), "y": _round(cmd[:, 1]), "z": _round(cmd[:, 2]),
                 "line": {"color": "#888", "width": 2}, "hoverinfo": "skip"})
    data.append({"type": "scatter3d", "mode": "lines+markers", "name": "actual",
                 "x": _round(act[:, 0]), "y": _round(act[:, 1]), "z": _round(act[:, 2]),
                 "marker": {"size": 2, "color": _round(ce, 4), "colorscale": "Viridis",
                            "colorbar": {"title": {"text": "contour<br>error µm"}},
                            "showscale": True},
                 "line": {"color": "rgba(0,0,0,0.15)", "width": 1},
                 "customdata": [int(v) for v in s["line"][idx]],
                 "hovertemplate": "X %{x:.3f} Y %{y:.3f} Z %{z:.3f} mm<br>line %{customdata}"
                                  "<br>contour error %{marker.color:.2f} µm<extra></extra>"})
    return {"data": data, "layout": _layout(
        title={"text": "tool path (machine coordinates, mm)"}, height=560,
        scene={"aspectmode": "data", "xaxis": {"title": {"text": "X mm"}},
               "yaxis": {"title": {"text": "Y mm"}}, "zaxis": {"title": {"text": "Z mm"}}},
        legend={"x": 0, "y": 1})}


def _box(center: np.ndarray, half: tuple[float, float, float]) -> tuple[list[float], ...]:
    """The 8 corners of an axis-aligned box (mesh3d x, y, z lists)."""
    sx = np.array([-1, 1, 1, -1, -1, 1, 1, -1]) * half[0]
    sy = np.array([-1, -1, 1, 1, -1, -1, 1, 1]) * half[1]
    sz = np.array([-1, -1, -1, -1, 1, 1, 1, 1]) * half[2]
    return (_round(center[0] + sx, 6), _round(center[1] + sy, 6), _round(center[2] + sz, 6))


#: Triangles of a box (mesh3d i, j, k over the corners of :func:`_box`).
_BOX_IJK = {"i": [0, 0, 4, 4, 0, 0, 3, 3, 0, 0, 1, 1], "j": [1, 2, 5, 6, 1, 5, 2, 6, 3, 7, 2, 6],
            "k": [2, 3, 6, 7, 5, 4, 6, 7, 7, 4, 6, 5]}


def machine_figure(run: Run) -> tuple[dict[str, Any], list[float], list[int]]:
    """The gantry as boxes at :data:`FRAMES` instants; returns the figure, the frames'
    times (s) and the source line of each frame."""
    s = run.signals
    n = len(s["t"])
    act = np.asarray(s["actual"]) * 1e3 if n else np.zeros((1, 3))
    t = np.asarray(s["t"]) if n else np.zeros(1)
    lines = np.asarray(s["line"]) if n else np.zeros(1, dtype=np.int64)
    frames_idx = np.unique(np.linspace(0, max(0, len(t) - 1), min(FRAMES, len(t))).round().astype(int))
    lo = act.min(axis=0)
    hi = act.max(axis=0)
    span = np.maximum(hi - lo, 10.0)
    mid = 0.5 * (lo + hi)
    # A gantry sized from the motion (mm): the X carriage rides just above the highest tool
    # point, the Y bridge on top of it; the Z ram runs through the carriage, long enough to
    # reach it from the lowest tool point (span + 40 mm above the 12 mm spindle nose).
    bridge_half = (0.5 * span[0] + 25, 8.0, 6.0)
    carriage_half = (14.0, 10.0, 10.0)
    ram_half = 0.5 * (span[2] + 40.0)
    z_carriage = hi[2] + 30.0
    z_bridge = z_carriage + carriage_half[2] + bridge_half[2]
    z_top = hi[2] + 12.0 + 2 * ram_half

    def bodies(p: np.ndarray) -> list[tuple[list[float], ...]]:
        x, y, z = p
        return [
            _box(np.array([mid[0], y, z_bridge]), bridge_half),                    # Y sled (bridge)
            _box(np.array([x, y, z_carriage]), carriage_half),                      # X sled (carriage)
            _box(np.array([x, y, z + 12.0 + ram_half]), (8.0, 8.0, ram_half)),      # Z sled (ram)
            _box(np.array([x, y, z + 6.0]), (3.0, 3.0, 6.0)),                       # spindle nose, tool
        ]

    names = ("Y sled (bridge)", "X sled (carriage)", "Z sled (ram)", "spindle + tool")
    colors = ("#9ecae1", "#fdae6b", "#a1d99b", "#636363")
    first = bodies(act[frames_idx[0]])
    data: list[dict[str, Any]] = []
    for (x, y, z), name, color in zip(first, names, colors, strict=True):
        data.append({"type": "mesh3d", "name": name, "x": x, "y": y, "z": z, **_BOX_IJK,
                     "color": color, "opacity": 1.0, "flatshading": True, "hoverinfo": "name"})
    pad = 20.0
    data.append({"type": "scatter3d", "mode": "lines", "name": "path",
                 "x": _round(act[frames_idx, 0]), "y": _round(act[frames_idx, 1]),
                 "z": _round(act[frames_idx, 2]), "line": {"color": "#d62728", "width": 3},
                 "hoverinfo": "skip"})
    frames = []
    for f, k in enumerate(frames_idx):
        bs = bodies(act[k])
        frames.append({"name": str(f), "data": [{"x": b[0], "y": b[1], "z": b[2]} for b in bs],
                       "traces": [0, 1, 2, 3]})
    times = [float(f"{t[k]:.5g}") for k in frames_idx]
    frame_lines = [int(lines[k]) for k in frames_idx]
    steps = [{"label": f"{times[f]:.2f}", "method": "animate",
              "args": [[str(f)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]} for f in range(len(frames))]
    rng = [[float(lo[i] - bridge_half[0] - pad), float(hi[i] + bridge_half[0] + pad)] for i in range(2)]
    layout = _layout(
        title={"text": "the machine as simulated"}, height=560,
        scene={"aspectmode": "data",
               "xaxis": {"title": {"text": "X mm"}, "range": rng[0]},
               "yaxis": {"title": {"text": "Y mm"}, "range": [rng[1][0], rng[1][1]]},
               "zaxis": {"title": {"text": "Z mm"},
                         "range": [float(lo[2] - pad), float(max(z_top, z_bridge + bridge_half[2]) + pad)]}},
        sliders=[{"active": 0, "currentvalue": {"prefix": "t = ", "suffix": " s"},
                  "pad": {"t": 30}, "steps": steps}],
        updatemenus=[{"type": "buttons", "showactive": False, "x": 0, "y": 0, "xanchor": "left",
                      "buttons": [
                          {"label": "▶ play", "method": "animate",
                           "args": [None, {"frame": {"duration": 60, "redraw": True},
                                           "fromcurrent": True, "transition": {"duration": 0}}]},
                          {"label": "❚❚ pause", "method": "animate",
                           "args": [[None], {"mode": "immediate", "frame": {"duration": 0}}]}]}])
    return {"data": data, "layout": layout, "frames": frames}, times, frame_lines


def signals_figure(run: Run) -> dict[str, Any]:
    """Following error, current, voltage (and cutting force) per axis against time."""
    s = run.signals
    rows = [("following error µm", (s["commanded"] - s["actual"]) * 1e6),
            ("current A", s["current"]), ("voltage V", s["voltage"])]
    if "cutting_force" in s:
        rows.append(("cutting force N", s["cutting_force"]))
    n = len(rows)
    gap = 0.04
    h = (1.0 - gap * (n - 1)) / n
    data = []
    layout = _layout(height=230 * n, hovermode="x unified", title={"text": "signals per axis"},
                     legend={"orientation": "h", "y": 1.02, "yanchor": "bottom"})
    t = np.asarray(s["t"])
    line = np.asarray(s["line"])
    for r, (label, y) in enumerate(rows):
        ax = "" if r == 0 else str(r + 1)
        top = 1.0 - r * (h + gap)
        layout[f"yaxis{ax}"] = {"title": {"text": label}, "domain": [top - h, top]}
        layout[f"xaxis{ax}"] = {"anchor": f"y{ax}", "matches": "x" if r else None,
                                "showticklabels": r == n - 1,
                                **({"title": {"text": "time s"}} if r == n - 1 else {})}
        for i, a in enumerate(_AXES):
            col = np.asarray(y[:, i]) if len(y) else np.zeros(0)
            idx = envelope(len(col), col)
            data.append({"type": "scattergl" if len(idx) > 1000 else "scatter", "mode": "lines",
                         "name": a.upper(), "legendgroup": a, "showlegend": r == 0,
                         "x": _round(t[idx], 7), "y": _round(col[idx], 4),
                         "customdata": [int(v) for v in line[idx]],
                         "line": {"color": _COLORS[i], "width": 1}, "xaxis": f"x{ax}",
                         "yaxis": f"y{ax}",
                         "hovertemplate": f"{a.upper()} %{{y}}<extra>line %{{customdata}}</extra>"})
    for k in list(layout):
        if k.startswith("xaxis") and layout[k].get("matches") is None:
            layout[k].pop("matches", None)
    return {"data": data, "layout": layout}


#: Relative width of each critical depth's bracket in the report's lobe diagram.
FIGURE_REL_TOL = 1e-3


@dataclass(frozen=True)
class FigureCut:
    """The lobe case of the report's diagram (:func:`figure_cut`): the cut the job cut
    longest, as `minimill.line_lobes` reads a line's (its engagement arc, its tool, its feed
    per tooth, so the diagram is the lobes the chatter advice gives where that cut is the one
    it advises); ``same`` marks the cutting lines of that case."""

    radial_immersion: float
    milling: str
    #: the tool the lines cut with (None: the machine's tool), its number (0 for it) and its
    #: name in the title
    tool: Tool | None
    tool_number: int
    tool_name: str
    #: the lines' feed per tooth, m, weighted by their cutting time (0: none known, the
    #: lobes without the edge force's pulse)
    feed_per_tooth_m: float
    same: np.ndarray


def figure_cut(run: Run, numbers: np.ndarray) -> FigureCut:
    """The lobe case the report's diagram draws for the cutting lines ``numbers``: the cut
    (a/D to 0.05, up/down, the tool) on which the job cut longest, each line's read from its
    engagement arc (`minimill.line_lobes.arc_cut`, with the height map's resolution at the
    wall as the advice reads it) and its tool (:func:`_tool_at_lines`), the case's feed per
    tooth its lines' weighted by cutting time (as `minimill.line_lobes.chatter_advice` weighs
    a case's), and which lines are that cut. A run folder without the arc (an earlier
    version's): a full slot, every line."""
    from minimill.line_lobes import arc_cut, wall_resolution_rad

    rows = run.cutting_lines()
    min_chip = float(run.machine.section("cutting")["min_chip_thickness_m"]) if run.machine else 0.0
    cell = float(run.machine.section("stock")["cell_m"]) if run.machine else 0.0
    tool_of = _tool_at_lines(run)
    entries: dict[int, Tool | None] = {}
    wall: dict[int, float] = {}
    keys: list[tuple[float, str, int] | None] = []
    time_of: dict[tuple[float, str, int], float] = {}
    feed_time: dict[tuple[float, str, int], float] = {}
    for n in numbers:
        r = rows.get(int(n)) or {}
        st, ex, fz = r.get("entry_angle_deg"), r.get("exit_angle_deg"), r.get("feed_per_tooth_mm")
        if st is None or ex is None or fz is None or ex <= st:
            keys.append(None)
            continue
        number = tool_of(int(n))
        if number not in entries:
            entries[number] = _report_tool(run, number)
            e = entries[number]
            diameter = (e.diameter_mm * 1e-3 if e is not None and e.diameter_mm else
                        float(run.machine.section("tool")["diameter_m"]) if run.machine else 0.0)
            wall[number] = wall_resolution_rad(cell, 0.5 * diameter) if cell > 0 else 0.0
        a, milling = arc_cut(math.radians(st), math.radians(ex), min_chip, fz * 1e-3,
                             wall[number])
        key = (max(0.05, round(a * 20) / 20), milling, number)
        keys.append(key)
        t = float(r.get("cutting_time_s") or 0.0)
        time_of[key] = time_of.get(key, 0.0) + t
        feed_time[key] = feed_time.get(key, 0.0) + fz * 1e-3 * t
    if not time_of:
        return FigureCut(1.0, "down", None, 0, "the tool", 0.0,
                         np.ones(len(numbers), dtype=bool))
    best = max(time_of, key=lambda k: (time_of[k], k[0]))
    feed = feed_time[best] / time_of[best] if time_of[best] > 0 else 0.0
    tool = entries[best[2]]
    # (a line without an arc, a ramp's or a plunge's of any tool, is drawn with the main case)
    return FigureCut(best[0], best[1], tool, best[2], _tool_name(run, best[2], tool), feed,
                     np.array([k == best or k is None for k in keys], dtype=bool))


def _tool_at_lines(run: Run) -> Any:
    """The tool number a source line cut with: the scene's ``line_tool``
    (`minimill.cutters.tool_at_lines`); in a folder of an earlier version, the report's
    operations (a tool's lines between its tool changes, in the order they ran: a subroutine
    defined above its calls falls outside its operation's range), and outside them the
    report's one cutting tool if it has only one, else 0 (the machine's tool)."""
    if "line_tool" in run.scene:
        by_line = dict(zip(np.asarray(run.scene["line_number"]).tolist(),
                           np.asarray(run.scene["line_tool"]).tolist(), strict=True))
        return lambda line: int(by_line.get(line, 0))
    ops = [(int(op["first_line"]), int(op["last_line"]), int(op.get("tool") or 0))
           for op in (run.report.get("cutting") or {}).get("operations") or []
           if op.get("kind") != "drilling"]
    tools = run.report.get("tools") or []
    only = int(tools[0].get("number") or 0) if len(tools) == 1 else 0

    def tool_of(line: int) -> int:
        return next((t for a, b, t in ops if a <= line <= b), only)
    return tool_of


def _report_tool(run: Run, number: int) -> Tool | None:
    """The table entry tool ``number`` cut as, from the report's ``tools`` (its diameter,
    teeth, flutes, and the stick-out it cut at); None where it cut as the machine's tool (no
    entry with a diameter), as `minimill.cutters.own_entry` decides for the job."""
    from minimill.program import Tool

    row = _tool_row(run, number)
    if number == 0 or row is None or not row.get("diameter_mm"):
        return None
    # (the stick-out the job cut it at: its own, the machine tool's lent to it, or its flutes
    # plus the machine tool's shank, `cutters.stick_out_from`; given as its own here, the
    # section `cutters.section` builds is the job's either way)
    return Tool(number, diameter_mm=float(row["diameter_mm"]), teeth=row.get("teeth"),
                flute_length_mm=row.get("flute_length_mm"),
                corner_radius_mm=row.get("corner_radius_mm"),
                stick_out_mm=row.get("stick_out_mm"))


def _tool_row(run: Run, number: int) -> dict[str, Any] | None:
    """The report's ``tools`` row of tool ``number`` (None: none)."""
    return next((t for t in run.report.get("tools") or [] if t.get("number") == number), None)


def _tool_name(run: Run, number: int, tool: Tool | None) -> str:
    """The diagram title's name of tool ``number``: ``T1, Ø5 mm``, a table tool without a
    diameter as the tool it cut as, or ``the tool`` (the machine's)."""
    if not number:
        return "the tool"
    if tool is not None:
        return f"T{number}, Ø{tool.diameter_mm:g} mm"
    row = _tool_row(run, number)
    return f"T{number}, cut as {row.get('simulated_as')}" if row is not None else f"T{number}"


def lobes_figure(run: Run) -> dict[str, Any] | None:
    """The tool's lobe diagram (the machine's tool mode where the job simulates it: on X the
    1-DOF model, on Y or on X and Y the 2-DOF one; the cut the job cut longest, with the tool
    it cut with and at its feed per tooth, :func:`figure_cut`, the lobes the chatter advice
    reads) with the job's cutting lines at their spindle speed and axial depth, those of
    another cut or tool marked apart, over speeds the spindle can run; None when there is
    nothing to show."""
    if run.machine is None or "line_depth_m" not in run.scene:
        return None
    depth = np.asarray(run.scene["line_depth_m"]) * 1e3
    rpm = np.asarray(run.scene["line_rpm"])
    # A canned cycle's lines drill: their depth is a hole's, not a side cut's axial depth, and
    # the lobes (peripheral milling) say nothing of them. A drilling-only job has no diagram
    # (and no semi-discretization at a drill's low speed, seconds of the report's time).
    ops = (run.report.get("cutting") or {}).get("operations") or []
    drilled = [n for op in ops if op.get("kind") == "drilling"
               for n in range(int(op["first_line"]), int(op["last_line"]) + 1)]
    cut = (depth > 0) & (rpm > 0) & ~np.isin(np.asarray(run.scene["line_number"]), drilled)
    if not cut.any():
        return None
    from minimill import chatter

    fc = figure_cut(run, np.asarray(run.scene["line_number"])[cut])
    immersion, milling, same = fc.radial_immersion, fc.milling, fc.same
    try:
        cfg = chatter.LobeConfig.from_machine(run.machine, "x", immersion, milling,
                                              tool=fc.tool).with_cut(
            feed_per_tooth_m=fc.feed_per_tooth_m)
    except ValueError:
        return None  # no tool mode configured: no lobes to draw
    lo, hi = float(rpm[cut].min()), float(rpm[cut].max())
    f_n = max(m.natural_freq_hz for m in cfg.modes)  # the fastest mode sizes the grid
    # The semi-discretization takes 20 intervals per vibration period of the mode while a
    # tooth cuts (at most the whole tooth period 60/(N·rpm)), at most 4000 per tooth
    # period: a stiff tool's kHz mode sets the lowest speed it can draw.
    rpm_min = 1.05 * 60.0 * 20 * f_n / (cfg.cut.teeth * 4000)
    if hi < rpm_min:
        # Every cut slower than that: the diagram could draw none of the job's points, and its
        # grid of thousand-interval semi-discretizations, where one fails to converge, fell
        # back speed by speed (20 s of a report at the default tool's S1000).
        return None
    g_lo, g_hi = max(500.0, 0.5 * lo, rpm_min), max(1.5 * hi, 2 * rpm_min)
    # No faster than the spindle runs: its rated speed (spindle.rated_speed_rpm, the top of
    # a desktop spindle's 400 Hz VFD), or the job's fastest cut if it programs more.
    n_spindle = float(run.machine.to_dict()["spindle"]["rated_speed_rpm"])
    cap = max(n_spindle, hi)
    if g_hi > cap > g_lo:
        g_hi = cap
    # Neighbouring lobes k, k+1 meet where f_c·τ passes an integer, τ = 60/(N·rpm): at
    # rpm they lie Δ = N·rpm²/(60·f_n) apart. A stiff tool's kHz mode puts them a few hundred
    # rpm apart (the default tool at 10 000 rpm: 300 rpm), so 100 speeds over 0.5-1.5x the
    # job's speeds would sample each lobe two or three times (an aliased curve) and cost a
    # thousand-interval semi-discretization at every low speed. Then the figure zooms to
    # 0.8-1.2x the job's speeds (at least eight lobes wide) and says so in its title.
    spacing = cfg.cut.teeth * hi ** 2 / (60.0 * f_n)
    zoom = (g_hi - g_lo) / spacing > 30
    if zoom:
        half = max(0.2 * hi, 4 * spacing)
        g_lo, g_hi = max(g_lo, lo - half), min(g_hi, hi + half)
    grid = np.linspace(g_lo, g_hi, 100)
    # The figure prints four significant digits: each depth's bracket is shrunk to 1e-3 of
    # it, not the library's 1e-6 (a third of the diagram's time: 5.6 against 8.0 s for the
    # default tool's 100 speeds, the depths within 5e-4 of the 1e-6 ones). Full immersion on
    # a grid in order: each speed's scan continues from its neighbour's depth
    # (`chatter.lobes(continued=True)`), not from zero.
    tol = FIGURE_REL_TOL
    try:
        depths = chatter.lobes(cfg.modal, cfg.cut, grid, steps=20, modal_y=cfg.modal_y,
                               rel_tol=tol, continued=True).to_dict()["critical_depth_mm"]
    except ValueError:
        # A speed whose monodromy eigenvalues do not converge (a stiff kHz mode gives
        # thousand-interval grids): draw the others, leave that speed out.
        depths = []
        for r in grid:
            try:
                d = chatter.critical_depth(cfg.modal, cfg.cut, float(r), steps=20,
                                           modal_y=cfg.modal_y, rel_tol=tol)
            except ValueError:
                depths.append(None)
                continue
            depths.append(d * 1e3 if math.isfinite(d) else None)
    diagram = {"critical_depth_mm": depths}
    crit = [None if d is None else float(f"{d:.4g}") for d in diagram["critical_depth_mm"]]
    texts = run.line_texts()
    numbers = run.scene["line_number"][cut]
    case = "full immersion" if immersion >= 1.0 else f"a/D {immersion:.2f}, {milling} milling"
    if cfg.cut.has_edge_force:
        case += f", {fc.feed_per_tooth_m * 1e3:.3g} mm a tooth with the edge force"
    model = run.machine.axis_dict("x")["compliance"]["model"]
    simulated = "modal" in (model, run.machine.axis_dict("y")["compliance"]["model"])
    # The job's tool bends where the machine carries the mode: the diagram of that model.
    modes = {"x": "X tool mode", "y": "Y tool mode, X rigid, 2-DOF",
             "xy": "X and Y tool modes, 2-DOF"}[cfg.axes]
    note = "" if not zoom else (
        f"<br><sub>lobes of the {f_n / 1e3:.3g} kHz tool mode lie about "
        f"{spacing:.0f} rpm apart: drawn from {g_lo:.0f} to {g_hi:.0f} rpm, around the job's "
        "speeds (minimill lobes for the whole range)</sub>")
    note += "" if g_hi != cap else (
        f"<br><sub>drawn up to {cap:.0f} rpm, the spindle's rated speed "
        "(spindle.rated_speed_rpm)" + (" or the job's fastest cut" if hi > n_spindle else "")
        + "</sub>")
    note += "" if simulated else (
        f"<br><sub>axes.x.compliance.model is {model}: this tool mode is not simulated in the "
        "job, the diagram says where the cuts would sit if it were</sub>")
    def marks(sel: np.ndarray, name: str, color: str) -> dict[str, Any]:
        return {"type": "scatter", "mode": "markers", "name": name,
                "x": _round(rpm[cut][sel]), "y": _round(depth[cut][sel]),
                "text": [f"line {int(n)}: {html.escape(texts.get(int(n), ''))}"
                         for n in numbers[sel]],
                "marker": {"size": 9, "color": color, "symbol": "x"},
                "hovertemplate": "%{text}<br>%{x:.0f} rpm, %{y:.3f} mm<extra></extra>"}

    others = [] if same.all() else [marks(~same, "cuts of another immersion or tool (other lobes)",
                                          "#999")]
    if others:
        note += ("<br><sub>grey: lines of another radial immersion, direction (their "
                 "engagement arc, lines.csv) or tool, whose lobes lie elsewhere</sub>")
    return {"data": [
        {"type": "scatter", "mode": "lines", "name": "critical depth (stable below)",
         "x": _round(grid), "y": crit, "line": {"color": "#444"}, "fill": "tozeroy",
         "fillcolor": "rgba(44,160,44,0.12)"},
        marks(same, f"the job's cuts at {case}", "#d62728"), *others],
        "layout": _layout(title={"text": f"stability lobes of {html.escape(fc.tool_name, quote=False)} ({case}, the job's "
                                         f"longest cut; {modes}) and the job's cuts" + note},
                          height=420, xaxis={"title": {"text": "spindle speed rpm"}},
                          yaxis={"title": {"text": "axial depth mm"}, "rangemode": "tozero"})}


# -- the page ------------------------------------------------------------------


def format_value(v: Any, digits: int = 4, booleans: tuple[str, str] = ("no", "yes")) -> str:
    """A report value as text: ``digits`` significant digits, ``—`` for none."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return booleans[v]
    if isinstance(v, float):
        return f"{v:.{digits}g}" if math.isfinite(v) else "—"
    return str(v)


def _fmt(v: Any, digits: int = 4) -> str:
    return html.escape(format_value(v, digits))


def _summary_html(report: dict[str, Any]) -> str:
    cls = {"ok": "ok", "warnings": "warn", "faults": "fault"}.get(report.get("verdict", ""), "")
    stable = servo_loops_text(report)
    rows = [("verdict", f"<b class='{cls}'>{_fmt(report.get('verdict'))}</b> ({stable})"),
            ("cycle time", f"{_fmt(report.get('cycle_time_s'))} s (planned "
                           f"{_fmt(report.get('planned_cycle_time_s'))} s)"),
            ("max contour error", f"{_fmt(report.get('max_contour_error_um'))} µm"
             + (f" at line {report['worst_line']}: <code>{_fmt(report.get('worst_line_source'))}</code>"
                if report.get("worst_line") else "")
             + "".join(f"<br>{html.escape(d.strip())}" for d in (drives_contour_text(report),
                                                                  rapid_contour_text(report)) if d)),
            ("moves", _fmt(report.get("moves")))]
    cut = report.get("cutting")
    if cut and not (cut["cutting_time_s"] or cut["removed_volume_mm3"]):
        rows.append(("cutting", html.escape(no_cut_text(report))))
    elif cut:
        pk = cut["peak_force_n"]
        rows.append(("cutting", f"{_fmt(cut['cutting_time_s'])} s, removed "
                                f"{removed_text(cut, _fmt)}, peak force X/Y/Z "
                                f"{_fmt(pk['x'])}/{_fmt(pk['y'])}/{_fmt(pk['z'])} N"))
    ch = report.get("chatter")
    if ch:
        assessed = ch.get("assessed", True)
        rows.append(("chatter", ("detected" if assessed else "drive vibration detected; tool "
                                 "chatter not assessed (rigid tool)") if ch["detected"]
                     else (f"not judged ({not_judged_reason(ch)})"
                           if (ch.get("note") or "").startswith(NOT_JUDGED) else "none")
                     if assessed else "not assessed (rigid tool)"))
    out = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    axes = report.get("axes", {})
    keys = [("max_following_error_um", "max err µm"), ("rms_following_error_um", "rms err µm"),
            ("max_encoder_error_um", "encoder err µm"), ("peak_current_a", "peak A"),
            ("rms_current_a", "rms A"), ("peak_voltage_v", "peak V"),
            ("saturation_fraction", "saturated"), ("energy_j", "energy J")]
    ax_rows = "".join(
        f"<tr><th>{a.upper()}</th>" + "".join(f"<td>{_fmt(m.get(k))}</td>" for k, _ in keys) + "</tr>"
        for a, m in axes.items())
    head = "".join(f"<th>{h}</th>" for _, h in keys)
    faults = "".join(f"<li class='fault'>{_fmt(f.get('kind'))}: {_fmt(f.get('message'))}</li>"
                     for f in report.get("faults", []))
    warns = "".join(f"<li class='warn'>{_fmt(w)}</li>" for w in report.get("warnings", []))
    # Notes leave the verdict alone: after the warnings, in grey.
    notes = "".join(f"<li class='note'>note: {_fmt(n)}</li>" for n in report.get("notes") or [])
    return (f"<table class='summary'>{out}</table>"
            f"<table class='grid'><tr><th>axis</th>{head}</tr>{ax_rows}</table>"
            + (f"<ul>{faults}{warns}{notes}</ul>" if faults or warns or notes else ""))


def _lines_html(rows: list[dict[str, Any]]) -> str:
    head = ("<tr><th>line</th><th>source</th><th>t s</th><th>max contour error µm</th>"
            "<th>max following error µm</th><th>peak current A</th><th>peak force N</th>"
            "<th>max chip µm</th><th>MRR mm³/s</th><th>peak power W</th><th>chatter</th></tr>")
    body = "".join(
        f"<tr data-t='{r['t_start_s']:.6g}'><td>{r['line']}</td><td><code>{html.escape(r['source'])}"
        f"</code></td><td>{r['t_start_s']:.3f}–{r['t_end_s']:.3f}</td>"
        f"<td>{r['max_contour_error_um']:.3f}</td><td>{r['max_following_error_um']:.3f}</td>"
        f"<td>{r['peak_current_a']:.3f}</td><td>{_fmt(r['peak_force_n'])}</td>"
        f"<td>{_fmt(r['max_chip_um'])}</td><td>{_fmt(r['mrr_mm3_per_s'])}</td>"
        f"<td>{_fmt(r['peak_power_w'])}</td>"
        f"<td>{'' if r['chatter'] is None else 'yes' if r['chatter'] else 'no'}</td></tr>"
        for r in rows[:TABLE_ROWS])
    more = f"<p>{len(rows) - TABLE_ROWS} more lines not shown.</p>" if len(rows) > TABLE_ROWS else ""
    return f"<table class='grid lines'>{head}{body}</table>{more}"


#: The operations table's columns (minimill.operations): header, key.
_OPERATION_COLUMNS = (
    ("op", "operation"), ("tool", "tool"), ("kind", "kind"), ("lines", "span"),
    ("time s", "time_s"), ("cutting s", "cutting_time_s"), ("drilling s", "drilling_time_s"),
    ("removed mm³", "removed_volume_mm3"),
    ("MRR mm³/s", "mrr_mm3_per_s"), ("peak force X/Y/Z N", "forces"),
    ("peak torque N·m", "peak_torque_nm"), ("peak power W", "peak_power_w"),
    ("energy J", "energy_j"), ("max chip µm", "max_chip_um"),
    ("feed/tooth mm", "feed_per_tooth_mm"), ("chatter", "chatter"),
)


def _operations_html(report: dict[str, Any]) -> str:
    """The per-operation table (empty without cutting)."""
    ops = (report.get("cutting") or {}).get("operations") or []
    if not ops:
        return ""
    head = "".join(f"<th>{h}</th>" for h, _ in _OPERATION_COLUMNS)
    body = ""
    for op in ops:
        v = {**op, "span": f"{op['first_line']}–{op['last_line']}",
             "forces": "/".join(format_value(op[f"peak_force_{a}_n"]) for a in "xyz")}
        body += "<tr>" + "".join(f"<td>{_fmt(v[k])}</td>" for _, k in _OPERATION_COLUMNS) + "</tr>"
    return (f"<h2>Operations</h2><table class='grid operations'><tr>{head}</tr>{body}</table>")


_CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}
h1{font-size:1.4em}h2{font-size:1.15em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}th,td{padding:2px 8px;text-align:left}
table.grid td{text-align:right;font-variant-numeric:tabular-nums}table.grid td:nth-child(2){text-align:left}
table.grid tr:nth-child(even){background:#f4f4f4}table.grid th{border-bottom:1px solid #999}
.ok{color:#1a7f1a}.warn{color:#a66a00}.fault{color:#b00}.note{color:#666}
.row{display:flex;gap:1em;flex-wrap:wrap}.row>div{flex:1 1 600px;min-width:0}
.gline{font-family:monospace;background:#f4f4f4;padding:4px 8px;min-height:1.4em;border-radius:4px}
code{background:#f4f4f4;padding:0 3px}
"""

_JS = """
(function(){
  const D = JSON.parse(document.getElementById('mm-data').textContent);
  const texts = D.line_text;
  const say = (el, n, t) => { el.textContent = (t !== undefined ? 't = ' + t.toFixed(3) + ' s, ' : '')
      + 'line ' + n + ': ' + (texts[n] || ''); };
  const draw = (id, fig) => Plotly.newPlot(id, fig.data, fig.layout,
      {responsive: true, displaylogo: false}).then(gd => { if (fig.frames) Plotly.addFrames(gd, fig.frames); return gd; });
  const ready = [];
  for (const [id, fig] of Object.entries(D.figures)) { if (fig) ready.push(draw(id, fig)); }
  Promise.all(ready).then(() => {
    const m = document.getElementById('fig-machine'), ml = document.getElementById('machine-line');
    const frame = f => { const i = Math.max(0, Math.min(D.frame_lines.length - 1, f|0));
                         say(ml, D.frame_lines[i], D.frame_times[i]); };
    if (D.frame_lines.length) frame(0);
    m.on('plotly_sliderchange', e => frame(+e.step.args[0][0]));
    m.on('plotly_animatingframe', e => frame(+e.name));
    const s = document.getElementById('fig-signals'), sl = document.getElementById('signal-line');
    s.on('plotly_hover', e => { const p = e.points[0]; say(sl, p.customdata, p.x); });
    const p3 = document.getElementById('fig-path'), pl = document.getElementById('path-line');
    p3.on('plotly_hover', e => { const p = e.points.find(q => q.customdata !== undefined);
                                 if (p) say(pl, p.customdata); });
    document.body.dataset.plotsDrawn = String(ready.length);
  });
})();
"""


def render(run: Run) -> str:
    """The whole page as one HTML string."""
    from plotly.offline import get_plotlyjs

    report = run.report
    machine_fig, times, frame_lines = machine_figure(run)
    lines_rows = per_line(run)
    lobes = lobes_figure(run)
    texts = {str(k): v for k, v in run.line_texts().items()}
    payload = {
        "figures": {"fig-path": path_figure(run), "fig-machine": machine_fig,
                    "fig-signals": signals_figure(run), "fig-lobes": lobes},
        "frame_times": times, "frame_lines": frame_lines, "line_text": texts,
    }
    # </script> inside the JSON would end the script element: escape '<' and '>' and '&'.
    data = (json.dumps(payload, separators=(",", ":"), allow_nan=False)
            .replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026"))
    material = f", material {report['material']}" if report.get("material") else ""
    title = html.escape(f"{report.get('program')} on {report.get('machine')}{material}")
    lobes_html = ("<h2>Where the cuts sit on the lobe diagram</h2><div id='fig-lobes'></div>"
                  if lobes else "")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>minimill: {title}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{_CSS}</style>
<script>{get_plotlyjs()}</script>
</head><body>
<h1>minimill: {title}</h1>
{_summary_html(report)}
<div class="row">
<div><h2>Tool path and stock</h2><div id="fig-path"></div>
<div class="gline" id="path-line">hover over the path for its G-code line</div></div>
<div><h2>The machine</h2><div id="fig-machine"></div>
<div class="gline" id="machine-line"></div></div>
</div>
<h2>Signals</h2>
<div class="gline" id="signal-line">hover over a signal for the G-code line at that instant</div>
<div id="fig-signals"></div>
{_operations_html(report)}
<h2>Lines, worst contour error first</h2>
{_lines_html(lines_rows)}
{lobes_html}
<script type="application/json" id="mm-data">{data}</script>
<script>{_JS}</script>
</body></html>
"""
