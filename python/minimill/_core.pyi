"""Type stub of the Rust binding `minimill._core` (crates/minimill-py).

All arrays are float64 and 1-D unless noted; units SI. `axis` is one axis
section as `Machine.axis_dict(name)` returns it, read into the core's types
through their serde derive; errors are `ValueError`s that name the argument or
the key path `axes.<axis_name>.<section>.<key>`. Every result is a dict built
from a Rust struct of the same name (crates/minimill-py/src/out.rs), described
field for field by the `TypedDict` below (tests/test_core_stub.py holds the two
to the same keys). Functions of other areas (chatter, linear model) are
registered by their own binding files and stubbed below theirs.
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
    current_limited: NDArray[np.bool_]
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

class FerrorPassDict(TypedDict):
    """The first tick whose following error (commanded − encoder) passed
    max(min_ferror_m, ferror_m·|v|/v_max) at the commanded speed v."""

    time_s: float
    line: int
    error_m: float
    limit_m: float
    speed_m_per_s: float

class AxisMetricsDict(TypedDict):
    """Metrics of one axis, accumulated at the full servo rate."""

    max_following_error_m: float
    rms_following_error_m: float
    max_encoder_error_m: float
    peak_current_a: float
    rms_current_a: float
    peak_voltage_v: float
    saturation_fraction: float
    current_limited_fraction: float
    energy_j: float
    #: None if the demagnetization current was never passed.
    demagnetization_time_s: float | None
    #: None if the following-error limit was never passed (judged at every tick).
    ferror_pass: FerrorPassDict | None

class FaultDict(TypedDict):
    """`kind`: `divergence` | `hard_stop` | `current_limit` (drives, `axis` "x"/"y"/"z")
    or a cutting fault (`spindle_off_in_cut`, ...; `axis` None)."""

    kind: str
    axis: str | None
    time_s: float
    line: int
    message: str

class ChatterDict(TypedDict):
    """The job's chatter detector."""

    detected: bool
    start_time_s: float | None
    start_line: int | None
    amplitude_m: float
    nonharmonic_rms_m: float
    dominant_frequency_hz: float | None
    tooth_passing_hz: float | None
    nonharmonic_fraction: float
    windows: int
    chatter_frequency_hz: float | None
    level_m: float
    feed_per_tooth_m: float
    window_s: float  # every window's length, s (ceil(chatter_window_s * f_s) samples)

class LinesDict(TypedDict):
    """The per-line cutting table as columns, one entry per source line cut (SI)."""

    line: list[int]
    time_s: list[float]
    cutting_time_s: list[float]
    feed_per_tooth_m: list[float]
    max_chip_m: list[float]
    mean_chip_m: list[float]
    peak_force_x_n: list[float]
    peak_force_y_n: list[float]
    peak_force_z_n: list[float]
    peak_torque_nm: list[float]
    peak_power_w: list[float]
    energy_j: list[float]
    removed_volume_m3: list[float]
    chatter_rms_m: list[float]
    chatter: list[bool]
    chatter_judged: list[bool]
    drilling_time_s: list[float]
    thrust_impulse_ns: list[float]
    min_rpm: list[float]
    # the widest arc a tooth cut on the line (0, 0, 0 where none cut with an XY feed):
    # immersion angles from the feed's left normal (M3; right for M4), rad; deepest b, m
    entry_angle_rad: list[float]
    exit_angle_rad: list[float]
    axial_depth_m: list[float]

class CuttingDict(TypedDict):
    """The cutting summary (peaks per axis x, y, z)."""

    peak_force_n: list[float]
    peak_force_time_s: list[float]
    cutting_time_s: float
    removed_volume_m3: float
    #: Of it, what the tool went through with the spindle stopped (a crash, no force).
    removed_stopped_m3: float
    surface_error_m: float
    #: None until a tooth has cut.
    surface_error_time_s: float | None
    surface_error_line: int | None
    substep_s: float
    substeps_per_tick: int
    chatter: ChatterDict
    faults: list[FaultDict]
    lines: LinesDict

class StockDict(TypedDict):
    """The stock's final height map."""

    #: [x, y] of the lower-left corner, m.
    origin_m: list[float]
    #: [dx, dy], m.
    cell_m: list[float]
    #: (ny, nx) float32 cell tops, m.
    top_m: NDArray[np.float32]

class SignalsDict(TypedDict):
    """Recorded every `record_every` ticks: (r,) or (r, 3) (columns x, y, z)."""

    t: _F
    commanded: _F
    actual: _F
    encoder: _F
    current: _F
    voltage: _F
    contour_error: _F
    line: NDArray[np.int32]
    #: (r, 3) N with cutting, None without.
    cutting_force: _F | None

class JobDict(TypedDict):
    """The job simulation's result (SI units)."""

    #: False after a hard stop or divergence.
    completed: bool
    ticks: int
    simulated_time_s: float
    #: x, y, z.
    axes: list[AxisMetricsDict]
    max_contour_error_m: float
    max_contour_error_time_s: float | None
    max_contour_error_line: int | None
    #: The sleds' own largest contour error (the tool point less the cutting tool's
    #: deflection), its time and line; None where the tool point is the sleds'.
    max_drives_contour_error_m: float | None
    max_drives_contour_error_time_s: float | None
    max_drives_contour_error_line: int | None
    #: The largest contour error on a rapid (the setpoint on a segment flagged in
    #: `JobSimulator`'s `rapid_segments`), its time and line, where it exceeds the feed
    #: moves' largest (`max_contour_error_m`, which leaves the rapids out); else None.
    max_rapid_contour_error_m: float | None
    max_rapid_contour_error_time_s: float | None
    max_rapid_contour_error_line: int | None
    faults: list[FaultDict]
    #: None without cutting.
    cutting: CuttingDict | None
    #: None without cutting.
    stock: StockDict | None
    signals: SignalsDict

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
    cutter: NDArray[np.int32] | None = None,
    rapid_segments: NDArray[np.bool_] | None = None,
) -> JobDict:
    """Three axes (x, y, z) following (n, 3) C-contiguous references, in chunks of ~0.1 s
    (~2 s without cutting) simulated with the GIL released; Ctrl-C raises
    KeyboardInterrupt, `progress(fraction)` is called between chunks. Without cutting the
    axes run on two threads (X and Z beside Y; ``MINIMILL_THREADS=1`` in the environment
    when the job starts: one thread), with the same results to the bit; with cutting the
    chatter monitor's analysis runs on a worker thread (the same switch, the same results).
    With ``cutting`` (the machine's ``tool``, ``material``,
    ``stock`` and ``cutting`` sections, and optionally ``cutters``, see
    :func:`minimill.job.cutting_config`) and ``spindle_rpm`` (one signed value per
    sample), the cutting process runs too (the result's ``cutting``, ``stock`` and
    ``signals["cutting_force"]``); ``cutter`` (one per sample, an index into
    ``cutting["cutters"]``; None: cutter 0) is the cutter in the spindle."""

class JobSimulator:
    """The three-axis job of `simulate_job`, fed chunk by chunk (memory: one chunk plus
    the recording). `total_ticks` is the job's length; `initial_position` (m) where the
    axes start at rest (normally the first setpoint). With `cutting` enabled,
    `spindle_rpm_range` = (lowest nonzero, highest) |rpm| of the whole job (it sizes the
    sub-steps and the delay line; None = the spindle never turns) and every `feed`
    needs `spindle_rpm`, each speed 0 or within the range, and may give `cutter`, the
    index of the cutter in the spindle per tick in `cutting["cutters"]` (`{"0": {"tool":
    <tool section>, "length_m": m}, ...}`; without it, `tool` is the one cutter; None:
    cutter 0). `rapid_segments` (one bool per segment of `path`) marks the rapids: the
    ticks whose setpoint lies on one keep their contour error apart from the feed moves'
    (the result's `max_rapid_contour_error_*`). The chunk boundaries do not change the
    results."""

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
        rapid_segments: NDArray[np.bool_] | None = None,
    ) -> None: ...
    def feed(
        self,
        ref_pos: NDArray[np.float64],
        ref_vel: NDArray[np.float64],
        ref_acc: NDArray[np.float64],
        line: NDArray[np.int32],
        path_index: NDArray[np.int32],
        spindle_rpm: NDArray[np.float64] | None = None,
        cutter: NDArray[np.int32] | None = None,
    ) -> int:
        """Simulate the next len(line) ticks ((c, 3) C-contiguous setpoints), checked whole
        first, in sub-chunks of ~0.1 s (~2 s without cutting) with the GIL released (Ctrl-C raises
        KeyboardInterrupt between them). Returns the ticks run: fewer after a hard stop
        or divergence, 0 once finished. More ticks than the job has left: ValueError."""
    def feed_plan(
        self,
        sampler: MotionSampler,
        start: int,
        stop: int,
        spindle_rpm: NDArray[np.float64] | None = None,
        cutter: NDArray[np.int32] | None = None,
    ) -> int:
        """``feed`` of the plan's ticks start ≤ k < stop (stop clamped to its end), sampled by
        the core (no setpoint arrays in Python); ``spindle_rpm`` and ``cutter`` per program
        move, spread over the ticks by each tick's move. Returns the ticks run."""
    @property
    def finished(self) -> bool: ...
    @property
    def ticks_done(self) -> int: ...
    @property
    def ticks_total(self) -> int: ...
    def result(self) -> JobDict:
        """The dict of `simulate_job` (at any point; the recording moves out, so once)."""

# --- motion sampling (crates/minimill-py/src/motion.rs) ---

class MotionSampler:
    """A motion plan (``minimill.planner.MotionPlan``'s arrays) sampled at the servo ticks
    k = 0 … n − 1, t = k / servo_rate_hz, by the core (motion_sampling.rs), n =
    ceil(t_end[-1]·servo_rate_hz − 1e-9) + 1 (``MotionPlan.n_samples``). ``t_end`` (n,) s
    finite, ≥ 0, non-decreasing; ``segments``: ``kind`` int8 (0 line, 1 arc, 2 dwell),
    ``length`` (n,), ``p0``/``p1``/``u`` (n, 3) m, ``line``/``move_index``/``path_fixed``
    int32, ``path_base``/``path_chords`` int64, ``path_points`` int; ``arcs``: ``seg``
    int64 (k,), ``perm`` int64 (k, 3), ``center`` (k, 2) and ``r0``, ``dr``, ``phi0``,
    ``dphi``, ``h0``, ``dh`` (k,) (geometry's ``Arcs``). Exactly one profile: ``phases``
    (``start`` (7n,), ``table`` (7n, 5): the planner's ``phase_table``) or
    ``trapezoids`` (``t_start``, ``duration``, ``accel``, ``v_entry``, ``v_cruise``,
    ``v_exit``, ``t_acc``, ``t_dec``, ``d_acc`` (n,)). All arrays C-contiguous with those
    dtypes; a mismatch is a ValueError naming the key."""

    def __init__(
        self,
        servo_rate_hz: float,
        t_end: NDArray[np.float64],
        segments: dict[str, Any],
        arcs: dict[str, NDArray[Any]],
        phases: dict[str, NDArray[np.float64]] | None = None,
        trapezoids: dict[str, NDArray[np.float64]] | None = None,
    ) -> None: ...
    def sample(
        self, start: int, stop: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
               NDArray[np.float64], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
        """Ticks start ≤ k < stop (stop clamped to the plan's ticks; at most 2**22 a call):
        t (m,), position, velocity, acceleration (m, 3), line, move_index, path_index (m,)
        int32, as ``MotionPlan.sample``."""

# --- linear model (crates/minimill-py/src/linear.rs) ---

class LinearModelDict(TypedDict):
    """``ẋ = A x + B u``, ``y = C x + D u`` of one axis (SI)."""

    a: _F
    b: _F
    c: _F
    d: _F
    #: Names of the states (columns of a), inputs (columns of b), outputs (rows of c).
    states: list[str]
    inputs: list[str]
    outputs: list[str]
    #: Index into `outputs` of what the encoder measures.
    feedback_output: int

def linear_model(axis: dict[str, Any], axis_name: str = "x") -> LinearModelDict: ...
def zoh_model(axis: dict[str, Any], servo_rate_hz: float, axis_name: str = "x") -> tuple[_F, _F]: ...
def pid_transfer(axis: dict[str, Any], servo_rate_hz: float, axis_name: str = "x") -> tuple[list[float], list[float]]: ...

# --- servo hunting (crates/minimill-py/src/hunting.rs) ---
_I64: TypeAlias = NDArray[np.int64]

class HuntsDict(TypedDict):
    """One entry per hunt in each column, in the order of `axes` and per axis in time.
    `start`/`end`: sample indices of the first and last counted rising crossing."""

    axis: _I64
    start: _I64
    end: _I64
    start_s: _F
    end_s: _F
    i_min_a: _F
    i_max_a: _F
    period_s: _F
    cycles: _I64
    counts: _I64
    excursion_m: _F

def hunting_holds(
    t: _F,
    commanded: _F,
    current: _F,
    encoder: _F,
    actual: _F,
    axes: list[tuple[int, float]],
    min_cycles: int,
    max_counts: int,
    min_period_samples: float,
    min_swing_a: float,
    min_swing_over_noise: float,
    period_spread: float,
    still_m: float,
    min_hold_s: float,
) -> HuntsDict: ...

# --- threads (crates/minimill-py/src/lib.rs) ---
#: Whether work may run on threads beside the caller's: False with ``MINIMILL_THREADS=1``
#: in the environment (read at each call) or one CPU for the process; the rule the core's
#: own threads follow, for the Python side's (minimill.hunting.hunting_notes_started).
def threads_allowed() -> bool: ...

# --- chatter (crates/minimill-py/src/chatter.rs) ---
# `modal`: {mass_kg, natural_freq_hz, damping_ratio}; `cut`: {teeth, kt_n_per_m2,
# kr_n_per_m2, radial_immersion, milling: "down" | "up"} (the core's ModalParams and
# CutParams, read through their serde derive). Bad values: ValueError naming the key
# (`cut.teeth: must be >= 1, got 0`).

class CriticalDepthDict(TypedDict):
    rpm: float
    depth_m: float
    multiplier_re: float
    multiplier_im: float
    #: "hopf" | "flip" | "fold" | "none".
    crossing: str
    chatter_freq_hz: float

class LobesDict(TypedDict):
    rpm: _F
    depth_m: _F
    multiplier_re: _F
    multiplier_im: _F
    chatter_freq_hz: _F
    crossing: list[str]

class ZoaDict(TypedDict):
    rpm: _F
    depth_m: _F
    chatter_freq_hz: _F
    lobe: NDArray[np.uint32]

class SimulationDict(TypedDict):
    stable: bool
    #: "tooth_left_cut" | "grew" | "decayed" | "larger_at_end" | "smaller_at_end".
    reason: str
    dt: float
    amplitude: _F
    x: _F

class VerdictsDict(TypedDict):
    stable: NDArray[np.bool_]
    reason: list[str]

def chatter_critical_depth(
    modal: dict[str, Any] | None,
    cut: dict[str, Any],
    rpm: float,
    steps: int = 40,
    depth_max: float | None = None,
    rel_tol: float = 1e-6,
    modal_y: dict[str, Any] | None = None,
) -> CriticalDepthDict:
    """Critical depth at one speed; ``modal`` the mode in X (None: X rigid), ``modal_y`` in Y
    (None: Y rigid): the 1-DOF model for X alone, the 2-DOF one otherwise."""

def chatter_lobes(
    modal: dict[str, Any] | None,
    cut: dict[str, Any],
    rpm: NDArray[np.float64],
    steps: int = 40,
    depth_max: float | None = None,
    rel_tol: float = 1e-6,
    modal_y: dict[str, Any] | None = None,
    continued: bool = False,
) -> LobesDict:
    """Critical depths over a speed grid (computed in parallel); ``continued``: each
    speed's depth scan from 0.8 × the previous speed's depth (a grid in order)."""

def chatter_zoa_lobes(
    cut: dict[str, Any],
    freq_hz: NDArray[np.float64],
    hxx_re: NDArray[np.float64],
    hxx_im: NDArray[np.float64],
    hyy_re: NDArray[np.float64],
    hyy_im: NDArray[np.float64],
    rpm: NDArray[np.float64],
) -> ZoaDict:
    """Stability lobes straight from the tool tip's measured receptance (m/N) in X and Y
    (zeros: that axis rigid), by the zero-order solution; ``depth_m`` inf where no boundary
    point of the band falls on a speed."""

def chatter_multiplier(
    modal: dict[str, Any] | None,
    cut: dict[str, Any],
    rpm: float,
    depth: float,
    steps: int = 40,
    modal_y: dict[str, Any] | None = None,
) -> tuple[float, float]:
    """Dominant multiplier; ``modal`` the mode in X (None: X rigid), ``modal_y`` in Y."""
def chatter_simulate(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: float,
    depth: float,
    steps_per_period: int = 256,
    max_periods: int = 4000,
    feed_per_tooth: float = 1e-4,
    perturbation: float = 1e-9,
    record: bool = False,
) -> SimulationDict: ...

def chatter_verdicts(
    modal: dict[str, Any],
    cut: dict[str, Any],
    rpm: NDArray[np.float64],
    depth: NDArray[np.float64],
    steps_per_period: int = 256,
    max_periods: int = 4000,
    feed_per_tooth: float = 1e-4,
    perturbation: float = 1e-9,
) -> VerdictsDict:
    """Time-domain verdicts at the points (rpm[i], depth[i]) (in parallel)."""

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

FmuFilesDict = TypedDict(
    "FmuFilesDict",
    {
        "modelDescription.xml": str,
        "resources/minimill.txt": str,
        "token": str,
        "binary": bytes | None,
    },
)

def fmu_files(
    axes: list[tuple[str, dict[str, Any], float]],
    loop_kind: str,
    servo_rate_hz: float,
    seed: int = 0,
    fmi_version: int = 3,
    generation_tool: str = "minimill",
) -> FmuFilesDict:
    """The files of an FMU of the axes ((name, axis dict, initial position m)); loop_kind 'open' | 'closed'.
    'binary' is the FMU's shared library for this platform (None if built without the
    fmu-binary feature)."""
