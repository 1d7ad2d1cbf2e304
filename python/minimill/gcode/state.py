"""The interpreter's modal state: one object that every part of the interpreter reads.

`ModalState` is what a block leaves behind for the next one: the position, the
offsets, the units, the modes of every modal group, the spindle, coolant and
tool, and the canned cycles' memory (`CycleMemory`). The motion emitter, the
canned cycles and the O-word parameters receive it; nothing else keeps modal
values of its own.

Positions and offsets are millimetres in machine coordinates (``pos`` is
where the controlled point is); a program value ``v`` on axis ``a`` lands at
``v * units + offset(a)`` with ``offset = G5x + G92 + tool length``, so changing
an offset never moves the machine, as on a real controller. The start-up modes
are LinuxCNC's.

`SystemParameters` shows the state as the numbered (``#5161``...) and named
(``#<_x>``...) parameters of LinuxCNC's parameter table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from minimill.gcode.errors import LineError
from minimill.gcode.moves import MoveState
from minimill.program import Plane, Vec3

#: Plane name and the (first, second, normal) axis indices of G17, G18 and G19 (times ten).
PLANES: dict[int, tuple[Plane, int, int, int]] = {
    170: ("XY", 0, 1, 2),
    180: ("XZ", 2, 0, 1),
    190: ("YZ", 1, 2, 0),
}
#: The coordinate systems G54..G59.3 (times ten), in parameter order.
COORDINATE_SYSTEMS = (540, 550, 560, 570, 580, 590, 591, 592, 593)


@dataclass(slots=True)
class CycleMemory:
    """What canned cycles remember between blocks, in program units (as LinuxCNC keeps it)."""

    r: float = 0.0
    cc: float = 0.0
    p: float = 0.0
    q: float = 0.0
    #: the initial level of the drilling axis (G98 returns there), and whether it is set
    il: float = 0.0
    il_flag: bool = False


def _three(values: Vec3 = (0.0, 0.0, 0.0)) -> list[float]:
    return [float(values[0]), float(values[1]), float(values[2])]


@dataclass(slots=True)
class ModalState:
    """Position, offsets and modes between blocks (mm, machine coordinates)."""

    pos: list[float] = field(default_factory=_three)
    #: G54..G59.3 offsets, mm
    g5x: list[list[float]] = field(default_factory=lambda: [_three() for _ in range(9)])
    #: index of the active coordinate system in `COORDINATE_SYSTEMS`
    cs: int = 0
    g92: list[float] = field(default_factory=_three)
    g92_saved: list[float] = field(default_factory=_three)
    #: G43 tool length, mm along Z
    tool_z: float = 0.0
    g28: list[float] = field(default_factory=_three)
    g30: list[float] = field(default_factory=_three)
    #: mm per program unit: 1 (G21) or 25.4 (G20)
    units: float = 1.0
    #: motion mode, G code times ten (G80 = 800: none)
    motion: int = 800
    plane: int = 170
    absolute: bool = True
    arc_absolute: bool = False
    inverse_time: bool = False
    #: feed rate, mm/min (units/min programmed)
    feed: float = 0.0
    #: G93 feed: 1/min, as programmed
    inverse_feed: float = 0.0
    speed: float = 0.0
    #: +1 M3, -1 M4, 0 M5
    spindle_dir: int = 0
    tool: int = 0
    selected_tool: int = 0
    mist: bool = False
    flood: bool = False
    coolant_state: str = "off"
    exact_stop: bool = False
    blend_mm: float | None = None
    retract_r_plane: bool = True
    cycle: CycleMemory = field(default_factory=CycleMemory)

    @classmethod
    def at(cls, position_mm: Vec3, work_offset_mm: Vec3) -> ModalState:
        """The start-up state with the machine at ``position_mm`` and G54 = ``work_offset_mm``."""
        state = cls(pos=_three(position_mm))
        state.g5x[0] = _three(work_offset_mm)
        return state

    def offset(self, axis: int) -> float:
        """Machine position (mm) of program zero on ``axis``: G5x + G92 (+ tool length on Z)."""
        value = self.g5x[self.cs][axis] + self.g92[axis]
        return value + self.tool_z if axis == 2 else value

    def program_coord(self, axis: int) -> float:
        """Current position on ``axis`` in program coordinates and units."""
        return (self.pos[axis] - self.offset(axis)) / self.units

    def to_machine(self, axis: int, value: float) -> float:
        """Absolute program value (program units) -> machine mm."""
        return value * self.units + self.offset(axis)

    def coolant(self) -> str:
        """The coolant as a move records it: off, mist, flood or both."""
        if self.mist and self.flood:
            return "both"
        if self.flood:
            return "flood"
        return "mist" if self.mist else "off"

    def move_state(self, exact_stop: bool | None = None) -> MoveState:
        """The modal part of the moves emitted now (``exact_stop`` overrides the path mode)."""
        return MoveState(
            PLANES[self.plane][0],
            self.speed * self.spindle_dir,
            self.tool,
            self.coolant_state,
            self.exact_stop if exact_stop is None else exact_stop,
            self.blend_mm,
        )


class SystemParameters:
    """The modal state seen as LinuxCNC's system parameters (values in program units)."""

    __slots__ = ("current_line", "state")

    def __init__(self, state: ModalState, current_line: Callable[[], int]) -> None:
        self.state = state
        #: the line being executed (``#<_line>``)
        self.current_line = current_line

    def read(self, number: int) -> float | None:
        """Value of system parameter ``number``, or None if it is not one."""
        s = self.state
        u = s.units
        if 5161 <= number <= 5169:
            return s.g28[number - 5161] / u if number <= 5163 else 0.0
        if 5181 <= number <= 5189:
            return s.g30[number - 5181] / u if number <= 5183 else 0.0
        if number == 5210:
            return 1.0 if any(s.g92) else 0.0
        if 5211 <= number <= 5219:
            return s.g92[number - 5211] / u if number <= 5213 else 0.0
        if number == 5220:
            return float(s.cs + 1)
        if 5221 <= number <= 5400 - 11:
            system, index = divmod(number - 5221, 20)
            if system < 9 and index < 3:
                return s.g5x[system][index] / u
            return 0.0 if system < 9 and index < 10 else None
        if number == 5400:
            return float(s.tool)
        if 5401 <= number <= 5409:
            return s.tool_z / u if number == 5403 else 0.0
        if 5420 <= number <= 5428:
            return s.program_coord(number - 5420) if number <= 5422 else 0.0
        return None

    def write(self, number: int, value: float, col: int) -> bool:
        """Set a writable system parameter; False if ``number`` is an ordinary one."""
        s = self.state
        u = s.units
        if 5161 <= number <= 5163:
            s.g28[number - 5161] = value * u
            return True
        if 5181 <= number <= 5183:
            s.g30[number - 5181] = value * u
            return True
        if 5221 <= number <= 5400 - 11:
            system, index = divmod(number - 5221, 20)
            if system < 9 and index < 3:
                s.g5x[system][index] = value * u
                return True
        if self.read(number) is not None:
            raise LineError(
                f"parameter #{number} reflects the interpreter state and is read-only here",
                col,
            )
        return False

    def read_named(self, name: str) -> float | None:
        """Value of the read-only named parameter ``#<name>``, or None if it is not one."""
        s = self.state
        if name in ("_x", "_y", "_z"):
            return s.program_coord("xyz".index(name[1]))
        simple = {
            "_metric": 1.0 if s.units == 1.0 else 0.0,
            "_imperial": 1.0 if s.units != 1.0 else 0.0,
            "_absolute": 1.0 if s.absolute else 0.0,
            "_incremental": 0.0 if s.absolute else 1.0,
            "_feed": s.feed / s.units,
            "_rpm": s.speed,
            "_current_tool": float(s.tool),
            "_selected_tool": float(s.selected_tool),
            "_coord_system": float(COORDINATE_SYSTEMS[s.cs]),
            "_line": float(self.current_line()),
            "_motion_mode": float(s.motion),
            "_plane": float(s.plane),
            "_inverse_time": 1.0 if s.inverse_time else 0.0,
            "_spindle_on": 1.0 if s.spindle_dir else 0.0,
            "_flood": 1.0 if s.flood else 0.0,
            "_mist": 1.0 if s.mist else 0.0,
            "_retract_r_plane": 1.0 if s.retract_r_plane else 0.0,
            "_retract_old_z": 0.0 if s.retract_r_plane else 1.0,
        }
        return simple.get(name)
