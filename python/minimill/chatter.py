"""Stability lobes of a milling cut and time-domain chatter verdicts.

One flexible mode of the tool in the feed direction (the 1-DOF milling model of
Insperger & Stépán and Bayly et al.), the cutting force of eq. (12) of the seed
paper and the regenerative chip thickness of eq. (13). The work is done in the
Rust core (``crates/minimill-core/src/chatter``):

* :func:`critical_depth` / :func:`lobes` — first-order semi-discretization of
  the delay equation, Floquet multipliers of the tooth period, the smallest
  depth whose dominant multiplier reaches the unit circle;
* :func:`is_stable` / :func:`simulate` — direct simulation of the nonlinear cut
  (teeth leave the cut when the chip vanishes) and a verdict from the growth of
  the regenerative vibration.

See ``docs/chatter.md`` for the method, its convergence and the comparison with
the literature.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from minimill import _core
from minimill.results import Result, panels

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "CriticalDepth",
    "CutParams",
    "LobeConfig",
    "LobeConfigError",
    "LobeDiagram",
    "ModalParams",
    "TimeDomainResult",
    "critical_depth",
    "critical_point",
    "is_stable",
    "lobes",
    "multiplier",
    "parse_rpm_range",
    "simulate",
    "verdicts",
]

Milling = Literal["down", "up"]


def _finite(
    name: str, value: object, *, positive: bool = False, non_negative: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        # The API's contract: every bad input is a ValueError naming the parameter.
        raise ValueError(f"{name}: must be a number, got {value!r}")  # noqa: TRY004
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    if positive and v <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {v}")
    if non_negative and v < 0.0:
        raise ValueError(f"{name}: must be >= 0, got {v}")
    return v


@dataclass(frozen=True)
class ModalParams:
    """One mode of the tool in the feed direction: ``m ẍ + 2ζω_n m ẋ + m ω_n² x = F``."""

    mass_kg: float
    natural_freq_hz: float
    damping_ratio: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "mass_kg", _finite("mass_kg", self.mass_kg, positive=True)
        )
        object.__setattr__(
            self,
            "natural_freq_hz",
            _finite("natural_freq_hz", self.natural_freq_hz, positive=True),
        )
        object.__setattr__(
            self,
            "damping_ratio",
            _finite("damping_ratio", self.damping_ratio, non_negative=True),
        )

    @classmethod
    def benchmark(cls) -> ModalParams:
        """The literature benchmark: m = 0.03993 kg, f_n = 922 Hz, ζ = 0.011."""
        return cls(0.03993, 922.0, 0.011)

    @property
    def stiffness_n_per_m(self) -> float:
        """Modal stiffness ``k = m ω_n²``, N/m."""
        return self.mass_kg * (2.0 * math.pi * self.natural_freq_hz) ** 2


@dataclass(frozen=True)
class CutParams:
    """``teeth`` straight, equally spaced teeth; eq. (12) coefficients; radial immersion a/D.

    ``process_damping_n_per_m`` is the flank's process damping ``C`` (N/m; 0: none): each
    cutting tooth feels ``−C b v_n / V_c`` along its chip normal, ``V_c = π D n / 60`` with
    the cutter diameter ``diameter_m`` (needed when ``C > 0``; docs/cutting.md).

    ``edge_kte_n_per_m``, ``edge_kre_n_per_m`` are eq. (12)'s edge coefficients K_TE, K_RE
    (N/m) and ``feed_per_tooth_m`` the feed per tooth f_z (m): with both, the lobes carry the
    edge force's pulse where a tooth's chip is zero (up milling's entry, down milling's exit),
    whose length the vibration moves, ``½ b K_E / f_z`` a pass (the core's
    ``chatter::engagement::arc_end_jumps``); a feed of 0 leaves it out, the classical lobes."""

    teeth: int
    kt_n_per_m2: float
    kr_n_per_m2: float
    radial_immersion: float
    milling: Milling = "down"
    process_damping_n_per_m: float = 0.0
    diameter_m: float = 0.0
    edge_kte_n_per_m: float = 0.0
    edge_kre_n_per_m: float = 0.0
    feed_per_tooth_m: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.teeth, bool) or not isinstance(
            self.teeth, (int, np.integer)
        ):
            raise ValueError(f"teeth: must be an integer, got {self.teeth!r}")  # noqa: TRY004
        if self.teeth <= 0:
            raise ValueError(f"teeth: must be >= 1, got {self.teeth}")
        object.__setattr__(self, "teeth", int(self.teeth))
        object.__setattr__(
            self, "kt_n_per_m2", _finite("kt_n_per_m2", self.kt_n_per_m2, positive=True)
        )
        object.__setattr__(
            self,
            "kr_n_per_m2",
            _finite("kr_n_per_m2", self.kr_n_per_m2, non_negative=True),
        )
        a = _finite("radial_immersion", self.radial_immersion)
        if not 0.0 < a <= 1.0:
            raise ValueError(f"radial_immersion: must be in (0, 1], got {a}")
        object.__setattr__(self, "radial_immersion", a)
        if self.milling not in ("down", "up"):
            raise ValueError(f'milling: must be "up" or "down", got {self.milling!r}')
        c = _finite("process_damping_n_per_m", self.process_damping_n_per_m, non_negative=True)
        object.__setattr__(self, "process_damping_n_per_m", c)
        d = _finite("diameter_m", self.diameter_m, non_negative=True)
        if c > 0.0 and d <= 0.0:
            raise ValueError(f"diameter_m: must be > 0 with process_damping_n_per_m = {c:g} "
                             f"(it sets the cutting speed), got {d}")
        object.__setattr__(self, "diameter_m", d)
        for name in ("edge_kte_n_per_m", "edge_kre_n_per_m", "feed_per_tooth_m"):
            object.__setattr__(self, name, _finite(name, getattr(self, name), non_negative=True))

    @property
    def has_edge_force(self) -> bool:
        """Whether the lobes carry the edge force's end-of-cut pulse: an edge coefficient and
        a feed per tooth (docs/cutting.md, "The edge force in the lobes")."""
        return (self.edge_kte_n_per_m > 0 or self.edge_kre_n_per_m > 0) and self.feed_per_tooth_m > 0

    @classmethod
    def benchmark(
        cls, radial_immersion: float = 1.0, milling: Milling = "down"
    ) -> CutParams:
        """The literature benchmark: 2 teeth, K_t = 6e8 N/m², K_n = 2e8 N/m²."""
        return cls(2, 6e8, 2e8, radial_immersion, milling)

    def tooth_passing_hz(self, rpm: float) -> float:
        """Tooth-passing frequency ``N · rpm / 60``, Hz."""
        return self.teeth * rpm / 60.0


def _rpm(value: object) -> float:
    return _finite("rpm", value, positive=True)


@dataclass(frozen=True)
class CriticalDepth(Result):
    """The stability boundary at one speed."""

    rpm: float
    depth_m: float
    """Smallest axial depth that chatters, m (``inf``: stable up to the search limit)."""
    multiplier: complex
    """Dominant characteristic multiplier just past the boundary."""
    crossing: str
    """``"hopf"`` (complex pair), ``"flip"`` (real −1, period doubling), ``"fold"`` or ``"none"``."""
    chatter_freq_hz: float
    """Of the frequencies the critical multiplier carries, the one nearest f_n, Hz."""


def _mode(modal: ModalParams | None) -> dict[str, Any] | None:
    return None if modal is None else asdict(modal)


def critical_point(
    modal: ModalParams | None,
    cut: CutParams,
    rpm: float,
    *,
    steps: int = 40,
    depth_max: float | None = None,
    modal_y: ModalParams | None = None,
    rel_tol: float = 1e-6,
) -> CriticalDepth:
    """Critical depth at ``rpm`` with the critical multiplier and crossing type.

    ``steps``: semi-discretization intervals per tooth period's cutting part and
    per vibration period of the mode (40 gives < 0.5 % error, see docs). ``modal`` is
    the tool's mode in X (the feed), ``modal_y`` its mode in Y; ``None`` makes that axis
    rigid. With ``modal_y`` the tool bends in Y (and in X when ``modal`` is given): the
    2-DOF model (Altintas' directional matrix, docs/chatter.md). ``rel_tol``: the relative
    width of the depth's final bracket."""
    r = _core.chatter_critical_depth(
        _mode(modal), asdict(cut), _rpm(rpm), steps, depth_max, rel_tol=rel_tol,
        modal_y=_mode(modal_y),
    )
    return CriticalDepth(
        rpm=r["rpm"],
        depth_m=r["depth_m"],
        multiplier=complex(r["multiplier_re"], r["multiplier_im"]),
        crossing=r["crossing"],
        chatter_freq_hz=r["chatter_freq_hz"],
    )


def critical_depth(
    modal: ModalParams | None,
    cut: CutParams,
    rpm: float,
    *,
    steps: int = 40,
    depth_max: float | None = None,
    modal_y: ModalParams | None = None,
    rel_tol: float = 1e-6,
) -> float:
    """Smallest axial depth (m) at which the cut at ``rpm`` chatters (semi-discretization;
    ``modal_y``: the 2-DOF tool, ``rel_tol`` the bracket's width, see :func:`critical_point`)."""
    return critical_point(modal, cut, rpm, steps=steps, depth_max=depth_max, modal_y=modal_y,
                          rel_tol=rel_tol).depth_m


def multiplier(
    modal: ModalParams | None, cut: CutParams, rpm: float, depth: float, *, steps: int = 40,
    modal_y: ModalParams | None = None,
) -> complex:
    """Dominant characteristic multiplier of the cut (stable iff ``abs(...) < 1``; the
    tool's modes as in :func:`critical_point`)."""
    re, im = _core.chatter_multiplier(
        _mode(modal),
        asdict(cut),
        _rpm(rpm),
        _finite("depth", depth, non_negative=True),
        steps,
        modal_y=_mode(modal_y),
    )
    return complex(re, im)


@dataclass
class TimeDomainResult(Result):
    """A simulated cut: verdict, per-tooth-period vibration amplitude, signal."""

    rpm: float
    depth_m: float
    stable: bool
    reason: str
    """``decayed``, ``grew``, ``tooth_left_cut``, ``smaller_at_end`` or ``larger_at_end``."""
    amplitude_m: NDArray[np.float64]
    """Largest ``|x(t) − x(t − τ)|`` in each tooth period after the kick, m."""
    dt: float
    x_m: NDArray[np.float64]
    """Tool displacement at every sub-step (empty unless ``record=True``), m."""

    def plot(self, ax: Axes | None = None, **kw: Any) -> Figure:
        """Regenerative vibration amplitude per tooth period (log scale); returns
        the figure (``results.py``'s convention; ``kw`` to the line)."""
        fig, (ax,) = panels(ax, 1, figsize=(6, 3.5))
        ax.semilogy(np.arange(len(self.amplitude_m)), self.amplitude_m * 1e6, **kw)
        verdict = "stable" if self.stable else "chatter"
        ax.set_title(
            f"{self.rpm:.0f} rpm, b = {self.depth_m * 1e3:.3f} mm: {verdict} ({self.reason})"
        )
        ax.set_xlabel("tooth period")
        ax.set_ylabel("max |x(t) − x(t−τ)|  [µm]")
        ax.grid(True, which="both", alpha=0.3)
        return fig


#: The time-domain verdict's kick, as a fraction of the feed (time_domain.rs: small enough
#: that the transient growth of a stiff tool's mode stays linear, 10⁹ below the clipping).
PERTURBATION = 1e-9


def simulate(
    modal: ModalParams,
    cut: CutParams,
    rpm: float,
    depth: float,
    *,
    steps_per_period: int = 256,
    max_periods: int = 4000,
    feed_per_tooth: float = 1e-4,
    record: bool = False,
) -> TimeDomainResult:
    """Simulate the nonlinear regenerative cut from a small kick off the chatter-free motion."""
    d = _finite("depth", depth, non_negative=True)
    r = _core.chatter_simulate(
        asdict(modal),
        asdict(cut),
        _rpm(rpm),
        d,
        steps_per_period,
        max_periods,
        feed_per_tooth,
        PERTURBATION,
        record,
    )
    return TimeDomainResult(
        rpm=float(rpm),
        depth_m=d,
        stable=bool(r["stable"]),
        reason=str(r["reason"]),
        amplitude_m=np.asarray(r["amplitude"]),
        dt=float(r["dt"]),
        x_m=np.asarray(r["x"]),
    )


def is_stable(
    modal: ModalParams,
    cut: CutParams,
    rpm: float,
    depth: float,
    *,
    steps_per_period: int = 256,
    max_periods: int = 4000,
) -> bool:
    """Time-domain verdict: ``True`` when the simulated cut does not chatter.

    The kick's regenerative vibration decaying 1000× means stable; growing 1000×
    or a tooth leaving the cut means chatter; otherwise the last 10 tooth
    periods are compared with the first 10 (see docs/chatter.md)."""
    return simulate(
        modal,
        cut,
        rpm,
        depth,
        steps_per_period=steps_per_period,
        max_periods=max_periods,
    ).stable


def verdicts(
    modal: ModalParams,
    cut: CutParams,
    rpm: ArrayLike,
    depth: ArrayLike,
    *,
    steps_per_period: int = 256,
) -> NDArray[np.bool_]:
    """Time-domain verdicts at the points ``(rpm[i], depth[i])``, in parallel."""
    r_arr = np.ascontiguousarray(rpm, dtype=float).ravel()
    d_arr = np.ascontiguousarray(depth, dtype=float).ravel()
    r = _core.chatter_verdicts(
        asdict(modal), asdict(cut), r_arr, d_arr, steps_per_period
    )
    return np.asarray(r["stable"], dtype=bool)


@dataclass
class LobeDiagram(Result):
    """Critical depth over spindle speed, with the crossing type per speed."""

    modal: ModalParams | None
    """The tool's mode in X (the feed), or ``None`` (X rigid: the mode is ``modal_y``'s)."""
    cut: CutParams
    rpm: NDArray[np.float64]
    depth_m: NDArray[np.float64]
    crossing: list[str]
    multiplier: NDArray[np.complex128]
    chatter_freq_hz: NDArray[np.float64]
    steps: int = 40
    modal_y: ModalParams | None = None
    """The tool's mode in Y (the 2-DOF model, with ``modal`` in X if given), or ``None``
    (the 1-DOF model of ``modal``)."""
    marker_rpm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    marker_depth_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    marker_stable: NDArray[np.bool_] = field(
        default_factory=lambda: np.zeros(0, dtype=bool)
    )

    @property
    def axes(self) -> str:
        """The flexible axes: ``"x"``, ``"y"`` or ``"xy"``."""
        return _axes(self.modal, self.modal_y)

    def minimum(self) -> tuple[float, float]:
        """``(rpm, depth_m)`` of the lowest critical depth on the grid."""
        i = int(np.argmin(self.depth_m))
        return float(self.rpm[i]), float(self.depth_m[i])

    def add_verdicts(
        self,
        n_speeds: int = 8,
        factors: tuple[float, ...] = (0.8, 1.2),
        *,
        steps_per_period: int = 256,
    ) -> LobeDiagram:
        """Time-domain verdicts at ``factors`` × the critical depth on ``n_speeds`` speeds
        spread over the grid (stored as plot markers); returns ``self``. The time-domain
        model is the 1-DOF one without process damping: a 2-DOF diagram (``modal_y``) or
        a cut with process damping has no verdicts (the job is that check)."""
        if self.modal is None or self.modal_y is not None:
            raise ValueError("verify: the time-domain verdicts are 1-DOF (a mode in X); a 2-DOF "
                             "diagram (a mode in Y) has none (use --verify 0)")
        if self.cut.process_damping_n_per_m > 0.0:
            raise ValueError("verify: the time-domain verdicts have no process damping; a cut with "
                             "process_damping_n_per_m > 0 has none (use --verify 0)")
        finite = np.isfinite(self.depth_m)
        idx = np.unique(np.linspace(0, len(self.rpm) - 1, n_speeds).round().astype(int))
        idx = idx[finite[idx]]
        r = np.repeat(self.rpm[idx], len(factors))
        d = np.concatenate([self.depth_m[i] * np.asarray(factors) for i in idx])
        self.marker_rpm, self.marker_depth_m = r, d
        self.marker_stable = verdicts(
            self.modal, self.cut, r, d, steps_per_period=steps_per_period
        )
        return self

    def markers_agree(self) -> bool:
        """Whether every verdict marker is on the side of the boundary that the lobes predict."""
        if len(self.marker_rpm) == 0:
            return True
        crit = np.interp(self.marker_rpm, self.rpm, self.depth_m)
        return bool(np.all((self.marker_depth_m < crit) == self.marker_stable))

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready; an infinite depth is ``None``)."""
        rpm_min, depth_min = self.minimum()

        def mm(v: float) -> float | None:
            return float(v) * 1e3 if math.isfinite(v) else None

        return {
            "model": {"modal": _mode(self.modal), "cut": asdict(self.cut),
                      "modal_y": _mode(self.modal_y), "axes": self.axes,
                      "dof": len(self.axes)},
            "method": {"name": "first-order semi-discretization", "steps": self.steps},
            "rpm": [float(v) for v in self.rpm],
            "critical_depth_mm": [mm(v) for v in self.depth_m],
            "crossing": list(self.crossing),
            "chatter_freq_hz": [float(v) for v in self.chatter_freq_hz],
            "minimum": {"rpm": rpm_min, "depth_mm": mm(depth_min)},
            "verdicts": [
                {"rpm": float(r), "depth_mm": float(d) * 1e3, "stable": bool(s)}
                for r, d, s in zip(
                    self.marker_rpm, self.marker_depth_m, self.marker_stable, strict=True
                )
            ],
        }

    def plot(self, ax: Axes | None = None, *, title: str | None = None, **kw: Any) -> Figure:
        """Stability lobes (depth in mm over rpm); flip-type boundary points marked
        in orange; time-domain verdict markers (o stable, x chatter) if computed.
        Returns the figure (``results.py``'s convention; ``kw`` to the boundary line)."""
        fig, (ax,) = panels(ax, 1, figsize=(7, 4))
        d_mm = np.where(np.isfinite(self.depth_m), self.depth_m * 1e3, np.nan)
        ax.plot(self.rpm, d_mm, **{"color": "k", "lw": 1.2, "label": "stability boundary (SD)", **kw})
        flip = np.array([c == "flip" for c in self.crossing])
        if flip.any():
            ax.plot(
                self.rpm[flip],
                d_mm[flip],
                ".",
                color="tab:orange",
                ms=3,
                label="flip (period doubling)",
            )
        if len(self.marker_rpm):
            s = self.marker_stable
            ax.plot(
                self.marker_rpm[s],
                self.marker_depth_m[s] * 1e3,
                "o",
                mfc="none",
                color="tab:green",
                label="time domain: stable",
            )
            ax.plot(
                self.marker_rpm[~s],
                self.marker_depth_m[~s] * 1e3,
                "x",
                color="tab:red",
                label="time domain: chatter",
            )
        ax.set_xlabel("spindle speed [rpm]")
        ax.set_ylabel("axial depth of cut [mm]")
        c = self.cut
        ax.set_title(
            title
            or f"a/D = {c.radial_immersion:g}, {c.milling} milling, {c.teeth} teeth"
        )
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
        return fig


def _axes(modal: ModalParams | None, modal_y: ModalParams | None) -> str:
    return ("x" if modal is not None else "") + ("y" if modal_y is not None else "")


def lobes(
    modal: ModalParams | None,
    cut: CutParams,
    rpm_grid: ArrayLike,
    *,
    steps: int = 40,
    depth_max: float | None = None,
    modal_y: ModalParams | None = None,
    rel_tol: float = 1e-6,
    continued: bool = False,
) -> LobeDiagram:
    """Critical depth at every speed of ``rpm_grid`` (parallel across cores); the tool's
    modes and ``rel_tol`` as in :func:`critical_point` (``modal`` in X, ``modal_y`` in Y,
    ``None`` rigid).

    ``continued``: for a grid in order, each speed's search scans up from 0.8 × the
    previous speed's critical depth where the cut is stable there, instead of from zero
    (``minimill_core::chatter::lobes::lobes_continued``: a fraction of the solves, for a
    picture of full-immersion lobes; it can miss an unstable band wholly below that start,
    the flip islands of a small immersion, so the default searches from zero)."""
    grid = np.ascontiguousarray(rpm_grid, dtype=float).ravel()
    if grid.size == 0:
        raise ValueError("rpm: the speed grid is empty")
    for v in grid:
        _rpm(v)
    r = _core.chatter_lobes(_mode(modal), asdict(cut), grid, steps, depth_max,
                            rel_tol=rel_tol, modal_y=_mode(modal_y), continued=continued)
    return LobeDiagram(
        modal=modal,
        cut=cut,
        rpm=np.asarray(r["rpm"]),
        depth_m=np.asarray(r["depth_m"]),
        crossing=list(r["crossing"]),
        multiplier=np.asarray(r["multiplier_re"]) + 1j * np.asarray(r["multiplier_im"]),
        chatter_freq_hz=np.asarray(r["chatter_freq_hz"]),
        steps=steps,
        modal_y=modal_y,
    )


def parse_rpm_range(text: str) -> NDArray[np.float64]:
    """``"START:STOP:STEP"`` (rpm, STOP included when on the grid) → speed grid."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"rpm: expected START:STOP:STEP, got {text!r}")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise ValueError(
            f"rpm: expected numbers in START:STOP:STEP, got {text!r}"
        ) from None
    for name, v in (("start", start), ("stop", stop), ("step", step)):
        if not math.isfinite(v) or v <= 0:
            raise ValueError(f"rpm: {name} must be finite and > 0, got {v}")
    if stop < start:
        raise ValueError(f"rpm: stop ({stop}) must be >= start ({start})")
    n = math.floor((stop - start) / step + 1e-9) + 1
    if n > 100_000:
        raise ValueError(f"rpm: {n} speeds is too many (at most 100000)")
    return start + step * np.arange(n, dtype=np.float64)


# --- the `minimill lobes --config` file ------------------------------------------------

#: Keys of the lobe configuration (all SI), with the benchmark as defaults. A
#: machine file may carry the same four sections; other top-level keys are ignored.
DEFAULT_CONFIG: dict[str, dict[str, Any]] = {
    "tool": {"teeth": 2, "diameter_m": 0.01905},
    "material": {"kt_n_per_m2": 6e8, "kr_n_per_m2": 2e8, "process_damping_n_per_m": 0.0,
                 "edge_kte_n_per_m": 0.0, "edge_kre_n_per_m": 0.0},
    "cut": {"radial_immersion": 1.0, "milling": "down", "feed_per_tooth_m": 0.0},
    "mode": {"mass_kg": 0.03993, "natural_freq_hz": 922.0, "damping_ratio": 0.011},
}

DEFAULT_CONFIG_YAML = """\
# Stability-lobe study: one tool mode in the feed direction (SI units).
# Defaults: the 1-DOF milling benchmark of Insperger & Stepan / Bayly et al.
tool:
  teeth: 2                  # number of straight, equally spaced teeth
  diameter_m: 0.01905       # cutter diameter, m (reported radial width = a/D * D)
material:
  kt_n_per_m2: 6.0e+8       # tangential cutting coefficient K_t, N/m^2 (eq. 12)
  kr_n_per_m2: 2.0e+8       # radial cutting coefficient K_r, N/m^2 (eq. 12)
  process_damping_n_per_m: 0.0  # flank process damping C, N/m (0: none; docs/cutting.md)
  edge_kte_n_per_m: 0.0     # tangential edge coefficient K_te, N/m (eq. 12's edge terms)
  edge_kre_n_per_m: 0.0     # radial edge coefficient K_re, N/m
cut:
  radial_immersion: 1.0     # a/D in (0, 1]
  milling: down             # down (climb) or up (conventional)
  feed_per_tooth_m: 0.0     # f_z, m: with an edge coefficient, the edge force's end-of-cut
                            # pulse in the lobes (0: left out; docs/cutting.md)
mode:
  mass_kg: 0.03993          # modal mass, kg
  natural_freq_hz: 922.0    # natural frequency, Hz
  damping_ratio: 0.011      # relative damping
"""


def _tool_text(machine: Any, entry: Any, section: dict[str, Any]) -> str:
    """A table tool's lobe study in words: its number, what it gives and what it borrows from
    the machine's tool (teeth, stick-out), and where its mode comes from."""
    from minimill.cutters import stick_out_from

    teeth = (f"{section['teeth']} teeth" if entry.teeth is not None
             else f"{section['teeth']} teeth (the machine tool's: the entry gives none)")
    return (f"T{entry.number}: Ø{section['diameter_m'] * 1e3:g} mm, {teeth}, "
            f"{section['stick_out_m'] * 1e3:.6g} mm stick-out ({stick_out_from(machine, entry)}), "
            "its bending mode the machine tool's scaled to it as a beam, as `simulate` cuts it")


class LobeConfigError(ValueError):
    """A lobe configuration file is wrong; the message names the key path. A YAML syntax
    error also has ``line`` and ``col`` (1-based) and ``detail`` (what is wrong there)."""

    def __init__(self, message: str, line: int | None = None, col: int | None = None,
                 detail: str = "") -> None:
        super().__init__(message)
        self.line, self.col, self.detail = line, col, detail


def _preset_coefficients(name: Any) -> dict[str, float]:
    """K_T, K_R, K_TE and K_RE of work-material preset ``name`` (:data:`minimill.config.MATERIAL_PRESETS`);
    an unknown name is a :class:`LobeConfigError` on ``material`` that lists the names."""
    from minimill.config import ConfigError, material_preset

    try:
        preset = material_preset(name)
    except ConfigError as e:
        raise LobeConfigError(f"material: {e.message}") from None
    return {k: preset.values[f"material.{k}"]
            for k in ("kt_n_per_m2", "kr_n_per_m2", "edge_kte_n_per_m", "edge_kre_n_per_m")}


def _material_of(given: Any) -> tuple[Any, str]:
    """A lobe file's ``material`` with a machine file's shorthands resolved, and its name:
    ``material: NAME`` or ``{preset: NAME, key: value}`` is the preset's K_T and K_R, the keys
    given over them (``NAME (kt_n_per_m2 given)``); no coefficient given is the benchmark's;
    anything else as it stands, ``custom``."""
    if isinstance(given, str):
        given = {"preset": given}
    if not isinstance(given, dict):
        return given, "custom"
    if "preset" not in given:
        named = {"kt_n_per_m2", "kr_n_per_m2"} & set(given)
        return given, "custom" if named else "benchmark"
    own = {k: v for k, v in given.items() if k != "preset"}
    changed = sorted(set(own) & {"kt_n_per_m2", "kr_n_per_m2"})
    name = str(given["preset"]) + (f" ({', '.join(changed)} given)" if changed else "")
    return {**_preset_coefficients(given["preset"]), **own}, name


@dataclass(frozen=True)
class LobeConfig:
    """What `minimill lobes` needs: the mode, the cut and the cutter diameter."""

    modal: ModalParams | None
    """The tool's mode in X (the feed; the 1-DOF model without ``modal_y``), or ``None``
    when only Y carries one."""
    cut: CutParams
    diameter_m: float
    modal_y: ModalParams | None = None
    """The tool's mode in Y when the machine has one there (the 2-DOF model)."""
    material: str = "custom"
    """The work material the cut's K_T and K_R are: a preset's name, ``benchmark`` or
    ``custom``."""
    tool: str = ""
    """Which tool the diagram is of, in words, where it is a tool table's (else empty)."""

    def material_text(self) -> str:
        """The work material in words, for `minimill lobes`' output."""
        return (f"material {self.material}: K_T {self.cut.kt_n_per_m2 * 1e-6:g} N/mm², "
                f"K_R {self.cut.kr_n_per_m2 * 1e-6:g} N/mm²")

    def with_cut(self, radial_immersion: float | None = None,
                 milling: str | None = None,
                 feed_per_tooth_m: float | None = None) -> LobeConfig:
        """A copy with the cut's radial immersion, milling direction and/or feed per tooth
        replaced (``None``: kept); a bad value is :class:`CutParams`' ``ValueError`` naming the
        parameter. A feed turns on the edge force's end-of-cut pulse where the material has
        edge coefficients (:attr:`CutParams.has_edge_force`)."""
        changes: dict[str, Any] = {}
        if radial_immersion is not None:
            changes["radial_immersion"] = radial_immersion
        if milling is not None:
            changes["milling"] = milling
        if feed_per_tooth_m is not None:
            changes["feed_per_tooth_m"] = feed_per_tooth_m
        return replace(self, cut=replace(self.cut, **changes)) if changes else self

    def with_material(self, name: str) -> LobeConfig:
        """A copy cutting work-material preset ``name`` (``--material``): its K_T, K_R and
        edge coefficients, the rest (process damping, the feed) this study's."""
        k = _preset_coefficients(name)
        cut = replace(self.cut, kt_n_per_m2=k["kt_n_per_m2"], kr_n_per_m2=k["kr_n_per_m2"],
                      edge_kte_n_per_m=k["edge_kte_n_per_m"],
                      edge_kre_n_per_m=k["edge_kre_n_per_m"])
        return replace(self, cut=cut, material=name)

    def mode_text(self) -> str:
        """The mode(s) in words, for `minimill lobes`' first line."""
        m = self.modal if self.modal is not None else self.modal_y
        assert m is not None, "a LobeConfig has a mode in X or in Y"
        where = {"x": "", "xy": " in X and Y (2-DOF)",
                 "y": " in Y alone (2-DOF model, X rigid)"}[self.axes]
        return f"mode {m.natural_freq_hz:g} Hz, zeta {m.damping_ratio:g}, {m.mass_kg:g} kg{where}"

    @property
    def axes(self) -> str:
        """The axes that carry a mode: ``"x"``, ``"y"`` or ``"xy"``."""
        return _axes(self.modal, self.modal_y)

    @property
    def modes(self) -> list[ModalParams]:
        """The flexible modes (X's first)."""
        return [m for m in (self.modal, self.modal_y) if m is not None]

    @classmethod
    def default(cls) -> LobeConfig:
        """The benchmark (full immersion, down milling)."""
        return cls.from_dict({})

    @classmethod
    def from_dict(cls, data: object) -> LobeConfig:
        """Validated config; missing keys take the defaults, unknown keys are errors."""
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise LobeConfigError("the file must hold a mapping")
        material, material_name = _material_of(data.get("material", {}))
        data = {**data, "material": material}
        merged: dict[str, dict[str, Any]] = {}
        for section, defaults in DEFAULT_CONFIG.items():
            given = data.get(section, {})
            if not isinstance(given, dict):
                raise LobeConfigError(f"{section}: must be a mapping")
            unknown = sorted(set(given) - set(defaults))
            if unknown:
                raise LobeConfigError(
                    f"{section}.{unknown[0]}: unknown key (expected one of {sorted(defaults)})"
                )
            merged[section] = {**defaults, **given}
        for section in ("tool", "material", "mode", "cut"):
            for key, value in merged[section].items():
                # PyYAML reads 6e8 (no sign in the exponent) as a string.
                if isinstance(value, str) and key != "milling":
                    try:
                        merged[section][key] = float(value)
                    except ValueError:
                        raise LobeConfigError(
                            f"{section}.{key}: must be a number, got {value!r}"
                        ) from None
        paths = {
            "teeth": "tool.teeth",
            "diameter_m": "tool.diameter_m",
            "kt_n_per_m2": "material.kt_n_per_m2",
            "kr_n_per_m2": "material.kr_n_per_m2",
            "process_damping_n_per_m": "material.process_damping_n_per_m",
            "edge_kte_n_per_m": "material.edge_kte_n_per_m",
            "edge_kre_n_per_m": "material.edge_kre_n_per_m",
            "feed_per_tooth_m": "cut.feed_per_tooth_m",
            "radial_immersion": "cut.radial_immersion",
            "milling": "cut.milling",
            "mass_kg": "mode.mass_kg",
            "natural_freq_hz": "mode.natural_freq_hz",
            "damping_ratio": "mode.damping_ratio",
        }
        try:
            modal = ModalParams(**merged["mode"])
            diameter = _finite(
                "diameter_m", merged["tool"]["diameter_m"], positive=True
            )
            cut = CutParams(
                teeth=merged["tool"]["teeth"],
                milling=merged["cut"]["milling"],
                radial_immersion=merged["cut"]["radial_immersion"],
                feed_per_tooth_m=merged["cut"]["feed_per_tooth_m"],
                diameter_m=diameter,
                **merged["material"],
            )
        except ValueError as e:
            name, _, rest = str(e).partition(": ")
            raise LobeConfigError(f"{paths.get(name, name)}: {rest}") from None
        return cls(modal, cut, diameter, material=material_name)

    @classmethod
    def from_machine(cls, machine: Any, axis: str = "x", radial_immersion: float = 1.0,
                     milling: str = "down", tool: Any = None) -> LobeConfig:
        """The machine's own tool, material and tool-side mode, as the job simulates it;
        with ``tool`` (a tool-table entry with a diameter, :class:`minimill.program.Tool`),
        that cutter as the job cuts with it: its :func:`minimill.cutters.section` (diameter,
        teeth, stick-out) and the machine tool's mode scaled to it as a beam
        (:func:`minimill.cutters.scaled_mode`).

        The mode's natural frequency and damping ratio follow from its modal mass m,
        stiffness k and damping c: f_n = √(k/m)/2π, ζ = c/(2√(k m)). The axes that carry
        it (``axes.x|y.compliance.model: modal``) decide the model: X alone, the 1-DOF one
        of X's mode (the feed direction); Y alone, the 2-DOF model with Y's mode in Y and X
        rigid (``modal`` None, ``modal_y``); both, the 2-DOF one with X's mode in X and Y's
        in Y. Only when neither carries it does ``axis`` pick the values
        (``axes.<axis>.compliance``) of a 1-DOF diagram: where the cuts would sit if it did.
        """
        from minimill import cutters

        d = machine.to_dict()
        # The machine's own tool is its own section, its mode scaled by ratios of exactly 1.
        section = cutters.section(machine, tool)

        def mode(a: str) -> dict[str, float]:
            # Scaled as a modal axis's, also where no axis carries the mode (the 1-DOF
            # diagram of where the cuts would sit if one did): the values are the mode's.
            comp = cutters.scaled_mode(machine, section,
                                       {**machine.axis_dict(a)["compliance"], "model": "modal"})
            m, k, c = comp["mass_kg"], comp["stiffness_n_per_m"], comp["damping_n_s_per_m"]
            return {"mass_kg": m, "natural_freq_hz": math.sqrt(k / m) / (2 * math.pi),
                    "damping_ratio": c / (2 * math.sqrt(k * m))}

        flexible = [a for a in ("x", "y") if machine.axis_dict(a)["compliance"]["model"] == "modal"]
        cfg = cls.from_dict({
            "tool": {"teeth": section["teeth"], "diameter_m": section["diameter_m"]},
            "material": {"kt_n_per_m2": d["material"]["kt_n_per_m2"],
                         "kr_n_per_m2": d["material"]["kr_n_per_m2"],
                         "process_damping_n_per_m": d["material"]["process_damping_n_per_m"]},
            "cut": {"radial_immersion": radial_immersion, "milling": milling},
            "mode": mode(flexible[0] if flexible else axis),
        })
        # The material's edge coefficients, for a feed per tooth to turn on (`with_cut`).
        edges = replace(cfg.cut, edge_kte_n_per_m=float(d["material"]["edge_kte_n_per_m"]),
                        edge_kre_n_per_m=float(d["material"]["edge_kre_n_per_m"]))
        named = replace(cfg, cut=edges, material=machine.material,
                        tool="" if tool is None else _tool_text(machine, tool, section))
        if "y" not in flexible:
            return named
        x = cfg.modal if "x" in flexible else None
        return replace(named, modal=x, modal_y=ModalParams(**mode("y")))

    @classmethod
    def from_yaml(cls, path: str | Path) -> LobeConfig:
        """Read a YAML file (errors: `LobeConfigError` with `FILE: key.path: ...`)."""
        import yaml

        p = Path(path)
        try:
            data = yaml.safe_load(p.read_text())
        except OSError as e:
            raise LobeConfigError(f"{p}: cannot read: {e.strerror}") from None
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            problem = getattr(e, "problem", None)
            detail = f"invalid YAML: {problem}" if problem else "invalid YAML"
            if mark is None:
                raise LobeConfigError(f"{p}: {detail}") from None
            raise LobeConfigError(f"{p}:{mark.line + 1}:{mark.column + 1}: {detail}",
                                  mark.line + 1, mark.column + 1, detail) from None
        try:
            return cls.from_dict(data)
        except LobeConfigError as e:
            raise LobeConfigError(f"{p}: {e}") from None
