"""A minimill machine from a LinuxCNC INI file: the values a servo configuration already
holds (travel, velocities, accelerations, following-error limits, the servo period, the
encoder scale, pid(9)'s gains), converted to the key paths and SI units of
:mod:`minimill.config`, each with the INI section, key and line it came from.

The conversions and what is not mapped are derived in docs/linuxcnc.md. In short, with the
machine unit ``u`` in metres (``[TRAJ]LINEAR_UNITS``) and a PWM H-bridge at supply ``V_s``
(voltage mode: pwmgen's duty is ``output / OUTPUT_SCALE``, the winding sees ``duty·V_s``),
one pid(9) output unit is ``V_s/|OUTPUT_SCALE|`` volts, so ``kp = P·V_s/(|OUTPUT_SCALE|·u)``
V/m and likewise I, D, FF1, FF2. ``V_s`` is not in the INI: it is the base machine's
``motor.supply_voltage_v``, and the plant (motor, screw, sled) is the base machine's too.
Where the HAL files set a joint's gain or PWM scale themselves, that is the running
machine's value and the one converted (:mod:`minimill.linuxcnc_hal`).

The reader follows LinuxCNC's own (src/emc/ini/inifile.cc): ``#``/``;`` comment lines,
``[SECTION]`` headers, ``KEY = value``, repeated keys kept in order (``[HAL]HALFILE``; a
lookup takes the first, as ``IniFile::Find`` does), ``\\`` continuation lines, ``#INCLUDE``
lines expanded as the ``linuxcnc`` script does. A number's
trailing ``# ...`` or ``; ...`` is a comment, as LinuxCNC ≤ 2.9's number reader and halcmd
(which substitutes ``[JOINT_0]P`` into ``setp``) read it.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from minimill.config import AXES, ConfigError, Machine

#: The letters of LinuxCNC's axes in its own order (trivkins' default ``coordinates``, and
#: the 2.7 layout's ``[AXIS_n]`` numbers).
_LETTERS = "XYZABCUVW"
_ROTARY = "ABC"

#: ``[TRAJ]LINEAR_UNITS`` names (IniFile::mapLinearUnits, caseless): machine units per mm.
_UNIT_NAMES = {"mm": 1.0, "metric": 1.0, "in": 1 / 25.4, "inch": 1 / 25.4,
               "imperial": 1 / 25.4}

#: The amplifiers the PID's output can drive; only a voltage-mode PWM bridge maps onto
#: minimill's PID, whose output is the winding voltage (docs/linuxcnc.md).
AMPLIFIERS = ("pwm", "velocity", "torque")

#: pid(9) terms with no counterpart in minimill's PID law: warned of when not zero.
_NO_COUNTERPART = {
    "FF0": "position feed-forward (output ∝ the commanded position itself): minimill's PID "
           "has none; on a position loop it is 0 unless the loop is a velocity loop",
    "FF3": "jerk feed-forward: minimill's PID feeds forward velocity and acceleration only",
    "BIAS": "constant output offset: minimill's PID has none (on Z the integrator holds the "
            "weight, as a pid(9) with I > 0 does)",
    "OUTPUT_OFFSET": "the amplifier's output offset: minimill's drive has none",
    "MAX_ERROR": "pid(9)'s error clamp (maxerror): minimill's PID does not clamp the error",
    "MAX_ERROR_I": "pid(9)'s integrator clamp (maxerrorI): minimill's PID clamps its "
                   "integrator only against the supply (anti-windup)",
    "MAX_ERROR_D": "pid(9)'s derivative clamp (maxerrorD): minimill's PID has none",
    "MAX_CMD_D": "pid(9)'s command-derivative clamp (maxcmdD): minimill's PID has none",
    "MAX_CMD_DD": "pid(9)'s command second-derivative clamp (maxcmdDD): minimill's PID has none",
    "BACKLASH": "LinuxCNC's backlash compensation (the command is offset on reversal): "
                "minimill's axial.backlash_m is the nut's physical play, another thing",
}

#: Keys that make a joint a step generator's, whatever its PID (pncconf's and stepconf's).
_STEPPER_KEYS = ("STEPGEN_MAXACCEL", "STEPGEN_MAXVEL", "STEPGEN_MAX_ACC", "STEPGEN_MAX_VEL",
                 "STEP_SCALE", "STEPLEN", "STEPSPACE", "DIRSETUP", "DIRHOLD")


class IniError(ValueError):
    """The INI file cannot be imported; ``str()`` is ``FILE:LINE: error: [SECTION]KEY ...``
    (``FILE: error: ...`` for the file as a whole, ``line`` 0)."""

    def __init__(self, path: str, line: int, message: str) -> None:
        self.path, self.line, self.message = path, line, message
        super().__init__(f"{path}:{line}: error: {message}" if line else
                         f"{path}: error: {message}")


class AmplifierRefused(ValueError):
    """An amplifier whose input is not a voltage (``--amplifier velocity|torque``): pid(9)'s
    gains have no counterpart in minimill's voltage-mode PID."""


@dataclass(frozen=True)
class Entry:
    """One ``KEY = value`` of the file, where it stands."""

    section: str
    key: str
    value: str
    line: int
    #: The ``#INCLUDE``d file it stands in ("": the INI itself).
    file: str = ""

    @property
    def name(self) -> str:
        return f"[{self.section}]{self.key}"

    @property
    def line_text(self) -> str:
        """``line 12``, or ``joint_0.inc line 3`` for an included file's."""
        return f"{os.path.basename(self.file)} line {self.line}" if self.file else f"line {self.line}"


@dataclass
class IniFile:
    """An INI file as LinuxCNC reads it: sections in order, each its entries in order."""

    path: str
    sections: dict[str, list[Entry]] = field(default_factory=dict)
    header_lines: dict[str, int] = field(default_factory=dict)
    #: The ``#INCLUDE``d file a section's header stands in (absent: the INI itself).
    header_files: dict[str, str] = field(default_factory=dict)
    #: Lines that are no ``KEY = value`` (``TOOL_CHANGE_POSITION -18 -12 0`` in a sample
    #: config): LinuxCNC ≤ 2.9's reader passes over them, so this one does, and says so.
    skipped: list[int] = field(default_factory=list)
    #: The same, of the ``#INCLUDE``d files: (file, line).
    skipped_included: list[tuple[str, int]] = field(default_factory=list)
    #: ``#INCLUDE`` lines that name no readable file: (line, what LinuxCNC's script says).
    include_problems: list[tuple[int, str]] = field(default_factory=list)
    #: A joint's keys as its HAL files set them ((section, key) → entry; set by the import
    #: from :func:`minimill.linuxcnc_hal.read_hal`): what the running machine uses, so a
    #: lookup takes them before the INI's own.
    overrides: dict[tuple[str, str], Entry] = field(default_factory=dict)
    #: PathPilot's base INI this one overlays (``[INI_CONFIG]BASE_INI_FILE``): its path and
    #: the entry that names it; None for a plain LinuxCNC INI.
    base: tuple[str, Entry] | None = None
    #: ``#INCLUDE`` lines of that base that name no readable file: (file, line, problem).
    base_problems: list[tuple[str, int, str]] = field(default_factory=list)

    def get(self, section: str, key: str) -> Entry | None:
        """``key`` of ``section`` as the running machine has it: the HAL's
        (:attr:`overrides`), else the INI's (:meth:`raw`)."""
        return self.overrides.get((section, key)) or self.raw(section, key)

    def raw(self, section: str, key: str) -> Entry | None:
        """The first ``key`` of ``section`` in the INI (LinuxCNC's ``Find``), or None."""
        for e in self.sections.get(section, ()):
            if e.key == key:
                return e
        return None

    def all(self, section: str, key: str) -> list[Entry]:
        """Every ``key`` of ``section``, in the file's order (``[HAL]HALFILE``)."""
        return [e for e in self.sections.get(section, ()) if e.key == key]

    def section_line(self, section: str) -> int:
        return self.header_lines.get(section, 1)

    def file_of(self, entry: Entry | None, section: str | None = None) -> str:
        """The file ``entry`` (or, without one, ``section``'s header) stands in."""
        if entry is not None:
            return entry.file or self.path
        return self.header_files.get(section or "", self.path)

    def loc(self, entry: Entry) -> str:
        """``FILE:LINE`` of ``entry``, in the included file it came from."""
        return f"{self.file_of(entry)}:{entry.line}"

    def error(self, entry: Entry | None, section: str, key: str, message: str) -> IniError:
        """An :class:`IniError` at ``entry``'s line, or at ``section``'s header for a key
        that is missing."""
        line = entry.line if entry is not None else self.section_line(section)
        # (a HAL file's setp is named as the HAL names it: pid.0.Pgain)
        name = entry.name if entry is not None else f"[{section}]{key}"
        return IniError(self.file_of(entry, section), line, f"{name}{message}")

    def number(self, section: str, key: str) -> tuple[float, Entry] | None:
        """``[section]key`` as a finite number (a trailing comment dropped), or None when
        the key is absent; anything else is an :class:`IniError` at its line."""
        e = self.get(section, key)
        if e is None:
            return None
        text = _without_comment(e.value)
        try:
            x = float(text)
        except ValueError:
            raise self.error(e, section, key, f" = {text!r}: not a number") from None
        if not math.isfinite(x):
            raise self.error(e, section, key, f" = {text!r}: not a finite number")
        return x, e

    def required(self, section: str, key: str, why: str) -> tuple[float, Entry]:
        found = self.number(section, key)
        if found is None:
            raise self.error(None, section, key, f" is missing: {why}")
        return found


def _without_comment(value: str) -> str:
    """``value`` up to a ``#`` or ``;`` that starts a word (a trailing comment)."""
    words = []
    for w in value.split():
        if w[0] in "#;":
            break
        words.append(w)
    return " ".join(words)


def _text_of(src: str) -> str:
    """The text of ``src``: UTF-8, else Latin-1; unreadable or binary: an :class:`IniError`."""
    try:
        with open(src, "rb") as f:
            data = f.read()
    except OSError as e:
        raise IniError(src, 0, f"cannot read the file: {e.strerror}") from None
    if b"\0" in data:
        raise IniError(src, 0, "not a text file (it holds NUL bytes)")
    try:
        # (a Windows editor's byte-order mark would hide the first [SECTION])
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        # Older configurations carry Latin-1 comments (German, French); the keys and numbers
        # LinuxCNC reads are ASCII either way.
        return data.decode("latin-1")


def _expanded_lines(src: str, ini: IniFile) -> list[tuple[str, int, str]]:
    """``(file, line, text)`` of ``src`` with its ``#INCLUDE`` lines replaced by the files
    they name ("" for ``src``'s own lines), as the ``linuxcnc`` script's ``handle_includes``
    (/usr/bin/linuxcnc) expands them before LinuxCNC reads the INI: a line whose first word is
    ``#INCLUDE``,
    the name relative to the INI's folder, ``~`` and ``$VAR`` expanded; the included text is
    inserted as it is (its own ``#INCLUDE`` lines stay comments); an ``#INCLUDE`` with no
    name or an unreadable file is reported and passed over (sim/axis/ini_with_includes)."""
    folder = os.path.dirname(os.path.abspath(src))
    out: list[tuple[str, int, str]] = []
    lines = _text_of(src).splitlines()
    # The script expands only a file with an #INCLUDE at the start of a line (grep
    # "^#INCLUDE"); then every line whose first word is #INCLUDE (`read a b`).
    expand = any(t.startswith("#INCLUDE") for t in lines)
    for number, raw in enumerate(lines, start=1):
        words = raw.split(None, 1)
        if not expand or not words or words[0] != "#INCLUDE":
            out.append(("", number, raw))
            continue
        if len(words) < 2:
            ini.include_problems.append((number, "#INCLUDE with no file name"))
            continue
        name = os.path.expandvars(os.path.expanduser(words[1].strip()))
        target = os.path.join(folder, name)
        try:
            text = _text_of(target)
        except IniError as e:
            ini.include_problems.append((number, f"#INCLUDE {words[1].strip()}: {e.message}"))
            continue
        out += [(target, n, t) for n, t in enumerate(text.splitlines(), start=1)]
    return out


def read_ini(path: str | os.PathLike[str]) -> IniFile:
    """Read ``path`` as LinuxCNC's INI reader does (module docstring). An unreadable file,
    a line that is neither a comment, a section nor ``KEY = value``, or a key before any
    section is an :class:`IniError` at its line.

    A PathPilot (Tormach) machine file names the file it overlays in ``[INI_CONFIG]
    BASE_INI_FILE``: PathPilot's ``makeini.py`` writes LinuxCNC's INI from that base with
    every ``[SECTION]KEY`` of this one set in it (replaced, or added), so that is what is
    read (`_onto_base`)."""
    ini = _read_one(os.fspath(path))
    base = ini.raw("INI_CONFIG", "BASE_INI_FILE")
    return ini if base is None else _onto_base(ini, base)


def _onto_base(ini: IniFile, base_entry: Entry) -> IniFile:
    """``ini``'s keys set in the file its ``[INI_CONFIG]BASE_INI_FILE`` names (relative to
    its folder), as PathPilot's makeini.py merges them: each key of ``ini`` (but
    ``[INI_CONFIG]``'s) replaces the base's, or is added to its section, or its section is
    added. Each entry keeps the file it stands in (``Entry.file``: the base's path)."""
    name = _without_comment(base_entry.value)
    target = os.path.join(os.path.dirname(os.path.abspath(ini.path)), name)
    if not name or os.path.abspath(target) == os.path.abspath(ini.path):
        raise ini.error(base_entry, "INI_CONFIG", "BASE_INI_FILE", f" = {name!r}: names no "
                        "other file (PathPilot's base INI, which this one overlays)")
    try:
        base = _read_one(target)
    except IniError as unread:
        raise ini.error(base_entry, "INI_CONFIG", "BASE_INI_FILE", f" = {name}: PathPilot's "
                        f"base INI, which this one overlays: {unread.message}") from None
    merged = IniFile(ini.path)
    for section, entries in base.sections.items():
        merged.sections[section] = [
            Entry(e.section, e.key, e.value, e.line, e.file or target) for e in entries]
        merged.header_lines[section] = base.header_lines[section]
        merged.header_files[section] = base.header_files.get(section, target)
    for section, entries in ini.sections.items():
        if section == "INI_CONFIG":
            continue
        if section not in merged.sections:
            merged.sections[section] = []
            merged.header_lines[section] = ini.header_lines[section]
            if section in ini.header_files:
                merged.header_files[section] = ini.header_files[section]
        into = merged.sections[section]
        for e in entries:
            at = next((i for i, old in enumerate(into) if old.key == e.key), None)
            into[:] = [old for old in into if old.key != e.key]
            into.insert(len(into) if at is None else at, e)
    merged.skipped = list(ini.skipped)
    merged.skipped_included = (list(ini.skipped_included) + [(target, n) for n in base.skipped]
                               + list(base.skipped_included))
    merged.include_problems = list(ini.include_problems)
    merged.base_problems = [(target, n, problem) for n, problem in base.include_problems]
    merged.base = (target, base_entry)
    return merged


def _read_one(src: str) -> IniFile:
    """One INI file (its ``#INCLUDE`` lines expanded), as LinuxCNC reads it."""
    ini = IniFile(src)
    current: str | None = None
    pending, pending_line = "", 0
    for file, number, raw in _expanded_lines(src, ini):
        here = file or src
        line = raw.rstrip()
        if line.endswith("\\"):  # continuation: counted at the first line
            if not pending:
                pending_line = number
            pending += line[:-1]
            continue
        if pending:
            line, number, pending = pending + line, pending_line, ""
        stripped = line.strip()
        if not stripped or stripped[0] in "#;":
            continue
        if stripped[0] == "[":
            end = stripped.find("]")
            name = stripped[1:end].strip() if end > 0 else ""
            if not name:
                raise IniError(here, number, f"invalid section header {stripped!r}")
            current = name
            # A section given twice is merged (LinuxCNC warns and merges).
            ini.sections.setdefault(name, [])
            if name not in ini.header_lines:
                ini.header_lines[name] = number
                if file:
                    ini.header_files[name] = file
            continue
        key, eq, value = stripped.partition("=")
        if not eq or not key.strip():
            if file:
                ini.skipped_included.append((file, number))
            else:
                ini.skipped.append(number)
            continue
        if current is None:
            raise IniError(here, number, f"{key.strip()} comes before any [SECTION]")
        ini.sections[current].append(Entry(current, key.strip(), value.strip(), number, file))
    return ini


# --------------------------------------------------------------------------
# The import
# --------------------------------------------------------------------------


@dataclass
class Imported:
    """What an INI file gives a base machine.

    ``values``: key path → SI value (``axes.x.controller.kp``); ``sources``: the same key
    paths → the comment that says which INI key (and line) it came from and how it was
    converted; ``warnings``: what could not be mapped or looks wrong, for stderr and the
    file's header; ``notes``: the assumptions, for the header."""

    path: str
    values: dict[str, Any] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    entries: dict[str, Entry] = field(default_factory=dict)

    def set(self, path: str, value: Any, source: str, entry: Entry | None = None) -> None:
        # Nine digits: the INI's own figures survive, a unit conversion's float noise
        # (0.025400000000000002) does not reach the printed file.
        self.values[path] = float(f"{value:.9g}") if isinstance(value, float) else value
        self.sources[path] = source
        if entry is not None:
            self.entries[path] = entry

    def machine(self, base: Machine) -> Machine:
        """``base`` with the imported values; a value the machine refuses (a negative gain,
        a home outside the limits) is an :class:`IniError` at the INI line it came from."""
        try:
            return base.with_values(self.values)
        except ConfigError as e:
            entry = self.entries.get(e.path)
            if entry is None:
                raise IniError(self.path, 0, f"{e.path}: {e.message}") from None
            # A plausibility bound's guess at a unit typed wrong ("probably a length in mm
            # typed as m") is about a file typed in SI; here the importer converted the value.
            message = re.sub(r";\s*probably [^(]*", " ", e.message).strip()
            if e.path.endswith(("sled.min_limit_m", "sled.max_limit_m")):
                # `unchecked:` is a machine file's key: no use to an INI's reader. A soft
                # limit metres out is LinuxCNC's way of having none (DCS-M4's ±8000 mm).
                message = re.sub(r"\s*\(a value meant so goes under `unchecked: [^)]*\)", "",
                                 message)
                message += (": LinuxCNC takes a soft limit this far (it is none: the travel "
                            "ends at the limit switches), the simulation needs the travel; "
                            f"write the machine's own travel in [{entry.section}]MIN_LIMIT and "
                            "MAX_LIMIT (of a copy of the INI) and import that")
            raise IniError(entry.file or self.path, entry.line,
                           f"{entry.name} = {_without_comment(entry.value)} gives {e.path}: "
                           f"{message}") from None


@dataclass(frozen=True)
class _Joint:
    """One imported axis: its letter's minimill axis, the sections that describe it."""

    axis: str          # x, y, z
    joint: str         # the joint section ([JOINT_n], or the 2.7 [AXIS_n])
    axis_section: str | None  # the 2.8 [AXIS_L], if present


def _kinematics(ini: IniFile) -> tuple[list[tuple[int, str]], Entry | None]:
    """``(joint number, letter)`` of every joint, by ``[KINS]KINEMATICS`` (2.8+, returned
    too) or the 2.7 ``[AXIS_n]`` numbers."""
    joints = sorted(int(s[6:]) for s in ini.sections if s.startswith("JOINT_") and s[6:].isdigit())
    if not joints:
        old = sorted(int(s[5:]) for s in ini.sections if s.startswith("AXIS_") and s[5:].isdigit())
        if not old:
            raise IniError(ini.path, 0, "no [JOINT_n] (LinuxCNC 2.8+) or [AXIS_n] (2.7) "
                           "section: not a LinuxCNC machine configuration")
        return [(n, _LETTERS[n]) for n in old if n < len(_LETTERS)], None
    kins = ini.get("KINS", "KINEMATICS")
    if kins is None:
        raise ini.error(None, "KINS", "KINEMATICS", " is missing: it says which joint moves "
                        "which axis (e.g. KINEMATICS = trivkins coordinates=XYZ)")
    words = _without_comment(kins.value).split()
    if not words or words[0] != "trivkins":
        raise ini.error(kins, "KINS", "KINEMATICS", f" = {kins.value!r}: only trivkins (one "
                        "joint per axis) maps onto minimill's three drives; other kinematics "
                        "move several joints for one axis")
    coords = _LETTERS
    for w in words[1:]:
        k, _, v = w.partition("=")
        if k.lower() == "coordinates":
            coords = v.upper()
    bad = [c for c in coords if c not in _LETTERS]
    if bad:
        raise ini.error(kins, "KINS", "KINEMATICS", f": coordinates={coords}: {bad[0]!r} is "
                        "not a LinuxCNC axis letter")
    return [(n, coords[n]) for n in joints if n < len(coords)], kins


def _joints(ini: IniFile, imp: Imported) -> list[_Joint]:
    """The joints of X, Y and Z; rotary ones are skipped (a warning), anything else refused."""
    new_layout = any(s.startswith("JOINT_") for s in ini.sections)
    seen: dict[str, str] = {}
    out = []
    mapping, kins = _kinematics(ini)
    for n, letter in mapping:
        section = f"JOINT_{n}" if new_layout else f"AXIS_{n}"
        line = ini.section_line(section)
        at_section = f"{ini.file_of(None, section)}:{line}"
        # What says which axis the joint drives: trivkins' coordinates=, or the 2.7 number.
        by = (f"[KINS]KINEMATICS = {_without_comment(kins.value)}: joint {n}, [{section}],"
              if kins is not None else f"[{section}]")
        at, at_file = ((kins.line, ini.file_of(kins)) if kins is not None
                       else (line, ini.file_of(None, section)))
        if letter in _ROTARY:
            imp.warnings.append(f"{at_section}: [{section}] drives the rotary {letter} "
                                "axis: minimill's machine has X, Y and Z only; not imported")
            continue
        if letter not in "XYZ":
            raise IniError(at_file, at, f"{by} drives the {letter} axis: minimill's machine "
                           "has X, Y and Z only, and a linear axis that carries part of the "
                           "motion cannot be left out; remove it from a copy of the file")
        if letter in seen:
            raise IniError(at_file, at, f"{by} drives {letter}, as [{seen[letter]}] does (a "
                           "gantry): minimill has one drive per axis; keep one of the two "
                           "joints in a copy of the file")
        seen[letter] = section
        kind = ini.get(section, "TYPE")
        if kind is not None and _without_comment(kind.value).upper() == "ANGULAR":
            raise ini.error(kind, section, "TYPE", f" = ANGULAR, but the joint drives the "
                            f"linear {letter} axis")
        axis_section = f"AXIS_{letter}" if new_layout and f"AXIS_{letter}" in ini.sections else None
        out.append(_Joint(letter.lower(), section, axis_section))
    if not out:
        raise IniError(ini.path, 0, "no joint drives X, Y or Z")
    for a in AXES:
        if a not in {j.axis for j in out}:
            imp.warnings.append(f"{ini.path}: no joint drives {a.upper()}: axes.{a} stays the "
                                "base machine's")
    return out


def _unit_m(ini: IniFile) -> tuple[float, Entry]:
    """The machine unit in metres, from ``[TRAJ]LINEAR_UNITS``: a name (mm, metric, in,
    inch, imperial) or a number of machine units per mm (LinuxCNC's initraj.cc)."""
    e = ini.get("TRAJ", "LINEAR_UNITS")
    if e is None:
        raise ini.error(None, "TRAJ", "LINEAR_UNITS", " is missing: every length of the file "
                        "is in these units (LinuxCNC refuses to start without it too); add "
                        "LINEAR_UNITS = mm or inch")
    text = _without_comment(e.value)
    per_mm = _UNIT_NAMES.get(text.lower())
    if per_mm is None:
        try:
            per_mm = float(text)
        except ValueError:
            per_mm = None
    if per_mm is None or not (math.isfinite(per_mm) and per_mm > 0):
        raise ini.error(e, "TRAJ", "LINEAR_UNITS", f" = {text!r}: not a unit LinuxCNC "
                        "knows: mm, metric, in, inch, imperial, or a number of machine units "
                        "per mm (0.03937 for inch)")
    return 1e-3 / per_mm, e


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _where(e: Entry) -> str:
    return f"{e.name} = {_fmt(float(_without_comment(e.value)))} ({e.line_text})"


def import_ini(path: str | os.PathLike[str], base: Machine, amplifier: str = "pwm") -> Imported:
    """The machine overrides of the LinuxCNC INI ``path`` on ``base`` (whose motor, screw
    and supply voltage stand for the user's: the INI holds none of them), with where each
    came from. ``amplifier``: what pid(9)'s output drives, ``pwm`` (a voltage-mode H-bridge,
    the only one that maps) or ``velocity``/``torque`` (refused). A bad file is an
    :class:`IniError` naming ``FILE:LINE [SECTION]KEY``."""
    src = os.fspath(path)
    if amplifier not in AMPLIFIERS:
        raise ValueError(f"amplifier must be one of {', '.join(AMPLIFIERS)}, got {amplifier!r}")
    if amplifier != "pwm":
        what = ("closes its own speed loop: pid(9)'s output is a speed command there"
                if amplifier == "velocity" else
                "closes its own current loop: pid(9)'s output is a torque (current) command")
        raise AmplifierRefused(
            f"--amplifier {amplifier}: such an amplifier {what}, while minimill's PID drives "
            "the winding voltage of a PWM bridge, so P, I, D and FF1/FF2 have no voltage-mode "
            "equivalent (their units differ, not only their scale). Import with --amplifier pwm "
            "only for a voltage-mode PWM drive; for a velocity or torque drive use "
            "controller.type: cascade (its velocity and current loops are those drives') and "
            "minimill config --design or minimill tune")
    ini = read_ini(src)
    imp = Imported(src)
    for line, problem in ini.include_problems:
        imp.warnings.append(f"{src}:{line}: {problem}: passed over, as LinuxCNC's linuxcnc "
                            "script does (it says so and starts without it)")
    for file, line, problem in ini.base_problems:
        imp.warnings.append(f"{file}:{line}: {problem}: passed over, as LinuxCNC's linuxcnc "
                            "script does (it says so and starts without it)")
    if ini.base is not None:
        target, entry = ini.base
        imp.notes.append(f"{entry.name} = {_without_comment(entry.value)} ({entry.line_text}): "
                         f"a PathPilot machine file; read as PathPilot's makeini.py writes "
                         f"LinuxCNC's INI: {target} with this file's keys set in it")
    for where in [f"{src}:{n}" for n in ini.skipped] + [f"{f}:{n}" for f, n in ini.skipped_included]:
        imp.warnings.append(f"{where}: neither a comment, a [SECTION] nor KEY = value: "
                            "passed over, as LinuxCNC 2.9's reader does (2.10's refuses it)")
    unit, unit_entry = _unit_m(ini)
    unit_text = f"{_without_comment(unit_entry.value)} = {unit * 1e3:g} mm"
    imp.notes.append(f"machine unit: {unit_entry.name} = {unit_text} ({unit_entry.line_text})")
    joints = _joints(ini, imp)
    _servo(ini, imp)
    # (imported here: the HAL reader builds on this module's INI types)
    from minimill.linuxcnc_hal import read_hal

    read = read_hal(ini, {int(j.joint.rpartition("_")[2]): j.joint for j in joints})
    ini.overrides.update(read.overrides)
    imp.warnings += read.warnings
    imp.notes += read.notes
    hal = read.outputs
    # LinuxCNC ≤ 2.9 plans trapezoids (its planner has no jerk limit): the same profile here;
    # 2.10's S-curve planner (PLANNER_TYPE = 1) limits each joint's and axis's MAX_JERK.
    planner = ini.get("TRAJ", "PLANNER_TYPE")
    scurve = planner is not None and _without_comment(planner.value) == "1"
    for j in joints:
        jerk = _both(ini, j, "MAX_JERK") if scurve else []
        if jerk:
            value, e = min(jerk, key=lambda f: f[0])
            if value <= 0:
                raise ini.error(e, e.section, "MAX_JERK", f" = {_fmt(value)}: a jerk limit "
                                "must be above 0")
            imp.set(f"axes.{j.axis}.limits.max_jerk_m_per_s3", value * unit,
                    f"{_where(e)} × {unit:g} m ([TRAJ]PLANNER_TYPE = 1: S-curves)", e)
        elif scurve:
            imp.notes.append(f"[TRAJ]PLANNER_TYPE = 1 but no [{j.joint}]MAX_JERK: "
                             f"axes.{j.axis}.limits.max_jerk_m_per_s3 stays the base machine's")
        else:
            imp.set(f"axes.{j.axis}.limits.max_jerk_m_per_s3", 0.0,
                    "0: LinuxCNC's trajectory planner (no [TRAJ]PLANNER_TYPE = 1) makes "
                    "trapezoids, no jerk limit")
    supply = {j.axis: float(base.axis_dict(j.axis)["motor"]["supply_voltage_v"]) for j in joints}
    imp.notes.append("supply voltage V_s (not in the INI): the base machine's "
                     + ", ".join(f"axes.{a}.motor.supply_voltage_v = {v:g} V"
                                 for a, v in supply.items())
                     + "; the motor, screw and sled are the base machine's too")
    steppers = []
    for j in joints:
        kind = _drive_kind(ini, j, hal)
        fed = read.stepgen_feedback.get(int(j.joint.rpartition("_")[2]))
        _frame(ini, imp, j, unit, ferror=not (kind == "stepper" and fed))
        if kind == "stepper" and fed:
            # LinuxCNC's following error is motor-pos-cmd − motor-pos-fb: fed back from the
            # step generator's own count it is a few steps of stepgen lag (a 0.005 mm FERROR
            # holds there), far below what the base machine's servo lags by.
            pin = ("joint" if j.joint.startswith("JOINT_") else "axis") + \
                f".{j.joint.rpartition('_')[2]}.motor-pos-fb"
            imp.notes.append(f"[{j.joint}]FERROR and MIN_FERROR not imported: {fed} feeds "
                             f"{pin}, so LinuxCNC's "
                             "following error there is the step generator's count against its "
                             "command (an open loop), not a servo's lag; "
                             f"axes.{j.axis}.limits.ferror_m and min_ferror_m stay the base "
                             "machine's")
        lead = float(base.axis_dict(j.axis)["screw"]["lead_m"])
        _encoder(ini, imp, j, unit, lead)
        if kind == "stepper":
            steppers.append(j)
            continue
        if kind == "none":
            imp.notes.append(f"[{j.joint}] has no PID gains (P): axes.{j.axis}.controller stays "
                             "the base machine's")
            continue
        if kind == "sim":
            imp.notes.append(f"[{j.joint}]: P = 0 with FF0 = 1 is a simulated joint (its "
                             f"output is its command): axes.{j.axis}.controller stays the base "
                             "machine's")
            continue
        _pid(ini, imp, j, unit, supply[j.axis])
    if steppers:
        imp.warnings.append(
            f"{src}: {', '.join(f'[{j.joint}]' for j in steppers)} drive a step generator "
            "(STEPGEN_*/STEP_SCALE keys, or a stepgen in the HAL file): not a servo drive, so "
            "their PID (if any) commands a step rate, not a voltage; only the frame, limits, "
            "following-error limits (where an encoder, not the step generator, feeds the "
            "joint back) and servo rate were imported, the drive (motor, encoder, controller) "
            "stays the base machine's servo")
    if hal == "unknown":
        imp.notes.append("no [HAL]HALFILE beside the INI names a pwmgen, DAC or stepgen: the "
                         "gains were converted for --amplifier pwm, a voltage-mode PWM bridge")
    if hal == "dac":
        imp.warnings.append(
            f"{src}: the HAL files drive a DAC and no PWM generator: a ±10 V analog output "
            "usually commands a velocity or torque amplifier, whose gains do not map onto a "
            "voltage-mode PID (--amplifier); the gains were converted as for a PWM bridge whose "
            "full output (OUTPUT_SCALE) is the supply voltage")
    return imp


def _servo(ini: IniFile, imp: Imported) -> None:
    found = ini.number("EMCMOT", "SERVO_PERIOD")
    if found is None:
        imp.notes.append("no [EMCMOT]SERVO_PERIOD: servo.rate_hz stays the base machine's")
        return
    period_ns, e = found
    if period_ns <= 0:
        raise ini.error(e, "EMCMOT", "SERVO_PERIOD", f" = {_fmt(period_ns)}: must be a period above 0 ns")
    imp.set("servo.rate_hz", 1e9 / period_ns,
            f"1e9 / {_where(e)} ns: LinuxCNC's servo thread", e)


def _both(ini: IniFile, j: _Joint, key: str) -> list[tuple[float, Entry]]:
    """``key`` of the joint's section and of its 2.8 ``[AXIS_L]`` (both limit the axis)."""
    out = []
    for section in (j.joint, j.axis_section):
        if section is not None and (found := ini.number(section, key)) is not None:
            out.append(found)
    return out


def _frame(ini: IniFile, imp: Imported, j: _Joint, u: float, ferror: bool = True) -> None:
    """Travel, home, velocity, acceleration and (``ferror``) following-error limits of one
    axis."""
    a = j.axis
    for key, path, pick, what in (
            ("MIN_LIMIT", "sled.min_limit_m", max, "soft limit"),
            ("MAX_LIMIT", "sled.max_limit_m", min, "soft limit"),
            ("MAX_VELOCITY", "limits.max_velocity_m_per_s", min, "velocity limit"),
            ("MAX_ACCELERATION", "limits.max_acceleration_m_per_s2", min, "acceleration limit")):
        found = _both(ini, j, key)
        if not found:
            imp.notes.append(f"no [{j.joint}]{key}: axes.{a}.{path} stays the base machine's")
            continue
        value, e = pick(found, key=lambda f: f[0])
        both = (f" (the tighter of [{j.joint}] and [{j.axis_section}]: LinuxCNC applies both)"
                if len(found) == 2 and found[0][0] != found[1][0] else "")
        if key.startswith("MAX_") and key != "MAX_LIMIT" and value <= 0:
            raise ini.error(e, e.section, key, f" = {_fmt(value)}: a {what} must be above 0")
        imp.set(f"axes.{a}.{path}", value * u, f"{_where(e)} × {u:g} m{both}", e)
    # HOME and the following-error limits are the joint's; LinuxCNC's defaults where absent
    # (inijoint.cc: HOME 0, FERROR 1, MIN_FERROR = FERROR).
    home = ini.number(j.joint, "HOME")
    if home is None:
        imp.set(f"axes.{a}.sled.home_m", 0.0, f"[{j.joint}]HOME absent: LinuxCNC's default 0")
    else:
        imp.set(f"axes.{a}.sled.home_m", home[0] * u, f"{_where(home[1])} × {u:g} m", home[1])
    if not ferror:
        return
    _ferror(ini, imp, j, u)


def _ferror(ini: IniFile, imp: Imported, j: _Joint, u: float) -> None:
    """The following-error limits of one axis: FERROR and MIN_FERROR (LinuxCNC's defaults,
    inijoint.cc: FERROR 1 unit, MIN_FERROR = FERROR)."""
    a = j.axis
    ferror = ini.number(j.joint, "FERROR")
    if ferror is None:
        ferror_v, ferror_src, ferror_e = 1.0, f"[{j.joint}]FERROR absent: LinuxCNC's default 1 unit", None
    else:
        ferror_v, ferror_src, ferror_e = ferror[0], _where(ferror[1]), ferror[1]
    imp.set(f"axes.{a}.limits.ferror_m", ferror_v * u, f"{ferror_src} × {u:g} m", ferror_e)
    min_ferror = ini.number(j.joint, "MIN_FERROR")
    if min_ferror is None:
        imp.set(f"axes.{a}.limits.min_ferror_m", ferror_v * u,
                f"[{j.joint}]MIN_FERROR absent: LinuxCNC takes FERROR", ferror_e)
    else:
        imp.set(f"axes.{a}.limits.min_ferror_m", min_ferror[0] * u,
                f"{_where(min_ferror[1])} × {u:g} m", min_ferror[1])
        if min_ferror[0] > ferror_v:
            # LinuxCNC's limit max(MIN_FERROR, FERROR·|v|/v_max) is MIN_FERROR at every speed
            # up to v_max then; minimill asks ferror_m >= min_ferror_m, so both are MIN_FERROR:
            # the same limit.
            imp.set(f"axes.{a}.limits.ferror_m", min_ferror[0] * u,
                    f"{_where(min_ferror[1])} × {u:g} m: MIN_FERROR is above FERROR "
                    f"{_fmt(ferror_v)}, so LinuxCNC's limit is MIN_FERROR at every speed",
                    min_ferror[1])
            imp.warnings.append(f"{ini.loc(min_ferror[1])}: {min_ferror[1].name} = "
                                f"{_fmt(min_ferror[0])} is above FERROR {_fmt(ferror_v)}: the "
                                "limit is MIN_FERROR at every speed, so limits.ferror_m takes "
                                "it too (minimill asks ferror_m >= min_ferror_m)")


def _encoder(ini: IniFile, imp: Imported, j: _Joint, u: float, lead: float) -> None:
    """``encoder.counts_per_rev`` from the counts per machine unit, through the base's lead:
    a motor encoder turns once per lead of travel, so counts/rev = |scale|·lead/u (a linear
    scale, ``mount: sled``, reads lead/N per count: the same N)."""
    found = ini.number(j.joint, "ENCODER_SCALE") or ini.number(j.joint, "INPUT_SCALE")
    if found is None:
        imp.notes.append(f"no [{j.joint}]INPUT_SCALE or ENCODER_SCALE: axes.{j.axis}.encoder "
                         "stays the base machine's")
        return
    scale, e = found
    other = ini.number(j.joint, "INPUT_SCALE")
    if e.key == "ENCODER_SCALE" and other is not None and other[0] != scale:
        imp.warnings.append(f"{ini.loc(e)}: [{j.joint}] gives both ENCODER_SCALE "
                            f"{_fmt(scale)} and INPUT_SCALE {_fmt(other[0])}: ENCODER_SCALE "
                            "taken (pncconf's encoder scale)")
    counts = abs(scale) * lead / u
    n = round(counts)
    if n < 1:
        raise ini.error(e, j.joint, e.key, f" = {_fmt(scale)}: {counts:.3g} counts per "
                        f"{lead * 1e3:g} mm lead; an encoder needs at least one")
    off = (n - counts) / counts
    rounding = f", rounded from {counts:.10g} ({off * 100:+.2g} %)" if abs(off) > 1e-12 else ""
    sign = " (its sign is the wiring's: the magnitude)" if scale < 0 else ""
    imp.set(f"axes.{j.axis}.encoder.counts_per_rev", n,
            f"|{_where(e)}| counts/unit × lead {lead * 1e3:g} mm / {u * 1e3:g} mm{sign}"
            f"{rounding}", e)


def _drive_kind(ini: IniFile, j: _Joint, hal: str) -> str:
    """``servo``, ``stepper``, ``sim`` (P = 0 and FF0 = 1: the output is the command) or
    ``none`` (no P)."""
    if any(ini.get(j.joint, k) is not None for k in _STEPPER_KEYS) or hal == "stepgen":
        return "stepper"
    p = ini.number(j.joint, "P")
    if p is None:
        return "none"
    ff0 = ini.number(j.joint, "FF0")
    if p[0] == 0.0 and ff0 is not None and ff0[0] != 0.0:
        return "sim"
    return "servo"


def _pid(ini: IniFile, imp: Imported, j: _Joint, u: float, supply: float) -> None:
    """pid(9)'s gains as minimill's PID: one output unit is V_s/|OUTPUT_SCALE| volts, one
    machine unit u metres (docs/linuxcnc.md)."""
    a, s = j.axis, j.joint
    out_scale, oe = ini.required(s, "OUTPUT_SCALE", "the PID's output is in its units "
                                 "(pwmgen duty = output / OUTPUT_SCALE), so no gain converts "
                                 "to volts without it")
    if out_scale == 0:
        raise ini.error(oe, s, "OUTPUT_SCALE", " = 0: the output would be divided by zero")
    volts = supply / abs(out_scale)  # V per output unit
    # (a scale the HAL sets names its line: the INI's OUTPUT_SCALE is not the one used then)
    scale = "OUTPUT_SCALE" if oe.name == f"[{s}]OUTPUT_SCALE" else oe.name
    scale_at = "" if scale == "OUTPUT_SCALE" else f" ({oe.line_text})"
    per = f"× {supply:g} V / (|{scale}| {_fmt(abs(out_scale))}{scale_at} × {u:g} m)"
    imp.set(f"axes.{a}.controller.type", "pid", f"[{s}] has pid(9)'s gains: minimill's PID law")
    for key, path, unit in (("P", "kp", ""), ("I", "ki", ""), ("D", "kd", ""),
                            ("FF1", "kvff", ""), ("FF2", "kaff", "")):
        found = ini.number(s, key)
        value, e = (0.0, None) if found is None else found
        src = (f"{_where(e)} {per}" if e is not None
               else f"[{s}]{key} absent: pid(9)'s default 0")
        imp.set(f"axes.{a}.controller.{path}", value * volts / u, src + unit, e)
    imp.set(f"axes.{a}.controller.derivative_filter_hz", 0.0,
            "0: pid(9) differences the error with no filter")
    imp.set(f"axes.{a}.controller.friction_compensation", 0.0,
            "0: pid(9) has no friction feed-forward")
    db = ini.number(s, "DEADBAND")
    if db is not None:
        if db[0] < 0:
            raise ini.error(db[1], s, "DEADBAND", f" = {_fmt(db[0])}: a dead band is >= 0")
        imp.set(f"axes.{a}.controller.deadband_m", db[0] * u, f"{_where(db[1])} × {u:g} m", db[1])
    else:
        imp.set(f"axes.{a}.controller.deadband_m", 0.0, f"[{s}]DEADBAND absent: pid(9)'s default 0")
    for key, why in _NO_COUNTERPART.items():
        found = ini.number(s, key)
        if found is not None and found[0] != 0.0:
            imp.warnings.append(f"{ini.loc(found[1])}: {found[1].name} = "
                                f"{_fmt(found[0])} not imported: {why}")
    _max_output(ini, imp, j, out_scale, supply)


def _max_output(ini: IniFile, imp: Imported, j: _Joint, out_scale: float, supply: float) -> None:
    """pid(9)'s ``maxoutput`` is the drive's voltage clamp at V_s·MAX_OUTPUT/|OUTPUT_SCALE|:
    minimill's PID clamps at the supply, so a clamp below it is the supply the winding
    sees (``motor.supply_voltage_v``: the model's only use of it is that clamp and what is
    judged against it); one at or above it never binds (the duty saturates at 100 %)."""
    found = ini.number(j.joint, "MAX_OUTPUT")
    if found is None or found[0] == 0.0:
        imp.notes.append(f"[{j.joint}]MAX_OUTPUT {'0' if found else 'absent'}: no clamp but "
                         f"the supply (axes.{j.axis}.motor.supply_voltage_v)")
        return
    limit, e = abs(found[0]), found[1]
    clamp = supply * limit / abs(out_scale)
    if clamp >= supply:
        imp.notes.append(f"{_where(e)}: {clamp:g} V at OUTPUT_SCALE {_fmt(abs(out_scale))}, at "
                         f"or above the {supply:g} V supply, which clamps first")
        return
    imp.set(f"axes.{j.axis}.motor.supply_voltage_v", clamp,
            f"{supply:g} V × {_where(e)} / |OUTPUT_SCALE| {_fmt(abs(out_scale))}: pid(9)'s "
            "output clamp, the largest voltage the drive applies (the gains are converted at "
            f"the {supply:g} V supply)", e)


def header(imp: Imported, base_name: str) -> str:
    """The comment lines that open the printed machine file: where it came from, the
    assumptions and the warnings."""
    lines = [f"Imported from the LinuxCNC configuration {imp.path}",
             f"by minimill config --from-linuxcnc, on the base machine {base_name!r} (its "
             "motor, screw, sled and supply stand for yours: the INI holds none of them).",
             "Each imported value's comment names the INI key and line it came from; the rest",
             "are the base machine's. Conversions: docs/linuxcnc.md."]
    lines += [f"note: {n}" for n in imp.notes]
    lines += [f"warning: {w}" for w in imp.warnings]
    return "\n".join(f"# {line}" for line in lines) + "\n"


def imported_machine(path: str | os.PathLike[str], base: Machine,
                     amplifier: str = "pwm") -> tuple[Machine, Imported]:
    """:func:`import_ini` applied to ``base``: the machine and what was imported. An axis
    that keeps the base's cascade (a stepper joint, one without PID gains) at another servo
    rate gets it designed again for that rate by the default's rule
    (:meth:`Machine.with_designed_gains`): its current loop was designed for the base's
    period, and at LinuxCNC's 1 ms it is unstable (|z| = 3.8)."""
    imp = import_ini(path, base, amplifier)
    m = imp.machine(base)
    if m.servo_rate_hz != base.servo_rate_hz:
        kept = "".join(a for a in AXES if f"axes.{a}.controller.type" not in imp.values
                       and m.axis_dict(a)["controller"]["type"] == "cascade")
        if kept:
            designed = m.with_designed_gains(kept)
            # Its record too: the chip load and cutting speed the base's files set (or left
            # to follow the material) are judged as in the written file, read back.
            m = Machine(designed.to_dict(), m.name, designed.given)
            imp.notes.append(
                f"{', '.join(f'axes.{a}' for a in kept)} keep the base machine's cascade, "
                f"designed again for servo.rate_hz = {m.servo_rate_hz:g} Hz by the default's "
                "rule (minimill config --design): the base's gains were for "
                f"{base.servo_rate_hz:g} Hz")
    return m, imp


def _leaves(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``section.key`` (``axes.x.motor.key``) → value of a machine's nested dict."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        if isinstance(v, Mapping):
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def base_notes(machine: Machine, base: Machine, base_name: str) -> dict[str, str]:
    """Comments for the values that are neither imported nor the default's: the schema's
    reasons describe the default's values (``lead_m: 0.004  # the seed: 10 mm/rev``), so
    beside a base machine's own motor, screw or sled they would mislead; a kept cascade
    designed again for the INI's servo rate is neither the base's nor the default's.
    (Material and drilling keys carry their preset's sources already.)"""
    default = _leaves(Machine.default().to_dict())
    had = _leaves(base.to_dict())
    out = {}
    for path, value in _leaves(machine.to_dict()).items():
        if path.split(".")[0] in ("material", "drilling") or path not in default:
            continue
        if value == default[path]:
            continue
        out[path] = (f"the base machine's ({base_name}), not the default's" if value == had.get(path)
                     else "designed again for servo.rate_hz by the default's rule "
                          "(minimill config --design)")
    return out


def yaml_text(machine: Machine, imp: Imported, base_name: str,
              base: Machine | None = None) -> str:
    """The commented machine file: :func:`header`, then the machine with each imported
    value's comment naming its INI key and, given ``base``, each of the base machine's own
    values saying so (:func:`base_notes`)."""
    notes: Mapping[str, str] = {**(base_notes(machine, base, base_name) if base is not None else {}),
                                **imp.sources}
    return header(imp, base_name) + machine.to_yaml(notes=notes)
