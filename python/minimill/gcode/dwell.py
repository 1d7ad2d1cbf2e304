"""Dwells long enough to be a unit mistake.

LinuxCNC's (and grbl's) ``G4 P`` and the ``P`` of the G82/G89 cycles are
seconds. Controllers and posts that write milliseconds there (Marlin's ``G4 P``,
Fanuc-style ``G82 ... P500``) give programs whose dwells run 1000 times too
long on a LinuxCNC machine: a spindle run-up of ``G4 P1000`` becomes 16.7
minutes, and the simulated cycle time with it. The program is read as LinuxCNC
reads it; `long_dwell_warning` names the dwells past `LONG_DWELL_S`.
"""

from __future__ import annotations

from minimill.gcode.moves import KIND_CODE, RECORD, MoveTable

#: A dwell longer than this is named, s. What a milling program waits for is seconds: a
#: spindle's run-up (2-10 s for a 24 000 rpm spindle with its VFD's ramp), coolant
#: reaching the cut, a chip-breaking pause at the bottom of a hole (fractions of a
#: second); a minute or more is a pause for the operator (M0 says that) or milliseconds
#: written where seconds are read.
LONG_DWELL_S = 60.0
#: Dwells named in the warning; the rest are counted.
_SHOWN = 5


def long_dwell_warning(table: MoveTable) -> str | None:
    """The warning naming the dwells longer than `LONG_DWELL_S`, or None."""
    dwell = KIND_CODE["dwell"]
    records = table.records
    long = [(int(records[i * RECORD + 5]), seconds)
            for i, (_centre, _turns, seconds) in sorted(table.extras.items())
            if seconds > LONG_DWELL_S and records[i * RECORD] == dwell]
    if not long:
        return None
    shown = ", ".join(f"line {line} ({seconds:g} s)" for line, seconds in long[:_SHOWN])
    more = f" and {len(long) - _SHOWN} more" if len(long) > _SHOWN else ""
    return (f"{len(long)} dwell{'s' if len(long) > 1 else ''} longer than "
            f"{LONG_DWELL_S:g} s: {shown}{more}; G4 P and the P of G82/G89 are seconds here "
            "(LinuxCNC, grbl): a program that meant milliseconds (Marlin's G4 P, Fanuc-style "
            "cycle P) waits 1000 times too long, and the cycle time with it")
