"""What the PNG plots and the report's traces draw of a long recording (trial finding F13:
`--out` spent seconds drawing every one of 166 000 samples a trace).

References: each bucket's min and max, computed here with numpy straight from the bucket
definition (``np.linspace(0, n, buckets + 1)`` edges, the first sample at an extreme), and
the recording itself for a short job (drawn whole, unchanged).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from minimill import plots, report_html
from minimill.run_folder import Run


def _buckets(n: int, points: int) -> list[tuple[int, int]]:
    edges = np.linspace(0, n, points // 2 + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in itertools.pairwise(edges) if b > a]


def _synthetic(n: int, seed: int = 3) -> Run:
    """A recording of ``n`` samples at 1 kHz: noise on a circle, one spike per signal."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    phi = 2 * np.pi * t / t[-1]
    cmd = np.stack([0.02 * np.cos(phi), 0.02 * np.sin(phi), -1e-3 * np.ones(n)], axis=1)
    act = cmd + rng.normal(scale=2e-6, size=(n, 3))
    act[n // 3, 0] += 4e-5  # a 40 µm following-error spike on X, one sample long
    current = rng.normal(size=(n, 3))
    current[2 * n // 3, 1] = 25.0  # a current spike on Y
    ce = np.abs(rng.normal(scale=1e-6, size=n))
    ce[n // 5] = 9e-5
    signals = {"t": t, "commanded": cmd, "actual": act, "encoder": act + 1e-7,
               "current": current, "voltage": rng.normal(size=(n, 3)),
               "contour_error": ce, "line": np.ones(n, dtype=np.int64)}
    return Run(None, {"program": "synthetic"}, signals)


def test_envelope_is_each_buckets_first_min_and_max() -> None:
    rng = np.random.default_rng(7)
    for n, points in ((100_000, 2000), (5001, 2000), (166_040, 6000), (4001, 4000)):
        # ties on purpose (rounded values, a flat stretch): the first extreme is kept
        y = np.round(rng.normal(size=n), 1)
        y[n // 2: n // 2 + 500] = 0.0
        want = set()
        for a, b in _buckets(n, points):
            want |= {a + int(np.argmin(y[a:b])), a + int(np.argmax(y[a:b]))}
        got = report_html.envelope(n, y, points)
        assert got.tolist() == sorted(want)


def test_a_long_recordings_traces_keep_every_buckets_min_and_max() -> None:
    n = 50_000
    run = _synthetic(n)
    fig = plots.plot_axis_signals(run)
    rows = fig.axes
    s = run.signals
    err_x = (s["commanded"][:, 0] - s["actual"][:, 0]) * 1e6
    drawn = {ln.get_label(): ln for ln in rows[0].get_lines()}["X true"]
    cur_y = {ln.get_label(): ln for ln in rows[1].get_lines()}["Y"]
    for full, line in ((err_x, drawn), (s["current"][:, 1], cur_y)):
        x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        assert len(y) <= plots.PLOT_POINTS < n
        assert np.all(np.diff(x) > 0)  # in time order, no sample twice
        for a, b in _buckets(n, plots.PLOT_POINTS):
            inside = y[(x >= s["t"][a]) & (x <= s["t"][b - 1])]
            assert full[a:b].min() in inside and full[a:b].max() in inside
    # the spikes themselves: 40 µm of following error (on 2 µm of noise), 25 A
    assert np.asarray(drawn.get_ydata()).min() == err_x[n // 3] < -30.0
    assert np.asarray(cur_y.get_ydata()).max() == 25.0
    plots.plt.close(fig)


def test_a_long_path_keeps_its_extents_and_its_worst_contour_error() -> None:
    run = _synthetic(50_000)
    s = run.signals
    fig = plots.plot_xy_path(run, magnify=1.0)
    for line, xyz in zip(fig.axes[0].get_lines(), (s["commanded"], s["actual"]), strict=True):
        x, y = line.get_xdata(), line.get_ydata()
        assert len(x) < len(xyz)
        assert (min(x), max(x), min(y), max(y)) == pytest.approx(
            (xyz[:, 0].min() * 1e3, xyz[:, 0].max() * 1e3, xyz[:, 1].min() * 1e3,
             xyz[:, 1].max() * 1e3), rel=1e-12)
    plots.plt.close(fig)
    fig = plots.plot_path_3d(run)
    colours = fig.axes[0].collections[0].get_array()
    assert len(colours) < len(s["t"]) and max(colours) == pytest.approx(90.0)
    plots.plt.close(fig)


def test_a_short_recording_is_drawn_whole() -> None:
    n = 4000
    run = _synthetic(n)
    fig = plots.plot_axis_signals(run)
    line = {ln.get_label(): ln for ln in fig.axes[2].get_lines()}["Z"]
    assert np.array_equal(line.get_xdata(), run.signals["t"])
    assert np.array_equal(line.get_ydata(), run.signals["voltage"][:, 2])
    plots.plt.close(fig)


def test_a_long_jobs_pngs_are_written(tmp_path: Path) -> None:
    written = plots.write_job_plots(_synthetic(200_000), tmp_path)
    assert [p.name for p in written] == ["axes.png", "path_xy.png", "path_3d.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)


def test_the_3d_dots_stay_a_solid_line_on_a_rapid() -> None:
    """100 000 samples dwelling at the origin, then 100 000 along 100 mm of X: the dots
    along the move are at most 1/1000 of the 100 mm extent apart (plus a sample's 1 µm),
    and the dwell keeps only its contour-error buckets' (1500 of the 3000) first samples."""
    n = 100_000
    run = _synthetic(2 * n)
    s = run.signals
    x = np.r_[np.zeros(n), np.linspace(0.0, 0.1, n)]
    s["actual"] = s["commanded"] = np.stack([x, np.zeros(2 * n), np.zeros(2 * n)], axis=1)
    s["contour_error"] = np.zeros(2 * n)
    fig = plots.plot_path_3d(run)
    dots = np.asarray(fig.axes[0].collections[0]._offsets3d[0])  # mm
    plots.plt.close(fig)
    assert len(dots) < 2 * plots.PLOT_POINTS + 1000
    assert np.count_nonzero(dots == 0.0) <= plots.PLOT_POINTS // 4 + 2
    gaps = np.diff(np.sort(dots))
    assert gaps.max() <= 100.0 / 1000 + 1e-3 + 1e-9
