"""Session 31: a LinuxCNC soft limit metres out, as a real configuration writes it.

evgeniident/Linuxcnc_DCS_-M4's axis files set ``MIN_LIMIT = -8000`` / ``MAX_LIMIT = 8000``
(mm): LinuxCNC takes them, and with them the soft limits do nothing (the travel ends at the
switches). The import refuses the axis (a mini mill's travel is checked, and the simulation
needs it), at the INI line; the message ended "(a value meant so goes under `unchecked:
[axes.y.sled.min_limit_m]`)", a key of a machine file the INI's reader never writes, and
ran "got -8(a value": it now says what the value is to LinuxCNC and what to write instead.
The INI here is our own (hm2-servo's layout, tests/test_linuxcnc_ini.py).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill.config import Machine
from minimill.linuxcnc_ini import IniError, imported_machine
from test_linuxcnc_ini import _hm2, _line_of, _write


def test_a_soft_limit_metres_out_is_refused_saying_what_to_write(tmp_path: Path) -> None:
    """[AXIS_X] and [JOINT_0] MIN_LIMIT = -400 in (-10.16 m): refused at the line LinuxCNC's
    tighter limit stands on, naming the section to correct."""
    text = _hm2()
    text = text.replace("MIN_LIMIT = -3.0\n", "MIN_LIMIT = -400\n", 1)
    text = text.replace("MIN_LIMIT =             -3.0\n", "MIN_LIMIT =             -400\n", 1)
    assert text.count("-400") == 2
    ini = _write(tmp_path, text)
    with pytest.raises(IniError) as caught:
        imported_machine(ini, Machine.default())
    e = caught.value
    assert e.line in (_line_of(ini, "MIN_LIMIT = -400"), _line_of(ini, "MIN_LIMIT =             -400"))
    assert "MIN_LIMIT = -400 gives axes.x.sled.min_limit_m: must be -2 to 2 m (a mini mill " \
           "travels under a metre), got -10.16: LinuxCNC takes a soft limit this far (it is " \
           "none: the travel ends at the limit switches), the simulation needs the travel; " \
           "write the machine's own travel in [" in e.message
    assert "unchecked" not in e.message
