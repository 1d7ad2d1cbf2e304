"""O-word structure: which line each sub, loop and branch jumps to.

The whole program is scanned once before it runs, so that a jump is a table
look-up and structural mistakes (an ``endwhile`` with no ``while``, a ``sub``
never closed) are reported at the line that is wrong. Constructs are matched
by label, innermost first, as LinuxCNC does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from minimill.gcode.blocks import OWordHeader
from minimill.gcode.errors import GCodeError

_LOOP_OPENERS = ("while", "do", "repeat")
#: The keyword each closing keyword closes.
_CLOSERS = {"endsub": "sub", "endwhile": "while", "endif": "if", "endrepeat": "repeat"}


@dataclass(slots=True)
class ControlFlow:
    """Jump targets by line index (0-based)."""

    #: label -> index of its ``sub`` line
    subs: dict[str, int] = field(default_factory=dict)
    #: ``sub`` index -> its ``endsub`` index
    sub_end: dict[int, int] = field(default_factory=dict)
    #: ``while`` head / ``repeat`` -> its ``endwhile`` / ``endrepeat``; ``do`` -> its ``while`` tail
    loop_end: dict[int, int] = field(default_factory=dict)
    #: the reverse: ``endwhile``/``endrepeat``/``while`` tail -> the opening line
    loop_start: dict[int, int] = field(default_factory=dict)
    #: ``if`` -> the following ``elseif``/``else`` lines and finally the ``endif``
    if_chain: dict[int, list[int]] = field(default_factory=dict)
    #: any ``elseif``/``else`` -> the ``endif`` that closes it
    branch_endif: dict[int, int] = field(default_factory=dict)
    #: ``break``/``continue`` -> the opening line of the loop they leave
    loop_of: dict[int, int] = field(default_factory=dict)
    #: indices of ``while`` lines that close a ``do`` (not loop heads)
    do_tails: set[int] = field(default_factory=set)


def analyse(headers: dict[int, OWordHeader], source: str) -> ControlFlow:
    """Match the O-word lines of a program. ``headers`` maps line index -> header."""
    flow = ControlFlow()
    open_stack: list[tuple[str, str, int]] = []  # (keyword, label, index)

    def fail(message: str, index: int, header: OWordHeader) -> GCodeError:
        return GCodeError(message, index + 1, header.col, source)

    def innermost(label: str, keywords: tuple[str, ...]) -> tuple[int, str, int] | None:
        for position in range(len(open_stack) - 1, -1, -1):
            keyword, open_label, index = open_stack[position]
            if open_label == label and keyword in keywords:
                return position, keyword, index
        return None

    for index in sorted(headers):
        header = headers[index]
        keyword, label = header.keyword, header.label
        if keyword == "sub":
            if label in flow.subs:
                raise fail(f"subroutine o{label} is defined twice", index, header)
            if any(k == "sub" for k, _, _ in open_stack):
                raise fail(
                    "a subroutine cannot be defined inside another one", index, header
                )
            flow.subs[label] = index
            open_stack.append(("sub", label, index))
        elif keyword in ("if", "repeat", "do"):
            open_stack.append((keyword, label, index))
            if keyword == "if":
                flow.if_chain[index] = []
        elif keyword == "while":
            found = innermost(label, ("do",))
            if found is not None and found[0] == len(open_stack) - 1:
                # closes a do ... while loop
                _, _, start = open_stack.pop()
                flow.loop_end[start] = index
                flow.loop_start[index] = start
                flow.do_tails.add(index)
            else:
                open_stack.append(("while", label, index))
        elif keyword in ("elseif", "else"):
            found = innermost(label, ("if",))
            if found is None:
                raise fail(f"o{label} {keyword} without a matching if", index, header)
            flow.if_chain[found[2]].append(index)
        elif keyword in _CLOSERS:
            opener = _CLOSERS[keyword]
            if (
                not open_stack
                or open_stack[-1][0] != opener
                or open_stack[-1][1] != label
            ):
                raise fail(
                    f"o{label} {keyword} without a matching o{label} {opener}",
                    index,
                    header,
                )
            _, _, start = open_stack.pop()
            _close(flow, opener, start, index)
        elif keyword in ("break", "continue"):
            found = innermost(label, _LOOP_OPENERS)
            if found is None:
                raise fail(
                    f"o{label} {keyword} outside a loop labelled o{label}",
                    index,
                    header,
                )
            flow.loop_of[index] = found[2]
        elif keyword == "return" and not any(k == "sub" for k, _, _ in open_stack):
            raise fail(f"o{label} return outside a subroutine", index, header)
        # "call" needs no structure: the sub may be defined anywhere in the file
    if open_stack:
        keyword, label, index = open_stack[-1]
        raise fail(f"o{label} {keyword} is never closed", index, headers[index])
    return flow


def _close(flow: ControlFlow, opener: str, start: int, index: int) -> None:
    """Record the jumps of the construct opened at ``start`` and closed at ``index``."""
    if opener == "sub":
        flow.sub_end[start] = index
    elif opener == "if":
        flow.if_chain[start].append(index)
        for branch in flow.if_chain[start][:-1]:
            flow.branch_endif[branch] = index
    else:
        flow.loop_end[start] = index
        flow.loop_start[index] = start
