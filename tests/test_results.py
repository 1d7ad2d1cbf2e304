"""One convention for result objects (issue 14): ``plot(ax=None, **kw)`` returns the
figure it drew into (a new bare one without ``ax``) and writes no file;
``to_dict()`` is plain JSON-ready data and ``to_json()`` that as text."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from minimill import Machine, _core, open_loop, step_response
from minimill.results import AXES, plain


@pytest.fixture(scope="module")
def results() -> list:
    m = Machine.default()
    return [step_response(m, "y", 1e-3, 0.05), open_loop(m, "x", np.linspace(0, 0.01, 11), 12.0)]


def test_plot_returns_a_new_figure_or_the_one_of_the_given_axes(results, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    for r in results:
        fig = r.plot()
        assert isinstance(fig, Figure)
        rows = len(fig.axes)
        target = Figure()
        axes = target.subplots(rows, 1)
        assert r.plot(axes, lw=0.5) is target
        assert all(line.get_linewidth() == 0.5 for a in axes for line in a.get_lines()[:1])
        with pytest.raises(ValueError, match=r"^ax: this plot needs"):
            r.plot(axes[:1])
    assert list(tmp_path.iterdir()) == []  # the library wrote nothing


def test_to_json_is_to_dict_as_text(results) -> None:
    for r in results:
        d = r.to_dict()
        assert json.loads(r.to_json()) == d
        assert d["axis"] in AXES
        assert d["t"] == pytest.approx(r.t.tolist())


def test_plain_maps_non_finite_numbers_to_null() -> None:
    assert plain({"a": np.array([1.0, math.nan]), "b": (np.float32(2.0), math.inf)}) == {
        "a": [1.0, None], "b": [2.0, None]}


def test_axis_names_come_from_the_core() -> None:
    assert AXES == tuple(_core.AXES) == ("x", "y", "z")
