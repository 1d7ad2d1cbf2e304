"""Tap-test receptances (`minimill.frf`, `minimill frf`): reading, the modal fit, and the
zero-order lobes, each against something independent — receptances built here from known
modes (the fit must return them), Tlusty's closed form and the semi-discretization of the
same modes (the lobes), the file's own line and column (the errors)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from minimill import chatter, frf

FREQ = np.arange(2000.0, 16000.0, 5.0)


def receptance(freq: np.ndarray, modes: list[tuple[float, float, float]]) -> np.ndarray:
    """Σ 1/(k − mω² + icω) of modes (f_n Hz, ζ, k N/m), written from the definition."""
    w = 2 * np.pi * freq
    out = np.zeros(len(freq), dtype=complex)
    for fn, zeta, k in modes:
        wn = 2 * np.pi * fn
        m = k / wn**2
        c = 2 * zeta * math.sqrt(k * m)
        out += 1 / (k - m * w**2 + 1j * c * w)
    return out


def write(path: Path, freq: np.ndarray, h: np.ndarray, header: str = "f,re,im\n",
          sep: str = ",") -> Path:
    lines = [f"{a:.3f}{sep}{b.real:.8e}{sep}{b.imag:.8e}" for a, b in zip(freq, h, strict=True)]
    path.write_text("# a tap test\n" + header + "\n".join(lines) + "\n")
    return path


#: The default tool's bending mode (config: 5.86 N/µm, 1.237 g, ζ 0.02) and a holder mode.
TOOL = (10957.1, 0.02, 5.86e6)
HOLDER = (4200.0, 0.04, 40e6)


def test_the_fit_returns_the_modes_the_receptance_was_built_from(tmp_path: Path) -> None:
    """Two modes and white noise of 0.5 % of the peak: each mode back within 0.2 % in
    frequency and 3 % in damping and stiffness, the tool's (the most compliant) first."""
    h = receptance(FREQ, [TOOL, HOLDER])
    rng = np.random.default_rng(7)
    h += (rng.normal(size=len(h)) + 1j * rng.normal(size=len(h))) * 0.005 * abs(h).max()
    fit = frf.fit_modes(frf.read_frf(write(tmp_path / "tap.csv", FREQ, h)))
    assert len(fit.modes) == 2
    for got, (fn, zeta, k) in zip(fit.modes, (TOOL, HOLDER), strict=True):
        assert got.freq_hz == pytest.approx(fn, rel=2e-3)
        assert got.damping_ratio == pytest.approx(zeta, rel=0.03)
        assert got.stiffness_n_per_m == pytest.approx(k, rel=0.03)
    assert fit.rms_error < 0.01
    # Without noise the inverse receptance is exact for the isolated tool mode.
    clean = frf.fit_modes(frf.read_frf(write(tmp_path / "clean.csv", FREQ, receptance(FREQ, [TOOL]))))
    (one,) = clean.modes
    assert one.mass_kg == pytest.approx(TOOL[2] / (2 * math.pi * TOOL[0]) ** 2, rel=1e-5)


def test_units_headers_and_the_sign_convention(tmp_path: Path) -> None:
    """µm/N, tabs and a conjugated (e^{-iωt}) file read as the same receptance in m/N."""
    h = receptance(FREQ, [TOOL])
    ref = frf.read_frf(write(tmp_path / "m.csv", FREQ, h))
    um = frf.read_frf(write(tmp_path / "um.txt", FREQ, h * 1e6, header="", sep="\t"), "um/N")
    conj = frf.read_frf(write(tmp_path / "conj.csv", FREQ, np.conj(h)))
    assert not ref.conjugated and conj.conjugated
    np.testing.assert_allclose(um.h, ref.h, rtol=1e-7)
    np.testing.assert_allclose(conj.h, ref.h, rtol=1e-12)
    lbf = frf.read_frf(write(tmp_path / "in.csv", FREQ, h / (0.0254 / 4.4482216152605)), "in/lbf")
    np.testing.assert_allclose(lbf.h, ref.h, rtol=1e-7)


@pytest.mark.parametrize(("text", "where", "what"), [
    ("f,re,im\n1000,1e-6,-1e-6\n1005,1e-6\n", ":3:6", "needs 3 columns"),
    ("1000,1e-6,-1e-6\n1005,x,-1e-6\n", ":2:6", "'x' is not a number"),
    ("1000,1e-6,-1e-6\n990,1e-6,-1e-6\n", ":2:1", "frequencies must increase"),
    ("0,1e-6,-1e-6\n", ":1:1", "frequency must be > 0 Hz"),
    ("1000,1e-6,-1e-6\n1005,1e-6,-1e-6\n", "", "holds 2 samples"),
])
def test_a_bad_file_names_its_line_and_column(tmp_path: Path, text: str, where: str,
                                               what: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(frf.FrfFileError) as e:
        frf.read_frf(path)
    assert str(e.value).startswith(f"{path}{where}: ") and what in str(e.value)
    cli = subprocess.run([sys.executable, "-m", "minimill.cli", "frf", str(path)],
                         capture_output=True, text=True)
    assert cli.returncode == 2 and "Traceback" not in cli.stderr
    assert f"{path}{where}: error: " in cli.stderr and what in cli.stderr


def test_the_zero_order_minimum_is_tlustys_closed_form() -> None:
    """One mode in X, slotting: the lowest boundary is b = 2kζ(1 + ζ)/(N K_R/4) (where
    −Re H peaks, 1/(4kζ(1 + ζ)); the mean directional factor of a slot N K_R/4)."""
    cut = chatter.CutParams.benchmark()
    f = np.linspace(600.0, 1400.0, 80001)
    mode = (922.0, 0.011, 0.03993 * (2 * math.pi * 922.0) ** 2)
    m = frf.MeasuredFrf(f, receptance(f, [mode]))
    d = frf.zoa_lobes(cut, np.arange(5000.0, 25000.0, 5.0), frf_x=m)
    _, b_min = d.minimum()
    k, zeta = mode[2], mode[1]
    assert b_min == pytest.approx(2 * k * zeta * (1 + zeta) / (cut.teeth * cut.kr_n_per_m2 / 4),
                                  rel=1e-3)


def zero_order_against_the_semi_discretization(cut: chatter.CutParams,
                                                speeds: np.ndarray) -> chatter.LobeDiagram:
    """The benchmark mode in X and Y under ``cut``: the zero-order lobes of its receptance
    within 4 % of the semi-discretization at ``speeds``, the chatter frequency within 1 %;
    returns the semi-discretization's."""
    mode = chatter.ModalParams.benchmark()
    f = np.linspace(500.0, 1500.0, 40001)
    m = frf.MeasuredFrf(f, receptance(f, [(mode.natural_freq_hz, mode.damping_ratio,
                                          mode.stiffness_n_per_m)]))
    z = frf.zoa_lobes(cut, speeds, frf_x=m, frf_y=m)
    sd = chatter.lobes(mode, cut, speeds, modal_y=mode)
    np.testing.assert_allclose(z.depth_m, sd.depth_m, rtol=0.04)
    np.testing.assert_allclose(z.chatter_freq_hz, sd.chatter_freq_hz, rtol=0.01)
    return sd


def test_the_zero_order_lobes_agree_with_the_semi_discretization() -> None:
    """The benchmark mode in X and Y, slotting: within 4 % of the semi-discretization of
    the same modes at speeds across three lobes, the chatter frequency within 1 %."""
    zero_order_against_the_semi_discretization(chatter.CutParams.benchmark(),
                                               np.array([5000.0, 8000.0, 12000.0]))


def test_the_tap_test_becomes_the_machines_tool(tmp_path: Path) -> None:
    """`minimill frf` on a tap test of the default tool (plus a holder mode) prints the
    default machine's own compliance keys back within 1 %, and the lowest boundary of its
    lobes lies between the holder-free semi-discretization's lowest and 20 % under it (the
    holder only adds compliance; the zero order is on the safe side of a resonance as wide
    as the tooth passing, docs/chatter.md)."""
    h = receptance(FREQ, [TOOL, HOLDER])
    tap = write(tmp_path / "tap.csv", FREQ, h)
    out = subprocess.run([sys.executable, "-m", "minimill.cli", "frf", str(tap), str(tap),
                          "--rpm", "14000:24000:100", "--json"],
                         capture_output=True, text=True, check=True).stdout
    data = json.loads(out)
    for a in "xy":
        keys = data["machine_keys"][f"axes.{a}.compliance"]
        assert keys["model"] == "modal"
        assert keys["stiffness_n_per_m"] == pytest.approx(5.86e6, rel=0.01)
        assert keys["mass_kg"] == pytest.approx(5.86e6 / (2 * math.pi * 10957.1) ** 2, rel=0.01)
    mode = chatter.ModalParams(TOOL[2] / (2 * math.pi * TOOL[0]) ** 2, TOOL[0], TOOL[1])
    cut = chatter.CutParams(2, 767e6, 168.8e6, 1.0)
    _, sd_min = chatter.lobes(mode, cut, np.arange(14000.0, 24001.0, 100.0), modal_y=mode).minimum()
    zoa_min = data["lobes"]["minimum"]["depth_mm"] * 1e-3
    assert 0.8 * sd_min <= zoa_min <= sd_min


def test_an_exporters_header_names_the_unit_and_the_columns(tmp_path: Path) -> None:
    """A tap-test export as such software writes it: title and test notes (words with
    numbers in them), then the column names with the unit. The unit comes from the header
    (1 mm/N = 1e-3 m/N) and one contradicting --units is refused at its line and column;
    magnitude and phase in degrees and in radians (1 mm/N at −120°: −0.5 − 0.866i mm/N)
    read as that complex number; a headerless magnitude file is refused, not misread."""
    n = 12
    freq = 1000.0 + 10.0 * np.arange(n)
    notes = "Tap test export\nTool: 6 mm 2FL carbide, ER16, 20 mm stick-out\nDate: 2026-12-17\n"
    rows = "\n".join(f"{f:.1f},2.0e-3,-4.0e-3" for f in freq)
    mm = tmp_path / "mm.csv"
    mm.write_text(notes + "Frequency (Hz),Real (mm/N),Imaginary (mm/N)\n" + rows + "\n")
    got = frf.read_frf(mm)
    assert got.units == "mm/N" and got.columns == "re-im"
    np.testing.assert_allclose(got.h, np.full(n, 2e-6 - 4e-6j), rtol=1e-12)
    with pytest.raises(frf.FrfFileError) as e:
        frf.read_frf(mm, "m/N")
    # Line 4 is the column header; "Frequency (Hz),Real (" is 21 characters: mm/N at 22.
    assert str(e.value).startswith(f"{mm}:4:22: ") and "mm/N" in str(e.value)
    cli = subprocess.run([sys.executable, "-m", "minimill.cli", "frf", str(mm), "--units", "m/N"],
                         capture_output=True, text=True)
    assert cli.returncode == 2 and f"{mm}:4:22: error: " in cli.stderr
    mag = "\n".join(f"{f:.1f}\t1.0\t-120" for f in freq)
    deg = tmp_path / "deg.txt"
    deg.write_text("Freq(Hz)\tMag(mm/N)\tPhase(deg)\n" + mag + "\n")
    rad = tmp_path / "rad.txt"
    rad.write_text("Freq [Hz]; Amplitude [in/lbf]; Phase [rad]\n"
                   + "\n".join(f"{f:.1f}; 1.0; {-2 * math.pi / 3!r}" for f in freq) + "\n")
    expected = (-0.5 - 0.5 * math.sqrt(3) * 1j) * 1e-3
    np.testing.assert_allclose(frf.read_frf(deg).h, np.full(n, expected), rtol=1e-12)
    # 1 in/lbf = 0.0254 m / 4.4482216152605 N (NIST) = 5.7101e-3 m/N
    np.testing.assert_allclose(frf.read_frf(rad).h, np.full(n, expected * 1e3 * 0.0254
                                                             / 4.4482216152605), rtol=1e-12)
    odd = tmp_path / "odd.csv"
    odd.write_text("Freq (Hz), Re (mm/lbf), Im (mm/lbf)\n" + rows + "\n")
    with pytest.raises(frf.FrfFileError, match=rf"{odd}:1:16: the header gives the receptance "
                       "in mm/lbf, which is none of"):
        frf.read_frf(odd)
    bare = tmp_path / "bare.txt"
    bare.write_text(mag + "\n")
    with pytest.raises(frf.FrfFileError, match="--columns mag-deg"):
        frf.read_frf(bare)
    np.testing.assert_allclose(frf.read_frf(bare, "mm/N", "mag-deg").h, np.full(n, expected),
                               rtol=1e-12)


def test_a_mode_outside_the_measured_band_is_said(tmp_path: Path) -> None:
    """The tool's 10 957 Hz mode past a band that ends at 10 500 Hz (an accelerometer's
    range) and at 9000 Hz: the output says the band misses a mode and to measure wider; the
    same modes measured over 2–16 kHz (both resonances inside) say nothing of the band."""
    modes = [TOOL, HOLDER]
    for top in (10500.0, 9000.0):
        freq = np.arange(2000.0, top, 5.0)
        fit = frf.fit_modes(frf.read_frf(write(tmp_path / "short.csv", freq, receptance(freq, modes))))
        said = [n for n in fit.notes if "measure wider" in n]
        assert said, fit.notes
        for i, m in enumerate(fit.modes, 1):
            if m.freq_hz > top:
                assert any(f"mode {i} at {m.freq_hz:.0f} Hz lies outside" in n for n in said)
    whole = frf.fit_modes(frf.read_frf(write(tmp_path / "whole.csv", FREQ, receptance(FREQ, modes))))
    assert not [n for n in whole.notes if "measure wider" in n], whole.notes


def test_a_coherence_column_named_in_the_header(tmp_path: Path) -> None:
    """Frequency, real, imaginary and the coherence (the header names it): the receptance
    reads as without it; a coherence of 0.5 at the tool mode's resonance (inside its
    half-power band f_n(1 ± ζ) = 10 738–11 176 Hz) is said, one of 1 everywhere is not; a
    coherence of 1.3 or a row without it is refused at its line and column."""
    h = receptance(FREQ, [TOOL])
    at = int(np.argmin(abs(FREQ - TOOL[0])))

    def with_coherence(name: str, coh: np.ndarray) -> Path:
        rows = [f"{f:.3f},{v.real:.8e},{v.imag:.8e},{c:.3f}"
                for f, v, c in zip(FREQ, h, coh, strict=True)]
        path = tmp_path / name
        path.write_text("Frequency (Hz),Real (m/N),Imag (m/N),Coherence\n" + "\n".join(rows) + "\n")
        return path

    good = frf.read_frf(with_coherence("good.csv", np.ones(len(FREQ))))
    np.testing.assert_allclose(good.h, frf.read_frf(write(tmp_path / "plain.csv", FREQ, h)).h,
                               rtol=1e-12)
    assert not [n for n in frf.fit_modes(good).notes if "coherence" in n]
    dip = np.ones(len(FREQ))
    dip[at] = 0.5
    notes = frf.fit_modes(frf.read_frf(with_coherence("dip.csv", dip))).notes
    assert any("coherence falls to 0.50" in n for n in notes), notes
    bad = np.ones(len(FREQ))
    bad[3] = 1.3
    path = with_coherence("bad.csv", bad)
    col = len(path.read_text().splitlines()[4].rsplit(",", 1)[0]) + 2
    with pytest.raises(frf.FrfFileError, match=rf"{path}:5:{col}: coherence must be in \[0, 1\]"):
        frf.read_frf(path)
    short = tmp_path / "short.csv"
    short.write_text("Frequency (Hz),Real (m/N),Imag (m/N),Coherence\n1000,1e-6,-1e-6,1\n"
                     "1005,1e-6,-1e-6\n")
    with pytest.raises(frf.FrfFileError, match=r":3:\d+: needs 4 columns"):
        frf.read_frf(short)


def test_windows_exporters_encodings(tmp_path: Path) -> None:
    """A "Real (µm/N)" header in cp1252 (µ is byte 0xB5) and the same file in UTF-16 with its
    byte-order mark (Excel's "Unicode text") read as the UTF-8 file does: 2 µm/N = 2e-6 m/N;
    a binary file is refused in one line."""
    freq = 1000.0 + 10.0 * np.arange(12)
    text = "Frequency (Hz)\tReal (µm/N)\tImag (µm/N)\n" + "\n".join(
        f"{f:.1f}\t2.0\t-4.0" for f in freq) + "\n"
    for name, data in (("cp1252.txt", text.encode("cp1252")), ("utf16.txt", text.encode("utf-16")),
                       ("utf8.txt", text.encode("utf-8"))):
        path = tmp_path / name
        path.write_bytes(data)
        got = frf.read_frf(path)
        assert got.units == "um/N", name
        np.testing.assert_allclose(got.h, np.full(len(freq), 2e-6 - 4e-6j), rtol=1e-12)
    binary = tmp_path / "tap.xls"
    binary.write_bytes(b"\xd0\xcf\x11\xe0\x00\x00\x01")
    with pytest.raises(frf.FrfFileError, match="NUL bytes"):
        frf.read_frf(binary)


def test_a_decimal_comma_export(tmp_path: Path) -> None:
    """A German-locale export: semicolons between the fields, decimal commas in them
    (1000,5;2,0E-3;-4,0E-3 is 1000.5 Hz and 2e-3 - 4e-3i mm/N); a bad field names its
    line and column there too."""
    freq = 1000.5 + 10.0 * np.arange(12)
    rows = "\n".join(f"{f:.1f};2,0E-3;-4,0E-3".replace(".", ",", 1) for f in freq)
    path = tmp_path / "de.csv"
    path.write_text("Frequenz [Hz];Real [mm/N];Imag [mm/N]\n" + rows + "\n")
    got = frf.read_frf(path)
    np.testing.assert_allclose(got.freq_hz, freq, rtol=1e-12)
    np.testing.assert_allclose(got.h, np.full(len(freq), 2e-6 - 4e-6j), rtol=1e-12)
    path.write_text("Frequenz [Hz];Real [mm/N];Imag [mm/N]\n" + rows + "\n1200,5;x;-4,0E-3\n")
    with pytest.raises(frf.FrfFileError, match=rf"{path}:14:8: 'x' is not a number"):
        frf.read_frf(path)


def _export(path: Path, header: str, scale: float, sep: str = ",", first: str = "") -> Path:
    """The default tool's mode written as an exporter would, in ``scale`` × m/N."""
    h = receptance(FREQ, [TOOL]) * scale
    rows = [f"{a:g}{sep}{b.real:.8e}{sep}{b.imag:.8e}" for a, b in zip(FREQ, h, strict=True)]
    path.write_text(header + "\n" + first + "\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(("unit", "scale"), [("\u00b5m/N", 1e6), ("\u03bcm/N", 1e6),
                                             ("nm/N", 1e9), ("mm/N", 1e3)])
def test_a_header_unit_in_any_spelling_reads_the_same_receptance(tmp_path: Path, unit: str,
                                                                 scale: float) -> None:
    """µ (U+00B5) and the Greek μ (U+03BC) both micro; nm/N nano (a header's unit was read
    as m/N, 10⁶ and 10⁹ off, without a word)."""
    m = frf.read_frf(_export(tmp_path / "t.csv", f"Freq (Hz), Real ({unit}), Imag ({unit})",
                             scale))
    np.testing.assert_allclose(m.h, receptance(FREQ, [TOOL]), rtol=1e-7)


@pytest.mark.parametrize("unit", ["(m/s^2)/N", "g/N", "(m/s)/N"])
def test_an_accelerance_or_mobility_is_refused_at_its_unit(tmp_path: Path, unit: str) -> None:
    path = _export(tmp_path / "a.csv", f"Freq (Hz), Real ({unit}), Imag ({unit})", 1.0)
    with pytest.raises(frf.FrfFileError) as e:
        frf.read_frf(path)
    assert f"{path}:1:" in str(e.value) and "not a receptance" in str(e.value)


def test_a_note_that_mentions_coherence_asks_for_no_fourth_column(tmp_path: Path) -> None:
    path = _export(tmp_path / "c.csv", "Tap test X, coherence checked\nFreq (Hz), Real (m/N), "
                   "Imag (m/N)", 1.0)
    assert frf.read_frf(path).coherence is None


def test_decimal_commas_where_the_first_sample_has_none(tmp_path: Path) -> None:
    """A semicolon export whose first sample (500;0;0) holds no comma: its later ones do."""
    h = receptance(FREQ, [TOOL])
    rows = [f"{a:g};{b.real:.8e};{b.imag:.8e}".replace(".", ",") for a, b in zip(FREQ, h,
                                                                              strict=True)]
    path = tmp_path / "eu.txt"
    path.write_text("Freq;Real (m/N);Imag (m/N)\n500;0;0\n" + "\n".join(rows) + "\n")
    m = frf.read_frf(path)
    np.testing.assert_allclose(m.h[1:], h, rtol=1e-7)


def test_process_damping_left_out_is_said(tmp_path: Path) -> None:
    """The zero order has no process damping: a machine with some gets the lobes without it
    and a note naming the value (it was left out without a word)."""
    tap = write(tmp_path / "tap.csv", FREQ, receptance(FREQ, [TOOL]))
    machine = tmp_path / "damped.yaml"
    machine.write_text("extends: default\nmaterial: {process_damping_n_per_m: 20000}\n")
    out = subprocess.run([sys.executable, "-m", "minimill.cli", "frf", str(tap), "--machine",
                          str(machine), "--rpm", "20000:21000:500", "--json"],
                         capture_output=True, text=True, check=True).stdout
    (note,) = [n for n in json.loads(out)["notes"] if "process damping" in n]
    assert "20000 N/m" in note and "not in these lobes" in note
