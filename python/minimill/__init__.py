"""minimill: a virtual-commissioning simulator for a three-axis mini milling centre."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

# numpy first, with one BLAS thread unless the user chose a number (_blas.py's doc).
import minimill._blas  # noqa: F401  (isort: skip)

from minimill._core import __version__
from minimill.config import ConfigError, Machine
from minimill.gcode import GCodeError, parse_gcode, parse_gcode_file
from minimill.job import JobResult, run_job
from minimill.planner import PlanError, PlannerLimits, Trajectory, plan
from minimill.program import Move, Program

if TYPE_CHECKING:
    from minimill import chatter
    from minimill.dynamics import OpenLoopResult, StepResponse, open_loop, step_response
    from minimill.linear import linear_model

# Heavier optional modules load on first use (``minimill.chatter``,
# ``minimill.linear_model``, ``open_loop``/``step_response``...), so that
# ``import minimill`` stays cheap (a job run needs none of them).
_LAZY_MODULES = ("chatter", "linear", "sweep", "tuning", "plots")
_LAZY_ATTRS = {"linear_model": ("minimill.linear", "linear_model"),
               **{n: ("minimill.dynamics", n)
                  for n in ("OpenLoopResult", "StepResponse", "open_loop", "step_response")}}


def __getattr__(name: str) -> Any:
    import importlib

    if name in _LAZY_MODULES:
        return importlib.import_module(f"minimill.{name}")
    if name in _LAZY_ATTRS:
        module, attr = _LAZY_ATTRS[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'minimill' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY_MODULES) | set(_LAZY_ATTRS))

__all__ = [
           "ConfigError",
           "GCodeError",
           "JobResult",
           "Machine",
           "Move",
           "OpenLoopResult",
           "PlanError",
           "PlannerLimits",
           "Program",
           "StepResponse",
           "Trajectory",
           "__version__",
           "chatter",
           "linear_model",
           "open_loop",
           "parse_gcode",
           "parse_gcode_file",
           "plan",
           "run_job",
           "step_response",
]
