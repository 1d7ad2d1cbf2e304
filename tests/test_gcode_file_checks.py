"""Files that are not whole programs (the session-24 trial's F8 and F10): a program that
stops without M2/M30 or a closing '%' (a copy cut short), an empty file, one of comments
only, and a binary file.

References: LinuxCNC's rs274 refuses a file without a program end ("File ended with no
percent sign or program end") and reads a NUL as the end of its line; Perl's -B file test
(a NUL byte, or more than a third of the first block odd) says what is not text; the line
numbers, columns and quoted lines below are counted by hand from the texts the tests build.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import minimill
from minimill import GCodeError, Machine, parse_gcode, parse_gcode_file

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "gcode_samples"
NO_END = "the program has no M2/M30 and no closing '%'"


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "minimill", *args], capture_output=True,
                          text=True, env=dict(os.environ), cwd=ROOT, timeout=600)


def _no_end(program: minimill.Program) -> list[str]:
    return [w for w in program.warnings if w.startswith(NO_END)]


# -- F8: a program without its end ---------------------------------------------------------


def test_a_sample_cut_short_in_a_word_warns_naming_its_last_line() -> None:
    """slot.nc cut three characters into its feed word (F2100 -> F21): it still runs (grbl
    style), but warns at its last line, line 10 by hand, and says that line has no line end."""
    text = (SAMPLES / "slot.nc").read_text()
    assert not _no_end(parse_gcode(text))  # the whole sample ends with M2
    cut = text[: text.index("F2100") + 3]
    assert cut.endswith("G1 X65 F21") and cut.count("\n") == 9
    program = parse_gcode(cut)
    (warning,) = _no_end(program)
    assert "it ends at line 10 ('G1 X65 F21'), its last line, which has no line end" in warning
    assert "in the middle of a word" in warning and "cut short" in warning
    assert "File ended with no percent sign or program end" in warning
    assert program.moves[-1].feed_mm_min == pytest.approx(21.0)  # it ran, as grbl would


def test_a_program_cut_at_a_line_end_warns_without_the_word_clause() -> None:
    program = parse_gcode("G21 G90\nG0 X1\nG1 X2 F100\n\n(tail comment)\n")
    (warning,) = _no_end(program)
    # the last non-blank line is the comment on line 5; the text ends with a line end
    assert "it ends at line 5 ('(tail comment)')" in warning and "no line end" not in warning


@pytest.mark.parametrize("text", [
    "G21 G90\nG0 X1\nM2\n",
    "G21 G90\nG0 X1\nM30",                 # M30 on a last line without a line end
    "%\nG21 G90\nG0 X1\n%\n",              # the '%' pair ends the program
    "%\nG21 G90\nG0 X1\n%\nG0 X99 (after the end: not read)\n",
    "G21 G90\no1 if [1]\nG0 X1\nM2\no1 endif\nG0 X5\n",   # the M2 that ran ends it
])
def test_a_program_with_its_end_does_not_warn(text: str) -> None:
    assert _no_end(parse_gcode(text)) == []


def test_the_warning_says_what_the_missing_end_means_and_what_to_do() -> None:
    """The warning every grbl-style program gets, read as its user reads it: the run went to
    the last line (grbl and router senders need no end), LinuxCNC refuses the file with
    rs274's own words (NCE_FILE_ENDED_WITH_NO_PERCENT_SIGN_OR_PROGRAM_END) and runs it with
    M30 or M2 as its last line, and a file cut short looks the same, with what to do then.
    A last line without its line end is where a cut copy stops: that comes first there."""
    (whole,) = _no_end(parse_gcode("G21 G90\nG0 X1 Y1\nG1 X2 F100\n"))
    assert "the simulation ran it to that line" in whole and "grbl" in whole
    assert "LinuxCNC refuses such a file (\"File ended with no percent sign or program end\")" \
        in whole
    assert "add M30 (or M2) as its last line" in whole
    assert "if line 3 is not where its toolpath ends, export or copy it again" in whole
    assert whole.index("grbl") < whole.index("cut short")
    (cut,) = _no_end(parse_gcode("G21 G90\nG0 X1 Y1\nG1 X2 F10"))
    assert cut.index("cut short") < cut.index("grbl") < cut.index("add M30 (or M2)")
    assert "export or copy it again and compare it with the original" in cut


def test_m30_in_a_subroutine_file_ends_the_program(tmp_path: Path) -> None:
    """LinuxCNC ends the program at an M30 wherever it runs, in a subroutine file too: the
    main program need not have one after the call. A subroutine file has no M2 of its own
    (it ends at endsub), which is no reason to warn either."""
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "finish.ngc").write_text("o<finish> sub\nG0 Z5\nM30\no<finish> endsub\n")
    (subs / "square.ngc").write_text("o<square> sub\nG1 X#1 F100\nG1 Y#1\no<square> endsub\n")
    main = tmp_path / "main.ngc"
    main.write_text("G21 G90\nG0 X0 Y0\no<finish> call\n")
    program = parse_gcode_file(main, subroutine_path=[subs])
    assert _no_end(program) == [] and program.moves[-1].end[2] == pytest.approx(5.0)
    with_end = tmp_path / "with_end.ngc"
    with_end.write_text("G21 G90\no<square> call [3]\nM2\n")
    assert _no_end(parse_gcode_file(with_end, subroutine_path=[subs])) == []
    # without an end in either, the warning names the main program's last line (3), not
    # the subroutine file's
    without = tmp_path / "without.ngc"
    without.write_text("G21 G90\nG0 X0\no<square> call [3]\n")
    (warning,) = _no_end(parse_gcode_file(without, subroutine_path=[subs]))
    assert "it ends at line 3 ('o<square> call [3]')" in warning


def test_an_error_on_a_cut_short_last_line_says_the_file_may_be_cut_short() -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode("G21 G90\nG1 X1 F100\nG1 X")
    assert (caught.value.line, caught.value.col) == (3, 5)
    assert "it has no line end: was the file cut short" in caught.value.message
    with pytest.raises(GCodeError) as whole:  # the same word with its line end: no hint
        parse_gcode("G21 G90\nG1 X1 F100\nG1 X\n")
    assert "cut short" not in whole.value.message


def test_the_warning_reaches_the_report_and_the_cli(tmp_path: Path) -> None:
    job = tmp_path / "cut.nc"
    job.write_text("G21 G90\nS10000 M3\nG0 X1 Y1 Z5\nG1 X2 F300")
    report = minimill.run_job(job, Machine.default()).report
    assert [w for w in report["warnings"] if w.startswith(NO_END)]
    r = _cli("simulate", str(job))
    assert r.returncode == 0, r.stderr
    assert "no M2/M30 and no closing '%'" in r.stdout + r.stderr


# -- F10: empty files, comments only, binary files -----------------------------------------


@pytest.mark.parametrize(("data", "detail"), [
    (b"", "0 bytes"),
    (b"  \n\n\t\r\n", "only blank lines"),
    (b"%\n\n%\n", "only '%' and blank lines"),
])
def test_an_empty_file_is_refused_at_line_1(data: bytes, detail: str) -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode(data, source="e.nc")
    assert (caught.value.line, caught.value.col) == (1, 1)
    assert caught.value.message == (f"the file is empty ({detail}): no G-code "
                                    "(a failed export?)")


def test_a_file_of_comments_only_is_refused_and_words_without_motion_run() -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode("(CAM header)\n; Post: generic\n\n(end)\n")
    assert (caught.value.line, caught.value.col) == (1, 1)
    assert caught.value.message.startswith("no G-code words, only comments (3 lines of them)")
    # words and no motion: a program, as before (nothing to simulate, a warning downstream)
    assert parse_gcode("(header)\nG21 G90\nM2\n").moves == []
    assert parse_gcode("%\nG21\n%\n").moves == []


def test_a_binary_file_is_named_before_its_long_first_line() -> None:
    """An ELF header: its first NUL is byte 8 (index 7), on line 1, in a 'line' far longer
    than rs274's 252 characters, which used to be the complaint."""
    data = b"\x7fELF\x02\x01\x01" + b"\x00" * 9 + b"\x03\x00>\x00" * 100 + b"\nG0 X1\n"
    with pytest.raises(GCodeError) as caught:
        parse_gcode(data, source="a.out")
    assert (caught.value.line, caught.value.col) == (1, 8)
    assert caught.value.message == ("not a text file: NUL byte at line 1 column 8 "
                                    "(is this really G-code?)")


def test_a_binary_file_without_nul_bytes_is_named_by_its_odd_characters() -> None:
    """Perl's -B: more than a third odd. Line 2 is 'G0 X1' (5 characters), then 20 control
    bytes 0x01 ... 0x14 less the six Perl reads as text (0x08-0x0D, 0x1b not among them:
    0x08 BS, 0x09 TAB, 0x0A LF, 0x0B VT, 0x0C FF, 0x0D CR): 14 odd of 26 characters."""
    body = bytes(range(1, 21))
    data = b"G0 X1\n" + body
    odd = sum(1 for b in body if b not in (8, 9, 10, 11, 12, 13))
    assert odd == 14 and 3 * odd > len(data)
    with pytest.raises(GCodeError) as caught:
        parse_gcode(data)
    assert (caught.value.line, caught.value.col) == (2, 1)  # 0x01 starts line 2
    assert caught.value.message.startswith(f"not a text file: {odd} of its first {len(data)} "
                                           "characters are control codes, the first at line "
                                           "2 column 1")


@pytest.mark.parametrize("codec", ["shift_jis", "gbk"])
def test_a_header_of_comments_in_a_legacy_encoding_is_text(codec: str) -> None:
    """A Japanese or Chinese post's header comments (Shift-JIS, GBK: mostly bytes that are not
    UTF-8) are free text to LinuxCNC; the program runs (a session-25 review found them refused
    as "not a text file" when non-UTF-8 bytes counted as odd). The body's four moves are read."""
    header = "".join(f"(工具 {n}: 直径 6 mm 超硬エンドミル 加工 時間 注意)\n" for n in range(12))
    body = "G21 G90 G17\nG0 X10 Y10 Z5\nG1 Z-1 F200\nG1 X20\nG1 Y20\nG0 Z5\nM2\n"
    data = (header + body).encode(codec)
    assert sum(b >= 0x80 for b in data) * 3 > len(data)  # more than a third: Perl's -B says binary
    program = parse_gcode(data)
    # Lines 13-19 are the body: its G0, three G1 and the retract G0, each ending where written.
    assert [m.line for m in program.moves] == [14, 15, 16, 17, 18]
    assert program.moves[-2].end[1] == pytest.approx(20.0)


def test_utf16_without_a_mark_is_named_and_a_stray_nul_says_what_rs274_drops() -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode("G21\nG0 X1\nM2\n".encode("utf-16-le"))
    assert (caught.value.line, caught.value.col) == (1, 2)  # 'G', then its NUL
    assert "NUL bytes between all the characters mean a UTF-16 file" in caught.value.message
    with pytest.raises(GCodeError) as stray:
        parse_gcode(b"G21\nG0 X1\x00Y5\nM2\n")
    assert (stray.value.line, stray.value.col) == (2, 6)
    assert "LinuxCNC ends the line there and drops the rest of it ('Y5')" in stray.value.message


def test_crlf_latin1_comments_and_the_bom_keep_their_behaviour() -> None:
    lf = parse_gcode(b"G21 G90\nG0 X1 Y2\nG1 X3 F100\nM2\n")
    crlf = parse_gcode(b"G21 G90\r\nG0 X1 Y2\r\nG1 X3 F100\r\nM2\r\n")
    assert [m.end for m in crlf.moves] == [m.end for m in lf.moves] == [(1.0, 2.0, 0.0),
                                                                        (3.0, 2.0, 0.0)]
    # a Latin-1 'é' (0xE9, not UTF-8) in a comment is text; outside one it is a bad byte
    assert len(parse_gcode(b"G21 (caf\xe9)\nG0 X1\nM2\n").moves) == 1
    with pytest.raises(GCodeError) as caught:
        parse_gcode(b"G21\nG0 X1 \xe9\nM2\n")
    assert (caught.value.line, caught.value.col) == (2, 7)
    assert caught.value.message.startswith("bad byte 0xe9 outside a comment: not UTF-8 text")
    # the UTF-8 byte-order mark stays refused as rs274 refuses it (its own message)
    with pytest.raises(GCodeError) as bom:
        parse_gcode(b"\xef\xbb\xbfG21\nG0 X1\nM2\n")
    assert bom.value.message.startswith("a byte-order mark (U+FEFF")


@pytest.mark.parametrize(("data", "words"), [
    (b"", "1:1: error: the file is empty (0 bytes): no G-code (a failed export?)"),
    (b"(only a comment)\n", "1:1: error: no G-code words, only comments"),
    (b"\x7fELF\x02\x01\x01\x00" + b"\xff" * 400, "1:8: error: not a text file: NUL byte at "
     "line 1 column 8 (is this really G-code?)"),
])
def test_the_cli_refuses_them_with_status_2_and_no_run_folder(tmp_path: Path, data: bytes,
                                                              words: str) -> None:
    job = tmp_path / "job.nc"
    job.write_bytes(data)
    out = tmp_path / "run"
    r = _cli("simulate", str(job), "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(f"{job}:{words}")
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    assert not out.exists()
    with pytest.raises(GCodeError):
        minimill.run_job(job, Machine.default())


# ------------------------------------------------- G-code after the program's end (session 28)
AFTER_END = "LinuxCNC reads nothing after M2/M30"
TWO_JOBS = ROOT / "tests" / "corpus" / "vectric_carvera_two_jobs.nc"


def test_a_second_program_after_m30_is_named_and_not_run() -> None:
    """vectric_carvera_two_jobs.nc: two toolpaths written one after the other, each ending
    in M30, as the session-28 trial's PirateShip.nc (183,434 lines unread after its line
    4246) and UGS's electric_turtle.nc are. rs274 makes the 17 moves of the first alone
    (the committed .canon); so does minimill, and it says that lines 22-33 (12 lines, the
    closing M30 of line 34 not counted) are not in the report."""
    from gcode_cases import oracle

    program = parse_gcode_file(TWO_JOBS)
    theirs = oracle.canon_moves(TWO_JOBS.with_suffix(".canon").read_text())
    assert theirs.error is None and len(program.moves) == len(theirs.moves) == 17
    assert max(m.line for m in program.moves) == 19
    (warning,) = [w for w in program.warnings if AFTER_END in w]
    assert warning.startswith(
        "the program ends at line 20 ('M30'), but 12 more lines of G-code follow it, from "
        "line 22 ('T2M6')")


@pytest.mark.parametrize(
    ("text", "warned"),
    [
        ("G21\nG1 X1 F100\nM2\nG1 X5\n", "1 more line of G-code follows it, from line 4"),
        # a closing '%', a second end code, comments and blanks leave nothing unread
        ("G21\nG1 X1 F100\nM30\n%\n", None),
        ("G21\nG1 X1 F100\nM30\nN10 M5 M9\nM2\n(end)\n\n; done\n", None),
        # a subroutine defined after M2 was read for the calls before it
        ("G21\no100 call\nM2\no100 sub\nG1 X1 F100\no100 endsub\n", None),
        ("G21\no100 call\nM2\no100 sub\nG1 X1 F100\no100 endsub\nG1 X9\n",
         "1 more line of G-code follows it, from line 7 ('G1 X9')"),
        # a '%'-delimited program: rs274 stops at the closing '%', so must the check
        ("%\nG21\nG1 X1 F100\nM30\n%\nG1 X3\n", None),
        # M2 inside a subroutine defined before its call: the program ends at the call (line
        # 7), so line 6's G0 ran, and only what follows the call is unread
        ("G21\no100 sub\nG1 X1 F100\nM2\no100 endsub\nG0 X0\no100 call\nG1 X5\nM30\n",
         "ends at line 7 ('o100 call', whose subroutine runs M2/M30), but 1 more line of G-code "
         "follows it, from line 8 ('G1 X5')"),
        ("G21\no100 sub\nG1 X1 F100\nM2\no100 endsub\nG0 X0\no100 call\nM30\n", None),
    ],
)
def test_lines_after_the_end_are_warned_only_when_they_hold_g_code(
        text: str, warned: str | None) -> None:
    warnings = [w for w in parse_gcode(text).warnings if AFTER_END in w]
    if warned is None:
        assert warnings == []
    else:
        assert len(warnings) == 1 and warned in warnings[0]
