"""Bad input: every malformed program ends in GCodeError with a line and a column.

Hand-picked cases check the message and location; a hypothesis property test
mutates the real sample programs (truncation, random words, huge and
non-finite numbers, unbalanced brackets and comments, runaway loops, stray
bytes) and asserts that nothing but `GCodeError` (or a normal result) comes out.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from minimill import GCodeError, parse_gcode

SAMPLES = sorted((Path(__file__).parent.parent / "gcode_samples").glob("*.nc"))
SAMPLE_TEXTS = [p.read_text() for p in SAMPLES]


def _error(text: str | bytes, **options: object) -> GCodeError:
    with pytest.raises(GCodeError) as caught:
        parse_gcode(text, **options)  # type: ignore[arg-type]
    error = caught.value
    assert isinstance(error, ValueError)
    assert error.line >= 1 and error.col >= 1
    return error


@pytest.mark.parametrize(
    ("text", "line", "col", "fragment"),
    [
        ("G21\nG1 X1\n", 2, 1, "zero feed"),
        ("G0 X1\nG0 A5\n", 2, 4, "A axis"),
        ("G0 X1\nG1 F100 X2 W3\n", 2, 12, "W axis"),
        ("G38.2 Z-5 F10\n", 1, 1, "probing"),
        ("G33 Z-5 K1\n", 1, 1, "threading"),
        ("G5.1 X1 I1 J1\n", 1, 1, "spline"),
        # cutter radius compensation: G41/G42 read the radius from a tool table (none here),
        # a D word needs G41/G42, and the entry move must be longer than the radius
        ("G41 D3\n", 1, 1, "tool table"),
        ("G1 F100 X1 D2\n", 1, 12, "D word with no G41"),
        ("G21\nG41.1 D4 F100\nG1 X1\n", 3, 1, "entry move"),
        ("G0 X[1/0]\n", 1, 7, "division by zero"),
        ("G0 X[1 + 2\n", 1, 5, "unclosed"),
        ("G0 X1 (comment\n", 1, 7, "unclosed comment"),
        ("G0 X1 E2\n", 1, 7, "E word"),
        ("G0 X1 X2\n", 1, 7, "multiple X"),
        ("G17 G18\n", 1, 5, "same modal group"),
        ("F100\nG2 X10 Y0 I5.2\n", 2, 11, "radius to end of arc"),
        ("G0 X#<missing>\n", 1, 5, "not defined"),
        ("G0 X[SQRT[-4]]\n", 1, 6, "SQRT"),
        ("G0 X[LN[0]]\n", 1, 6, "LN"),
        ("G0 X[EXP[1000]]\n", 1, 6, "overflow"),
        # 404 characters: rs274 refuses the line before its number ("Command too long"); a
        # number too big for a float needs 309 digits, more than a line holds
        ("G0 X" + "9" * 400 + "\n", 1, 1, "command too long"),
        ("o1 while [1]\no1 endwhile\n", 2, 1, "runaway"),
        ("o1 endwhile\n", 1, 1, "without a matching"),
        ("o2 sub\nG0 X1\n", 1, 1, "never closed"),
        ("o3 call\n", 1, 1, "not defined"),
        ("G0 X1\n\x00\n", 2, 1, "not a text file: NUL byte at line 2 column 1"),
        ("G0 X1 M123\n", 1, 7, "user-defined"),
        ("F10 G83 X1 Y1 Z-2 R1 Q0\n", 1, 1, "Q"),
    ],
)
def test_bad_programs_are_located(
    text: str, line: int, col: int, fragment: str
) -> None:
    error = _error(text, max_iterations=1000)
    assert error.line == line, error
    assert fragment.lower() in error.message.lower(), error
    if col > 1:
        assert error.col == col, error


def test_non_utf8_bytes_are_a_located_error() -> None:
    error = _error(b"G21\nG0 X1 \xff\xfe Y2\n")
    assert (error.line, error.col) == (2, 7)


def test_max_iterations_is_configurable() -> None:
    loop = "#1=0\no1 while [#1 LT 50]\n#1=[#1+1]\no1 endwhile\nG0 X#1\n"
    assert parse_gcode(loop, max_iterations=100).moves[-1].end[0] == 50.0
    assert "runaway" in _error(loop, max_iterations=10).message


def test_error_message_carries_the_location() -> None:
    error = _error("G0 X1\nG0 B1\n", source="job.nc")
    assert error.located() == "job.nc:2:4: error: " + error.message
    assert str(error).startswith("job.nc:2:4:")


_NASTY_WORDS = st.sampled_from(
    [
        "G1",
        "G2",
        "G3",
        "G81",
        "G83 Q0",
        "G10 L2 P1 X",
        "G28",
        "G92",
        "G53",
        "M6",
        "M99",
        "T-1",
        "X",
        "Y[",
        "Z]",
        "#",
        "#<",
        "##1=",
        "[",
        "]",
        "(",
        ")",
        ";",
        "@",
        "^",
        "O1 call",
        "o1 endsub",
        "F0",
        "F-1",
        "R0",
        "P-1",
        "I0 J0",
        "X1e9",
        "X" + "9" * 320,
        "S-5",
        "G4",
        "G64 P-1",
        "%",
        "o9 while [1]",
        "o9 endwhile",
        "o8 do",
        "o8 while [1]",
        "o7 repeat [1e9]",
        "o7 endrepeat",
        "G0 X[1/0]",
        "G0 X[2**2000]",
        "G0 X[ATAN[1]]",
        "G0 X[EXISTS[1]]",
        "\x00",
        "\udcff",
        "é",
    ]
)
_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
)


@st.composite
def mutated_programs(draw: st.DrawFn) -> str:
    lines = draw(st.sampled_from(SAMPLE_TEXTS)).splitlines()
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        action = draw(
            st.sampled_from(
                ["truncate", "insert", "number", "delete_char", "duplicate"]
            )
        )
        index = draw(st.integers(min_value=0, max_value=max(0, len(lines) - 1)))
        if not lines:
            lines = [""]
        if action == "truncate":
            cut = draw(st.integers(min_value=0, max_value=len(lines[index])))
            lines = lines[:index] + [lines[index][:cut]]
        elif action == "insert":
            word = draw(_NASTY_WORDS)
            line = lines[index]
            at = draw(st.integers(min_value=0, max_value=len(line)))
            lines[index] = line[:at] + " " + word + " " + line[at:]
        elif action == "number":
            letter = draw(st.sampled_from("XYZIJKRFPQSL"))
            lines[index] = lines[index] + f" {letter}{draw(_NUMBERS)}"
        elif action == "delete_char" and lines[index]:
            at = draw(st.integers(min_value=0, max_value=len(lines[index]) - 1))
            lines[index] = lines[index][:at] + lines[index][at + 1 :]
        else:
            lines.insert(index, lines[index])
    return "\n".join(lines)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_programs())
def test_mutated_programs_fail_only_with_gcode_error(text: str) -> None:
    try:
        program = parse_gcode(
            text, max_iterations=2000, work_offset_mm=(30.0, 30.0, 70.0)
        )
    except GCodeError as error:
        assert error.line >= 1 and error.col >= 1
        assert error.message
        return
    for move in program.moves:
        values = [*move.start, *move.end, *(move.center or ()), move.dwell_s]
        if move.feed_mm_min is not None:
            values.append(move.feed_mm_min)
        assert all(math.isfinite(v) for v in values), move


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_fail_only_with_gcode_error(data: bytes) -> None:
    try:
        parse_gcode(data, max_iterations=2000)
    except GCodeError as error:
        assert error.line >= 1 and error.col >= 1
