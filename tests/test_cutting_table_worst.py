"""The per-line table's worst lines (`LineTable.worst`) against the ranking it names, written
out here as a full sort: chattering lines first, then by peak resultant force, then by peak
power, ties in the table's order, lines that did not cut left out — on tables full of ties."""

from __future__ import annotations

import math
import random

from minimill.cutting_table import LineTable


def _ranking(rows: list[dict], n: int) -> list[dict]:
    cutting = [r for r in rows if r["cutting_time_s"] > 0]
    order = sorted(range(len(cutting)), key=lambda i: (
        not bool(cutting[i]["chatter"]),
        -math.sqrt(sum(cutting[i][f"peak_force_{a}_n"] ** 2 for a in "xyz")),
        -cutting[i]["peak_power_w"], i))
    return [cutting[i] for i in order[:n]]


def test_worst_lines_are_the_full_ranking_ties_in_table_order() -> None:
    rng = random.Random(13)
    for trial in range(200):
        rows = [{"line": i + 1, "cutting_time_s": rng.choice([0.0, 0.01, 0.2]),
                 "chatter": rng.choice([None, False, True]),
                 **{f"peak_force_{a}_n": float(rng.choice([0, 3, 4, 5])) for a in "xyz"},
                 "peak_power_w": float(rng.choice([10, 20]))}
                for i in range(rng.randint(0, 40))]
        table = LineTable(rows)
        for n in (1, 10, 50):
            got = table.worst(n)
            assert [r["line"] for r in got] == [r["line"] for r in _ranking(rows, n)], (trial, n)
