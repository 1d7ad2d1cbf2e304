"""The CAM fast path: runs of plain ``G0/G1/G2/G3 X Y Z I J K R F`` lines, no `Block` built.

Most lines a CAM post writes are ``[N..] [G0|G1|G2|G3] [X..] [Y..] [Z..] [I..]
[J..] [K..] [R..] [F..] [(comment) | ;comment]`` in this order. `run_cam_lines`
does exactly what the general path does with such a line (F first, then the
motion) with one regular expression per line and the modal state held in
locals, writing straight and rapid moves into the table's records. Anything
unusual (inverse time, a canned cycle in force, no feed yet, a message
comment, an error of any kind) stops the run of lines, and the general path
reads that line again from scratch: it also reports the errors.
"""

from __future__ import annotations

import math
import re

from minimill.gcode.blocks import Block
from minimill.gcode.errors import LineError
from minimill.gcode.lexer import MAX_LINE_CHARS
from minimill.gcode.motion import COORDINATE_LIMIT, MotionEmitter

_NUMBER = r"([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+))"
#: The CAM line: groups G digit, X Y Z I J K R F numbers, the text of a ``( )``
#: or ``;`` comment at the end.
_CAM_LINE = re.compile(
    r"[ \t]*(?:[Nn][0-9]+[ \t]*)?(?:[Gg]0*([0-3])(?![0-9.])[ \t]*)?"
    + "".join(rf"(?:[{c}{c.lower()}][ \t]*{_NUMBER}[ \t]*)?" for c in "XYZIJKR")
    + r"(?:[Ff][ \t]*([0-9]+\.?[0-9]*|\.[0-9]+)[ \t]*)?"
    r"(?:\(([^()]*)\)[ \t]*|;(.*))?"
)
_CAM_MOTION = {"0": 0, "1": 10, "2": 20, "3": 30}
#: Lines longer than this go to the general path: it refuses the lines LinuxCNC finds too
#: long (`MAX_LINE_CHARS`, a CRLF line's CR counting: one less here).
_FAST_LINE_CHARS = MAX_LINE_CHARS - 1
#: A comment the general path must see: ``(MSG, ...)``, ``(DEBUG, ...)``, ``(PRINT, ...)``.
MESSAGE = re.compile(r"\s*(msg|debug|print)\s*,(.*)", re.IGNORECASE | re.DOTALL)


def run_cam_lines(lines: list[str], index: int, end: int, emitter: MotionEmitter) -> int:
    """Run plain CAM lines from ``index`` on; return the first line they cannot handle.

    One function on purpose (about 90 lines): it is the loop a million-line
    program spends its time in, with every value it needs in a local
    variable; splitting it would cost a call per line.
    """
    state = emitter.state
    if state.inverse_time:
        return index
    match = _CAM_LINE.fullmatch
    message = MESSAGE.match
    put = emitter.table.records.extend
    u = state.units
    absolute = state.absolute
    ox, oy, oz = state.offset(0), state.offset(1), state.offset(2)
    x, y, z = state.pos
    feed = state.feed
    motion = state.motion
    g_seen = False
    limit = COORDINATE_LIMIT
    nan = math.nan
    while index < end:
        raw = lines[index]
        cam = match(raw) if len(raw) <= _FAST_LINE_CHARS else None
        if cam is None:
            break
        g, xs, ys, zs, is_, js, ks, rs, fs, comment, semi = cam.groups()
        if comment is not None or semi is not None:
            if message(comment if comment is not None else semi):
                break
        if g is not None:
            mode = _CAM_MOTION[g]
        elif xs is None and ys is None and zs is None:
            if is_ is not None or js is not None or ks is not None or rs is not None:
                break  # offsets with no motion to use them: the error is the general path's
            if fs is not None:
                feed = float(fs) * u
            index += 1
            continue
        else:
            mode = motion
        if mode == 10 or mode == 0:
            if is_ is not None or js is not None or ks is not None or rs is not None:
                break
            if fs is not None:
                new_feed = float(fs) * u
                if mode == 10 and new_feed <= 0.0:
                    break
                feed = new_feed
            elif mode == 10 and feed <= 0.0:
                break
            if absolute:
                nx = x if xs is None else float(xs) * u + ox
                ny = y if ys is None else float(ys) * u + oy
                nz = z if zs is None else float(zs) * u + oz
            else:
                nx = x if xs is None else x + float(xs) * u
                ny = y if ys is None else y + float(ys) * u
                nz = z if zs is None else z + float(zs) * u
            if not (-limit < nx < limit and -limit < ny < limit and -limit < nz < limit):
                break
            if mode == 10:
                put((1.0, nx, ny, nz, feed, index + 1))
            else:
                put((0.0, nx, ny, nz, nan, index + 1))
            x, y, z = nx, ny, nz
            if g is not None:
                g_seen = True
            motion = mode
            index += 1
            continue
        if mode != 20 and mode != 30:
            break
        # an arc: the general path's arc code, with the state written back first
        state.pos = [x, y, z]
        state.motion = motion
        state.feed = float(fs) * u if fs is not None else feed
        if g is not None:
            state.cycle.il_flag = False
        if not _cam_arc(emitter, raw, index + 1, mode, (xs, ys, zs, is_, js, ks, rs, fs)):
            state.feed = feed
            break
        x, y, z = state.pos
        feed = state.feed
        motion = mode
        index += 1
    state.pos = [x, y, z]
    state.feed = feed
    state.motion = motion
    if g_seen:
        state.cycle.il_flag = False
    return index


def _cam_arc(
    emitter: MotionEmitter, raw: str, line: int, motion: int,
    texts: tuple[str | None, ...],
) -> bool:
    """A CAM line's arc; False (and nothing emitted) if the general path must run it."""
    if emitter.state.feed <= 0.0:
        return False
    words = {
        letter: float(text) for letter, text in zip("XYZIJKRF", texts, strict=True)
        if text is not None
    }
    block = Block(line, raw, words=words)
    emitter.state.motion = motion
    try:
        emitter.arc(block, motion, emitter.end_point(block, False))
    except LineError:
        return False
    return True
