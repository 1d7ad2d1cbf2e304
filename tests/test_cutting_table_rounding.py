"""The per-line table's rounding (`minimill.cutting_table._rounded`) against the spelling it
replaced, Python's own ``float(format(v, '.6g'))`` with zeros kept and non-finite values 0, to the
bit: random bit patterns (every exponent, subnormals, NaNs, infinities), ordinary magnitudes, and
the ties and edges of six significant digits."""

import math
import random
import struct

from minimill.cutting_table import _rounded


def _format_g6(v: float) -> float:
    if v == 0.0:
        return float(v)
    if not math.isfinite(v):
        return 0.0
    return float(format(v, ".6g"))


def _bits(v: float) -> bytes:
    return struct.pack("<d", v)


def test_rounding_is_format_g6_to_the_bit() -> None:
    rng = random.Random(16)
    edges = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
             math.inf, -math.inf, math.nan, 0.5, 1.0000005, 1.0000015, 123456.5, 999999.5,
             9999995.0, -9999995.0, 1e-7, 3, -7]
    patterns = [struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))[0]
                for _ in range(100_000)]
    ordinary = [rng.uniform(-1e4, 1e4) * 10.0 ** rng.randint(-12, 6) for _ in range(100_000)]
    values = edges + patterns + ordinary
    for v, got in zip(values, _rounded(values), strict=True):
        assert _bits(got) == _bits(_format_g6(v)), (v, got)
