"""Exact invariances of the regenerative milling equation (metamorphic checks).

m ẍ + c ẋ + k x = −b w(t) (x − x(t−τ)) depends on the depth b only through
b·w/m, and w is linear in (K_t, K_r): scaling both coefficients by s divides the
critical depth by s; scaling the modal mass by s (same f_n and ζ) multiplies it
by s. Up and down milling at full immersion are the same cut.
"""

from __future__ import annotations

import math

from hypothesis import example, given, settings
from hypothesis import strategies as st
from minimill import chatter

MODAL = chatter.ModalParams.benchmark()


@settings(max_examples=12, deadline=None)
# a monodromy matrix whose Schur iteration stalled at 1e-14 (found by hypothesis)
@example(a=0.05, milling="down", rpm=22156.27148005296, s=4.177826842219435)
@given(
    a=st.sampled_from([1.0, 0.5, 0.1, 0.05]),
    milling=st.sampled_from(["down", "up"]),
    rpm=st.floats(3000.0, 30000.0),
    s=st.floats(0.2, 5.0),
)
def test_depth_scales_with_coefficients_and_mass(
    a: float, milling: str, rpm: float, s: float
) -> None:
    cut = chatter.CutParams.benchmark(a, milling)
    b = chatter.critical_depth(MODAL, cut, rpm)
    strong = chatter.CutParams(2, 6e8 * s, 2e8 * s, a, milling)  # type: ignore[arg-type]
    heavy = chatter.ModalParams(
        MODAL.mass_kg * s, MODAL.natural_freq_hz, MODAL.damping_ratio
    )
    assert math.isfinite(b) and b > 0
    assert math.isclose(chatter.critical_depth(MODAL, strong, rpm) * s, b, rel_tol=1e-5)
    assert math.isclose(chatter.critical_depth(heavy, cut, rpm) / s, b, rel_tol=1e-5)


@settings(max_examples=8, deadline=None)
@given(rpm=st.floats(3000.0, 30000.0))
def test_full_immersion_up_equals_down(rpm: float) -> None:
    up = chatter.critical_point(MODAL, chatter.CutParams.benchmark(1.0, "up"), rpm)
    down = chatter.critical_point(MODAL, chatter.CutParams.benchmark(1.0, "down"), rpm)
    assert math.isclose(up.depth_m, down.depth_m, rel_tol=1e-9)
    assert up.crossing == down.crossing
