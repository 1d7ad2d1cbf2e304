"""What the session-29 trial's public CAM programs exposed (tests/corpus/SOURCES.md,
"Session 29 trial").

Each test runs a program written here in the format of the post that exposed the
finding (the ``tests/corpus/`` entries named below, with rs274's canonical calls
committed next to them and compared move for move by ``test_corpus.py``); the
expectations are rs274's behaviour and figures read off the programs by hand.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill.gcode import GCodeError, parse_gcode, parse_gcode_file
from test_gcode_conformance import oracle

CORPUS = Path(__file__).resolve().parent / "corpus"
CASES = Path(__file__).resolve().parent / "gcode_cases"


def _lines(path: Path) -> list[str]:
    return path.read_text().split("\n")


# -- A0 on the first positioning line (a post for four-axis controls) ---------------------------


def test_a_zero_a_word_on_the_first_positioning_line_runs_as_rs274_runs_it() -> None:
    """norn93_gcode_a0.gcode writes ``G0 G90 G54 X0.0 Y0.0 Z10.0 A0 S8000 M3 F600`` (line 9),
    as norn93/gcode's generator and Fanuc-style posts for four-axis controls do. rs274
    accepts it (its committed output: no error, line 9's move to X0 Y0 Z10); until session
    29 minimill refused the whole program at 9:31, "A axis word". A zero A word moves
    nothing on a machine whose A stays at 0, so it is read, and named once."""
    program = CORPUS / "norn93_gcode_a0.gcode"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error is None
    assert theirs.moves[1].end == pytest.approx((0.0, 0.0, 10.0))
    assert "A0 S8000" in _lines(program)[8]
    parsed = parse_gcode_file(program)
    # one move each for N2 (G0 with no axis word: rs274 moves to where it is) and N4-N26
    assert len(parsed.moves) == len(theirs.moves) == 24
    assert (parsed.moves[1].line, parsed.moves[1].end) == (9, pytest.approx((0.0, 0.0, 10.0)))
    rotary = [w for w in parsed.warnings if "read and ignored" in w]
    assert rotary == [
        "A0 (line 9) read and ignored: this machine has no rotary axis, and a zero rotary "
        "word moves nothing (a post for a four-axis control writes it); any other value is "
        "refused"]


def test_zero_rotary_words_in_every_place_rs274_takes_them() -> None:
    """gcode_cases/rotary_zero_words.ngc puts A0/B0/C0 on a rapid, alone on a line, on a
    feed, an arc, G10 L2/L20, G92, G28 G91, G53 and G30 (test_gcode_conformance compares
    its 14 moves with rs274's); the warning names each letter's first line."""
    parsed = parse_gcode_file(CASES / "rotary_zero_words.ngc")
    assert len(parsed.moves) == 14
    [warning] = [w for w in parsed.warnings if "read and ignored" in w]
    assert warning.startswith("A0 (line 5), B0 (line 9), C0 (line 12) read and ignored")


@pytest.mark.parametrize(("line", "col", "word"), [
    ("G0 X1 A5", 7, "A5"),
    ("G1 X1 F100 C0.0001", 12, "C0.0001"),
    ("G0 X1 B[2+3]", 7, "B5"),
])
def test_a_rotary_word_that_would_turn_the_part_is_refused_naming_it(
        line: str, col: int, word: str) -> None:
    """rs274 (nine axes) turns A to 5 degrees; this machine has no A, and a part that
    should have turned would be cut wrong: refused at the word, naming its value and what
    is read instead (docs/gcode.md, "Refused with an error at the word")."""
    with pytest.raises(GCodeError) as caught:
        parse_gcode(f"G21 G90\n{line}\nM2\n")
    assert (caught.value.line, caught.value.col) == (2, col)
    letter = word[0]
    assert caught.value.message.startswith(
        f"{letter} axis word {word}: this machine has only X, Y and Z ({letter}0, which keeps "
        f"{letter} where it is, is read and ignored")


def test_a_rotary_word_in_a_canned_cycle_is_refused_as_rs274_refuses_it() -> None:
    """rs274: "Cannot put a b in canned cycle" at ``X20 B0`` (its committed output)."""
    program = CASES / "err_rotary_in_canned_cycle.ngc"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error == "Cannot put a b in canned cycle"
    with pytest.raises(GCodeError) as caught:
        parse_gcode_file(program)
    assert _lines(program)[caught.value.line - 1] == theirs.error_line == "X20 B0"
    assert (caught.value.col, caught.value.message) == (5, "cannot put a B word in a canned cycle")


# -- '//' comment lines (MillMaster Pro, hand-edited Mastercam headers) -------------------------


def test_c_style_comment_lines_are_refused_saying_how_to_write_a_comment() -> None:
    """millmaster_slash_comments.nc starts its header lines with ``//`` (as
    JonahTsai/F16's MillMaster Pro programs do). rs274 refuses line 2, "Bad character '/'
    used"; minimill refused it too, as "bad character '/': not the start of a word", which
    does not say that the line was meant as a comment nor how to write one. And it refused
    line 5 first (``// Note: ... for mm (G70 inch) ...``: a comment after the word 'm'):
    the search for O-words read every line starting with N or O before the program ran,
    and stopped at the first it could not read, where rs274 reads the lines in order."""
    program = CORPUS / "millmaster_slash_comments.nc"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error == "Bad character '/' used"
    with pytest.raises(GCodeError) as caught:
        parse_gcode_file(program)
    assert (caught.value.line, caught.value.col) == (2, 2)
    assert _lines(program)[1] == theirs.error_line
    assert caught.value.message.startswith("'//' does not start a comment in G-code")
    assert "( ) or after ';'" in caught.value.message
    # after a word too (rs274: the same "Bad character '/' used")
    with pytest.raises(GCodeError) as caught:
        parse_gcode("G21\nG0 X1 // park\nM2\n")
    assert (caught.value.line, caught.value.col) == (2, 7)
    assert caught.value.message.startswith("'//' does not start a comment")
    # a '/' alone keeps the plain message: nothing says it was meant as a comment
    with pytest.raises(GCodeError) as caught:
        parse_gcode("G21\nG0 X1 / 2\nM2\n")
    assert caught.value.message == "bad character '/': not the start of a word"


# -- M5 before the last retract (drl2gcode) ------------------------------------------------------


def test_a_retract_straight_up_after_m5_is_not_called_a_crash() -> None:
    """drl2gcode_m5_retract.gcode ends ``M5`` / ``G1 Z4.0 F30000``, as drl2gcode.py writes
    every drilling file: the drill rises out of the hole it drilled (X35 Y25, Z-2 to 4)
    with the spindle stopping. The warning called that "a cut there crashes the tool into
    the stock"; a move straight up meets nothing the tool did not cut. A stopped feed that
    moves sideways, or down, is still named."""
    program = CORPUS / "drl2gcode_m5_retract.gcode"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error is None
    last, before = theirs.moves[-1], theirs.moves[-2]
    assert last.end == pytest.approx((35.0, 25.0, 4.0)) and before.end[2] == pytest.approx(-2.0)
    parsed = parse_gcode_file(program)
    assert not [w for w in parsed.warnings if w.startswith("the spindle is stopped on")]
    text = program.read_text()
    for tail, line in (("G1 Z4.0 F30000\nG1 X40 F300\n", 30), ("G1 Z-3 F100\n", 29)):
        changed = parse_gcode(text.replace("G1 Z4.0 F30000\n", tail))
        stopped = [w for w in changed.warnings if w.startswith("the spindle is stopped on")]
        assert stopped and f"line {line} (1 move; M5 at line 27 stopped it)" in stopped[0]


# -- lines rs274 reads only to skip them, and lines it never reads -------------------------------


def test_a_line_after_m2_that_cannot_be_read_is_warned_of_not_a_traceback() -> None:
    """rs274 reads nothing after M2 (``G0 X1 (x`` after it: no error). The warning about
    lines after the end normalised them, and an unclosed comment there escaped as a
    traceback (LineError, exit status 1); it is a line of text after the end."""
    program = parse_gcode("G21\nG0 X2\nM2\nG0 X1 (x\n")
    assert [m.end for m in program.moves] == [pytest.approx((2.0, 0.0, 0.0))]
    [warning] = program.warnings
    assert "1 more line of G-code follows it, from line 4 ('G0 X1 (x')" in warning


@pytest.mark.parametrize(("text", "line", "col", "message"), [
    # a subroutine never called and nothing else moving: was a LineError traceback
    ("G21\no100 sub\nG0 X1 (x\no100 endsub\nM2\n", 3, 7, "unclosed comment"),
    ("G21\no100 while [0]\nG0 X1 (x\no100 endwhile\nG0 X2\nM2\n", 3, 7, "unclosed comment"),
    ("G21\no101 repeat [0]\nG0 X1 (a) (b\no101 endrepeat\nG0 X1\nM2\n", 3, 11,
     "unclosed comment"),
    # a ';' inside a closed comment is text: the second comment is still unclosed
    ("G21\no100 sub\nG0 X1 (a;b) (c\no100 endsub\nG0 X1\nM2\n", 3, 13, "unclosed comment"),
    ("G21\no102 do\nG0 X1\no103 if [1]\no102 break\no103 endif\nG0 X9 ((b))\n"
     "o102 while [1]\nG0 X1\nM2\n", 7, 8, "nested comment"),
])
def test_lines_skipped_by_o_words_are_checked_as_rs274_checks_them(
        text: str, line: int, col: int, message: str) -> None:
    """rs274 reads the lines an O-word skips and refuses an unclosed or nested comment in
    them ("Unclosed comment found", "Nested comment found"; run on each of these programs),
    nothing else (``G1 X1 F`` or ``G0 A5`` in a skipped body pass). minimill ran such
    programs, or raised a traceback; gcode_cases/err_comment_unclosed_in_skipped_sub.ngc and
    err_comment_nested_in_else.ngc (a subroutine never called, an else not taken) hold
    rs274's output for two more. A ';' comment before the '(' makes it text, as in rs274."""
    with pytest.raises(GCodeError) as caught:
        parse_gcode(text)
    assert (caught.value.line, caught.value.col) == (line, col)
    assert caught.value.message.startswith(message)
    skipped_only = "G21\no100 sub\nG1 X1 F\nG0 A5\nG0 X1 ; (x\no100 endsub\nG0 X1\nM2\n"
    assert len(parse_gcode(skipped_only).moves) == 1


def test_a_user_m_code_is_refused_saying_what_it_is() -> None:
    """Thaddeus-Maximus/lagun-linuxcnc's subroutine library starts every operation with
    ``M101 ; enable Z-axis``, a program of that machine's USER_M_PATH. rs274 refuses it
    ("Unknown m code used: M101", gcode_cases/err_user_m_code.ngc); so does minimill, at the
    same word, and says what such a code is and what to do ("is not supported" alone did
    not)."""
    program = CASES / "err_user_m_code.ngc"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error == "Unknown m code used: M101"
    with pytest.raises(GCodeError) as caught:
        parse_gcode_file(program)
    assert _lines(program)[caught.value.line - 1] == theirs.error_line
    assert caught.value.col == 1
    assert caught.value.message.startswith("user-defined M code M101 is not supported: LinuxCNC "
                                           "runs it as a program of the machine's own")
    assert "USER_M_PATH" in caught.value.message and "remove the line" in caught.value.message


# -- a tool the program gives its own diameter (G10 L1 R) ---------------------------------------

#: Thaddeus-Maximus/lagun-linuxcnc's programs start ``G10 L1 P1 Z0.0 R[8/25.4 /2] ; set tool``,
#: ``T1 ; set tool to T1``, ``M06 ; manual toolchange``: the program writes T1's radius.
LAGUN_STYLE = ("G21 G90\nG10 L1 P1 Z0.0 R3.0 ; set tool\nT1   ; set tool to T1\n"
               "M06  ; manual toolchange\nG54\nM3 S9000\nG0 X5 Y5 Z2\nG1 Z-1 F200\n"
               "G1 X30 F400\nG0 Z5\nM2\n")


def test_a_tool_the_program_sizes_with_g10_l1_is_not_called_ignored() -> None:
    """LinuxCNC's G10 L1 R is the tool's radius: R3.0 makes T1 Ø6 mm, and the simulation
    cuts with it (the report's tools: ``T1 (Ø6 mm)``). Without a tool table the warning
    still said "no tool table: T1 (line 3) ignored; every cut uses the machine's tool".
    A G10 L1 with no R (length only), or a T1 never loaded with M6, keeps the warning."""
    from minimill import Machine, cutters

    program = parse_gcode(LAGUN_STYLE)
    assert program.tools[1].diameter_mm == pytest.approx(6.0)
    assert not [w for w in program.warnings if w.startswith("no tool table")]
    [row] = cutters.report_rows(program, Machine.default())
    assert row["simulated_as"] == "T1 (Ø6 mm)"
    changed = parse_gcode(LAGUN_STYLE.replace("Z0.0 R3.0", "Z0.0"))
    assert [w for w in changed.warnings if w.startswith("no tool table")] == [
        "no tool table: T1 (line 3) ignored; every cut uses the machine's tool (give "
        "--tool-table FILE or tools: in the machine file)"]
    # with no M6 a table would not load T1 either (session 31): the warning says so
    unloaded = parse_gcode(LAGUN_STYLE.replace("M06  ; manual toolchange", "; no M6"))
    assert [w for w in unloaded.warnings if w.startswith("no tool table")] == [
        "no tool table: T1 (line 3) selected but never loaded: the program has no M6, so the "
        "spindle keeps tool 0, as in LinuxCNC, and every cut uses the machine's tool, with a "
        "tool table too (put M6 after the T word, or make the machine's tool the one the "
        "operator puts in)"]
    two = parse_gcode(LAGUN_STYLE.replace("G54\n", "G54\nT2 M6\nG0 X1\nT1 M6\n"))
    [warning] = [w for w in two.warnings if w.startswith("no tool table")]
    assert warning.startswith("no tool table: T2 (line 6) ignored: its cuts use the "
                              "machine's tool, while T1 cuts with the diameter the program's "
                              "G10 L1")


def test_mach3s_m47_is_refused_saying_what_it_is() -> None:
    """vlachoudis/bCNC's tests/static/sample.gcode (1381a93) ends ``M47`` / ``M30``; rs274
    refuses the M47 ("Unknown m code used: M47", run on a program ending so), minimill too,
    at the same word; the message says it is Mach3's repeat and what to do."""
    with pytest.raises(GCodeError) as caught:
        parse_gcode("G21 G90\nG00 Z2.0000\n(Block-name: block)\nG00 X0Y0\nM47\nM30\n")
    assert (caught.value.line, caught.value.col) == (5, 1)
    assert caught.value.message.startswith("M47 is Mach3's 'repeat the program from its first "
                                           "line', not a LinuxCNC M code")
