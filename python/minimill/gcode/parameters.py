"""Parameter storage: numbered ``#1..#5602`` and named ``#<local>`` / ``#<_global>``.

``#1``..``#30`` and named parameters without a leading underscore are local to
the subroutine call that sets them (the main program has its own scope);
everything else is global. Numbered parameters that were never set read as 0;
reading an unset named parameter is an error, as in LinuxCNC. System
parameters that mirror the interpreter's state (offsets, stored positions, the
current position) are answered by a callback from the interpreter.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from minimill.gcode.errors import LineError

#: The numbered parameters local to a subroutine call.
LOCAL_NUMBERED = range(1, 31)


@dataclass(slots=True)
class Scope:
    """The local parameters of one subroutine call (or of the main program)."""

    numbered: dict[int, float] = field(default_factory=dict)
    named: dict[str, float] = field(default_factory=dict)


class Parameters:
    """All parameters, with a stack of local scopes."""

    __slots__ = (
        "named_global",
        "named_system",
        "numbered",
        "position_locked",
        "scopes",
        "system_reader",
        "system_writer",
    )

    def __init__(
        self,
        system_reader: Callable[[int], float | None],
        system_writer: Callable[[int, float, int], bool],
        named_system: Callable[[str], float | None],
    ) -> None:
        self.numbered: dict[int, float] = {}
        self.named_global: dict[str, float] = {}
        self.scopes: list[Scope] = [Scope()]
        #: returns the value of a system parameter, or None if ``n`` is not one
        self.system_reader = system_reader
        #: handles a write to a system parameter; False if ``n`` is not one
        self.system_writer = system_writer
        #: read-only named state (``#<_x>``, ``#<_metric>``, ...), None if not one
        self.named_system = named_system
        #: whether cutter radius compensation is on: #5420-#5428 may not be read then
        self.position_locked: Callable[[], bool] = _never

    # -- ParameterSource -----------------------------------------------------------
    def get_numbered(self, number: int, col: int) -> float:
        if number <= 30:
            return self.scopes[-1].numbered.get(number, 0.0)
        if 5420 <= number <= 5428 and self.position_locked():
            raise LineError(
                f"cannot read the current position (#{number}) with cutter radius "
                "compensation on: the programmed and the tool's positions differ "
                "(LinuxCNC refuses it too); read it before G41/G42 or after G40", col)
        system = self.system_reader(number)
        if system is not None:
            return system
        return self.numbered.get(number, 0.0)

    def get_named(self, name: str, col: int) -> float:
        table = self.named_global if name.startswith("_") else self.scopes[-1].named
        value = table.get(name)
        if value is None and name.startswith("_"):
            value = self.named_system(name)
        if value is None:
            raise LineError(f"named parameter #<{name}> is not defined", col)
        return value

    def has_named(self, name: str) -> bool:
        table = self.named_global if name.startswith("_") else self.scopes[-1].named
        return name in table or (
            name.startswith("_") and self.named_system(name) is not None
        )

    # -- setting -------------------------------------------------------------------
    def set(self, ref: int | str, value: float, col: int) -> None:
        if isinstance(ref, str):
            if (
                ref.startswith("_")
                and ref not in self.named_global
                and self.named_system(ref) is not None
            ):
                raise LineError(f"cannot assign to read-only parameter #<{ref}>", col)
            table = self.named_global if ref.startswith("_") else self.scopes[-1].named
            table[ref] = value
        elif ref <= 30:
            self.scopes[-1].numbered[ref] = value
        elif not self.system_writer(ref, value, col):
            self.numbered[ref] = value

    def push_scope(self, args: list[float]) -> None:
        scope = Scope()
        for index, value in enumerate(args[:30], start=1):
            scope.numbered[index] = value
        self.scopes.append(scope)

    def pop_scope(self) -> None:
        if len(self.scopes) > 1:
            self.scopes.pop()


def _never() -> bool:
    return False
