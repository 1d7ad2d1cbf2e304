"""The one convention every result object follows (python-control's).

- ``plot(ax=None, **kw)`` draws into the given matplotlib ``Axes`` (or sequence
  of them, for a multi-panel result) or, without one, into a new bare
  ``Figure`` (no pyplot, no GUI backend); it returns the figure. Keyword
  arguments go to the data lines. Files are written by the caller (the CLI:
  ``save_figure(result.plot(), path)``), never by the library.
- ``to_dict()`` returns plain JSON-ready data (numbers, strings, lists; numpy
  arrays as lists, non-finite numbers as ``None``), ``to_json()`` that as text.

Every public result follows it: ``OpenLoopResult``, ``StepResponse``
(``minimill.dynamics``), ``JobResult``, ``BodeResult``, ``TuneResult``,
``SweepResult``, ``BallbarResult``, ``LobeDiagram`` and ``TimeDomainResult``
(``minimill.chatter``), ``OptimizeResult``, ``Trajectory``
(``tests/test_results.py`` checks each). The axis names live in :data:`AXES`
(the core's order, ``_core.AXES``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from minimill import _core

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: The machine's axes, in the core's order (x, y, z).
AXES: tuple[str, ...] = tuple(_core.AXES)


def plain(value: Any) -> Any:
    """``value`` as JSON-ready data: arrays and tuples as lists, numpy scalars as
    Python numbers, NaN/inf as ``None``, dataclasses and mappings as dicts, a
    complex number as ``[re, im]``, a path as its text."""
    if isinstance(value, Result):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, complex):
        return [plain(value.real), plain(value.imag)]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Result:
    """Mixin of a dataclass result: ``to_dict`` / ``to_json`` of its fields.

    A result may override :meth:`to_dict` (a report's own layout, units in its
    keys); :meth:`to_json` is then that as text, and a result nested in another
    exports through its own :meth:`to_dict`."""

    def to_dict(self) -> dict[str, Any]:
        """The result as plain, JSON-ready data (SI units)."""
        return {f.name: plain(getattr(self, f.name))
                for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def to_json(self, **kw: Any) -> str:
        """:meth:`to_dict` as JSON text (``kw`` goes to :func:`json.dumps`;
        strict JSON: no NaN, which :meth:`to_dict` already maps to null)."""
        import json

        return json.dumps(plain(self.to_dict()), **{"allow_nan": False, **kw})


def panels(ax: Axes | Sequence[Axes] | None, rows: int, cols: int = 1, *,
           figsize: tuple[float, float] | None = None,
           sharex: bool | Literal["none", "all", "row", "col"] = True,
           **subplot_kw: Any) -> tuple[Figure, list[Axes]]:
    """``rows`` × ``cols`` axes to draw a result into (row-major): the given ones,
    or a new bare figure's (shared x axis unless ``sharex=False``;
    ``subplot_kw`` such as ``projection="polar"``)."""
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize or (8 * cols ** 0.5, 2.2 * rows + (1.8 if rows == 1 else 0)),
                     layout="constrained")
        grid = fig.subplots(rows, cols, sharex=sharex, squeeze=False,
                            subplot_kw=subplot_kw or None)
        return fig, list(np.ravel(grid))
    # One Axes, or any sequence of them (a list, the array plt.subplots returns).
    axes: list[Any] = [ax] if hasattr(ax, "plot") else list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != rows * cols:
        raise ValueError(f"ax: this plot needs {rows * cols} axes, got {len(axes)}")
    return axes[0].get_figure(root=True), axes


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 110, **kw: Any) -> Path:
    """Write ``fig`` as a PNG, atomically (the CLI's writer; ``kw`` to ``savefig``)."""
    from minimill.files import write_with

    return write_with(path, lambda f: fig.savefig(f, format="png", dpi=dpi, **kw))
