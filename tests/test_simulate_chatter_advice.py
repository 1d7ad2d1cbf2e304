"""`minimill simulate` tells a chattering job what the lobes say: the speeds and the depth at
which its deepest chattering line's cut is stable (`JobResult.advise_chatter`,
`minimill.line_lobes.chatter_advice`).

The check is the job itself, a model apart from the lobes (the time-domain cutting process with
its edge force, minimum chip and teeth leaving the cut, against the linear semi-discretization):
the default machine's chatter sample, re-run at each advised speed with the same chip per tooth
and at the advised depth at its own speed, does not chatter, where the sample as written does.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from minimill import report_schema
from minimill.cli import app
from minimill.job import run_job
from typer.testing import CliRunner

SAMPLES = Path(__file__).resolve().parent.parent / "gcode_samples"


def _simulate_json(path: Path) -> dict:
    r = CliRunner().invoke(app, ["simulate", str(path), "--json"])
    assert r.exit_code in (0, 1), r.output
    out: dict = json.loads(r.stdout)
    return out


def _variant(tmp_path: Path, name: str, rpm: float | None = None,
             depth_mm: float | None = None) -> Path:
    """chatter.nc with its S (and F, keeping 0.05 mm a tooth) or its slot's depth changed."""
    text = (SAMPLES / "chatter.nc").read_text()
    if rpm is not None:
        text = text.replace("S22600", f"S{rpm:.0f}").replace("F2260", f"F{0.1 * round(rpm):.1f}")
    if depth_mm is not None:
        text = re.sub(r"G0 Z-0\.4\b", f"G0 Z-{depth_mm:.4f}", text)
    path = tmp_path / f"{name}.nc"
    path.write_text(text)
    return path


def test_the_advised_speeds_and_depth_do_not_chatter(tmp_path: Path) -> None:
    report = _simulate_json(SAMPLES / "chatter.nc")
    report_schema.check(report)
    chatter = report["chatter"]
    assert chatter["detected"], chatter
    advice = chatter["advice"]
    assert advice is not None
    # the slot of line 11, 0.4 mm at S22600, read from the job as it ran
    assert (advice["line"], advice["rpm"], advice["radial_immersion"]) == (11, 22600.0, 1.0)
    assert abs(advice["axial_depth_mm"] - 0.4) < 0.01
    # beyond its lobe (the sample's header: a valley of 0.31 mm there), and told so
    assert advice["critical_depth_mm"] < advice["axial_depth_mm"]
    assert advice["max_depth_mm"] < advice["critical_depth_mm"]
    assert advice["text"] in report["notes"]
    assert f"critical depth there is {advice['critical_depth_mm']:.3g} mm" in advice["text"]
    bands = advice["stable_rpm"]
    assert bands and advice["suggested_rpm"] == bands[0]["best"]
    lo, hi = advice["spindle_rpm"]
    printed = [(float(a), float(b)) for a, b in re.findall(r"from S(\d+) to S(\d+)",
                                                           advice["text"])]
    assert len(printed) == len(bands)
    for band, (a, b) in zip(bands, printed, strict=True):
        assert lo <= band["from"] <= band["best"] <= band["to"] <= hi
        # (the JSON's speeds are to 0.1 rpm, the text's to 1 rpm)
        assert abs(band["from"] - a) <= 0.6 and abs(band["to"] - b) <= 0.6

    # The job, re-run as advised: at each band's speed, and at the advised depth.
    for k, band in enumerate(bands):
        again = run_job(_variant(tmp_path, f"speed{k}", rpm=band["best"])).report["chatter"]
        assert not again["detected"], (band, again)
    shallower = run_job(_variant(tmp_path, "depth", depth_mm=advice["max_depth_mm"]))
    assert not shallower.report["chatter"]["detected"], shallower.report["chatter"]
    # (the advice's depth is the tests' 0.8× bound: at 0.9× the sample still chatters)
    between = run_job(_variant(tmp_path, "between", depth_mm=0.9 * advice["critical_depth_mm"]))
    assert between.report["chatter"]["detected"]


def test_run_job_leaves_it_to_the_caller_and_a_quiet_job_gets_none() -> None:
    result = run_job(SAMPLES / "chatter.nc")
    assert result.report["chatter"]["detected"]
    assert "advice" not in result.report["chatter"]  # run_job does not pay for the lobes
    text = result.advise_chatter()
    assert text is not None and text == result.report["chatter"]["advice"]["text"]
    assert result.report["notes"].count(text) == 1
    assert result.advise_chatter() == text  # asked again: the same, noted once
    assert result.report["notes"].count(text) == 1
    report = result.to_dict()
    report_schema.check(report)
    # every key of the schema's advice section is in the advised report, and no other
    from test_verdict import flat_keys

    assert ({k for k in flat_keys(report) if k.startswith("chatter.advice.")}
            == {k for k in report_schema.keys() if k.startswith("chatter.advice.")})

    quiet = run_job(SAMPLES / "chatter_stable.nc")
    assert not quiet.report["chatter"]["detected"]
    assert quiet.advise_chatter() is None
    assert "advice" not in quiet.report["chatter"]
