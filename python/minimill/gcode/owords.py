"""O-word execution: subroutine calls, returns, branches and loops at run time.

`control_flow.analyse` matches the O-word lines once before the program runs;
`OWordRunner` follows those jumps while it runs: it keeps the call stack
(`Frame`), the counts of open ``repeat`` loops, and the bound on loop
iterations plus calls that stops a runaway program. Each keyword has its own
handler returning the index of the next line to run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from minimill.gcode.blocks import OWordHeader, read_oword_args
from minimill.gcode.control_flow import ControlFlow
from minimill.gcode.errors import LineError
from minimill.gcode.lexer import NormalizedLine
from minimill.gcode.parameters import Parameters

#: Deepest subroutine nesting (LinuxCNC allows a few tens of levels).
MAX_CALL_DEPTH = 64


@dataclass(slots=True)
class Frame:
    """One active subroutine call."""

    label: str
    return_index: int
    call_index: int
    #: remaining iterations of the ``repeat`` loops open in this call, by line index
    repeats: dict[int, int] = field(default_factory=dict)


def _condition(args: list[float], header: OWordHeader, keyword: str) -> bool:
    if len(args) != 1:
        raise LineError(f"o{header.label} {keyword} needs one condition in [ ]", header.col)
    return args[0] != 0.0


class OWordRunner:
    """Runs O-word lines against the program's `ControlFlow`."""

    def __init__(
        self,
        headers: dict[int, OWordHeader],
        normalized: dict[int, NormalizedLine],
        flow: ControlFlow,
        params: Parameters,
        max_iterations: int,
        set_line: Callable[[int], None],
    ) -> None:
        self.headers = headers
        self.normalized = normalized
        self.flow = flow
        self.params = params
        self.max_iterations = max_iterations
        #: tells the interpreter which line is being evaluated (``#<_line>``)
        self.set_line = set_line
        self.iterations = 0
        self.frames: list[Frame] = []
        #: called with the call depth of a subroutine that returns (M73's autorestore)
        self.on_return: Callable[[int], None] = lambda depth: None
        #: finds a subroutine the program does not define (its file on the subroutine
        #: path): label, column -> index of its ``sub`` line, or None
        self.find_sub: Callable[[str, int], int | None] = lambda label, col: None
        self._main_repeats: dict[int, int] = {}
        self._handlers: dict[str, Callable[[int, OWordHeader], int]] = {
            "sub": self._sub,
            "call": self._call,
            "endsub": self._return,
            "return": self._return,
            "if": self._if,
            "elseif": self._leave_if,
            "else": self._leave_if,
            "endif": self._next,
            "while": self._while,
            "endwhile": self._endwhile,
            "do": self._next,
            "repeat": self._repeat,
            "endrepeat": self._endrepeat,
            "break": self._break,
            "continue": self._continue,
        }

    def run(self, index: int) -> int:
        """Execute the O-word line ``index``; return the index of the next line."""
        header = self.headers[index]
        handler = self._handlers.get(header.keyword)
        if handler is None:  # pragma: no cover - read_oword_header knows only these
            raise LineError(f"O-word keyword {header.keyword} is not supported", header.col)
        return handler(index, header)

    def count_iteration(self, col: int) -> None:
        """One more loop iteration or call; refuse a program that goes past the bound."""
        self.iterations += 1
        if self.iterations > self.max_iterations:
            raise LineError(
                f"more than {self.max_iterations} loop iterations and subroutine calls: "
                "runaway loop? (raise max_iterations if the program is right)",
                col,
            )

    def _args(self, index: int, header: OWordHeader) -> list[float]:
        return read_oword_args(self.normalized[index], header, self.params)

    def _repeats(self) -> dict[int, int]:
        if self.frames:
            return self.frames[-1].repeats
        return self._main_repeats

    # -------------------------------------------------------------- handlers
    def _next(self, index: int, header: OWordHeader) -> int:
        return index + 1

    def _sub(self, index: int, header: OWordHeader) -> int:
        # a definition met in the flow of the program: skip over its body
        return self.flow.sub_end[index] + 1

    def _call(self, index: int, header: OWordHeader) -> int:
        args = self._args(index, header)
        target = self.flow.subs.get(header.label)
        if target is None:
            target = self.find_sub(header.label, header.col)
        if target is None:
            where = (f" (and no {header.label[1:-1]}.ngc on the subroutine path)"
                     if header.label.startswith("<") else "")
            raise LineError(f"subroutine o{header.label} is not defined{where}", header.col)
        if len(self.frames) >= MAX_CALL_DEPTH:
            raise LineError(f"subroutine calls nested deeper than {MAX_CALL_DEPTH}", header.col)
        self.count_iteration(header.col)
        self.params.push_scope(args)
        self.frames.append(Frame(header.label, index + 1, index))
        return target + 1

    def _return(self, index: int, header: OWordHeader) -> int:
        args = self._args(index, header)
        keyword = header.keyword
        if not self.frames:
            raise LineError(f"o{header.label} {keyword} reached without a call", header.col)
        frame = self.frames[-1]
        # `return` leaves the sub that is running whatever its label: LinuxCNC's own examples
        # (nc_files/retval.ngc, m73-demo.ngc) label it with the enclosing if's number, and
        # rs274 checks only that a sub is running (interp_read.cc, read_o). An `endsub` ends
        # the definition, so it carries the sub's own label.
        if keyword == "endsub" and frame.label != header.label:
            raise LineError(
                f"o{header.label} {keyword} inside subroutine o{frame.label}", header.col
            )
        self.on_return(len(self.frames))
        self.frames.pop()
        self.params.pop_scope()
        named = self.params.named_global
        if args:
            named["_value"] = args[0]
            named["_value_returned"] = 1.0
        else:
            # LinuxCNC clears the returned value when a sub returns none
            named["_value"] = 0.0
            named["_value_returned"] = 0.0
        return frame.return_index

    def _if(self, index: int, header: OWordHeader) -> int:
        if _condition(self._args(index, header), header, "if"):
            return index + 1
        for branch in self.flow.if_chain[index]:
            branch_header = self.headers[branch]
            if branch_header.keyword == "elseif":
                self.set_line(branch + 1)
                if _condition(self._args(branch, branch_header), branch_header, "elseif"):
                    return branch + 1
                continue
            return branch + 1  # else, or endif
        return index + 1

    def _leave_if(self, index: int, header: OWordHeader) -> int:
        # reached by falling out of a branch that ran: leave the whole if
        return self.flow.branch_endif[index] + 1

    def _while(self, index: int, header: OWordHeader) -> int:
        flow = self.flow
        holds = _condition(self._args(index, header), header, "while")
        if index in flow.do_tails:
            if holds:
                self.count_iteration(header.col)
                return flow.loop_start[index] + 1
            return index + 1
        return index + 1 if holds else flow.loop_end[index] + 1

    def _endwhile(self, index: int, header: OWordHeader) -> int:
        self.count_iteration(header.col)
        return self.flow.loop_start[index]

    def _repeat(self, index: int, header: OWordHeader) -> int:
        args = self._args(index, header)
        if len(args) != 1:
            raise LineError("repeat needs one count: o<label> repeat [count]", header.col)
        count = round(args[0])
        repeats = self._repeats()
        if count <= 0:
            repeats.pop(index, None)
            return self.flow.loop_end[index] + 1
        repeats[index] = count
        return index + 1

    def _endrepeat(self, index: int, header: OWordHeader) -> int:
        start = self.flow.loop_start[index]
        repeats = self._repeats()
        left = repeats.get(start, 1) - 1
        if left > 0:
            self.count_iteration(header.col)
            repeats[start] = left
            return start + 1
        repeats.pop(start, None)
        return index + 1

    def _break(self, index: int, header: OWordHeader) -> int:
        start = self.flow.loop_of[index]
        self._repeats().pop(start, None)
        return self.flow.loop_end[start] + 1

    def _continue(self, index: int, header: OWordHeader) -> int:
        start = self.flow.loop_of[index]
        if self.headers[start].keyword == "while":
            self.count_iteration(header.col)
            return start
        return self.flow.loop_end[start]  # the do's while tail, or endrepeat
