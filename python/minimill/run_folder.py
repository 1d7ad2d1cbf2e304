"""The run folder ``--out DIR`` writes, and reading one back.

A run folder holds:

- ``report.json``: the report (schema: :mod:`minimill.report_schema`);
- ``signals.npz``: the recorded signals (:data:`minimill.job.SIGNALS`, SI units);
- ``scene.npz``: what the views need beyond the signals: the source text of the
  lines the recording passes (``line_number``, ``line_text``), each line's
  spindle speed and axial depth of cut (``line_rpm``, ``line_depth_m``), the tool in the
  spindle (``line_tool``, since session 35) and, with cutting, the stock's final height map (``stock_top_m`` (ny, nx), ``stock_origin_m``,
  ``stock_cell_m``; block-minimum decimated to at most :data:`STOCK_CELLS` a side);
- ``machine.yaml``: the machine it ran on;
- the PNG plots and ``report.html``.

A folder may come from someone else, so reading one is reading data: numpy
arrays with ``allow_pickle=False``, every member's size bounded before it is
decompressed, every array's dtype and shape checked, the report checked
against its schema, the machine through the machine file's own validation. Anything
wrong is one :class:`RunFolderError` naming the file and what is wrong.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill import report_schema
from minimill.config import ConfigError, Machine
from minimill.files import write_text, write_with

if TYPE_CHECKING:
    from minimill.job import JobResult

#: Largest side of the saved height map (cells); 1.2 M cells of the default stock become 300 × 250.
STOCK_CELLS = 300
#: Largest report.json / machine.yaml read back, bytes.
MAX_TEXT_BYTES = 64 << 20
#: Largest uncompressed array read back, bytes (the recording cap is ~220 MB, BENCHMARKS.md).
MAX_ARRAY_BYTES = 1 << 30

#: Recorded signals and their shapes ("n": samples; 3: axes).
SIGNAL_SHAPES: dict[str, tuple[Any, ...]] = {
    "t": ("n",), "commanded": ("n", 3), "actual": ("n", 3), "encoder": ("n", 3),
    "current": ("n", 3), "voltage": ("n", 3), "contour_error": ("n",), "line": ("n",),
}
OPTIONAL_SIGNALS: dict[str, tuple[Any, ...]] = {"cutting_force": ("n", 3)}
SCENE_SHAPES: dict[str, tuple[Any, ...]] = {
    "line_number": ("m",), "line_text": ("m",), "line_rpm": ("m",), "line_depth_m": ("m",),
}
#: The cutting engineer's per-line table (minimill.cutting_table), the columns the page shows.
CUT_COLUMNS = ("max_chip_um", "mrr_mm3_per_s", "peak_power_w", "chatter", "cutting_time_s",
               "feed_per_tooth_mm", "entry_angle_deg", "exit_angle_deg")
CUT_SHAPES: dict[str, tuple[Any, ...]] = {"cut_line": ("c",), **{f"cut_{k}": ("c",) for k in CUT_COLUMNS}}
#: The columns a folder of a version before session 31 lacks (its table is still read: the
#: lobe diagram then draws a full slot, `report_html.figure_cut`).
CUT_LATER = frozenset({"cut_cutting_time_s", "cut_feed_per_tooth_mm", "cut_entry_angle_deg",
                       "cut_exit_angle_deg"})
#: Scene arrays a folder of an earlier version lacks: each line's tool number (session 35;
#: without it the lobe diagram reads the tools from the report, `report_html.figure_cut`).
SCENE_LATER: dict[str, tuple[Any, ...]] = {"line_tool": ("m",)}
STOCK_SHAPES: dict[str, tuple[Any, ...]] = {
    "stock_top_m": ("ny", "nx"), "stock_origin_m": (2,), "stock_cell_m": (2,),
}


class RunFolderError(ValueError):
    """A folder that is not a readable minimill run folder (exit status 2)."""


@dataclass
class Run:
    """A run read back from its folder (or taken from a fresh result)."""

    folder: Path | None
    report: dict[str, Any]
    signals: dict[str, np.ndarray]
    scene: dict[str, np.ndarray] = field(default_factory=dict)
    machine: Machine | None = None

    @property
    def name(self) -> str:
        return self.folder.name if self.folder is not None else str(self.report.get("program"))

    def line_texts(self) -> dict[int, str]:
        """Source text by line number (only the lines the recording passes)."""
        if "line_number" not in self.scene:
            return {}
        return {int(n): str(t) for n, t in zip(self.scene["line_number"], self.scene["line_text"], strict=True)}

    def cutting_lines(self) -> dict[int, dict[str, float | None]]:
        """The per-line cutting figures (:data:`CUT_COLUMNS`) by line number; {} without.
        A figure the job did not assess (chatter on a rigid tool, stored as -1) is None."""
        if "cut_line" not in self.scene:
            return {}

        def value(k: str, i: int) -> float | None:
            # (a folder of an earlier version lacks the later columns: None)
            if f"cut_{k}" not in self.scene:
                return None
            v = float(self.scene[f"cut_{k}"][i])
            return None if v < 0 else v
        return {int(n): {k: value(k, i) for k in CUT_COLUMNS}
                for i, n in enumerate(self.scene["cut_line"])}

    def stock(self) -> dict[str, np.ndarray] | None:
        """The final height map (``top_m``, ``origin_m``, ``cell_m``), None without cutting."""
        if "stock_top_m" not in self.scene:
            return None
        return {"top_m": self.scene["stock_top_m"], "origin_m": self.scene["stock_origin_m"],
                "cell_m": self.scene["stock_cell_m"]}


# -- writing -----------------------------------------------------------------


def decimate_stock(top: np.ndarray, origin: Any, cell: Any, cells: int = STOCK_CELLS
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The height map in blocks of ``k × k`` cells, each its lowest top (a cut stays visible)."""
    top = np.asarray(top, dtype=np.float32)
    ny, nx = top.shape
    k = max(1, -(-max(nx, ny) // cells))
    if k > 1:
        py, px = -ny % k, -nx % k
        padded = np.pad(top, ((0, py), (0, px)), mode="edge")
        top = padded.reshape(padded.shape[0] // k, k, padded.shape[1] // k, k).min(axis=(1, 3))
    return top, np.asarray(origin, dtype=np.float64), np.asarray(cell, dtype=np.float64) * k


def scene_of(result: JobResult) -> dict[str, np.ndarray]:
    """``scene.npz``'s arrays for a fresh result."""
    s = result.signals
    numbers = np.unique(np.asarray(s["line"], dtype=np.int64))
    numbers = numbers[numbers > 0]
    lines = result.source_lines
    text = [lines[n - 1].strip()[:200] if n <= len(lines) else "" for n in numbers]
    rpm_of: dict[int, float] = {}
    move_lines = result.program.columns().line
    for n, rpm in zip(move_lines, result.program.state_column("spindle_rpm"), strict=True):
        rpm_of.setdefault(int(n), abs(float(rpm)))
    scene: dict[str, np.ndarray] = {
        "line_number": numbers.astype(np.int32),
        "line_text": np.array(text, dtype=np.str_) if text else np.zeros(0, dtype="<U1"),
        "line_rpm": np.array([rpm_of.get(int(n), 0.0) for n in numbers], dtype=np.float64),
        "line_depth_m": np.zeros(len(numbers)),
    }
    from minimill.cutters import tool_at_lines

    tool_of = tool_at_lines(result.program)
    scene["line_tool"] = np.array([tool_of.get(int(n), 0) for n in numbers], dtype=np.int32)
    table = getattr(result, "lines", None)
    rows = table.rows if table is not None else []
    if rows:
        scene["cut_line"] = np.array([r["line"] for r in rows], dtype=np.int32)
        for k in CUT_COLUMNS:
            # -1 stands for None (chatter not assessed on a rigid tool): the folder holds
            # finite numbers only, and every real figure here is >= 0.
            scene[f"cut_{k}"] = np.array([-1.0 if r[k] is None else float(r[k]) for r in rows],
                                         dtype=np.float64)
    stock = getattr(result, "stock", None)
    if stock is not None:
        top, origin, cell = decimate_stock(stock["top_m"], stock["origin_m"], stock["cell_m"])
        scene.update(stock_top_m=top, stock_origin_m=origin, stock_cell_m=cell)
        from minimill.line_lobes import line_depths

        scene["line_depth_m"] = line_depths(result, numbers)
    return scene


def write(result: JobResult, out: Path, plots: bool = True, html: bool = True) -> list[Path]:
    """Write every file of the run folder into ``out`` (an empty folder); return their paths.
    ``html=False`` leaves ``report.html`` out (its lobe diagram is most of the folder's time,
    BENCHMARKS.md "`--out`: where the time went"); :func:`rebuild` writes it later from the
    folder alone."""
    written = [write_text(out / "report.json", result.to_json())]

    def npz(arrays: dict[str, np.ndarray]) -> Any:
        # allow_pickle spelled out (its default) so no array name can bind to it
        return lambda f: np.savez_compressed(f, allow_pickle=True, **arrays)

    written.append(write_with(out / "signals.npz", npz(result.signals)))
    scene = scene_of(result)
    written.append(write_with(out / "scene.npz", npz(scene)))
    written.append(write_text(out / "machine.yaml", result.machine.to_yaml()))
    if result.lines.rows:
        written.append(write_text(out / "lines.csv", result.lines.to_csv()))
    if plots:
        from minimill.plots import write_job_plots

        written += write_job_plots(result, out)
    if html:
        from minimill import report_html

        run = Run(out, result.report, result.signals, scene, result.machine)
        written.append(write_text(out / "report.html", report_html.render(run)))
    return written


# -- reading -----------------------------------------------------------------


def _text(path: Path) -> str:
    if not path.is_file():
        raise RunFolderError(f"{path}: missing (not a minimill run folder?)")
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise RunFolderError(f"{path}: {size} bytes, more than a report holds ({MAX_TEXT_BYTES})")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise RunFolderError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None


def _arrays(path: Path, shapes: dict[str, tuple[Any, ...]], optional: dict[str, tuple[Any, ...]],
            dims: dict[str, int]) -> dict[str, np.ndarray]:
    """The arrays of an npz, each checked for size, dtype and shape (``dims`` binds names)."""
    if not path.is_file():
        raise RunFolderError(f"{path}: missing (not a minimill run folder?)")
    try:
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                if info.file_size > MAX_ARRAY_BYTES:
                    raise RunFolderError(f"{path}: {info.filename} holds {info.file_size} bytes, "
                                         f"more than {MAX_ARRAY_BYTES}")
        with np.load(path, allow_pickle=False) as data:
            names = set(data.files)
            missing = sorted(set(shapes) - names)
            if missing:
                raise RunFolderError(f"{path}: no array {missing[0]!r} (holds {', '.join(sorted(names))})")
            out = {k: data[k] for k in (*shapes, *(k for k in optional if k in names))}
    except RunFolderError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as e:
        raise RunFolderError(f"{path}: not a readable numpy archive ({e})") from None
    for k, a in out.items():
        want = shapes.get(k, optional.get(k))
        assert want is not None
        text = k == "line_text"
        if text:
            if a.dtype.kind != "U":
                raise RunFolderError(f"{path}: {k}: expected text, got dtype {a.dtype}")
        elif a.dtype.kind not in "fiu":
            raise RunFolderError(f"{path}: {k}: expected numbers, got dtype {a.dtype}")
        elif a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise RunFolderError(f"{path}: {k}: holds non-finite values")
        if a.ndim != len(want):
            raise RunFolderError(f"{path}: {k}: expected {len(want)} dimension(s), got shape {a.shape}")
        for size, d in zip(a.shape, want, strict=True):
            if isinstance(d, int):
                if size != d:
                    raise RunFolderError(f"{path}: {k}: expected shape {want}, got {a.shape}")
            elif dims.setdefault(d, size) != size:
                raise RunFolderError(f"{path}: {k}: has {size} rows where the other arrays have "
                                     f"{dims[d]}")
    return out


def load(folder: str | Path) -> Run:
    """Read a run folder back; :class:`RunFolderError` if it is damaged or not one."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RunFolderError(f"{folder}: not a folder")
    try:
        report = json.loads(_text(folder / "report.json"))
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{folder / 'report.json'}:{e.lineno}:{e.colno}: not JSON: {e.msg}") from None
    try:
        report_schema.check(report)
    except ValueError as e:
        raise RunFolderError(f"{folder / 'report.json'}: not a minimill report: {e}") from None
    dims: dict[str, int] = {}
    signals = _arrays(folder / "signals.npz", SIGNAL_SHAPES, OPTIONAL_SIGNALS, dims)
    t = signals["t"]
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise RunFolderError(f"{folder / 'signals.npz'}: t: times are not increasing")
    scene: dict[str, np.ndarray] = {}
    if (folder / "scene.npz").exists():
        scene = _arrays(folder / "scene.npz", SCENE_SHAPES,
                        {**SCENE_LATER, **STOCK_SHAPES, **CUT_SHAPES}, {})
        if (any(k in scene for k in CUT_SHAPES)
                and not all(k in scene for k in CUT_SHAPES if k not in CUT_LATER)):
            raise RunFolderError(f"{folder / 'scene.npz'}: a per-line cutting table missing columns")
        if "stock_top_m" in scene and not all(k in scene for k in STOCK_SHAPES):
            raise RunFolderError(f"{folder / 'scene.npz'}: a height map without its grid")
    machine = None
    if (folder / "machine.yaml").exists():
        try:
            machine = Machine.from_yaml(folder / "machine.yaml")
        except ConfigError as e:
            raise RunFolderError(f"{folder / 'machine.yaml'}: {e}") from None
    return Run(folder, report, signals, scene, machine)


def rebuild(folder: str | Path, plots: bool = True) -> list[Path]:
    """Rewrite ``report.html`` (and the PNG plots) of a run folder from its saved data."""
    from minimill import report_html
    from minimill.plots import write_job_plots

    run = load(folder)
    assert run.folder is not None
    written = write_job_plots(run, run.folder) if plots else []
    written.append(write_text(run.folder / "report.html", report_html.render(run)))
    return written
