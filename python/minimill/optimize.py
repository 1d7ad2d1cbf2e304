"""Feed optimisation (issue 16): choose each line's feed from the physics, rewrite the program.

Method ``physics``: the input is simulated once; from its per-line cutting table
(`minimill.cutting_table.LineTable`) and contour error each cutting line gets the
largest feed under every limit, by the scaling laws of the cutting model at fixed
engagement (radial/axial depth and spindle speed are fixed by the path):

* chip thickness h = f_z·sin φ (eq. 13) and the shearing force F = K·a·h (eq. 12)
  are ∝ the feed per tooth f_z = F/(N·n), so ∝ the feed F. The edge (rubbing)
  term of eq. 12 does not scale, so the linear law over-predicts the force when
  the feed rises (conservative) and under-predicts it when the feed falls — the
  verification pass catches the latter;
* power P = T·ω with T ∝ F at fixed ω: ∝ feed;
* contour error: ∝ feed as a first estimate (the following error of a type-1
  loop is v/Kv), corrected by the verification pass.

So new feed = feed·min_k(limit_k / value_k), capped by ``max_feed`` and the
machine's velocity limit. A line that does not cut (no tooth engagement) gets
that cap. The rewritten program is simulated again; a line still over a limit is
slowed by the measured ratio, for at most ``max_passes`` re-simulations.
Chatter does not depend on the feed in the linear stability model (it is set by
the axial depth and spindle speed, docs/chatter.md), so a chattering line keeps
its feed and is reported as infeasible, as is a line that would need a feed
below ``min_feed``.

Method ``curvature`` is the baseline that scales feed by path curvature alone
(the idea of FreeCAD's PR 24287): straights faster, tight arcs and lines into
sharp corners slower; it is verified by the same simulation but not corrected.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from minimill.config import Machine
from minimill.job import JobResult, run_job

#: Limit names, their units and the metric they bound.
LIMIT_KEYS: dict[str, str] = {
    "chip_load_mm": "mm",
    "force_n": "N",
    "power_w": "W",
    "contour_error_um": "µm",
}

#: A line whose feed would change by less than this fraction keeps its feed
#: (a program already at its limits comes back unchanged; 2 %, below the spread
#: of the sub-step peak detection between runs at different feeds).
KEEP_FRACTION = 0.02

#: Straight-line boost of the curvature baseline (×1.5) and the arc radius, in tool
#: diameters, below which it slows down (R/(2D)): a heuristic as in the FreeCAD proposal.
CURVATURE_BOOST = 1.5
CURVATURE_REF_DIAMETERS = 2.0
#: Junction angle (rad) above which a line ends in a "sharp corner" (60°).
SHARP_CORNER_RAD = math.pi / 3


class OptimizeError(ValueError):
    """Input the optimiser cannot rewrite (one line, for the CLI's exit 2)."""


def default_limits(machine: Machine) -> dict[str, float]:
    """Limits from the machine config when the user gives none.

    ``chip_load_mm``: 0.05 mm, a 6 mm two-flute carbide end mill in aluminium
    (catalogue chip load 0.025–0.06 mm at ``tool.diameter_m`` = 6 mm), scaled ∝
    the diameter. ``force_n``: 150 N, keeps the tool deflection of the modal mode
    (``compliance.stiffness_n_per_m`` 1.34e6 N/m) near 0.1 mm. There is no spindle power key in the config, so ``power_w`` has no
    default (give ``--limit power_w=…``). ``contour_error_um`` has no default either:
    the measured per-line contour error is dominated by the transients at corners
    and entries, which do not scale ∝ feed, so a default 10 µm limit drove whole
    programs toward ``min_feed`` (measured on gcode_samples/pocket.nc); give it
    explicitly to bound it.
    """
    d = machine.to_dict()
    dia_mm = float(d["tool"]["diameter_m"]) * 1e3
    del d  # contour error: opt-in, see above
    return {
        "chip_load_mm": 0.05 * dia_mm / 6.0,
        "force_n": 150.0,
    }


def machine_max_feed(machine: Machine) -> float:
    """The feed cap from the machine, mm/min: the slowest axis's ``limits.max_velocity_m_per_s``."""
    return min(float(machine.axis_dict(a)["limits"]["max_velocity_m_per_s"]) for a in "xyz") * 60e3


@dataclass
class LineMeasure:
    """What a simulation says about one source line (report units)."""

    line: int
    feed: float
    cutting: bool
    values: dict[str, float]
    chatter: bool


def measure(result: JobResult) -> dict[int, LineMeasure]:
    """Per-line feed, engagement and limit metrics of a simulated job."""
    feeds: dict[int, float] = {}
    for m in result.program.moves:
        if m.kind in ("feed", "arc_cw", "arc_ccw") and m.feed_mm_min is not None:
            feeds[m.line] = max(feeds.get(m.line, 0.0), float(m.feed_mm_min))
    ce: dict[int, float] = {}
    sig_line = np.asarray(result.signals.get("line", np.zeros(0)), dtype=np.int64)
    sig_ce = np.asarray(result.signals.get("contour_error", np.zeros(0)), dtype=float)
    if sig_line.size and sig_ce.size == sig_line.size:
        for ln in np.unique(sig_line):
            ce[int(ln)] = float(np.max(np.abs(sig_ce[sig_line == ln]))) * 1e6
    rows = {int(r["line"]): r for r in result.lines.rows}
    out: dict[int, LineMeasure] = {}
    for ln, f in feeds.items():
        r = rows.get(ln)
        cutting = bool(r and r["cutting_time_s"] > 0)
        values: dict[str, float] = {"contour_error_um": ce.get(ln, 0.0)}
        if r is not None:
            values["chip_load_mm"] = float(r["max_chip_um"]) * 1e-3
            values["force_n"] = math.sqrt(r["peak_force_x_n"] ** 2 + r["peak_force_y_n"] ** 2
                                          + r["peak_force_z_n"] ** 2)
            values["power_w"] = float(r["peak_power_w"])
        out[ln] = LineMeasure(ln, f, cutting, values, bool(r and r["chatter"]))
    return out


def _ratio(m: LineMeasure, limits: dict[str, float]) -> tuple[float, str | None]:
    """Largest feed factor under every limit (all metrics ∝ feed) and the binding limit."""
    best, which = math.inf, None
    for k, lim in limits.items():
        v = m.values.get(k, 0.0)
        if v > 0 and lim / v < best:
            best, which = lim / v, k
    return best, which


# ---------------------------------------------------------------- rewriting


def _split_code(line: str) -> list[tuple[bool, int, int]]:
    """Spans (is_code, start, end) of a line: code outside ``(...)`` and after ``;``."""
    spans: list[tuple[bool, int, int]] = []
    i, start, n = 0, 0, len(line)
    while i < n:
        c = line[i]
        if c == "(":
            if i > start:
                spans.append((True, start, i))
            j = line.find(")", i)
            j = n if j < 0 else j + 1
            spans.append((False, i, j))
            i = start = j
            continue
        if c == ";":
            if i > start:
                spans.append((True, start, i))
            spans.append((False, i, n))
            return spans
        i += 1
    if start < n:
        spans.append((True, start, n))
    return spans


def _fmt_feed(f: float) -> str:
    return f"{f:.1f}".rstrip("0").rstrip(".")


def set_feed(line: str, feed: float) -> str:
    """``line`` with its F word set to ``feed`` (replaced if present, else appended
    before any comment); every other word and comment kept."""
    import re

    word = re.compile(r"[Ff]\s*(?:\[[^\]]*\]|[-+]?[0-9]*\.?[0-9]+|#\d+)")
    spans = _split_code(line)
    for is_code, a, b in spans:
        if is_code:
            seg = line[a:b]
            mt = word.search(seg)
            if mt:
                return line[:a] + seg[:mt.start()] + "F" + _fmt_feed(feed) + seg[mt.end():] + line[b:]
    # No F word: append after the last code span.
    code_end = max((b for is_code, _, b in spans if is_code), default=0)
    head = line[:code_end].rstrip()
    return head + f" F{_fmt_feed(feed)}" + line[code_end:] if head else line


def rewrite(text: str, result: JobResult, new_feeds: dict[int, float],
            header: list[str]) -> str:
    """The program with only F words changed or added.

    Walks the feed moves in execution order: a line whose feed changes gets an
    explicit F; a following line that relied on the modal feed gets its original
    F back. ``new_feeds`` is mm/min; an inch (G20) program gets inch/min.
    """
    lines = text.splitlines()
    inch = _is_inch(lines)
    scale = 1 / 25.4 if inch else 1.0
    set_on: dict[int, float] = {}
    prev_changed = False
    for m in result.program.moves:
        if m.kind not in ("feed", "arc_cw", "arc_ccw") or m.feed_mm_min is None:
            continue
        want = new_feeds.get(m.line, m.feed_mm_min)
        changed = abs(want - m.feed_mm_min) > 1e-9
        if changed or prev_changed:
            set_on[m.line] = want
        prev_changed = changed
    if not any(abs(new_feeds.get(ln, f) - f) > 1e-9 for ln, f in
               ((m.line, m.feed_mm_min) for m in result.program.moves
                if m.feed_mm_min is not None)):
        return text
    out = [f"({h})" for h in header]
    for i, src in enumerate(lines, start=1):
        out.append(set_feed(src, set_on[i] * scale) if i in set_on else src)
    return "\n".join(out) + "\n"


def _is_inch(lines: list[str]) -> bool:
    import re

    g20 = g21 = False
    for src in lines:
        code = "".join(src[a:b] for c, a, b in _split_code(src) if c).upper().replace(" ", "")
        g20 |= re.search(r"G0*20(?![0-9.])", code) is not None
        g21 |= re.search(r"G0*21(?![0-9.])", code) is not None
    if g20 and g21:
        raise OptimizeError("the program switches between G20 and G21; the optimiser "
                            "rewrites single-unit programs only")
    return g20


# ---------------------------------------------------------------- result


@dataclass
class OptimizeResult:
    """The optimised program and the side-by-side figures of input and output.

    ``before``/``after``: cycle time (s), the worst value of each limit and its
    line, chatter lines. ``infeasible``: lines that cannot meet a limit at any
    feed ≥ ``min_feed`` with the reason. ``changes``: per changed line, old and
    new feed (mm/min), largest change first. ``simulations``: how many times the
    job was simulated (1 for the input + re-simulations).
    """

    method: str
    program_text: str
    limits: dict[str, float]
    before: dict[str, Any]
    after: dict[str, Any]
    changes: list[dict[str, Any]]
    infeasible: list[dict[str, Any]]
    simulations: int
    max_feed: float
    min_feed: float
    notes: list[str] = field(default_factory=list)

    @property
    def cycle_time_saved(self) -> float:
        """Fraction of the input's cycle time saved (negative: longer)."""
        b = self.before["cycle_time_s"]
        return (b - self.after["cycle_time_s"]) / b if b > 0 else 0.0

    @property
    def limits_held(self) -> bool:
        return all(w["value"] <= self.limits[k] * (1 + KEEP_FRACTION)
                   for k, w in self.after["worst"].items() if k in self.limits)

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method, "limits": self.limits, "max_feed_mm_min": self.max_feed,
            "min_feed_mm_min": self.min_feed, "before": self.before, "after": self.after,
            "cycle_time_saved": self.cycle_time_saved, "limits_held": self.limits_held,
            "changes": self.changes, "infeasible": self.infeasible,
            "simulations": self.simulations, "notes": self.notes,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"

    def plot(self, ax: Any = None, **kw: Any) -> Any:
        """Old vs new feed per changed line."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ch = sorted(self.changes, key=lambda c: c["line"])
        ax.plot([c["line"] for c in ch], [c["old_mm_min"] for c in ch], "o", label="input", **kw)
        ax.plot([c["line"] for c in ch], [c["new_mm_min"] for c in ch], "x", label="optimised",
                **kw)
        ax.set_xlabel("source line")
        ax.set_ylabel("feed [mm/min]")
        ax.legend()
        return ax


def summary(result: JobResult, meas: dict[int, LineMeasure]) -> dict[str, Any]:
    """Cycle time, worst value of each limit metric (cutting lines) and chatter."""
    worst: dict[str, dict[str, float]] = {}
    for m in meas.values():
        if not m.cutting:
            continue
        for k, v in m.values.items():
            if k not in worst or v > worst[k]["value"]:
                worst[k] = {"value": round(v, 6), "line": m.line}
    return {
        "cycle_time_s": float(result.report["cycle_time_s"] or 0.0),
        "worst": worst,
        "chatter_lines": sorted(m.line for m in meas.values() if m.chatter),
    }


# ---------------------------------------------------------------- the search


def _simulate(text: str, machine: Machine, name: str) -> JobResult:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        return run_job(path, machine)


def _curvature_feeds(result: JobResult, cap: float, machine: Machine) -> dict[int, float]:
    """Curvature-only scaling: ×boost on straights, R/(2D) on tight arcs, no boost into a
    sharp corner."""
    d_mm = float(machine.to_dict()["tool"]["diameter_m"]) * 1e3
    r_ref = CURVATURE_REF_DIAMETERS * d_mm
    moves = [m for m in result.program.moves if m.kind != "dwell"]
    feeds: dict[int, float] = {}
    for i, m in enumerate(moves):
        if m.kind == "rapid" or m.feed_mm_min is None:
            continue
        if m.kind == "feed":
            s = CURVATURE_BOOST
            nxt = moves[i + 1] if i + 1 < len(moves) else None
            if nxt is not None and nxt.kind == "feed":
                a = np.subtract(m.end, m.start)
                b = np.subtract(nxt.end, nxt.start)
                na, nb = np.linalg.norm(a), np.linalg.norm(b)
                if na > 0 and nb > 0:
                    ang = math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb))))
                    if ang > SHARP_CORNER_RAD:
                        s = 1.0
        else:
            c = np.asarray(m.center, dtype=float)
            r = float(np.linalg.norm(np.subtract(m.start, c)[:2]))
            s = max(0.5, min(CURVATURE_BOOST, r / r_ref))
        f = min(cap, m.feed_mm_min * s)
        feeds[m.line] = min(feeds.get(m.line, math.inf), f)
    return feeds


def optimize(
    job: str | os.PathLike[str],
    machine: Machine | None = None,
    *,
    limits: dict[str, float] | None = None,
    max_feed: float | None = None,
    min_feed: float = 10.0,
    method: str = "physics",
    max_passes: int = 3,
) -> OptimizeResult:
    """Optimise the feeds of a G-code file; see the module docstring.

    ``limits`` override :func:`default_limits` key by key (keys :data:`LIMIT_KEYS`);
    ``max_feed``/``min_feed`` in mm/min (``max_feed`` is further capped by the
    machine's velocity limit).
    """
    machine = machine or Machine.default()
    if method not in ("physics", "curvature"):
        raise OptimizeError(f"unknown method {method!r} (physics, curvature)")
    lim = default_limits(machine)
    for k, v in (limits or {}).items():
        if k not in LIMIT_KEYS:
            raise OptimizeError(f"unknown limit {k!r} ({', '.join(LIMIT_KEYS)})")
        if not (math.isfinite(v) and v > 0):
            raise OptimizeError(f"limit {k} must be a positive number, got {v}")
        lim[k] = float(v)
    cap = machine_max_feed(machine)
    if max_feed is not None:
        cap = min(cap, float(max_feed))
    if not (min_feed > 0 and min_feed <= cap):
        raise OptimizeError(f"--min-feed {min_feed} must be in (0, {cap:g}] mm/min")
    path = Path(job)
    text = path.read_bytes().decode("utf-8", errors="surrogateescape")
    base = run_job(path, machine)
    sims = 1
    meas0 = measure(base)
    before = summary(base, meas0)
    infeasible: dict[int, dict[str, Any]] = {}
    if method == "curvature":
        feeds = _curvature_feeds(base, cap, machine)
    else:
        feeds = {}
        for ln, m in meas0.items():
            if not m.cutting:
                feeds[ln] = cap
                continue
            if m.chatter:
                infeasible[ln] = {"line": ln, "reason": "chatter at every feed: the axial "
                                  "depth is beyond the stability lobe at this spindle speed"}
                feeds[ln] = m.feed
                continue
            r, which = _ratio(m, lim)
            f = min(cap, m.feed * r)
            if f < min_feed:
                infeasible[ln] = {"line": ln, "reason": f"{which} needs a feed of "
                                  f"{f:.3g} mm/min, below --min-feed {min_feed:g}"}
                f = min_feed
            feeds[ln] = m.feed if abs(f - m.feed) <= KEEP_FRACTION * m.feed else f
    header = [f"minimill optimize --method {method}: feeds rewritten from {path.name}; "
              "only F words changed or added",
              "limits: " + ", ".join(f"{k}={v:g}" for k, v in lim.items())
              + f"; feeds {min_feed:g}..{cap:g} mm/min"]
    out_text = rewrite(text, base, feeds, header)
    result = base
    if out_text != text:
        result = _simulate(out_text, machine, path.name)
        sims += 1
        for _ in range(max_passes - 1 if method == "physics" else 0):
            meas = measure(result)
            slowed = False
            for ln, m in meas.items():
                if not m.cutting or ln in infeasible:
                    continue
                r, which = _ratio(m, lim)
                if r < 1 - KEEP_FRACTION:
                    f = feeds.get(ln, m.feed) * r
                    if f < min_feed:
                        infeasible[ln] = {"line": ln, "reason": f"{which} needs a feed below "
                                          f"--min-feed {min_feed:g} mm/min"}
                        f = min_feed
                    feeds[ln] = f
                    slowed = True
            if not slowed:
                break
            out_text = rewrite(text, base, feeds, header)
            result = _simulate(out_text, machine, path.name)
            sims += 1
    after = summary(result, measure(result))
    changes = [{"line": ln, "old_mm_min": m.feed, "new_mm_min": round(feeds[ln], 3),
                "ratio": round(feeds[ln] / m.feed, 4)}
               for ln, m in meas0.items() if ln in feeds and abs(feeds[ln] - m.feed) > 1e-9]
    changes.sort(key=lambda c: abs(math.log(c["ratio"])), reverse=True)
    return OptimizeResult(method, out_text, lim, before, after, changes,
                          sorted(infeasible.values(), key=lambda d: d["line"]), sims,
                          cap, min_feed)
