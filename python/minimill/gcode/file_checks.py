"""What makes a file not a program, or a program not whole: a binary file, an empty one,
one of comments only, and one that stops without its end (M2/M30 or a closing ``%``).

These are the traces of a failed CAM export or a copy cut short, which LinuxCNC meets as
bad characters or a missing end; each is named here as what it probably is, before any
complaint about a line of it (a binary file's first "line" is usually too long).
"""

from __future__ import annotations

import re

from minimill.gcode.errors import GCodeError

#: How much of a file the odd-character test reads (Perl's -B reads "the first block or
#: so"); a NUL byte is looked for everywhere.
TEXT_PROBE_CHARS = 4096
#: A character no text file holds: a control code other than the ones Perl's -T counts as
#: text (backspace, tab, LF, CR, form feed, escape; vertical tab too, a blank to rs274) or
#: DEL. Unlike Perl's test, a byte that is not UTF-8 does not count: a comment in Shift-JIS
#: or GBK (a Japanese or Chinese post's header) is mostly such bytes, LinuxCNC runs it (a
#: comment is free text), and outside a comment the lexer names the byte at its column.
_ODD = re.compile("[\x00-\x07\x0e-\x1a\x1c-\x1f\x7f]")
#: A whole-program end LinuxCNC asks for (rs274's refusal of a file without one).
RS274_NO_END = "File ended with no percent sign or program end"


def position_of(text: str, index: int) -> tuple[int, int]:
    """1-based (line, column) of ``text[index]``, lines ended by LF (as `source_lines`')."""
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def _mostly_text(head: str) -> bool:
    """Perl's -T: no more than a third of the characters odd (`_ODD`)."""
    return 3 * len(_ODD.findall(head)) <= len(head)


def refuse_not_text(text: str, source: str) -> None:
    """Refuse a file that is not text (an executable, an archive, a picture): Perl's -B
    file test, a NUL byte anywhere or more than a third of the first block's characters
    odd (`_ODD`). A Latin-1 or Windows-1252 comment's few bytes stay far below a third
    (and are refused, where they are outside a comment, as bad bytes at their column)."""
    head = text[:TEXT_PROBE_CHARS]
    nul = text.find("\x00")
    if nul >= 0:
        line, col = position_of(text, nul)
        message = f"not a text file: NUL byte at line {line} column {col} (is this really G-code?)"
        if len(head) >= 4 and (all(c == "\x00" for c in head[1:64:2])
                               or all(c == "\x00" for c in head[0:64:2])):
            message += ("; NUL bytes between all the characters mean a UTF-16 file: save it "
                        "as UTF-8 or ASCII")
        elif _mostly_text(head.replace("\x00", "")):
            # text but for a stray NUL: rs274 would run the line up to it, silently
            end = text.find("\n", nul)
            rest = text[nul + 1: end if end >= 0 else len(text)].replace("\x00", "").strip()
            message += ("; LinuxCNC ends the line there" + (f" and drops the rest of it "
                                                           f"({_quote(rest)})" if rest else "")
                        + ": remove the NUL byte")
        raise GCodeError(message, line, col, source)
    if not _mostly_text(head):
        odd = _ODD.findall(head)
        first = _ODD.search(head)
        assert first is not None  # more than a third of it is odd
        line, col = position_of(text, first.start())
        raise GCodeError(
            f"not a text file: {len(odd)} of its first {len(head)} characters are control "
            f"codes, the first at line {line} column {col} (is this really G-code?)",
            line, col, source)


def refuse_empty(text: str, source: str) -> None:
    """Refuse a file with nothing in it but blanks, line ends and ``%`` lines."""
    if text.strip(" \t\r\n\f\v%"):
        return
    if not text:
        detail = "0 bytes"
    elif "%" in text:
        detail = "only '%' and blank lines"
    else:
        detail = "only blank lines"
    raise GCodeError(f"the file is empty ({detail}): no G-code (a failed export?)", 1, 1, source)


def refuse_comments_only(lines: list[str], has_words: list[bool], source: str) -> None:
    """Refuse a program whose lines hold comments and no word (``has_words[i]``: line
    ``i`` has one): a header a CAM export wrote before it failed, say. A program with words
    and no motion (``G21 M2``) is a program and runs."""
    if any(has_words):
        return
    comments = sum(1 for line in lines if line.strip(" \t\r%"))
    raise GCodeError(
        f"no G-code words, only comments ({comments} line{'s' if comments != 1 else ''} of "
        "them): nothing to run (a CAM export that wrote its header and no toolpath?)",
        1, 1, source)


def _quote(line: str, limit: int = 40) -> str:
    text = line.strip()
    return repr(text if len(text) <= limit else text[: limit - 1] + "…")


def no_end_warning(lines: list[str], ends_with_line_end: bool) -> str | None:
    """The warning of a program that has no M2/M30 and no ``%`` pair (the caller knows it
    ran to its text's end): LinuxCNC refuses it ("File ended with no percent sign or
    program end"); grbl-style programs often end so, and so does a file cut short.

    Said for the user who meets it on every grbl program: that the simulation ran it to its
    last line (so the report covers all of it), what the missing end changes (LinuxCNC will
    not run the file; grbl and router senders need none), the fix for LinuxCNC, and the one
    case it is a sign of damage, with what to do. A last line without a line end, where a
    copy cut short most often stops, puts the damage first."""
    last = next((i for i in range(len(lines) - 1, -1, -1) if lines[i].strip()), None)
    if last is None:
        return None
    head = (f"the program has no M2/M30 and no closing '%': it ends at line {last + 1} "
            f"({_quote(lines[last])}), its last line")
    ran = ("the simulation ran it to that line, as grbl and most router senders do (they "
           "need no program end)")
    linuxcnc = (f"LinuxCNC refuses such a file (\"{RS274_NO_END}\"): to run it there, add "
                "M30 (or M2) as its last line")
    if not ends_with_line_end:
        return (f"{head}, which has no line end, so the file may stop in the middle of a word: "
                "a file cut short by a failed export or copy stops like this: export or copy it "
                f"again and compare it with the original; {ran}; {linuxcnc}")
    return (f"{head}; {ran}; {linuxcnc}. A file cut short by a failed export or copy also "
            f"looks like this: if line {last + 1} is not where its toolpath ends, export or "
            "copy it again")


def after_end_warning(lines: list[str], stop: int, rest: list[int], in_call: bool = False) -> str:
    """The warning of a program whose M2/M30 (line index ``stop``; ``in_call``: the call
    whose subroutine ran it) is followed by lines of G-code (indices ``rest``) that neither
    LinuxCNC nor the simulation reads: two programs joined into one file (a CAM job exported
    with each toolpath after the last's M30) look like this, and the report would cover the
    first alone."""
    first, n = rest[0], len(rest)
    how = ", whose subroutine runs M2/M30" if in_call else ""
    return (f"the program ends at line {stop + 1} ({_quote(lines[stop])}{how}), but {n} more "
            f"line{'s' if n > 1 else ''} of G-code follow{'' if n > 1 else 's'} it, from line "
            f"{first + 1} ({_quote(lines[first])}): LinuxCNC reads nothing after M2/M30 and "
            "neither does the simulation, so they are not in this report; if the file holds "
            "two programs one after the other, give each its own file")


#: What an error on the last line of a file without a final line end adds.
CUT_SHORT_HINT = ("; this is the file's last line and it has no line end: was the file cut "
                  "short (a failed export or copy)?")
