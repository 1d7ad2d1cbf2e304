"""`minimill compare`'s table at 80 columns (trial finding F13's cosmetic: a number split with
a lone digit on the next line). Reference: the numbers as the report holds them, each of
which must appear whole on one line of the printed table."""

from __future__ import annotations

import io
from pathlib import Path

from rich.console import Console

from minimill.compare import Comparison, Row, render_text
from minimill.run_folder import Run


def test_compare_never_splits_a_number_at_80_columns() -> None:
    """The trial's table: ``0.518803`` over a lone ``7`` on the next line."""
    rows = [Row("cutting.operations.0.feed_per_tooth_mm", 0.5188037, 0.5188031),
            Row("axes.x.rms_following_error_um", 0.000123456, -1234567.0),
            Row("worst_line_source", "G01 X-11.62696 Y0.62695 F300", "G1 Y35"),
            Row("cutting.removed_volume_mm3", 12345.678, 1.5e-7)]
    # the table names the runs by their folders' names
    a, b = (Run(Path(name), {}, {}) for name in ("outline2_long_name", "outline_opt_long_name"))
    c = Comparison(a, b, rows)
    buf = io.StringIO()
    render_text(c, console=Console(file=buf, width=80, color_system=None))
    lines = buf.getvalue().splitlines()
    assert max(len(ln) for ln in lines) <= 80
    for number in ("0.518804", "0.518803", "0.000123456", "-1.23457e+06", "12345.7", "1.5e-07",
                   "X-11.62696", "Y0.62695"):
        assert any(number in ln for ln in lines), (number, buf.getvalue())
    assert any("−" in ln and "%" in ln for ln in lines)  # the B − A and % columns are there
