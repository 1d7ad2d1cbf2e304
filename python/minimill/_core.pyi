"""Type stub of the Rust binding `minimill._core` (crates/minimill-py).

All arrays are float64 and 1-D unless noted; units SI. `axis` is one axis
section as `Machine.axis_dict(name)` returns it; errors are `ValueError`s that
name the argument or the key path `axes.<axis_name>.<section>.<key>`.
Functions of other areas (chatter, linear model) are registered by their own
binding files and stubbed below theirs.
"""

from collections.abc import Callable, Sequence
from typing import Any, TypeAlias, TypedDict

import numpy as np
from numpy.typing import NDArray

_F: TypeAlias = NDArray[np.float64]

__version__: str
#: The axis names in the order of every (n, 3) array.
AXES: list[str]

class OpenLoopDict(TypedDict):
    t: _F
    current: _F
    theta_m: _F
    omega_m: _F
    theta_s: _F
    omega_s: _F
    position: _F
    velocity: _F
    mode_deflection: _F

class ClosedLoopDict(TypedDict):
    t: _F
    position: _F
    position_encoder: _F
    velocity: _F
    current: _F
    voltage: _F
    saturated: NDArray[np.bool_]
    theta_m: _F
    omega_m: _F
    theta_s: _F
    omega_s: _F
    mode_deflection: _F

def open_loop(
    axis: dict[str, Any],
    t: _F,
    voltage: _F,
    force: _F,
    axis_name: str = "x",
) -> OpenLoopDict:
    """Loop open, from rest at position 0; voltage (V) and force (N) linear
    between the samples on the strictly increasing `t` (s)."""

def closed_loop(
    axis: dict[str, Any],
    servo_rate_hz: float,
    ref_pos: _F,
    ref_vel: _F,
    ref_acc: _F,
    force: _F | None = None,
    seed: int = 0,
    axis_name: str = "x",
    initial_position: float | None = None,
) -> ClosedLoopDict:
    """One sample per servo tick, from rest at `initial_position` (default
    `ref_pos[0]`); `voltage[k]` is held over tick k, `force` linear between ticks."""

def simulate_job(
    axes: Sequence[dict[str, Any]],
    servo_rate_hz: float,
    ref_pos: NDArray[np.float64],
    ref_vel: NDArray[np.float64],
    ref_acc: NDArray[np.float64],
    line: NDArray[np.int32],
    path: NDArray[np.float64],
    path_index: NDArray[np.int32],
    record_every: int = 1,
    seed: int = 0,
    progress: Callable[[float], object] | None = None,
    initial_position: Sequence[float] | None = None,
    cutting: dict[str, Any] | None = None,
    spindle_rpm: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """Three axes (x, y, z) following (n, 3) C-contiguous references, in chunks of ~0.1 s
    simulated with the GIL released; Ctrl-C raises KeyboardInterrupt, `progress(fraction)`
    is called between chunks. Returns (SI units):
    With ``cutting`` (the machine's ``tool``, ``material``, ``stock`` and ``cutting``
    sections, see :func:`minimill.job.cutting_config`) and ``spindle_rpm`` (one signed
    value per sample), the cutting process runs too: the result gains ``cutting``
    (peaks, removed volume, surface error, chatter report, faults; None when
    ``cutting.enabled`` is false), ``stock`` (the final height map: ``origin_m`` [x, y],
    ``cell_m`` [dx, dy], ``top_m`` (ny, nx) float32 in m; None without cutting) and
    ``signals["cutting_force"]`` (r, 3), N.

    - `completed` (False after a hard stop or divergence), `ticks`, `simulated_time_s`;
    - `axes`: three dicts with `max_following_error_m`, `rms_following_error_m`,
      `max_encoder_error_m`, `peak_current_a`, `rms_current_a`, `peak_voltage_v`,
      `saturation_fraction`, `energy_j`, `demagnetization_time_s` (None if never);
    - `max_contour_error_m`, `max_contour_error_time_s`, `max_contour_error_line`;
    - `faults`: dicts `kind` (`divergence` | `hard_stop` | `current_limit`), `axis`,
      `time_s`, `line`, `message`;
    - `signals`: `t` (r,), `commanded`, `actual`, `encoder`, `current`, `voltage` (r, 3),
      `contour_error` (r,), `line` (r,) int32, one row every `record_every` ticks.
    """

class JobSimulator:
    """The three-axis job of `simulate_job`, fed chunk by chunk (memory: one chunk plus
    the recording). `total_ticks` is the job's length; `initial_position` (m) where the
    axes start at rest (normally the first setpoint). With `cutting` enabled,
    `spindle_rpm_range` = (lowest nonzero, highest) |rpm| of the whole job (it sizes the
    sub-steps and the delay line; None = the spindle never turns) and every `feed`
    needs `spindle_rpm`, each speed 0 or within the range. The chunk boundaries do not
    change the results."""

    def __init__(
        self,
        axes: Sequence[dict[str, Any]],
        servo_rate_hz: float,
        path: NDArray[np.float64],
        total_ticks: int,
        record_every: int,
        seed: int,
        initial_position: Sequence[float],
        cutting: dict[str, Any] | None = None,
        spindle_rpm_range: tuple[float, float] | None = None,
    ) -> None: ...
    def feed(
        self,
        ref_pos: NDArray[np.float64],
        ref_vel: NDArray[np.float64],
        ref_acc: NDArray[np.float64],
        line: NDArray[np.int32],
        path_index: NDArray[np.int32],
        spindle_rpm: NDArray[np.float64] | None = None,
    ) -> int:
        """Simulate the next len(line) ticks ((c, 3) C-contiguous setpoints), checked whole
        first, in sub-chunks of ~0.1 s with the GIL released (Ctrl-C raises
        KeyboardInterrupt between them). Returns the ticks run: fewer after a hard stop
        or divergence, 0 once finished. More ticks than the job has left: ValueError."""
    @property
    def finished(self) -> bool: ...
    @property
    def ticks_done(self) -> int: ...
    @property
    def ticks_total(self) -> int: ...
    def result(self) -> dict[str, Any]:
        """The dict of `simulate_job` (at any point; the recording moves out, so once)."""

# --- linear model (crates/minimill-py/src/linear.rs) ---

def linear_model(axis: dict[str, Any], axis_name: str = "x") -> dict[str, Any]: ...
def zoh_model(axis: dict[str, Any], servo_rate_hz: float, axis_name: str = "x") -> tuple[_F, _F]: ...
def pid_transfer(axis: dict[str, Any], servo_rate_hz: float, axis_name: str = "x") -> tuple[list[float], list[float]]: ...

# --- chatter (crates/minimill-py/src/chatter.rs) ---
# `modal`: {mass_kg, natural_freq_hz, damping_ratio}; `cut`: {teeth, kt_n_per_m2,
# kr_n_per_m2, radial_immersion, milling: "down" | "up"}. Bad values: ValueError
# naming the parameter.

def chatter_critical_depth(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: float,
    steps: int = 40,
    depth_max: float | None = None,
    rel_tol: float = 1e-6,
) -> dict[str, Any]:
    """{rpm, depth_m, multiplier_re, multiplier_im, crossing, chatter_freq_hz}."""

def chatter_lobes(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: NDArray[np.float64],
    steps: int = 40,
    depth_max: float | None = None,
    rel_tol: float = 1e-6,
) -> dict[str, Any]:
    """Arrays rpm, depth_m, multiplier_re, multiplier_im, chatter_freq_hz; crossing: list[str]."""

def chatter_multiplier(
    modal: dict[str, Any], cut: dict[str, Any], rpm: float, depth: float, steps: int = 40
) -> tuple[float, float]: ...
def chatter_simulate(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: float,
    depth: float,
    steps_per_period: int = 256,
    max_periods: int = 4000,
    feed_per_tooth: float = 1e-4,
    perturbation: float = 1e-4,
    record: bool = False,
) -> dict[str, Any]:
    """{stable, reason, dt, amplitude, x}."""

def chatter_verdicts(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: NDArray[np.float64],
    depth: NDArray[np.float64],
    steps_per_period: int = 256,
    max_periods: int = 4000,
    feed_per_tooth: float = 1e-4,
    perturbation: float = 1e-4,
) -> dict[str, Any]:
    """{stable: bool array, reason: list[str]}."""

class _Schema:
    """`_core.schema`: the machine file's keys as the core's parameter types read
    them (crates/minimill-core/src/{params,machine}.rs) and the core's validator."""

    @staticmethod
    def keys() -> list[tuple[str, str, list[str]]]:
        """`(path, kind, choices)` of every key, in file order (`axes.x.motor.kp`
        …); kind is `float`, `int`, `bool`, `str` or `choice` (then `choices`)."""

    @staticmethod
    def validate(machine: dict[str, Any]) -> None:
        """Check a complete machine dict (`Machine.to_dict()`); a `ValueError`
        names the first bad key path (`axes.y.sled.mass_kg: must be > 0, got -3`)."""

schema: _Schema

class DerivedDict(TypedDict):
    screw_ratio_m_per_rad: float
    reflected_inertia_kg_m2: float
    count_m: float
    stall_v_per_n: float
    kvff: float
    kaff: float
    cascade_aff: float

class CascadeDesignDict(TypedDict):
    kpi: float
    kii: float
    kv: float
    kiv: float
    kp_pos: float

class _Design:
    """`_core.design`: quantities derived from an axis's parameters
    (crates/minimill-core/src/design.rs, each formula derived there)."""

    @staticmethod
    def derived(axis: dict[str, Any], axis_name: str = "x") -> DerivedDict:
        """Screw ratio p/2π, reflected inertia Jm + Js + m r², one encoder count,
        stall volts per newton R r/kt, the PID feed-forwards, the cascade's aff."""

    @staticmethod
    def cascade(axis: dict[str, Any], servo_rate_hz: float, current_hz: float,
                velocity_hz: float, axis_name: str = "x") -> CascadeDesignDict:
        """Cascade gains for a current-loop pole at `current_hz` and a velocity
        crossover at `velocity_hz`, at the servo rate."""

design: _Design
def fmu_files(
    axes: list[tuple[str, dict[str, Any], float]],
    loop_kind: str,
    servo_rate_hz: float,
    seed: int = 0,
    fmi_version: int = 3,
    generation_tool: str = "minimill",
) -> dict[str, Any]:
    """{'modelDescription.xml': str, 'resources/minimill.txt': str, 'token': str, 'binary': bytes | None}
    of an FMU of the axes ((name, axis dict, initial position m)); loop_kind 'open' | 'closed'.
    'binary' is the FMU's shared library for this platform (None if built without the
    fmu-binary feature)."""
