"""The one convention every result object follows (python-control's).

- ``plot(ax=None, **kw)`` draws into the given matplotlib ``Axes`` (or sequence
  of them, for a multi-panel result) or, without one, into a new bare
  ``Figure`` (no pyplot, no GUI backend); it returns the figure. Keyword
  arguments go to the data lines. Files are written by the caller (the CLI:
  ``result.plot().savefig(path)``), never by the library.
- ``to_dict()`` returns plain JSON-ready data (numbers, strings, lists; numpy
  arrays as lists, non-finite numbers as ``None``), ``to_json()`` that as text.

The axis names live in :data:`AXES` (the core's order, ``_core.AXES``).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill import _core

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: The machine's axes, in the core's order (x, y, z).
AXES: tuple[str, ...] = tuple(_core.AXES)


def plain(value: Any) -> Any:
    """``value`` as JSON-ready data: arrays and tuples as lists, numpy scalars as
    Python numbers, NaN/inf as ``None``, dataclasses and mappings as dicts."""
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
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Result:
    """Mixin of a dataclass result: ``to_dict`` / ``to_json`` of its fields."""

    def to_dict(self) -> dict[str, Any]:
        """The result as plain, JSON-ready data (SI units)."""
        out = plain(self)
        assert isinstance(out, dict)
        return out

    def to_json(self, **kw: Any) -> str:
        """:meth:`to_dict` as JSON text (``kw`` goes to :func:`json.dumps`)."""
        return json.dumps(self.to_dict(), **kw)


def panels(ax: Axes | Sequence[Axes] | None, rows: int) -> tuple[Figure, list[Axes]]:
    """``rows`` axes to draw a result into: the given ones, or a new figure's
    (one column, shared time axis)."""
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, 2.2 * rows), layout="constrained")
        return fig, list(fig.subplots(rows, 1, sharex=True))
    # One Axes, or any sequence of them (a list, the array plt.subplots returns).
    axes: list[Any] = [ax] if hasattr(ax, "plot") else list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != rows:
        raise ValueError(f"ax: this plot needs {rows} axes, got {len(axes)}")
    return axes[0].get_figure(root=True), axes
