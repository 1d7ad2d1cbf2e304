"""Plots of a simulated job (matplotlib, Agg backend; PNG files written atomically)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from minimill.files import write_with  # noqa: E402
from minimill.report_html import envelope  # noqa: E402
from minimill.results import AXES as _AXES  # noqa: E402

#: Points per drawn line at most: 3000 buckets keep their min and max (the axes are about
#: 1000 pixels wide at 110 dpi, so three buckets a pixel column draw the ink of the
#: full-rate line, spikes included); a job of 166 000 samples drew 166 000 points a trace,
#: seconds of `--out`. Shorter recordings are drawn whole.
PLOT_POINTS = 6000


class JobResult(Protocol):
    """What the plots read: a fresh :class:`minimill.job.JobResult` or a saved
    :class:`minimill.run_folder.Run`."""

    report: dict[str, Any]
    signals: dict[str, np.ndarray]



def shown(*ys: np.ndarray, points: int = PLOT_POINTS) -> np.ndarray:
    """Indices of the samples drawn: each bucket's min and max of every ``ys`` (a path
    keeps the extremes of each coordinate), sorted."""
    n = len(ys[0])
    return np.unique(np.concatenate([envelope(n, np.asarray(y), points) for y in ys]))


def _along(path: np.ndarray, points: int = 5 * PLOT_POINTS) -> np.ndarray:
    """Indices of the first sample in each step of the path's length: steps of 1/1000 of its
    largest extent (a 1.9-pixel dot a sample in a view about 600 pixels wide touches its
    neighbours), longer where that would give more than ``points`` samples."""
    n = len(path)
    if n <= points:
        return np.arange(n)
    length = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    step = max(float(np.ptp(path, axis=0).max()) / 1000, length[-1] / points)
    if step <= 0:
        return np.array([0, n - 1])
    return np.unique(np.r_[np.unique(np.floor(length / step), return_index=True)[1], n - 1])


def _save(fig: Any, path: Path) -> Path:
    write_with(path, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return path


def plot_axis_signals(result: JobResult) -> Any:
    """Following error, current and voltage of every axis against time (seed Fig. 4)."""
    fig, rows = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    draw_axis_signals(result, rows)
    fig.suptitle(f"{result.report['program']}: axis signals")
    fig.tight_layout()
    return fig


def draw_axis_signals(result: JobResult, rows: Any, **kw: Any) -> None:
    """The panels of :func:`plot_axis_signals` into three given axes (``kw`` to the lines)."""
    s = result.signals
    t = s["t"]
    err = (s["commanded"] - s["actual"]) * 1e6
    enc = (s["commanded"] - s["encoder"]) * 1e6
    line_kw = {"lw": 0.8, **kw}
    cur, volt = s["current"], s["voltage"]
    for i, a in enumerate(_AXES):
        k = shown(err[:, i])
        (line,) = rows[0].plot(t[k], err[k, i], **{"label": f"{a.upper()} true", **line_kw})
        k = shown(enc[:, i])
        rows[0].plot(t[k], enc[k, i], lw=0.5, ls=":", color=line.get_color(),
                     label=f"{a.upper()} encoder")
        k = shown(cur[:, i])
        rows[1].plot(t[k], cur[k, i], **{"label": a.upper(), **line_kw})
        k = shown(volt[:, i])
        rows[2].plot(t[k], volt[k, i], **{"label": a.upper(), **line_kw})
    rows[0].set_ylabel("following error [µm]")
    rows[1].set_ylabel("current [A]")
    rows[2].set_ylabel("voltage [V]")
    rows[2].set_xlabel("time [s]")
    for r in rows:
        r.grid(alpha=0.3)
        r.legend(loc="upper right", fontsize=7, ncol=3)


def plot_xy_path(result: JobResult, magnify: float | None = None) -> Any:
    """Commanded XY path against the actual one, the deviation magnified."""
    s = result.signals
    cmd = s["commanded"] * 1e3
    act = s["actual"] * 1e3
    dev = act - cmd
    span = float(np.ptp(cmd[:, :2], axis=0).max()) if len(cmd) else 1.0
    peak = float(np.abs(dev[:, :2]).max()) if len(dev) else 0.0
    if magnify is None:
        # Show the worst deviation as about 5 % of the drawing.
        magnify = 1.0 if peak == 0 else max(1.0, round(0.05 * span / peak, -1) or 1.0)
    drawn = cmd + magnify * dev
    k = shown(cmd[:, 0], cmd[:, 1], drawn[:, 0], drawn[:, 1])
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(cmd[k, 0], cmd[k, 1], lw=0.8, color="0.5", label="commanded")
    ax.plot(drawn[k, 0], drawn[k, 1], lw=0.8, color="tab:red", label=f"actual (error ×{magnify:g})")
    ax.set_xlabel("X [mm, machine]")
    ax.set_ylabel("Y [mm, machine]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{result.report['program']}: XY path")
    fig.tight_layout()
    return fig


def plot_path_3d(result: JobResult) -> Any:
    """3-D view of the tool path (machine coordinates), coloured by contour error."""
    s = result.signals
    act = s["actual"] * 1e3
    cmd = s["commanded"] * 1e3
    c = s["contour_error"] * 1e6
    # The dots: the worst contour error per bucket, and one dot per step along the path
    # (a rapid drawn as dots a millisecond apart stays a solid line, a dwell one dot).
    k = np.union1d(shown(c), _along(act))
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(act[k, 0], act[k, 1], act[k, 2], c=c[k], s=1.5, cmap="viridis")
    k = shown(*cmd.T)
    ax.plot(cmd[k, 0], cmd[k, 1], cmd[k, 2], lw=0.4, color="0.6")
    ax.set_xlabel("X [mm]")
    ax.set_ylabel("Y [mm]")
    ax.set_zlabel("Z [mm]")
    fig.colorbar(sc, ax=ax, shrink=0.6, label="contour error [µm]")
    ax.set_title(f"{result.report['program']}: tool path")
    fig.tight_layout()
    return fig


def write_job_plots(result: JobResult, out_dir: Path) -> list[Path]:
    """All plots of a job as PNG files in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        _save(plot_axis_signals(result), out_dir / "axes.png"),
        _save(plot_xy_path(result), out_dir / "path_xy.png"),
        _save(plot_path_3d(result), out_dir / "path_3d.png"),
    ]
