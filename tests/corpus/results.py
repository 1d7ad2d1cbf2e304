"""The corpus results table of SOURCES.md: every program run as a user would.

    python tests/corpus/results.py            # prints the Markdown table
    python tests/corpus/results.py --write    # and puts it into SOURCES.md's "## Results"

Each program accepted by rs274 is placed with ``--fit`` (``minimill.placement.place``)
on the default machine and simulated (``run_job``); FreeCAD's programs also run
with their tool table (``freecad_tools.yaml``, the tools ``make_freecad.py``
gave FreeCAD). A program rs274 refuses is listed with the line we refuse (the
line rs274 refuses, held by ``tests/test_corpus.py``).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

CORPUS = Path(__file__).resolve().parent
sys.path.insert(0, str(CORPUS.parent / "gcode_cases"))

import oracle  # noqa: E402  (tests/gcode_cases/oracle.py)

SUFFIXES = {".ngc", ".nc", ".tap", ".gcode"}


#: Short names of the hand-written programs' formats (SOURCES.md's ``Generator:`` says more).
_BY_HAND = {"camotics_tpl": "CAMotics TPL", "camotics_g10l2": "CAMotics CAM",
            "estlcam10": "Estlcam 10", "estlcam11": "Estlcam 11",
            "fusion_fanuc": "Fusion 360 Fanuc post", "fusion_grbl": "Fusion 360 grbl post", "fusion_linuxcnc": "Fusion 360 LinuxCNC post",
            "fusion_mpcnc": "Fusion 360 MPCNC post", "vcarve": "VCarve Mach3 post",
            "vectric_carvera": "Vectric Carvera post", "norn93_gcode": "norn93/gcode generator",
            "millmaster": "MillMaster Pro (Mastercam header)", "drl2gcode": "drl2gcode.py",
            "pcbgcode": "pcb-gcode (Eagle ULP)", "sender_dwell": "gSender example (dwell first)",
            "voxelizer": "Voxelizer 2", "fusion_haas": "Fusion 360 Haas Desktop Mill post",
            "dxf2gcode_plasma": "dxf2gcode LinuxCNC plasma post",
            "haas_prose": "hand-written Haas (prose tool list)"}


def generator(name: str) -> str:
    """A short name of the program's generator: FreeCAD's post, or the format written by hand."""
    text = (CORPUS / "SOURCES.md").read_text()
    entry = text.split(f"### {name}\n", 1)[1].split("\n### ", 1)[0]
    post = re.search(r"Generator: FreeCAD.*?post `(\w+)`", entry)
    if post:
        return f"FreeCAD `{post.group(1)}`"
    fmt = next((v for k, v in _BY_HAND.items() if name.startswith(k)), "?")
    return f"{fmt} format, by hand"


def run(program: Path, machine_file: Path | None) -> tuple[str, str, str]:
    """(verdict, max contour error µm, cycle time s) of ``program`` placed with --fit."""
    from minimill import Machine, run_job
    from minimill.placement import place

    machine = Machine.from_yaml(machine_file) if machine_file else Machine.default()
    placed = place(program, machine, fit=True)
    report = run_job(program, placed.machine).report
    kinds = sorted({f["kind"] for f in report["faults"]})
    verdict = report["verdict"] + (f" ({', '.join(kinds)})" if kinds else "")
    return verdict, f"{report['max_contour_error_um']:.1f}", f"{report['cycle_time_s']:.1f}"


def main() -> None:
    from minimill import GCodeError
    from minimill.placement import PlacementError

    rows = ["| program | generator | lines | verdict (`--fit`) | max contour error µm | "
            "cycle time s |", "|---|---|---|---|---|---|"]
    tools = CORPUS / "freecad_tools.yaml"
    for program in sorted(p for p in CORPUS.iterdir() if p.suffix in SUFFIXES):
        n = len(program.read_text().splitlines())
        gen = generator(program.name)
        expected = oracle.canon_moves(program.with_suffix(".canon").read_text())
        if expected.error is not None:
            try:
                run(program, None)
                outcome = "ran (rs274 refuses it!)"
            except GCodeError as e:
                outcome = f"refused at line {e.line}, as rs274"
            rows.append(f"| {program.name} | {gen} | {n} | {outcome} | – | – |")
            continue
        started = time.perf_counter()
        try:
            verdict, ce, cycle = run(program, None)
        except PlacementError as e:
            reason = str(e).split(" (", 1)[0].replace("the program ", "")
            rows.append(f"| {program.name} | {gen} | {n} | not placed: {reason} | – | – |")
            continue
        rows.append(f"| {program.name} | {gen} | {n} | {verdict} | {ce} | {cycle} |")
        if program.name.startswith("freecad_") and tools.exists():
            verdict, ce, cycle = run(program, tools)
            rows.append(f"| {program.name} + `freecad_tools.yaml` | {gen} | {n} | {verdict} | "
                        f"{ce} | {cycle} |")
        print(f"{program.name}: {time.perf_counter() - started:.0f} s", file=sys.stderr)
    table = "\n".join(rows)
    print(table)
    if "--write" in sys.argv:
        sources = CORPUS / "SOURCES.md"
        head, _, rest = sources.read_text().partition("## Results\n")
        intro = rest.split("\n| program |", 1)[0].rstrip("\n").replace("RESULTS_TABLE", "")
        sources.write_text(f"{head}## Results\n{intro.rstrip()}\n\n{table}\n")


if __name__ == "__main__":
    main()
