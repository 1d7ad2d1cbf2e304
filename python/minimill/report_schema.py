"""The job report's keys and their types: what ``--fail-on`` may name, and what a
``report.json`` read back from a run folder must hold.

The schema lists the keys ``build_report`` writes (``tests/test_report_schema.py``
holds the two in step). A report may carry more keys than the schema (a newer
minimill); it may not lack one, nor hold one of the wrong type.
"""

from __future__ import annotations

import re
from typing import Any

from minimill.cutting_table import COLUMNS as LINE_COLUMNS

NUM = "number"
NUM_OR_NULL = "number|null"
INT_OR_NULL = "int|null"
STR = "text"
STR_OR_NULL = "text|null"
BOOL = "bool"
BOOL_OR_NULL = "bool|null"

_FAULT = {"kind": STR, "message": STR}
#: A tool that cuts (`minimill.cutters.report_rows`): where its entry comes from (table,
#: declared, machine), the entry, lines, cuts, the stick-out it cut at and whether that is
#: its own.
_TOOL: dict[str, Any] = {
    "number": NUM, "source": STR, "in_table": BOOL, "diameter_mm": NUM_OR_NULL,
    "teeth": INT_OR_NULL, "flute_length_mm": NUM_OR_NULL, "corner_radius_mm": NUM_OR_NULL,
    "length_mm": NUM_OR_NULL, "first_line": NUM, "last_line": NUM, "cuts": NUM,
    "simulated_as": STR, "stick_out_mm": NUM, "stick_out_from": STR, "stick_out_own": BOOL}
#: A program event (M0, M6, M8, M62 ...: `minimill.program.Event`).
_EVENT = {"kind": STR, "line": NUM, "code": STR, "detail": STR}

_AXIS = {
    "max_following_error_um": NUM_OR_NULL, "rms_following_error_um": NUM_OR_NULL,
    "max_encoder_error_um": NUM_OR_NULL, "peak_current_a": NUM_OR_NULL,
    "rms_current_a": NUM_OR_NULL, "peak_voltage_v": NUM_OR_NULL,
    "saturation_fraction": NUM_OR_NULL, "current_limited_fraction": NUM_OR_NULL,
    "energy_j": NUM_OR_NULL,
    "demagnetization_exceeded": BOOL,
}

_CUTTING: dict[str, Any] = {
    "cutting_time_s": NUM_OR_NULL, "removed_volume_mm3": NUM_OR_NULL,
    "removed_stopped_mm3": NUM_OR_NULL,
    "peak_force_n": {"x": NUM_OR_NULL, "y": NUM_OR_NULL, "z": NUM_OR_NULL},
    "substeps_per_tick": NUM,
}

_CHATTER: dict[str, Any] = {
    "detected": BOOL, "start_time_s": NUM_OR_NULL, "start_line": INT_OR_NULL,
    "start_line_source": STR_OR_NULL, "vibration_amplitude_um": NUM_OR_NULL,
    "nonharmonic_rms_um": NUM_OR_NULL, "dominant_frequency_hz": NUM_OR_NULL,
    "tooth_passing_hz": NUM_OR_NULL, "frequency_over_tooth_passing": NUM_OR_NULL,
    "nearest_harmonic": INT_OR_NULL, "offset_from_harmonic_hz": NUM_OR_NULL,
    "nonharmonic_fraction": NUM_OR_NULL, "surface_error_um": NUM_OR_NULL,
    "surface_error_line": INT_OR_NULL, "chatter_frequency_hz": NUM_OR_NULL,
    "chatter_level_um": NUM_OR_NULL, "windows": NUM, "window_s": NUM_OR_NULL, "assessed": BOOL,
    "note": STR_OR_NULL,
}


class Optional_:
    """A section that is ``null`` when absent (``cutting``/``chatter`` without cutting)."""

    def __init__(self, inner: dict[str, Any]) -> None:
        self.inner = inner


class ListOf:
    """A list whose items follow ``item``."""

    def __init__(self, item: Any) -> None:
        self.item = item


class OneOf:
    """A text key with a fixed set of values."""

    def __init__(self, *values: str) -> None:
        self.values = values


_TOOL["source"] = OneOf("table", "declared", "machine")

# What the lobes say of the main chattering line (JobResult.advise_chatter, which
# `minimill simulate` calls; absent from run_job's report; null: none could be drawn).
_CHATTER["advice"] = Optional_({
    "line": "int", "chattering_lines": "int", "text": STR,
    "rpm": NUM, "axial_depth_mm": NUM, "radial_immersion": NUM, "milling": OneOf("up", "down"),
    "feed_per_tooth_mm": NUM, "tool": INT_OR_NULL, "model": STR, "material": STR, "critical_depth_mm": NUM,
    "max_depth_mm": NUM_OR_NULL, "suggested_rpm": NUM_OR_NULL,
    # ("up_milling": session 33's, where the shear-only lobes advised nothing; still read)
    "basis": OneOf("lobes", "below_lobe", "up_milling"),
    "stable_rpm": ListOf({"from": NUM, "to": NUM, "best": NUM, "critical_depth_mm": NUM}),
    "spindle_rpm": ListOf(NUM), "deepest_stable": Optional_({"rpm": NUM, "depth_mm": NUM}),
    "others": ListOf({"line": "int", "rpm": NUM, "axial_depth_mm": NUM,
                      "radial_immersion": NUM, "milling": OneOf("up", "down"),
                      "feed_per_tooth_mm": NUM, "critical_depth_mm": NUM, "max_depth_mm": NUM_OR_NULL,
                      "basis": OneOf("lobes", "up_milling")}),
})

# The ten worst rows of the per-line table (minimill.cutting_table).
# ``chatter`` and ``chatter_rms_um`` are None on a line no detector window looked at.
_CUTTING["worst_lines"] = ListOf({name: ("int" if name == "line" else STR if name == "source"
                                         else BOOL_OR_NULL if name == "chatter"
                                         else NUM_OR_NULL if name == "chatter_rms_um" else NUM)
                                  for name, _ in LINE_COLUMNS})

# The per-operation figures (minimill.operations).
_CUTTING["operations"] = ListOf({
    "operation": "int", "tool": NUM, "kind": OneOf("drilling", "milling", "none"),
    "first_line": "int", "last_line": "int", "lines": "int",
    **{k: NUM for k in ("time_s", "cutting_time_s", "drilling_time_s", "removed_volume_mm3",
                        "energy_j",
                        "peak_force_x_n", "peak_force_y_n", "peak_force_z_n", "peak_torque_nm",
                        "peak_power_w", "max_chip_um", "feed_per_tooth_mm", "mrr_mm3_per_s",
                        "mean_power_w")},
    "chatter": BOOL_OR_NULL,
})

#: The report (``*``: every key of that mapping, e.g. the axes x, y, z).
SCHEMA: dict[str, Any] = {
    "program": STR, "machine": STR, "material": STR, "servo_rate_hz": NUM,
    "verdict": OneOf("ok", "warnings", "faults"),
    "stable": BOOL_OR_NULL, "simulated": BOOL, "completed": BOOL, "settled": BOOL,
    "cycle_time_s": NUM_OR_NULL, "planned_cycle_time_s": NUM_OR_NULL,
    "faults": ListOf(_FAULT), "warnings": ListOf(STR), "notes": ListOf(STR),
    "max_contour_error_um": NUM_OR_NULL, "worst_line": INT_OR_NULL,
    "worst_line_source": STR_OR_NULL, "worst_time_s": NUM_OR_NULL,
    "drives_contour_error_um": NUM_OR_NULL, "drives_worst_line": INT_OR_NULL,
    "rapid_contour_error_um": NUM_OR_NULL, "rapid_worst_line": INT_OR_NULL,
    "rapid_worst_line_source": STR_OR_NULL, "moves": NUM,
    "events": ListOf(_EVENT), "tools": ListOf(_TOOL),
    "axes": {"x": _AXIS, "y": _AXIS, "z": _AXIS},
    "cutting": Optional_(_CUTTING), "chatter": Optional_(_CHATTER),
    "work_offset_mm": {"x": NUM, "y": NUM, "z": NUM},
    "stock_mm": {f"{a}_{end}": NUM for a in "xyz" for end in ("min", "max")},
}


def keys(schema: dict[str, Any] = SCHEMA, prefix: str = "") -> list[str]:
    """Every dotted key path of the schema (per-axis keys as ``axes.*.KEY``)."""
    out: list[str] = []
    for k, spec in schema.items():
        path = f"{prefix}{k}"
        if isinstance(spec, Optional_):
            spec = spec.inner
        if isinstance(spec, dict):
            if set(spec) == {"x", "y", "z"} and all(isinstance(v, dict) for v in spec.values()):
                out += keys(spec["x"], f"{path}.*.")
            else:
                out += keys(spec, f"{path}.")
        else:
            out.append(path)
    return out


def _type_ok(spec: str, v: Any) -> bool:
    nullable = spec.endswith("|null")
    if v is None:
        return nullable
    base = spec.split("|")[0]
    if base == "bool":
        return isinstance(v, bool)
    if isinstance(v, bool):
        return False
    if base == "number":
        return isinstance(v, (int, float))
    if base == "int":
        return isinstance(v, int)
    return isinstance(v, str)


#: Keys added after run folders were first written: a report.json of an earlier version may lack
#: them (its run is still read; every reader takes them with ``.get``). A list's items are
#: named without their index (``tools.stick_out_mm``).
ADDED_LATER = frozenset({"drives_contour_error_um", "drives_worst_line",
                         "cutting.removed_stopped_mm3", "chatter.window_s",
                         "rapid_contour_error_um", "rapid_worst_line",
                         "rapid_worst_line_source", "notes", "tools.stick_out_mm",
                         "tools.stick_out_from", "tools.stick_out_own", "material",
                         "tools.source", "chatter.advice", "chatter.advice.feed_per_tooth_mm",
                         "chatter.advice.others.feed_per_tooth_mm"})


def check(obj: Any, schema: Any = SCHEMA, path: str = "") -> None:
    """Raise ``ValueError`` naming the first key that is missing or of the wrong type."""
    where = path or "the report"
    if isinstance(schema, Optional_):
        if obj is None:
            return
        schema = schema.inner
    if isinstance(schema, dict):
        if not isinstance(obj, dict):
            raise ValueError(f"{where}: expected a mapping, got {type(obj).__name__}")
        for k, spec in schema.items():
            sub = f"{path}.{k}" if path else k
            if k not in obj:
                if re.sub(r"\[\d+\]", "", sub) in ADDED_LATER:
                    continue
                raise ValueError(f"{sub}: missing")
            check(obj[k], spec, sub)
    elif isinstance(schema, ListOf):
        if not isinstance(obj, list):
            raise ValueError(f"{where}: expected a list, got {type(obj).__name__}")
        for i, item in enumerate(obj):
            check(item, schema.item, f"{path}[{i}]")
    elif isinstance(schema, OneOf):
        if obj not in schema.values:
            raise ValueError(f"{where}: expected one of {', '.join(schema.values)}, got {obj!r}")
    elif not _type_ok(schema, obj):
        raise ValueError(f"{where}: expected {schema}, got {type(obj).__name__} {obj!r:.40}")
