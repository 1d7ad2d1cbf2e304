"""The `minimill` command line (typer). Parsing of arguments only; the work is
done by the library modules, and errors in the user's input become one line
``FILE:LINE:COL: error: ...`` (or the config key path) with exit status 2."""

from __future__ import annotations

import contextlib
import copy
import gc
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TextIO, cast

import typer

from minimill.config import DEFAULT_MATERIAL, MATERIAL_PRESETS, ConfigError, Machine
from minimill.results import save_figure

if TYPE_CHECKING:
    from minimill.fail_on import Check

app = typer.Typer(
    name="minimill",
    help="Virtual-commissioning simulator for a three-axis mini milling centre.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            typer.echo(f"minimill {version('minimill')}")
        except PackageNotFoundError:  # running from a source tree that was never installed
            typer.echo("minimill (not installed: version unknown)")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """minimill: G-code in, servo-level dynamics out."""


def require_extra(module: str, extra: str, what: str) -> None:
    """Exit 2 with the install command when an optional dependency is missing."""
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        _fail(f"error: {what} needs the '{extra}' extra: pip install 'minimill[{extra}]'")


def _fail(message: str) -> NoReturn:
    """One line on stderr and exit status 2: the user's input is wrong."""
    typer.echo(message, err=True)
    raise typer.Exit(2)


_MATERIAL_HELP = (f"Work material preset ({', '.join(MATERIAL_PRESETS)}; the default machine "
                  f"cuts {DEFAULT_MATERIAL}): its milling coefficients and Kienzle's k_c1 and m_c "
                  "replace the machine's, and its largest chip load (∝ D) becomes the tool's where the "
                  "machine file sets none (docs/cutting.md, \"Work materials\").")


def load_machine(machine: Path | None = None, preset: str | None = None,
                 material: str | None = None) -> Machine:
    """The machine a command runs on: a YAML file, a preset, or the default; with
    ``material`` (``--material NAME``), cutting that work material's preset."""
    try:
        if machine is not None and preset is not None:
            _fail("error: give either --machine or --preset, not both")
        m = Machine.from_yaml(machine) if machine is not None else Machine.preset(preset or "default")
        if material is not None:
            try:
                m = m.with_material(material)
            except ConfigError as e:
                # The preset's own name, or the key of the machine it clashes with.
                _fail(f"error: --material {material}: {e.message}" if e.path == "material"
                      else f"error: --material {material}: {e}")
        return m
    except ConfigError as e:
        _fail(f"error: {e}")


@app.command("config")
def config_cmd(
    default: bool = typer.Option(False, "--default", help="Print the default machine."),
    preset: str | None = typer.Option(None, "--preset", help="Print a preset (default, paper, pid, flexible, rigid)."),
    material: str | None = typer.Option(None, "--material", metavar="NAME", help=_MATERIAL_HELP),
    check: Path | None = typer.Option(None, "--check", help="Validate a machine file and the "
                                      "stability of its loops (exit 1: a loop is unstable)."),
    design: Path | None = typer.Option(None, "--design", help="Print a machine file with every "
                                       "controller gain designed for its own plant (motor, "
                                       "screw, coupling, sled) by the default's rule."),
    from_linuxcnc: Path | None = typer.Option(
        None, "--from-linuxcnc", metavar="FILE.ini", help="Print a machine file from a LinuxCNC "
        "INI and the HAL files it names (travel, limits, FERROR, servo period, encoder scale, "
        "pid(9) gains as the HAL sets them, converted to SI on the base machine's motor, screw "
        "and supply; docs/linuxcnc.md), then check it as "
        "--check does (exit 1: a loop is unstable)."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="--from-linuxcnc: the "
                                        "base machine file (default: --preset, or the default)."),
    amplifier: str = typer.Option("pwm", "--amplifier", help="--from-linuxcnc: what pid(9)'s "
                                  "output drives: pwm (a voltage-mode PWM bridge, the one that "
                                  "maps); velocity or torque are refused with the reason."),
) -> None:
    """Print a machine description as commented YAML, or check one."""
    if check is not None:
        m = load_machine(check, None, material)
        unstable, warned = _machine_checks(m, check)
        if unstable:
            raise typer.Exit(1)
        more = f", {len(warned)} warning{'s' if len(warned) > 1 else ''}" if warned else ""
        typer.echo(f"{check}: ok ({m.name}){more}")
        return
    if from_linuxcnc is not None:
        _from_linuxcnc(from_linuxcnc, load_machine(machine, preset, material),
                       str(machine) if machine is not None else preset or "default", amplifier)
        return
    from minimill.linear import loop_warnings

    if design is not None:
        m = load_machine(design, None, material).with_designed_gains()
        typer.echo(m.to_yaml(), nl=False)
        unstable = loop_warnings(m, designed=True)
        for text in unstable:
            typer.echo(f"warning: {_named(text, design)}", err=True)
        if unstable:
            raise typer.Exit(1)
        from minimill.tuning import count_kick_warnings, thin_margin_warnings

        # The rule's fixed crossovers fit plants like the default's; on others a designed loop
        # can be stable by a dB or two, or kicked to the rails by one encoder count, which the
        # designed file must not hide.
        for text in thin_margin_warnings(m) + count_kick_warnings(m):
            # What to tune is the designed file this prints, not the one it read.
            typer.echo(f"warning: {_named(text, Path('designed.yaml'))}", err=True)
        return
    if machine is not None or amplifier != "pwm":
        _fail("error: --machine and --amplifier go with --from-linuxcnc (the base machine of "
              "the import, what its PID drives)")
    typer.echo(load_machine(None, preset or "default", material).to_yaml(), nl=False)


def _machine_checks(m: Machine, name: Path) -> tuple[list[str], list[str]]:
    """`config --check`'s findings on ``m``, printed on stderr under ``name``: the unstable
    loops, then the warnings; returned as ``(unstable, warnings)``."""
    from minimill.config import current_limit_warnings, feedforward_mismatches
    from minimill.cutters import table_tool_warnings, tool_mode_warnings
    from minimill.linear import loop_warnings
    from minimill.tuning import count_kick_warnings, thin_margin_warnings

    unstable = loop_warnings(m)
    for text in unstable:
        typer.echo(f"{name}: {_named(text, name)}", err=True)
    # What `simulate` warns of for any program on this machine, before a program is run:
    # warnings, as there (exit 0); only an unstable loop fails the check. And the drive's own
    # figures a new machine file gets wrong by inheriting them: a feed-forward of another
    # plant, a current clamp above the motor's magnets, a loop stable only by a dB or two,
    # gains that one encoder count drives to the rails.
    warned = (tool_mode_warnings(None, m) + table_tool_warnings(None, m)
              + feedforward_mismatches(m) + current_limit_warnings(m)
              + thin_margin_warnings(m) + count_kick_warnings(m))
    for text in warned:
        typer.echo(f"{name}: warning: {_named(text, name)}", err=True)
    return unstable, warned


def _from_linuxcnc(ini: Path, base: Machine, base_name: str, amplifier: str) -> None:
    """`config --from-linuxcnc`: the imported machine file on stdout (whole, or nothing on a
    bad INI: exit 2), the import's warnings and then `--check`'s findings on stderr."""
    from minimill.linuxcnc_ini import AMPLIFIERS, AmplifierRefused, IniError, imported_machine, yaml_text

    if amplifier not in AMPLIFIERS:
        _fail(f"error: --amplifier must be one of {', '.join(AMPLIFIERS)}, got {amplifier!r}")
    try:
        m, imp = imported_machine(ini, base, amplifier)
    except IniError as e:
        _fail(str(e))
    except AmplifierRefused as e:
        _fail(f"{ini}: error: {e}")
    typer.echo(yaml_text(m, imp, base_name, base), nl=False)
    for text in imp.warnings:
        typer.echo(f"warning: {text}", err=True)
    # The check is of the file just printed, under the name the user will save it as.
    unstable, warned = _machine_checks(m, Path(f"{ini.stem}.yaml"))
    if unstable:
        raise typer.Exit(1)
    typer.echo(f"{ini}: imported ({len(imp.values)} values), loops stable"
               + (f", {len(warned)} warning{'s' if len(warned) > 1 else ''}" if warned else ""),
               err=True)


def _overspeed(job: Path, machine: Machine, options: dict[str, Any]) -> str | None:
    """The job report's warning of S words above ``spindle.rated_speed_rpm`` for ``job``
    (:func:`minimill.gcode.spindle.overspeed_warning`), for a command that does not print
    the job's report."""
    from minimill.gcode.spindle import overspeed_warning
    from minimill.job import load_program

    program, _lines = load_program(job, machine, **options)
    return overspeed_warning(program, machine.section("spindle")["rated_speed_rpm"])


def _named(text: str, machine: Path | None) -> str:
    """A library sentence with its ``MACHINE.yaml`` placeholder made the user's file."""
    return text if machine is None else text.replace("MACHINE.yaml", str(machine))


_UNITS_HELP = ("Units of a program with no G20/G21 before its first move: mm or inch "
               "(default: the machine's gcode.default_units, mm).")
_STOCK_HELP = ("Take the stock block from the program (the machine's stock: from_program): "
               "the block its header declares (Carbide Create's stockMin/stockMax, an APT "
               "STOCK/BLOCK, Voxelizer 2's material_size), else the box of its cuts grown by the tool radius and stock.margin_m, from "
               "program Z0 down, instead of the machine file's block (the default: X0..60 Y0..50 "
               "Z-20..0 mm from the program zero, which a program with its origin at the top "
               "left or the centre misses).")
_TOOL_TABLE_HELP = ("LinuxCNC tool table (.tbl, values in mm): T, M6, G43 H and G10 L1 use it; "
                    "it replaces the machine file's tools:.")
_SUB_PATH_HELP = ("Folder searched for name.ngc by o<name> call (repeatable; the program's "
                  "own folder is searched last).")
_SPINDLE_HELP = ("A spindle switched on by hand: it turns clockwise at RPM from the program's "
                 "start, as if the program began with S<RPM> M3 (its own S, M3, M4, M5 words act "
                 "as usual after that). For programs with no spindle command (jscut, many "
                 "router posts); the report's notes say it was used.")


@app.command("simulate")
def simulate_cmd(
    job: Path = typer.Argument(..., help="G-code program (.nc, .ngc)."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    material: str | None = typer.Option(None, "--material", metavar="NAME", help=_MATERIAL_HELP),
    out: Path | None = typer.Option(None, "--out", "-o", help="Write report.json, signals.npz "
                                    "and plots into this directory."),
    plot: bool = typer.Option(False, "--plot", help="Write the PNG plots (into --out, or "
                              "out/<job name>/)."),
    html: bool = typer.Option(True, "--html/--no-html", help="Write report.html into the "
                              "folder (its stability-lobe diagram is most of the folder's "
                              "time; `minimill report DIR` writes it later)."),
    as_json: bool = typer.Option(False, "--json", help="Print only the JSON report on stdout."),
    fail_on: str | None = typer.Option(
        None, "--fail-on", help="Exit 1 when any check holds: comma-separated KEY OP NUMBER "
        "(report keys, dotted; > >= < <= ==) or bare names (chatter, saturation, warnings), "
        "e.g. \"max_contour_error_um>20,chatter,saturation\"."),
    units: str | None = typer.Option(None, "--units", help=_UNITS_HELP),
    tool_table: Path | None = typer.Option(None, "--tool-table", help=_TOOL_TABLE_HELP),
    subroutine_path: list[Path] = typer.Option([], "--subroutine-path", help=_SUB_PATH_HELP),  # noqa: B006
    spindle_rpm: float | None = typer.Option(None, "--spindle-rpm", metavar="RPM",
                                             help=_SPINDLE_HELP),
    work_offset: str | None = typer.Option(None, "--work-offset", help="G54 as X,Y,Z (mm, "
                                           "machine coordinates of the program zero)."),
    fit: bool = typer.Option(False, "--fit", help="Centre the program in the travel (program "
                             "Z0 = stock top) and print the work offset used."),
    stock_from_program: bool = typer.Option(False, "--stock-from-program", help=_STOCK_HELP),
    max_hours: float = typer.Option(24.0, "--max-hours", help="Refuse (exit 2, before "
                                    "simulating) a program planned longer than this, h "
                                    "(a slip such as F0.001 plans days); inf: no bound."),
) -> None:
    """Simulate a G-code job on the machine and report how accurately it follows it.

    Exit status: 0 when the verdict is ok or warnings, 1 on faults (or a --fail-on check
    holding), 2 for bad input, 130 when interrupted."""
    from minimill.job import run_job
    from minimill.report import render_text

    checks: list[Check] = []
    if fail_on is not None:
        # The checks' parser and the report's key list load with the option (≈ 1 ms of
        # every run without it).
        from minimill import fail_on as fo
        from minimill import report_schema

        try:
            checks = fo.parse(fail_on, report_schema.keys())
        except fo.FailOnError as e:
            _fail(f"error: {e}")
    if not max_hours > 0.0:
        _fail(f"error: --max-hours must be a number of hours above 0, got {max_hours:g}")
    options = _gcode_options(units, tool_table, subroutine_path, spindle_rpm)
    m = _placed(job, _with_stock(load_machine(machine, preset, material), stock_from_program),
                work_offset, fit, quiet=as_json, gcode_options=options)
    target = out if out is not None else Path("out") / job.stem if plot else None
    if target is not None:
        with _user_errors(target):
            check_out_dir(target)
    with _user_errors(job), _progress_bar(enabled=not as_json) as progress:
        # A warning known before the first tick (a plan of many hours) is printed then,
        # on stderr as `parse`'s are, not only in the report at the end.
        result = run_job(job, m, progress=progress, gcode_options=options,
                         max_hours=max_hours,
                         notice=lambda w: typer.echo(f"warning: {w}", err=True))
    # A chattering job's note: what the lobes say of its main chattering line (speeds at
    # which that cut is stable, the depth that is at its own; a lobe diagram, 0.5-1 s).
    try:
        result.advise_chatter()
    except Exception as e:  # noqa: BLE001 (an optional note must not cost the run its folder)
        typer.echo(f"warning: the lobes' chatter advice could not be made: {e}", err=True)
    # The run folder first: what is printed after it (into a closed pipe, say) cannot lose it.
    written = None
    if target is not None:
        with _user_errors(target), _writing(target):
            # Ctrl-C while saving: 130, the folder whole or absent
            written = result.save(target, plots=True, html=html)
    if as_json:
        typer.echo(result.to_json(), nl=False)
    else:
        render_text(result.report)
        if written is not None:
            typer.echo(f"wrote {target}/: {', '.join(w.name for w in written)}")
    failed: list[str] = []
    if checks:
        from minimill.fail_on import evaluate

        failed = evaluate(checks, result.report)
    for line in failed:
        typer.echo(f"fail-on: {line}", err=True)
    if result.report["verdict"] == "faults" or failed:
        raise typer.Exit(1)


def check_out_file(target: Path | None, option: str) -> None:
    """Refuse, before any work is done, an output file that cannot be written: a folder of
    that name, or a file where its path needs a folder (the write would fail only after the
    work, with a traceback)."""
    if target is None:
        return
    if target.is_dir():
        _fail(f"{target}: error: {option}: is a folder; give a file name in it")
    _check_parents(target, option)


def _check_parents(target: Path, option: str) -> None:
    """Refuse a path whose nearest existing parent is a file, not a folder."""
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                _fail(f"{target}: error: {option}: {parent} is a file, not a folder")
            return


@contextlib.contextmanager
def _writing(target: Path) -> Iterator[None]:
    """What the checks cannot see (no permission, a full disk): one line, status 2; the file
    is whole or absent (minimill.files writes it under a temporary name)."""
    try:
        yield
    except OSError as e:
        _fail(f"{target}: error: cannot write it: {e.strerror or e}")


def check_out_dir(target: Path) -> None:
    """Refuse an output folder that exists and is not a run folder (it would be replaced)."""
    from minimill.files import OutDirError, check_replaceable

    try:
        check_replaceable(target)
    except OutDirError as e:
        _fail(f"{target}: error: {e}")
    _check_parents(target, "--out")


def _gcode_options(units: str | None, tool_table: Path | None,
                   subroutine_path: list[Path], spindle_rpm: float | None = None
                   ) -> dict[str, Any]:
    """The interpreter options of ``--units``, ``--tool-table``, ``--subroutine-path`` and
    ``--spindle-rpm``."""
    from minimill.gcode import read_tool_table_file
    from minimill.gcode.spindle import check_hand_rpm

    options: dict[str, Any] = {}
    if units is not None:
        if units not in ("mm", "inch"):
            _fail(f"error: --units must be mm or inch, got {units!r}")
        options["default_units"] = units
    if tool_table is not None:
        with _user_errors(tool_table):
            options["tool_table"] = read_tool_table_file(tool_table)
    if subroutine_path:
        for folder in subroutine_path:
            if not folder.is_dir():
                _fail(f"{folder}: error: --subroutine-path is not a folder")
        options["subroutine_path"] = [str(p) for p in subroutine_path]
    if spindle_rpm is not None:
        try:
            options["spindle_rpm"] = check_hand_rpm(spindle_rpm)
        except ValueError:
            _fail(f"error: --spindle-rpm must be the hand-started spindle's speed, a finite "
                  f"number of rpm above 0, got {spindle_rpm:g}")
    return options


def _with_stock(m: Machine, from_program: bool) -> Machine:
    """The machine with its stock sized from the program (``--stock-from-program``), under its
    own name (the report names the machine; the option is the job's, as --fit's offset is)."""
    if not from_program:
        return m
    sized = m.with_values({"stock.from_program": True})
    sized.name = m.name
    return sized


def _placed(job: Path, m: Machine, work_offset: str | None, fit: bool, quiet: bool,
            gcode_options: dict[str, Any], stock_note: bool = True) -> Machine:
    """The machine with the job's work offset (``--work-offset``, ``--fit``; the program
    read with ``gcode_options``); the offset chosen by ``--fit`` is printed (on stderr
    with ``--json``), and on stderr where the stock is when the placed cuts mostly miss it
    (``stock_note``: for the commands that cut)."""
    if work_offset is None and not fit:
        return m
    # Loaded only to place the program (≈ 2 ms of every run without an offset).
    from minimill.placement import parse_offset, place

    with _user_errors(job):
        offset = parse_offset(work_offset) if work_offset is not None else None
        placement = place(job, m, work_offset_mm=offset, fit=fit, gcode_options=gcode_options)
    if fit:
        x, y, z = placement.offset_mm
        typer.echo(f"work offset (--fit): --work-offset {x:.6g},{y:.6g},{z:.6g} (mm, G54)",
                   err=quiet)
        if placement.stock_note is not None and stock_note:
            typer.echo(f"warning: {placement.stock_note}", err=True)
    return placement.machine


@contextlib.contextmanager
def _user_errors(source: Path) -> Iterator[None]:
    """Map the library's input errors to one line and exit status 2; Ctrl-C to 130."""
    from minimill.gcode import GCodeError

    try:
        yield
    except GCodeError as e:
        where = e.source if e.source != "<string>" else source
        _fail(f"{where}:{e.line}:{e.col}: error: {e.message}")
    except ConfigError as e:
        _fail(f"error: {e}")
    except FileNotFoundError as e:
        _fail(f"{source}: error: {e.strerror}")
    except IsADirectoryError:
        _fail(f"{source}: error: is a directory")
    except KeyboardInterrupt:
        typer.echo("minimill: interrupted", err=True)
        raise typer.Exit(130) from None
    except ValueError as e:
        line = getattr(e, "line", None)
        if line is not None:
            _fail(f"{source}:{line}:{getattr(e, 'col', 1) or 1}: error: {e}")
        # Any other input the checks let through and the core refused: still one line.
        _fail(f"{source}: error: {e}")


@contextlib.contextmanager
def _progress_bar(enabled: bool) -> Iterator[Callable[[float], None] | None]:
    """A progress callback that shows a bar on stderr once a job has taken 1 s."""
    if not enabled:
        yield None
        return
    from rich.console import Console

    started = time.monotonic()
    console = Console(stderr=True)
    if not (console.is_terminal or console.is_jupyter):
        # stderr is a pipe or a file: rich's live display draws nothing there, and what a
        # bar started after 1 s leaves is the one empty line its stop prints on a console
        # that is not interactive. That line alone, without importing rich.progress and
        # starting its refresh thread (≈ 6.5 ms of the CLI's time).
        shown = False

        def note(fraction: float) -> None:
            nonlocal shown
            shown = shown or time.monotonic() - started >= 1.0

        try:
            yield note
        finally:
            if shown and not console.is_interactive:
                console.print()
        return
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TimeRemainingColumn

    bar = Progress("simulating", BarColumn(), TaskProgressColumn(), TimeRemainingColumn(),
                   console=console, transient=True)
    task: list[Any] = []

    def update(fraction: float) -> None:
        if not task:
            if time.monotonic() - started < 1.0:
                return
            bar.start()
            task.append(bar.add_task("job", total=1.0))
        bar.update(task[0], completed=fraction)

    try:
        yield update
    finally:
        if task:
            bar.stop()


@app.command("report")
def report_cmd(
    run: Path = typer.Argument(..., help="A run folder written by `simulate --out`."),
    plots: bool = typer.Option(True, "--plots/--no-plots", help="Also rewrite the PNG plots."),
) -> None:
    """Rebuild report.html (and the PNG plots) of a saved run, without simulating again."""
    from minimill import run_folder

    try:
        written = run_folder.rebuild(run, plots=plots)
    except run_folder.RunFolderError as e:
        _fail(f"error: {e}")
    except KeyboardInterrupt:
        typer.echo("minimill: interrupted", err=True)
        raise typer.Exit(130) from None
    typer.echo(f"wrote {run}/: {', '.join(w.name for w in written)}")


@app.command("compare")
def compare_cmd(
    run_a: Path = typer.Argument(..., help="Run folder A (`simulate --out`)."),
    run_b: Path = typer.Argument(..., help="Run folder B."),
    html_out: Path | None = typer.Option(None, "--html", help="Also write the comparison as a "
                                         "page (table and overlaid plots) to this file."),
    as_json: bool = typer.Option(False, "--json", help="Print only the figures as JSON."),
    differences: bool = typer.Option(False, "--differences", help="Only the figures that differ."),
) -> None:
    """Two runs side by side: every report figure, B − A and the relative change."""
    from minimill import compare as cmp
    from minimill import run_folder
    from minimill.files import write_text

    check_out_file(html_out, "--html")
    try:
        c = cmp.compare(run_folder.load(run_a), run_folder.load(run_b))
    except run_folder.RunFolderError as e:
        _fail(f"error: {e}")
    if html_out is not None:
        with _writing(html_out):
            write_text(html_out, cmp.render_html(c))
    if as_json:
        typer.echo(c.to_json(), nl=False)
        return
    cmp.render_text(c, only_differences=differences)
    if html_out is not None:
        typer.echo(f"wrote {html_out}")


#: The most frequencies of `bode --json`'s table.
_BODE_POINTS_MAX = 10_000


@app.command("bode")
def bode_cmd(
    axis: str = typer.Option("x", "--axis", "-a", help="Axis: x, y or z."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the Bode plots to this PNG."),
    as_json: bool = typer.Option(False, "--json", help="Print only JSON (metrics and the "
                                 "response table) on stdout."),
    points: int = typer.Option(60, "--points", help="Frequencies in the --json table (log-spaced)."),
) -> None:
    """Frequency response of an axis: plant, loop with its discrete PID, margins, modes."""
    import json

    import numpy as np

    from minimill.linear import bode

    check_out_file(plot, "--plot")
    m = load_machine(machine, preset)
    if axis not in ("x", "y", "z"):
        _fail(f"error: --axis: must be x, y or z, got {axis!r}")
    if not 2 <= points <= _BODE_POINTS_MAX:
        # 10 000 take ≈ 2 s; 10⁸ ran for minutes without an end
        _fail(f"error: --points: must be in [2, {_BODE_POINTS_MAX}], got {points}")
    try:
        result = bode(m, axis)
        table = bode(m, axis, np.geomspace(1.0, 2.0 * m.servo_rate_hz, points)).table()
    except ValueError as e:
        _fail(f"error: {e}")
    if plot is not None:
        with _writing(plot):
            save_figure(result.plot(), plot)
    if as_json:
        typer.echo(json.dumps({**result.info, "response": table}, indent=2, allow_nan=False))
        return
    i = result.info
    typer.echo(f"axis {axis} ({m.name}), {i['controller']}, servo {m.servo_rate_hz:g} Hz, "
               f"encoder on the {i['feedback']}")
    bad = i["unstable_loop"]
    typer.echo(f"  closed loop:    {'stable' if i['stable'] else 'UNSTABLE'}"
               + ("" if bad is None else f": the {bad['loop']} loop, a closed-loop pole at "
                  f"|z| = {bad['pole_abs']:.3g}"))
    # The PID has one loop; the cascade each of its loops (each broken at its own input,
    # inner to outer). An unstable loop has no margins, and neither has a loop around it
    # (the outer loops and the actuator's, whose break sees the unstable pole inside; the
    # PID's own margins read -47 deg / +20 dB at kp 1e6): none is printed as if it meant
    # something, nor the bandwidth of an unstable closed loop. The inner loops keep theirs.
    unstable = not i["stable"]
    loops = {"": i} if i["controller"] == "pid" else i["loops"]
    order = list(loops)
    worst = (order.index(bad["loop"]) if bad is not None and bad["loop"] in loops
             else 0 if unstable and i["controller"] == "pid" else None)
    for k, (name, lm) in enumerate(loops.items()):
        pm, gm = lm["phase_margin_deg"], lm["gain_margin_db"]
        pm_txt = "inf" if pm is None else f"{pm:.1f} deg at {lm['gain_crossover_hz']:.1f} Hz"
        gm_txt = "inf" if gm is None else f"{gm:.1f} dB at {lm['phase_crossover_hz']:.1f} Hz"
        label = f"{(name + ' loop') if name else 'margins'}:"
        if k == worst:
            typer.echo(f"  {label:<15} UNSTABLE (margins of an unstable loop mean nothing)")
            continue
        if unstable and (worst is None or k > worst):
            typer.echo(f"  {label:<15} not judged: it closes around the unstable loop")
            continue
        if not name:
            typer.echo(f"  phase margin:   {pm_txt}")
            typer.echo(f"  gain margin:    {gm_txt}")
        else:
            typer.echo(f"  {label:<15} phase margin {pm_txt}, gain margin {gm_txt}")
    if bad is not None:
        from minimill.linear import unstable_loop_text

        typer.echo("  " + _named(unstable_loop_text(axis, i["controller"], bad["loop"],
                                                    bad["pole_abs"]), machine))
    if i["tracking_bandwidth_hz"] is not None and not unstable:
        typer.echo(f"  bandwidth:      {i['tracking_bandwidth_hz']:.1f} Hz (-3 dB, reference to sled)")
    for md in i["modes"]:
        typer.echo(f"  {md['name'] + ' mode:':<15} {md['frequency_hz']:.1f} Hz, damping {md['damping']:.3f}")
    typer.echo(f"  (two-inertia closed form, rigid nut: {i['coupling_resonance_closed_form_hz']:.1f} Hz)")
    if plot is not None:
        typer.echo(f"wrote {plot}")


#: The longest step response `minimill step` simulates, servo ticks (400 s at 5 kHz: every
#: signal of it in memory is ≈ 0.2 GB).
_STEP_TICKS_MAX = 2_000_000


@app.command("step")
def step_cmd(
    axis: str = typer.Option("x", "--axis", "-a", help="Axis: x, y or z."),
    distance_mm: float = typer.Option(1.0, "--distance-mm", help="Step size, mm."),
    duration_s: float = typer.Option(3.0, "--duration-s", help="Simulated time, s."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    as_json: bool = typer.Option(False, "--json", help="Print only the metrics as JSON (SI units)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write position/voltage/current plots to this PNG."),
) -> None:
    """Closed-loop step response of one axis: rise, settling, overshoot, steady-state error."""
    import json
    import math

    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from minimill.dynamics import step_response

    check_out_file(plot, "--plot")
    m = load_machine(machine, preset)
    # One sample of every signal per servo tick: 1e7 s asked for 373 GiB and a MemoryError.
    if duration_s * m.servo_rate_hz > _STEP_TICKS_MAX:
        _fail(f"error: --duration-s: {duration_s:g} s is {duration_s * m.servo_rate_hz:.3g} servo "
              f"ticks at {m.servo_rate_hz:g} Hz; at most {_STEP_TICKS_MAX / m.servo_rate_hz:g} s "
              "(a step settles within a second or so)")
    try:
        s = step_response(m, axis, distance_mm / 1000.0, duration_s)
    except ValueError as e:
        _fail(f"error: {e}")
    if plot is not None:
        with _writing(plot):
            save_figure(s.plot(), plot, dpi=120)
    info = {k: (v if math.isfinite(v) else None) for k, v in s.info.items()}
    from minimill.linear import loop_warnings

    # A step of an unstable loop is a limit cycle, whose "settling" figures describe nothing:
    # said on stderr, and exit 1 (the metrics are still printed, for the record).
    unstable = loop_warnings(m, axis)
    for text in unstable:
        typer.echo(f"warning: {_named(text, machine)}", err=True)
    peak_a = float(abs(s.current).max())
    demag_a = float(m.axis_dict(axis)["motor"]["demagnetization_current_a"])
    if peak_a > demag_a:
        # What a job calls a current_limit fault; a step is no job, but the figure is the same.
        typer.echo(f"warning: the peak current {peak_a:.3g} A passes axes.{axis}.motor."
                   f"demagnetization_current_a = {demag_a:g} A: this step would demagnetize the "
                   f"motor (lower axes.{axis}.controller.current_limit_a, or the gains)", err=True)
    # How long the drive held at its current limit (a job's current_limited_fraction): a
    # figure of the step, not a warning, as a large step is meant to run into it.
    limited_s = int(s.current_limited.sum()) / m.servo_rate_hz
    limit_a = float(m.axis_dict(axis)["controller"]["current_limit_a"])
    if info["RiseTime"] is None:
        final = info["SteadyStateValue"]
        reached = "" if final is None else f" (it ends at {final * 1e3:.4g} mm)"
        typer.echo(f"warning: the axis did not reach 90 % of the {distance_mm:g} mm step in "
                   f"{duration_s:g} s{reached}: no rise, settling or overshoot to measure",
                   err=True)
    if as_json:
        out = {"axis": axis, "machine": m.name, "distance_m": s.distance, "duration_s": duration_s,
               "servo_rate_hz": m.servo_rate_hz, **info,
               "OvershootOfTarget": s.overshoot_of_target,
               "PeakCurrent": peak_a, "PeakVoltage": float(abs(s.voltage).max()),
               "CurrentLimitedTime": limited_s, "CurrentLimit": limit_a,
               "unstable": bool(unstable)}
        typer.echo(json.dumps(out, indent=2, allow_nan=False))
        if unstable:
            raise typer.Exit(1)
        return
    console = Console()
    console.print(f"{distance_mm:g} mm step, axis {axis}, {escape(m.name)} machine, "
                  f"servo {m.servo_rate_hz:g} Hz, "
                  f"{duration_s:g} s simulated")
    table = Table()
    table.add_column("metric")
    table.add_column("value", justify="right")
    mm = 1e3

    def row(name: str, value: float | None, scale: float, unit: str, fmt: str) -> None:
        table.add_row(name, "—" if value is None else f"{value * scale:{fmt}} {unit}")

    row("rise time (10→90 %)", info["RiseTime"], 1e3, "ms", ".2f")
    row("settling time (2 %)", info["SettlingTime"], 1e3, "ms", ".2f")
    row("overshoot (of final value)", info["Overshoot"], 1.0, "%", ".3f")
    row("overshoot (of target)", s.overshoot_of_target, 1.0, "%", ".3f")
    row("undershoot", info["Undershoot"], 1.0, "%", ".3f")
    row("peak", info["Peak"], mm, "mm", ".5f")
    row("peak time", info["PeakTime"], 1e3, "ms", ".2f")
    row("settling min / max", info["SettlingMin"], mm, "mm", ".5f")
    row("", info["SettlingMax"], mm, "mm", ".5f")
    row("final value", info["SteadyStateValue"], mm, "mm", ".5f")
    row("steady-state error", info["SteadyStateError"], 1e6, "µm", ".2f")
    row("peak current", peak_a, 1.0, "A", ".2f")
    row("peak voltage", float(abs(s.voltage).max()), 1.0, "V", ".2f")
    table.add_row(f"current-limited (±{limit_a:g} A)", f"{limited_s * 1e3:.2f} ms")
    console.print(table)
    if plot is not None:
        typer.echo(f"wrote {plot}")
    if unstable:
        raise typer.Exit(1)


@app.command("sweep")
def sweep_cmd(
    spec: Path = typer.Argument(..., help="Sweep spec (YAML; see minimill.sweep)."),
    out: Path = typer.Option(Path("out/sweep"), "--out", "-o", help="Directory for sweep.csv "
                             "and sweep.png."),
    workers: int | None = typer.Option(None, "--workers", "-j", help="Local processes "
                                       "(default: all cores; 1 = in this process)."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Run on a Dask cluster: "
                                         "tcp://HOST:PORT of its scheduler."),
    as_json: bool = typer.Option(False, "--json", help="Print only the summary as JSON."),
) -> None:
    """Grid or Monte-Carlo study over config values, on a step or a job: one CSV + plots."""
    import json

    from minimill.sweep import SweepSpec, run_sweep

    if scheduler is not None:
        require_extra("distributed", "dask", "--scheduler")
    if out.exists() and not out.is_dir():
        _fail(f"{out}: error: --out: is a file; give a folder (sweep.csv and sweep.png go in it)")
    check_out_file(out / "sweep.csv", "--out")
    if workers is not None and workers < 1:
        _fail(f"error: --workers: must be >= 1, got {workers}")
    if scheduler is not None and workers is not None:
        _fail("error: give either --workers or --scheduler, not both")
    try:
        s = SweepSpec.from_yaml(spec)
    except ConfigError as e:
        _fail(f"error: {e}")
    try:
        # a target job's G-code error is FILE:LINE:COL of that program, as `simulate` says it
        with _user_errors(spec):
            result = run_sweep(s, workers=workers, scheduler=scheduler)
    except OSError as e:
        if scheduler is None:
            raise
        _fail(f"error: --scheduler {scheduler}: {e}")
    with _writing(out):
        out.mkdir(parents=True, exist_ok=True)
        result.to_csv(out / "sweep.csv")
        save_figure(result.plot(), out / "sweep.png")
    if as_json:
        typer.echo(json.dumps({"runs": len(result.rows), "csv": str(out / "sweep.csv"),
                               "summary": result.summary}, indent=2))
        return
    typer.echo(f"{len(result.rows)} runs ({s.mode}, {s.target['kind']}) -> {out / 'sweep.csv'}, "
               f"{out / 'sweep.png'}")
    for name, st in result.summary.items():
        typer.echo(f"  {name:<40} min {st['min']:<12.4g} mean {st['mean']:<12.4g} max {st['max']:.4g}")


@app.command("tune")
def tune_cmd(
    axis: str = typer.Option("x", "--axis", "-a", help="Axis: x, y or z."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    target: list[str] = typer.Option([], "--target", "-t", help="NAME=VALUE, repeatable: "  # noqa: B006
                                     "phase_margin_deg, gain_margin_db, overshoot_pct, step_m, "
                                     "feed_mm_min, move_mm, force_n, volts_per_count, "
                                     "amps_per_count."),
    out: Path | None = typer.Option(None, "--out", "-o", help="Write the tuned machine (YAML)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write before/after plots to this PNG."),
    relay: bool = typer.Option(True, "--relay/--no-relay", help="Also run the relay-feedback "
                               "(at_pid) method for comparison."),
    max_evaluations: int = typer.Option(160, "--max-evaluations", help="Simulations the optimiser may run."),
    as_json: bool = typer.Option(False, "--json", help="Print only the before/after report as JSON."),
) -> None:
    """Tune an axis's controller (PID or cascade) for targets (margins of every loop,
    overshoot, saturation, following error)."""
    import dataclasses
    import json

    from minimill.files import write_text
    from minimill.tuning import Targets, tune

    require_extra("scipy.optimize", "tune", "minimill tune")
    if max_evaluations < 1:  # the optimiser's own error was "min() arg is an empty sequence"
        _fail(f"error: --max-evaluations: must be >= 1, got {max_evaluations}")
    check_out_file(out, "--out")
    check_out_file(plot, "--plot")
    m = load_machine(machine, preset)
    if axis not in ("x", "y", "z"):
        _fail(f"error: --axis: must be x, y or z, got {axis!r}")
    fields = {f.name for f in dataclasses.fields(Targets)}
    given: dict[str, float] = {}
    for t in target:
        name, _, value = t.partition("=")
        if name not in fields:
            _fail(f"error: --target {t}: unknown target; choose from {', '.join(sorted(fields))}")
        try:
            given[name] = float(value)
        except ValueError:
            _fail(f"error: --target {t}: value must be a number")
    from minimill.linear import AxisModel, unstable_loop_text

    model = AxisModel.of(m, axis)
    bad = model.unstable_loop()
    if bad is not None and bad[0] == "current":
        # tune keeps the current loop's pole-zero design: it cannot mend that loop.
        text = (f"{_named(unstable_loop_text(axis, model.law, *bad), machine)}; tune keeps "
                "the current loop's design, so design the gains first and tune the designed "
                "file")
        if as_json:
            typer.echo(json.dumps({"axis": axis, "refused": text, "unstable_loop":
                                   {"loop": bad[0], "pole_abs": bad[1]}}))
        typer.echo(f"error: {text}", err=True)
        raise typer.Exit(1)
    try:
        result = tune(m, axis, Targets(**given), relay=relay, max_evaluations=max_evaluations)
    except ValueError as e:
        _fail(f"error: {e}")
    if out is not None:
        # The tuned gains' comments say where they come from, not the default's formulas.
        before = result.report["before"]["gains"]
        notes = {f"axes.{axis}.controller.{g}": (
            f"tuned by `minimill tune --axis {axis}` for its targets (was {before[g]:.6g})")
            for g, v in result.report["after"]["gains"].items() if before.get(g) != v}
        with _writing(out):
            write_text(out, result.machine.to_yaml(notes=notes))
    if plot is not None:
        with _writing(plot):
            save_figure(result.plot(), plot)
    rep = result.report
    if as_json:
        typer.echo(json.dumps(rep, indent=2, allow_nan=False))
        return
    cols = [c for c in ("before", "after", "relay") if c in rep]
    typer.echo(f"axis {axis} ({rep['law']}): {rep['verdict']} ({rep['evaluations']} simulations)")
    units = {"kp": "V/m", "ki": "V/(m s)", "kd": "V s/m", "derivative_filter_hz": "Hz",
             "kp_pos": "1/s", "kv": "A/(m/s)", "kiv": "A/m"}
    after = rep["after"]
    # (label, path into an evaluation's dict): gains, per-loop margins (cascade), the figures
    rows: list[tuple[str, tuple[str, ...]]] = [
        (f"{g} [{units.get(g, '')}]", ("gains", g)) for g in after["gains"]]
    if rep["law"] != "pid":
        for fig, unit in (("phase_margin_deg", "PM [deg]"), ("gain_margin_db", "GM [dB]")):
            rows += [(f"{n} loop {unit}", ("loops", n, fig)) for n in after["loops"]]
    noise = ("A per encoder count", "amps_per_count") if rep["law"] != "pid" else \
        ("V per encoder count", "volts_per_count")
    rows += [("phase margin [deg]", ("phase_margin_deg",)), ("gain margin [dB]", ("gain_margin_db",)),
             ("step overshoot [%]", ("overshoot_pct",)),
             ("max following error [um]", ("max_following_error_um",)),
             ("peak voltage [V]", ("peak_voltage_v",)), (noise[0], (noise[1],)),
             ("saturated", ("saturated",))]

    def get(e: dict[str, Any], path: tuple[str, ...]) -> Any:
        for key in path:
            e = e[key]
        return e

    def cell(v: float | None) -> str:
        return f"{'inf' if v is None else format(float(v), '.4g'):>14}"

    typer.echo(f"  {'':<26}" + "".join(f"{c:>14}" for c in cols))
    for label, keys in rows:
        typer.echo(f"  {label:<26}" + "".join(cell(get(rep[c], keys)) for c in cols))
    if "relay_note" in rep:
        typer.echo(f"relay: {rep['relay_note']}")
    for path in (out, plot):
        if path is not None:
            typer.echo(f"wrote {path}")


@app.command("gcode")
def gcode_cmd(
    program: Path = typer.Argument(..., help="G-code program (.nc, .ngc)."),
    as_json: bool = typer.Option(False, "--json", help="Print the moves as JSON on stdout."),
    units: str | None = typer.Option(None, "--units", help=_UNITS_HELP),
    tool_table: Path | None = typer.Option(None, "--tool-table", help=_TOOL_TABLE_HELP),
    subroutine_path: list[Path] = typer.Option([], "--subroutine-path", help=_SUB_PATH_HELP),  # noqa: B006
    spindle_rpm: float | None = typer.Option(None, "--spindle-rpm", metavar="RPM",
                                             help=_SPINDLE_HELP),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file: its "
                                        "G54 and home (without it: G54 = 0, start at 0)."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    work_offset: str | None = typer.Option(None, "--work-offset", help="G54 as X,Y,Z (mm)."),
    fit: bool = typer.Option(False, "--fit", help="Centre the program in the machine's travel."),
    extents: bool = typer.Option(False, "--extents", help="Print the program's bounding box in "
                                 "work and machine coordinates instead of the moves."),
) -> None:
    """Interpret a G-code program and print its moves (mm, machine coordinates)."""
    import dataclasses
    import json

    from minimill.gcode import parse_gcode_file
    from minimill.placement import Frame, parse_options, place

    options = _gcode_options(units, tool_table, subroutine_path, spindle_rpm)
    on_machine = (machine is not None or preset is not None or work_offset is not None or fit
                  or extents)
    m = None
    if on_machine:
        m = _placed(program, load_machine(machine, preset), work_offset, fit, quiet=as_json,
                    gcode_options=options, stock_note=False)
        options = {**parse_options(m), **options}
    with _user_errors(program):
        if extents:
            assert m is not None
            ext = place(program, m, extents=True, gcode_options=options).extents
            assert ext is not None
            box = {"source": str(program), **ext.to_dict(m.work_offset_mm)}
            if as_json:
                typer.echo(json.dumps(box))
                return
            _print_extents(box, Frame.from_machine(m))
            return
        result = parse_gcode_file(program, **options)
    if as_json:
        moves = [dataclasses.asdict(move) for move in result.moves]
        typer.echo(json.dumps({
            "source": str(program), "moves": moves, "messages": result.messages,
            "warnings": result.warnings,
            "events": [dataclasses.asdict(e) for e in result.events],
            "tools": {str(k): dataclasses.asdict(t) for k, t in result.tools.items()},
        }))
        return
    for warning in result.warnings:
        typer.echo(f"warning: {warning}", err=True)
    for move in result.moves:
        x, y, z = move.end
        text = f"{move.line:6d} {move.kind:8s} X{x:.4f} Y{y:.4f} Z{z:.4f}"
        if move.center is not None:
            cx, cy, cz = move.center
            text += f" C({cx:.4f}, {cy:.4f}, {cz:.4f}) turns={move.turns}"
        if move.feed_mm_min is not None:
            text += f" F{move.feed_mm_min:g}"
        if move.kind == "dwell":
            text += f" {move.dwell_s:g} s"
        typer.echo(text)
    for event in result.events:
        detail = f" ({event.detail})" if event.detail else ""
        typer.echo(f"{event.line:6d} event    {event.code} {event.kind}{detail}")


def _print_extents(box: dict[str, Any], frame: Any) -> None:
    """The ``gcode --extents`` table: per axis, work and machine extents and the travel."""
    x, y, z = box["work_offset_mm"]
    typer.echo(f"{box['source']}: work offset (G54) {x:g}, {y:g}, {z:g} mm")
    typer.echo(f"{'axis':4s} {'work mm':>22s} {'machine mm':>22s} {'travel mm':>20s}  cutting (work) mm")
    for i, a in enumerate("xyz"):
        def span(v: list[float] | None) -> str:
            return "-" if v is None else f"{v[0]:.3f} .. {v[1]:.3f}"
        travel = f"{frame.min_mm[i]:g} .. {frame.max_mm[i]:g}"
        typer.echo(f"{a.upper():4s} {span(box['work_mm'][a]):>22s} {span(box['machine_mm'][a]):>22s} "
                   f"{travel:>20s}  {span(box['cutting_mm'][a])}")


@app.command("lobes")
def lobes_cmd(
    config: Path | None = typer.Option(None, "--config", "-c", help="Lobe study YAML (tool, material, "
                                       "cut, mode); default: the 1-DOF benchmark. --default-config prints one."),
    rpm: str | None = typer.Option(None, "--rpm", help="Speed grid START:STOP:STEP, rpm "
                                   "(default 5000:25000:200; with --machine/--preset it stops "
                                   "at the spindle's rated speed)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the lobe diagram as a PNG."),
    as_json: bool = typer.Option(False, "--json", help="Print only JSON on stdout."),
    verify: int = typer.Option(8, "--verify", help="Speeds with time-domain verdict markers at "
                               "0.8x and 1.2x the boundary (0: none)."),
    steps: int = typer.Option(40, "--steps", help="Semi-discretization steps per tooth period's cut "
                              "and per vibration period."),
    default_config: bool = typer.Option(False, "--default-config", help="Print the default lobe "
                                        "configuration (commented YAML) and exit."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML: its tool, "
                                        "material and tool mode (axes.x|y.compliance)."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    material: str | None = typer.Option(None, "--material", metavar="NAME", help=(
        f"Work material preset ({', '.join(MATERIAL_PRESETS)}): its K_T and K_R replace the "
        "machine's, or the --config file's (docs/cutting.md, \"Work materials\").")),
    tool_table: Path | None = typer.Option(None, "--tool-table", help="LinuxCNC tool table "
                                           "(.tbl, mm), as `simulate` takes it: the table of --tool."),
    tool: int | None = typer.Option(None, "--tool", metavar="N", help="The lobes of tool N of "
                                    "--tool-table (without it: of the machine file's tools:) on "
                                    "the machine, as `simulate` cuts with it: its diameter, "
                                    "teeth, stick-out and the machine tool's mode scaled to it."),
    program: Path | None = typer.Option(None, "--program", metavar="FILE", help="With --tool "
                                        "N: tool N as the G-code program FILE declares it in "
                                        "its comments (Fusion's header, Carbide Create's "
                                        "TOOL/MILL, ...), as `simulate` reads it without a "
                                        "table."),
    axis: str = typer.Option("x", "--axis", help="x or y: the axis whose compliance values are "
                             "the tool mode when neither X nor Y carries one (compliance.model: "
                             "modal decides)."),
    immersion: float | None = typer.Option(None, "--immersion", help="Radial immersion a_e/D, "
                                           "in (0, 1] (default 1 with --machine/--preset; "
                                           "over a --config file's cut.radial_immersion)."),
    milling: str | None = typer.Option(None, "--milling", help="down or up (default down "
                                       "with --machine/--preset; over a --config file's "
                                       "cut.milling)."),
    feed_per_tooth: float | None = typer.Option(None, "--feed-per-tooth", metavar="MM",
                                                help="Feed per tooth f_z, mm: with the "
                                                "material's edge coefficients, the lobes carry "
                                                "the edge force's end-of-cut pulse (docs/"
                                                "cutting.md, \"The edge force in the lobes\"; "
                                                "default: left out)."),
) -> None:
    """Stability lobes (critical axial depth over spindle speed) of the configured tool mode.

    With --machine or --preset: the machine's own tool, material and mode; with --tool N,
    tool N of its table. With --config: a lobe study file. With neither: the 1-DOF milling
    benchmark of the literature. --material sets the work material of a machine or a --config
    file; alone, it draws the default machine's tool in that material."""
    import json

    import numpy as np

    from minimill import chatter

    if default_config:
        typer.echo(chatter.DEFAULT_CONFIG_YAML, nl=False)
        return
    if config is not None and (machine is not None or preset is not None):
        _fail("error: give either --config or --machine/--preset, not both (a lobe-study "
              "file describes its own tool and mode)")
    if config is not None and tool is not None:
        _fail("error: --tool is a tool of the machine's table (--machine/--preset, or the "
              "default machine), not of a --config lobe-study file (it describes its own tool)")
    if tool_table is not None and tool is None:
        _fail(f"{tool_table}: error: --tool-table: give --tool N, the tool whose lobes to draw")
    if program is not None and tool is None:
        _fail(f"{program}: error: --program: give --tool N, the tool whose lobes to draw")
    if program is not None and tool_table is not None:
        _fail("error: give --tool-table or --program, not both (a table decides for itself, as "
              "in `simulate`)")
    check_out_file(plot, "--plot")
    if axis not in ("x", "y"):  # Z never carries the tool's mode (axes.z.compliance)
        _fail(f"error: --axis: must be x or y, got {axis!r}")
    if verify < 0:
        _fail(f"error: --verify: must be >= 0 (0: no time-domain verdicts), got {verify}")
    try:
        if config is None and (machine is not None or preset is not None or material is not None
                               or tool is not None):
            the_machine = load_machine(machine, preset, material)
            entry = (None if tool is None else _program_tool(tool, program, the_machine)
                     if program else _table_tool(tool, tool_table, the_machine))
            cfg = chatter.LobeConfig.from_machine(the_machine, axis, tool=entry)
            if rpm is None:
                # No faster than the machine's spindle runs (spindle.rated_speed_rpm, the top
                # of a desktop spindle's 400 Hz VFD): a lobe it cannot reach is no advice.
                top = min(25000.0, float(the_machine.to_dict()["spindle"]["rated_speed_rpm"]))
                rpm = f"5000:{max(top, 5200.0):g}:200"
        else:
            cfg = chatter.LobeConfig.from_yaml(config) if config else chatter.LobeConfig.default()
            if material is not None:  # over the file's own (a preset name, as elsewhere)
                try:
                    cfg = cfg.with_material(material)
                except chatter.LobeConfigError as e:
                    _fail(f"error: --material {material}: {str(e).removeprefix('material: ')}")
    except ValueError as e:
        # a YAML syntax error where it is, as a G-code error is; else the file and key path
        if isinstance(e, chatter.LobeConfigError) and e.line is not None:
            _fail(f"{config}:{e.line}:{e.col}: error: {e.detail}")
        _fail(f"error: {e}")
    try:
        fz = None if feed_per_tooth is None else feed_per_tooth * 1e-3
        cfg = cfg.with_cut(radial_immersion=immersion, milling=milling, feed_per_tooth_m=fz)
    except ValueError as e:
        key, _, rest = str(e).partition(": ")
        if key == "feed_per_tooth_m":  # the option is in mm
            _fail(f"error: --feed-per-tooth: must be finite and >= 0, got {feed_per_tooth:g}")
        _fail(f"error: --{'immersion' if key == 'radial_immersion' else key}: {rest}")
    try:
        grid = chatter.parse_rpm_range(rpm or "5000:25000:200")
    except ValueError as e:
        _fail(f"error: --{e}")  # "rpm: ..."
    try:
        diagram = chatter.lobes(cfg.modal, cfg.cut, grid, steps=steps, modal_y=cfg.modal_y)
        # The time-domain verdicts integrate the 1-DOF model without process damping: on a
        # 2-DOF diagram or a cut with process damping they are not run, and the output says so.
        two_dof_skip = bool(verify) and cfg.modal_y is not None
        damped_skip = bool(verify) and not two_dof_skip and cfg.cut.process_damping_n_per_m > 0
        if two_dof_skip or damped_skip:
            verify = 0
        if verify:
            diagram.add_verdicts(n_speeds=verify)
    except ValueError as e:
        # the core's bound on --steps ("steps: must be in [4, 5000]"), named as the option
        _fail(f"error: --{e}" if str(e).startswith("steps:") else f"error: {e}")
    if plot is not None:
        with _writing(plot):
            save_figure(diagram.plot(), plot, dpi=120, bbox_inches="tight")
    data = diagram.to_dict()
    data["model"]["tool_diameter_m"] = cfg.diameter_m
    data["model"]["material"] = cfg.material
    data["model"]["tool"] = cfg.tool or None
    # null when no verdict was run: agreement of no verdicts is not a claim
    data["verdicts_agree"] = diagram.markers_agree() if verify else None
    if as_json:
        typer.echo(json.dumps(data))
        return
    c = cfg.cut
    lo_rpm, lo_depth = diagram.minimum()
    typer.echo(f"{c.teeth} teeth, a/D = {c.radial_immersion:g} ({c.radial_immersion * cfg.diameter_m * 1e3:.2f} mm "
               f"of a {cfg.diameter_m * 1e3:.2f} mm cutter), {c.milling} milling; {cfg.mode_text()}"
               + (f"; process damping C = {c.process_damping_n_per_m:g} N/m"
                  if c.process_damping_n_per_m > 0 else ""))
    if cfg.tool:
        typer.echo(f"tool {cfg.tool}")
    typer.echo(cfg.material_text())
    if c.has_edge_force:
        typer.echo(f"edge force at {c.feed_per_tooth_m * 1e3:g} mm a tooth: K_TE "
                   f"{c.edge_kte_n_per_m * 1e-3:g}, K_RE {c.edge_kre_n_per_m * 1e-3:g} N/mm, its "
                   "pulse where the chip is zero in the lobes"
                   + (" (none on a mode in X alone: the chip's normal there is along Y)"
                      if cfg.axes == "x" else ""))
    elif c.edge_kte_n_per_m > 0 or c.edge_kre_n_per_m > 0:
        typer.echo("edge force left out: give --feed-per-tooth for its end-of-cut pulse "
                   "(docs/cutting.md, \"The edge force in the lobes\")")
    elif c.feed_per_tooth_m > 0:
        typer.echo("--feed-per-tooth changes nothing here: the material has no edge "
                   "coefficients (a machine's or --material's have; in a lobe-study file: "
                   "material.edge_kte_n_per_m, edge_kre_n_per_m)")
    typer.echo(f"lowest critical depth {lo_depth * 1e3:.3f} mm at {lo_rpm:.0f} rpm; "
               f"{data['crossing'].count('flip')} of {len(grid)} speeds lose stability by a flip")
    typer.echo("     rpm   depth mm  crossing  chatter Hz")
    for i in sorted(set(np.linspace(0, len(grid) - 1, min(len(grid), 21)).round().astype(int))):
        d = data["critical_depth_mm"][i]
        text = f"{d:10.3f}" if d is not None else "   > limit"
        typer.echo(f"{grid[i]:8.0f} {text}  {data['crossing'][i]:8s}  {data['chatter_freq_hz'][i]:10.1f}")
    if verify:
        ok = "agree" if data["verdicts_agree"] else "DISAGREE"
        typer.echo(f"time-domain verdicts at {len(diagram.marker_rpm)} points: {ok} with the boundary")
    elif two_dof_skip:
        typer.echo("time-domain verdicts: not run (they integrate the 1-DOF model; the 2-DOF check is "
                   "`minimill simulate` of a cut on this machine)")
    elif damped_skip:
        typer.echo("time-domain verdicts: not run (they have no process damping, "
                   "material.process_damping_n_per_m; the check is `minimill simulate` of a cut)")
    if plot is not None:
        typer.echo(f"wrote {plot}")


@app.command("frf")
def frf_cmd(
    frf_x: Path = typer.Argument(..., metavar="TAP_X", help="Measured receptance in X (the "
                                 "feed): a text file of frequency Hz, real, imaginary (or "
                                 "magnitude, phase) per line."),
    frf_y: Path | None = typer.Argument(None, metavar="[TAP_Y]", help="Measured receptance in Y "
                                        "(without it: Y rigid)."),
    units: str | None = typer.Option(None, "--units", help="The files' receptance unit: m/N, "
                                     "mm/N, um/N, nm/N or in/lbf (default: the unit their header "
                                     "names, e.g. 'Real (mm/N)', else m/N)."),
    columns: str | None = typer.Option(None, "--columns", help="What the columns after the "
                                       "frequency hold: re-im (real, imaginary), mag-deg or "
                                       "mag-rad (magnitude, phase) (default: as their header "
                                       "names them, else re-im)."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML: its tool "
                                        "(teeth, diameter) and material set the cut."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    material: str | None = typer.Option(None, "--material", metavar="NAME", help=(
        f"Work material preset ({', '.join(MATERIAL_PRESETS)}).")),
    immersion: float = typer.Option(1.0, "--immersion", help="Radial immersion a_e/D, in (0, 1]."),
    milling: str = typer.Option("down", "--milling", help="down or up."),
    rpm: str | None = typer.Option(None, "--rpm", help="Speed grid START:STOP:STEP, rpm "
                                   "(default 5000 to the spindle's rated speed, step 100)."),
    modes: int = typer.Option(4, "--modes", help="Most modes fitted per receptance."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the lobe diagram as a PNG."),
    fit_plot: Path | None = typer.Option(None, "--fit-plot", help="Write the measured and fitted "
                                         "receptance of TAP_X as a PNG."),
    as_json: bool = typer.Option(False, "--json", help="Print only JSON on stdout."),
) -> None:
    """A tap test's receptances: their modes, the machine's tool mode, and the stability lobes
    straight from the measurement (zero-order solution, every measured mode in it).

    The fitted dominant mode of each file is printed as the machine file's
    axes.x|y.compliance keys, so that `simulate` and `lobes --machine` use the measured tool
    (docs/chatter.md, "Lobes from a tap test")."""
    import json
    import math

    import numpy as np

    from minimill import chatter, frf

    if units is not None and units not in frf.FRF_UNITS:
        _fail(f"error: --units: must be one of {', '.join(frf.FRF_UNITS)}, got {units!r}")
    if columns is not None and columns not in frf.FRF_COLUMNS:
        _fail(f"error: --columns: must be one of {', '.join(frf.FRF_COLUMNS)}, got {columns!r}")
    if modes < 1:
        _fail(f"error: --modes: must be >= 1, got {modes}")
    check_out_file(plot, "--plot")
    check_out_file(fit_plot, "--fit-plot")
    measured: dict[str, frf.MeasuredFrf] = {}
    fits: dict[str, frf.ModalFit] = {}
    for axis, path in (("x", frf_x), ("y", frf_y)):
        if path is None:
            continue
        try:
            measured[axis] = frf.read_frf(path, units, columns)
            fits[axis] = frf.fit_modes(measured[axis], modes)
        except frf.FrfFileError as e:
            where = e.path if e.line is None else f"{e.path}:{e.line}:{e.col or 1}"
            _fail(f"{where}: error: {e.detail}")
        except ValueError as e:
            _fail(f"error: {e}")
    try:
        the_machine = load_machine(machine, preset, material)
        cfg = chatter.LobeConfig.from_machine(the_machine, "x").with_cut(
            radial_immersion=immersion, milling=milling)
    except ValueError as e:
        key, _, rest = str(e).partition(": ")
        if key in ("radial_immersion", "milling"):
            _fail(f"error: --{'immersion' if key == 'radial_immersion' else key}: {rest}")
        _fail(f"error: {e}")
    if rpm is None:
        top = float(the_machine.to_dict()["spindle"]["rated_speed_rpm"])
        rpm = f"5000:{max(top, 5200.0):g}:100"
    try:
        grid = chatter.parse_rpm_range(rpm)
    except ValueError as e:
        _fail(f"error: --{e}")
    cut = cfg.cut
    left_out = cut.process_damping_n_per_m
    if left_out > 0:
        # The zero order has no process damping (the core refuses it): left out, and said.
        from dataclasses import replace

        cut = replace(cut, process_damping_n_per_m=0.0)
    try:
        diagram = frf.zoa_lobes(cut, grid, measured.get("x"), measured.get("y"))
    except ValueError as e:
        _fail(f"error: {e}")
    if plot is not None:
        with _writing(plot):
            save_figure(diagram.plot(), plot, dpi=120, bbox_inches="tight")
    if fit_plot is not None:
        with _writing(fit_plot):
            save_figure(fits["x"].plot(), fit_plot, dpi=120, bbox_inches="tight")
    keys = {f"axes.{a}.compliance": {"model": "modal",
                                     "stiffness_n_per_m": float(f"{f.dominant.stiffness_n_per_m:.4g}"),
                                     "damping_n_s_per_m": float(f"{f.dominant.damping_n_s_per_m:.4g}"),
                                     "mass_kg": float(f"{f.dominant.mass_kg:.4g}")}
            for a, f in fits.items()}
    notes = [f"{measured[a].source}: {n}" for a in fits for n in fits[a].notes]
    if left_out > 0:
        notes.append(f"the machine's process damping (material.process_damping_n_per_m = "
                     f"{left_out:g} N/m) is not in these lobes (the zero-order solution has "
                     "none), so they lie below the damped ones at low speed; `minimill lobes "
                     "--machine` with the keys above draws them with it")
    for m in measured.values():
        if m.conjugated:
            notes.append(f"{m.source}: its imaginary part is positive (the e^(-iwt) sign "
                         "convention): read as its conjugate")
    rpm_min, depth_min = diagram.minimum()
    if math.isfinite(depth_min):
        f_c = float(diagram.chatter_freq_hz[int(np.argmin(diagram.depth_m))])
        lo = max(float(m.freq_hz[0]) for m in measured.values())
        hi = min(float(m.freq_hz[-1]) for m in measured.values())
        if min(f_c - lo, hi - f_c) < 0.02 * (hi - lo):
            notes.append(f"the lowest boundary chatters at {f_c:.0f} Hz, at the edge of the "
                         f"measured band ({lo:.0f}–{hi:.0f} Hz): a mode outside it is not in "
                         "these lobes; measure wider")
    if immersion < 0.3:
        notes.append(f"a/D = {immersion:g}: the zero-order solution has no flip (period-doubling) "
                     "lobes, which a small radial immersion has; the fitted modes' lobes by "
                     "semi-discretization (`minimill lobes --machine` with the keys above) do")
    if as_json:
        typer.echo(json.dumps({"fits": {a: f.to_dict() for a, f in fits.items()},
                               "machine_keys": keys, "lobes": diagram.to_dict(),
                               "material": cfg.material, "notes": notes}))
        return
    for a, f in fits.items():
        m = measured[a]
        layout = "real, imaginary" if m.columns == "re-im" else f"magnitude, phase ({m.columns[4:]})"
        typer.echo(f"{m.source} ({a.upper()}): {len(m.freq_hz)} samples, "
                   f"{m.freq_hz[0]:g}–{m.freq_hz[-1]:g} Hz, {layout} in {m.units}; "
                   f"{len(f.modes)} mode"
                   f"{'s' if len(f.modes) > 1 else ''} rebuild it within "
                   f"{100 * f.rms_error:.1f} % RMS of its peak")
        for i, md in enumerate(f.modes, 1):
            typer.echo(f"  {i}: {md.freq_hz:8.1f} Hz  zeta {md.damping_ratio:.4f}  k "
                       f"{md.stiffness_n_per_m * 1e-6:.3g} N/µm  m {md.mass_kg * 1e3:.3g} g  "
                       f"peak {md.peak_compliance_m_per_n * 1e6:.3g} µm/N")
    typer.echo("the dominant modes as the machine's tool mode (a machine file's keys):")
    for k, v in keys.items():
        typer.echo(f"  {k}: {{model: modal, stiffness_n_per_m: {v['stiffness_n_per_m']:g}, "
                   f"damping_n_s_per_m: {v['damping_n_s_per_m']:g}, mass_kg: {v['mass_kg']:g}}}")
    if "y" not in fits:
        typer.echo("  (no TAP_Y: Y rigid in these lobes)")
    c = cut
    typer.echo(f"lobes from the measured receptance (zero-order solution, Altintas & Budak 1995): "
               f"{c.teeth} teeth, a/D = {c.radial_immersion:g}, {c.milling} milling; "
               f"{cfg.material_text()}")
    if math.isfinite(depth_min):
        typer.echo(f"lowest critical depth {depth_min * 1e3:.3f} mm at {rpm_min:.0f} rpm")
    else:
        typer.echo("no stability boundary at these speeds within the measured band")
    typer.echo("     rpm   depth mm  lobe  chatter Hz")
    for i in sorted(set(np.linspace(0, len(grid) - 1, min(len(grid), 21)).round().astype(int))):
        d = diagram.depth_m[i]
        if math.isfinite(d):
            typer.echo(f"{grid[i]:8.0f} {d * 1e3:10.3f} {diagram.lobe[i]:5d}  "
                       f"{diagram.chatter_freq_hz[i]:10.1f}")
        else:
            typer.echo(f"{grid[i]:8.0f}   > limit      -           -")
    for n in notes:
        typer.echo(f"note: {n}")
    for target in (plot, fit_plot):
        if target is not None:
            typer.echo(f"wrote {target}")


def _program_tool(number: int, program: Path, m: Machine) -> Any:
    """Entry ``number`` as G-code ``program`` declares it in its comments, as `simulate` reads
    it without a table (`minimill.gcode.tool_header.declared_tools`, and the program's own
    G10 L1 entries and Voxelizer operations its parse gives), which must give a diameter. The
    program is parsed first: an error in it is its line and column."""
    from minimill.gcode import parse_gcode_file
    from minimill.gcode.tool_header import declared_tools

    with _user_errors(program):
        parsed = parse_gcode_file(program, default_units=m.default_units)
        text = program.read_bytes().decode("utf-8", errors="replace")
    tools = {n: t for n, (t, _) in declared_tools(text, m.default_units).items()}
    tools.update(parsed.tools)
    listed = ", ".join(f"T{n}" for n in sorted(tools)) or "none"
    entry = tools.get(number)
    if entry is None or not entry.diameter_mm:
        _fail(f"{program}: error: --tool {number}: the program declares no T{number} with a "
              f"diameter (the tools it declares: {listed})")
    return entry


def _table_tool(number: int, tool_table: Path | None, m: Machine) -> Any:
    """Entry ``number`` of ``--tool-table`` (or of the machine file's ``tools:``), which must
    give a diameter: the cutter `simulate` cuts with (:func:`minimill.cutters.own_entry`)."""
    from minimill.gcode import read_tool_table_file

    if tool_table is not None:
        with _user_errors(tool_table):
            tools = read_tool_table_file(tool_table)
        where, key = f"{tool_table}: error: --tool {number}:", f"T{number}"
    else:
        tools, where, key = m.tools, f"error: --tool {number}:", f"tools.{number}"
    listed = ", ".join(f"T{n}" for n in sorted(tools)) or "none"
    if number == 0:
        _fail(f"{where} T0 is the empty spindle; give one of the table's tools ({listed})")
    entry = tools.get(number)
    if entry is None:
        more = ("" if tool_table is not None else
                " in the machine file; a LinuxCNC table's: --tool-table FILE.tbl")
        _fail(f"{where} no {key} (its tools: {listed}{more})")
    if not entry.diameter_mm:
        _fail(f"{where} {key} gives no diameter, so `simulate` cuts with the machine's tool "
              "there: give it one, or leave out --tool for the machine tool's lobes")
    return entry


@app.command("ballbar")
def ballbar_cmd(
    radius: float = typer.Option(10.0, "--radius", help="Circle radius, mm."),
    feed: float = typer.Option(1000.0, "--feed", help="Feed rate, mm/min."),
    plane: str = typer.Option("xy", "--plane", help="xy, xz or yz."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the polar plot as a PNG."),
    as_json: bool = typer.Option(False, "--json", help="Print only JSON on stdout."),
) -> None:
    """The ISO 230-4 circular (ballbar) test: CCW and CW circles with run-in and run-out,
    circularity, radius deviation, reversal spikes per quadrant, servo mismatch."""
    from minimill import ballbar

    check_out_file(plot, "--plot")
    m = load_machine(machine, preset)
    try:
        result = ballbar.ballbar(m, radius_mm=radius, feed_mm_min=feed, plane=plane.lower())
    except ValueError as e:
        _fail(f"error: {e}")
    if plot is not None:
        with _writing(plot):
            ballbar.save_plot(result, plot)
    if as_json:
        typer.echo(result.to_json(), nl=False)
        return
    p, q = result.axes
    typer.echo(f"ballbar {plane.upper()} R{radius:g} mm F{feed:g} mm/min on {m.name} "
               "(ISO 230-4 circular test, CCW then CW)")
    typer.echo(f"circularity (bidirectional, LSC centre) {result.circularity_um:8.3f} µm")
    typer.echo(f"radius deviation (mean - R)             {result.radius_deviation_um:+8.3f} µm")
    typer.echo(f"servo mismatch ({q} lags {p} by)           {result.servo_mismatch_ms:+8.3f} ms")
    typer.echo(f"largest reversal spike                  {result.reversal_spike_um:8.3f} µm")
    typer.echo("run  circ µm  quadrant spikes: at axis height µm / width °")
    for run in result.runs:
        spikes = "  ".join(f"{s['at_deg']:3.0f}° {s['axis']} {s['height_um']:+.2f}/{s['width_deg']:.1f}"
                           for s in run.spikes)
        typer.echo(f"{run.direction:4s} {run.circularity_um:7.3f}  {spikes}")
    if result.reversal_spike_um <= 1.5 * result.resolution_um:
        typer.echo(f"the spikes are within about one encoder count ({result.resolution_um:.2f} µm): "
                   "quantization, not friction")
    if plot is not None:
        typer.echo(f"wrote {plot}")


@app.command("fmu")
def fmu_cmd(
    out: Path = typer.Option(..., "--out", "-o", help="FMU file to write (e.g. axis_x.fmu)."),
    axis: str | None = typer.Option(None, "--axis", "-a", help="One axis: x, y or z (the default: x)."),
    machine_axes: bool = typer.Option(False, "--machine-axes", help="All three axes with their controllers."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    loop: str = typer.Option("closed", "--loop", help="closed: the controller inside (position reference in); "
                             "open: the bare drive (voltage in)."),
    fmi_version: int = typer.Option(3, "--fmi-version", help="FMI version: 3 or 2."),
) -> None:
    """Write an FMI co-simulation FMU of one axis or of the machine (docs/fmu.md)."""
    from minimill.fmu import FmuError, export_fmu

    if axis is not None and machine_axes:
        _fail("error: give either --axis or --machine-axes, not both")
    m = load_machine(machine, preset)
    axes = ("x", "y", "z") if machine_axes else (axis or "x",)
    try:
        r = export_fmu(m, out, axes=axes, loop=loop, fmi_version=fmi_version)
    except (FmuError, ValueError, OSError) as e:
        _fail(f"error: {e}")
    typer.echo(f"wrote {r.path} (FMI {r.fmi_version}.0 co-simulation, axes {', '.join(r.axes)}, loop {r.loop})")


@app.command("optimize")
def optimize_cmd(
    job: Path = typer.Argument(..., help="G-code program (.nc, .ngc)."),
    machine: Path | None = typer.Option(None, "--machine", "-m", help="Machine YAML file."),
    preset: str | None = typer.Option(None, "--preset", help="Machine preset (default, paper, pid, flexible, rigid)."),
    material: str | None = typer.Option(None, "--material", metavar="NAME", help=_MATERIAL_HELP),
    out: Path | None = typer.Option(None, "--out", "-o", help="Optimised program "
                                    "(default JOB.opt.nc next to JOB)."),
    limit: list[str] = typer.Option([], "--limit", help="KEY=VALUE: chip_load_mm, force_n, "  # noqa: B006
                                    "power_w, contour_error_um (repeatable)."),
    max_feed: float | None = typer.Option(None, "--max-feed", help="Highest feed, mm/min "
                                          "(also capped by the machine's velocity limit)."),
    min_feed: float = typer.Option(10.0, "--min-feed", help="Lowest feed, mm/min."),
    method: str = typer.Option("physics", "--method", help="physics | curvature."),
    no_split: bool = typer.Option(False, "--no-split", help="Never split a line (only F words "
                                  "change)."),
    as_json: bool = typer.Option(False, "--json", help="Print only the JSON result on stdout."),
    units: str | None = typer.Option(None, "--units", help=_UNITS_HELP),
    tool_table: Path | None = typer.Option(None, "--tool-table", help=_TOOL_TABLE_HELP),
    subroutine_path: list[Path] = typer.Option([], "--subroutine-path", help=_SUB_PATH_HELP),  # noqa: B006
    spindle_rpm: float | None = typer.Option(None, "--spindle-rpm", metavar="RPM",
                                             help=_SPINDLE_HELP),
    work_offset: str | None = typer.Option(None, "--work-offset", help="G54 as X,Y,Z (mm, "
                                           "machine coordinates of the program zero)."),
    fit: bool = typer.Option(False, "--fit", help="Centre the program in the travel (as "
                             "simulate --fit) and print the work offset used."),
    stock_from_program: bool = typer.Option(False, "--stock-from-program", help=_STOCK_HELP),
) -> None:
    """Choose each line's feed from the physics (chip, force, power, contour error),
    write the rewritten program and verify it by simulation (docs/optimize.md).

    Exit status: 0 when the verifying run held every limit ("limits held yes"); 1 when it
    did not (a line over a limit, a line no feed brings under one, a fault such as a broken
    tool: "limits held NO"), the rewritten program written all the same; 2 for bad input.
    """
    from minimill import optimize as opt
    from minimill.files import write_text

    limits: dict[str, float] = {}
    for item in limit:
        key, eq, value = item.partition("=")
        try:
            limits[key.strip()] = float(value)
        except ValueError:
            _fail(f"error: --limit {item!r}: expected KEY=NUMBER")
        if not eq:
            _fail(f"error: --limit {item!r}: expected KEY=NUMBER")
    if max_feed is not None and not max_feed > 0.0:
        _fail(f"error: --max-feed must be a feed above 0 mm/min, got {max_feed:g}")
    options = _gcode_options(units, tool_table, subroutine_path, spindle_rpm)
    m = _placed(job, _with_stock(load_machine(machine, preset, material), stock_from_program),
                work_offset, fit, quiet=as_json, gcode_options=options)
    target = out if out is not None else job.with_suffix(".opt.nc")
    check_out_file(target, "--out")
    with _user_errors(job):
        try:
            result = opt.optimize(job, m, limits=limits, max_feed=max_feed,
                                  min_feed=min_feed, method=method, split=not no_split,
                                  gcode_options=options)
        except opt.OptimizeError as e:
            _fail(f"{job}: error: {e}")
    with _user_errors(target), _writing(target):
        write_text(target, result.program_text)
    overspeed = _overspeed(job, m, options)
    if overspeed is not None:
        # The optimiser's chips are at the programmed S, as the job simulates it; a spindle
        # held to its top speed cuts the optimised feeds with thicker ones than the table says.
        # On stderr, so also beside --json's stdout.
        typer.echo(f"warning: {overspeed}; the chip loads above, and 'limits held', are at the "
                   f"programmed speed, not the one the spindle can turn", err=True)
    if as_json:
        typer.echo(result.to_json(), nl=False)
        if not result.limits_held:
            raise typer.Exit(1)
        return
    b, a = result.before, result.after
    plural = "s" if result.simulations != 1 else ""
    typer.echo(f"optimize --method {result.method}: {result.simulations} simulation{plural} in "
               f"{result.timings_s['total']:.1f} s, wrote {target}")
    # L<n>: the input program's line, as in the changes and the infeasible lines below (a
    # line of the optimised program is named by the input line it came from).
    typer.echo(f"{'(L: input line)':22s} {'input':>12s} {'optimised':>12s} {'limit':>10s}")
    typer.echo(f"{'cycle time [s]':22s} {b['cycle_time_s']:12.3f} {a['cycle_time_s']:12.3f} "
               f"{'':>10s}  ({100 * result.cycle_time_saved:+.1f} % saved)")
    for k in opt.LIMIT_KEYS:
        wb, wa = b["worst"].get(k), a["worst"].get(k)
        if wb is None and wa is None:
            continue
        cell = [f"{w['value']:.4g} L{w.get('input_line', w['line'])}" if w else "-"
                for w in (wb, wa)]
        # the optimised worst line's own limit (its tool's, where the tools' differ)
        lim = (wa or {}).get("limit", result.limits.get(k))
        typer.echo(f"{k:22s} {cell[0]:>12s} {cell[1]:>12s} "
                   f"{(f'{lim:.4g}' if lim is not None else '-'):>10s}")
    typer.echo(f"{'chatter lines':22s} {len(b['chatter_lines']):12d} {len(a['chatter_lines']):12d}")
    # A "yes" beside an optimised figure over its limit says that it is within the tolerance.
    over = any(w["value"] > w.get("limit", result.limits[k]) for k, w in a["worst"].items()
               if k in result.limits)
    held = (f"yes (within {100 * opt.KEEP_FRACTION:g} %)" if over else "yes") \
        if result.limits_held else "NO"
    typer.echo(f"{'limits held':22s} {'':>12s} {held:>12s}")
    for t in result.tool_limits:  # a tool of the table held to its own chip load and force
        own = ", ".join(f"{k} {v:.4g}" for k, v in opt.own_limits(t, result.limits).items())
        typer.echo(f"limits of {t['tool']} (lines {t['first_line']}-{t['last_line']}): {own}")
    for f in a.get("faults", []):
        where = f" (line {f['line']})" if f.get("line") else ""
        typer.echo(f"verifying run: fault {f['kind']}{where}: {f['message']}")
    for note in result.notes:
        typer.echo(f"note: {note}")
    for c in result.changes[:5]:
        pieces = c.get("pieces")
        new_f = (" / ".join(f"F{p['feed_mm_min']:g}" for p in pieces) + f" ({len(pieces)} pieces)"
                 if pieces else f"F{c['new_mm_min']:g}")
        # where the tools' limits differ: whose limit set the feed
        whose = (f" ({c['tool']}: {c['limit']})" if result.tool_limits and c.get("limit")
                 else "")
        typer.echo(f"line {c['line']}: F{c['old_mm_min']:g} -> {new_f} mm/min{whose}")
    for i in result.infeasible:
        lines = i.get("lines") or [i["line"]]
        more = f" (lines {lines[0]}-{lines[-1]}, one run)" if len(lines) > 1 else ""
        typer.echo(f"{job}:{i['line']}: cannot meet the limits{more}: {i['reason']}")
    if not result.limits_held:
        raise typer.Exit(1)


def app_for(args: list[str]) -> typer.Typer:
    """The app that runs the command line ``args``: when the first names a command, the app
    with that command alone.

    Before it parses anything, typer builds a click command of every command it holds (each
    function's signature and annotations read: ≈ 6 ms for this app's thirteen), and a run
    uses one. The command's parsing, help and errors are its own (they name no other
    command); anything else (``--help``, ``--version``, a misspelt command, none) gets the
    whole app."""
    chosen = [c for c in app.registered_commands if args and c.name == args[0]]
    if not chosen:
        return app
    one = copy.copy(app)
    one.registered_commands = chosen
    return one


class _OutputStream:
    """``sys.stdout`` or ``sys.stderr`` of the console script: a reader that stops early, or
    a stream that cannot be written, ends in no traceback.

    - Once a pipe's reader has closed it (``minimill gcode pocket.nc | head``), what is still
      written goes to /dev/null instead of raising ``BrokenPipeError``. Without it click
      turns the error into exit status 1, rich's console does the same
      (``Console.on_broken_pipe``), and an error in the interpreter's last flush is an
      "Exception ignored" line on stderr. With it the command runs to its end and exits with
      its own status (0, or 1 for a run's faults or a --fail-on check): the reader that
      stopped reading asked for no more output, which is no error of the command's (README,
      "Commands").
    - Any other write error (``> out.json`` on a full disk) is one line on stderr and status
      2, as an output file that cannot be written is.

    Everything else is the stream's own (``__getattr__``: its encoding, ``isatty``,
    ``fileno``, which click and rich read)."""

    def __init__(self, stream: TextIO, name: str) -> None:
        self._stream = stream
        self._name = name

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._to_devnull()
            return len(text)
        except OSError as e:
            self._cannot_write(e)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._to_devnull()
        except OSError as e:
            self._cannot_write(e)

    def _to_devnull(self) -> None:
        # The file descriptor itself: the stream's buffer (what the reader did not take) and
        # every later write then go to /dev/null, the interpreter's last flush included.
        null = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(null, self._stream.fileno())
        finally:
            os.close(null)
        with contextlib.suppress(OSError, ValueError):
            self._stream.flush()

    def _cannot_write(self, error: OSError) -> NoReturn:
        self._to_devnull()
        with contextlib.suppress(OSError):  # stderr itself may be what fails
            os.write(2, f"minimill: error: cannot write {self._name}: "
                        f"{error.strerror or error}\n".encode())
        raise SystemExit(2)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def guard_output_streams() -> None:
    """Wrap ``sys.stdout`` and ``sys.stderr`` in :class:`_OutputStream` (the console script's
    process: a test's CliRunner brings its own streams)."""
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if stream is not None and not isinstance(stream, _OutputStream):
            setattr(sys, name, cast(TextIO, _OutputStream(stream, name)))


def main() -> None:
    """Entry point of the `minimill` console script."""
    guard_output_streams()
    # The console script owns its process, and what its imports made (≈ 26 k objects:
    # modules, classes, functions of numpy, typer, minimill) lives until the exit: out of
    # the collector's sight, the collections during a job and the interpreter's final ones
    # at the exit do not walk them again (the pocket's exit ≈ 32 → 12 ms). Here, not in a
    # command: `app` run in another process (a test's CliRunner) leaves its collector
    # alone, as the library (run_job, `import minimill`) always does.
    gc.freeze()
    app_for(sys.argv[1:])()


if __name__ == "__main__":  # `python -m minimill.cli`, as `python -m minimill`
    import minimill.__main__

    minimill.__main__.run()
