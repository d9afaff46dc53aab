"""drill_core: the drill-string simulator's Rust core from Python.

Runs are built exactly as `drill_sim run` builds them (params files, `-p NAME=VALUE` overrides
as ``params={...}``, the same options), so the arrays hold the very values `drill_sim run --csv`
writes. The GIL is released while Rust simulates.
"""

import os
from typing import Callable, Literal, Mapping, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

PathLike = Union[str, os.PathLike[str]]
ParamsFiles = Union[PathLike, Sequence[PathLike], None]
ParamValue = Union[float, int, bool, str, Sequence[Union[float, int, bool, str]]]

#: The CSV columns of `drill_sim run --csv`, in order.
COLUMNS: list[str]
#: The CSV columns of `drill_sim map`, in order.
MAP_COLUMNS: list[str]
#: The CSV columns of `drill_sim sweep`, in order.
SWEEP_COLUMNS: list[str]

class ParamsFileError(ValueError):
    """A params file that cannot be read or holds a bad value; the message names file and line."""

class SimulationError(RuntimeError):
    """A run that could not finish (it diverged, or an adaptive integrator gave up)."""

class Metrics(TypedDict):
    window_from: float
    window_to: float
    severity: float
    stick_fraction: float
    dominant_frequency: float
    dominant_amplitude: float
    omega_min: float
    omega_max: float
    omega_mean: float
    max_motor_torque: float
    max_string_torque: float

class Run:
    """The samples of one run, column by column as `drill_sim run --csv` writes them."""

    @property
    def columns(self) -> list[str]:
        """The CSV's column names, in its order."""
    @property
    def metrics(self) -> Metrics:
        """The metrics `drill_sim run` prints, over its window (from ``metrics_from``, default
        10 s after the load, or 20 s without one)."""
    @property
    def summary(self) -> str:
        """The metric lines `drill_sim run` prints on standard error."""
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        """One column as a read-only float64 array (KeyError names the columns)."""
    def __len__(self) -> int: ...
    def __contains__(self, name: str) -> bool: ...
    def metrics_window(self, from_: float, to: float = ...) -> Metrics:
        """The metrics over ``from_ <= t <= to`` (stick threshold 0.1 rad/s)."""
    def to_csv(self, path: PathLike) -> None:
        """Writes the CSV `drill_sim run --csv` writes for the same run, byte for byte."""

def simulate(
    params_file: ParamsFiles = None,
    /,
    *,
    controller: str | None = None,
    setpoint: float = 6.0,
    mu: float | None = None,
    wob: float | None = None,
    load_at: float | None = None,
    duration: float = 60.0,
    dt: float | None = None,
    integrator: Literal["rk4", "dopri5", "rodas3", "rodas4"] | None = None,
    brake: str | Sequence[str] | None = None,
    record_every: int = 1,
    metrics_from: float | None = None,
    wob_regulation: Literal["auto", "on", "off"] | None = None,
    observer: bool = False,
    params: Mapping[str, ParamValue] | None = None,
) -> Run:
    """One run from rest, as `drill_sim run` with the same flags.

    ``params_file`` is a params file or a list of them (applied in order; none: the built-in
    field set); ``params`` overrides parameters by name as ``-p NAME=VALUE`` does; ``brake`` is
    ``"TIME:sudden:FORCE"``, ``"TIME:ramp:FORCE:RAMP_TIME"`` or ``"TIME:release"`` (or a list).
    Raises ParamsFileError for a bad file, ValueError for a bad option (the CLI's message),
    SimulationError when the run cannot finish.
    """

class Plant:
    """The two-DOF string stepped by hand, for a controller of your own (true-state sensors, no
    brake schedule, no measurement chain)."""

    def __init__(
        self,
        params_file: ParamsFiles = None,
        /,
        *,
        mu: float | None = None,
        integrator: str | None = None,
        params: Mapping[str, ParamValue] | None = None,
    ) -> None: ...
    @property
    def t(self) -> float:
        """Simulated time [s]."""
    @property
    def dt(self) -> float:
        """``sim.dt`` [s], the batch runner's period."""
    @property
    def state(self) -> dict[str, float]:
        """t, omega_top, omega_bit, twist, current, theta_top, theta_bit."""
    def sensors(self) -> dict[str, float]:
        """t, omega_top, omega_bit, motor_current, torque_on_bit, as the batch runner reads them."""
    def step(self, command: float, dt: float, wob: float = 0.0) -> None:
        """Holds the drive ``command`` [V] and ``wob`` [N] for ``dt`` [s] and advances."""
    def reset(self) -> None:
        """Back to rest at t = 0."""

class Controller:
    """The parameters' control loop (observer, speed controller, drive, WOB regulation)."""

    def __init__(
        self,
        params_file: ParamsFiles = None,
        /,
        *,
        controller: str | None = None,
        wob_regulation: Literal["auto", "on", "off"] | None = None,
        observer: bool = False,
        params: Mapping[str, ParamValue] | None = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    def reset(self) -> None: ...
    def step(
        self, sensors: Mapping[str, float], setpoint: float, wob_command: float, dt: float
    ) -> dict[str, float]:
        """One period; returns voltage, torque_command (NaN for a voltage command),
        weight_on_bit, brake_relief (how far WOB regulation eases the optional
        ``sensors["brake_command"]`` [N], with ``wob_regulation.eases: brake``),
        omega_bit_est and tob_est."""

def spectrum(
    signal: npt.ArrayLike, sample_rate: float, window: Literal["hann", "rectangular"] = "hann"
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The core's single-sided amplitude spectrum (mean removed): (frequencies, amplitudes)."""

def severity(omega: npt.ArrayLike) -> float:
    """Stick-slip severity (max - min) / (2 |mean|)."""

def stick_fraction(omega: npt.ArrayLike, threshold: float = 0.1) -> float:
    """Share of samples with |omega| below ``threshold`` [rad/s]."""

def map_cell(
    params_file: ParamsFiles = None,
    /,
    *,
    setpoint: float,
    mu: float | None = None,
    wob: float | None = None,
    brake_force: float = 0.0,
    controller: str | None = None,
    start: Literal["loaded", "rest"] = "loaded",
    transient: float = 40.0,
    window: float = 40.0,
    settle_horizon: float = 60.0,
    wob_regulation: Literal["auto", "on", "off"] | None = None,
    observer: bool = False,
    params: Mapping[str, ParamValue] | None = None,
    settle: tuple[bool, float] | None = None,
) -> dict[str, float | bool | str]:
    """One cell of `drill_sim map` with the same flags: a dict keyed by MAP_COLUMNS, and
    ``row``, the cell's line of the map CSV. ``settle`` is map_settle() of its setpoint, which
    all cells at that setpoint share (computed here when absent)."""

def map_settle(
    params_file: ParamsFiles = None,
    /,
    *,
    setpoint: float,
    controller: str | None = None,
    settle_horizon: float = 60.0,
    wob_regulation: Literal["auto", "on", "off"] | None = None,
    observer: bool = False,
    params: Mapping[str, ParamValue] | None = None,
) -> tuple[bool, float]:
    """The unloaded start-up's settling at ``setpoint``: (settled, time [s])."""

class MapPlan(TypedDict):
    controller: str
    comments: list[str]
    cells: list[tuple[int, float, float, float, float]]

def map_plan(
    params_file: ParamsFiles = None,
    /,
    *,
    setpoints: Sequence[float],
    mu: Sequence[float] | None = None,
    wob: Sequence[float] | None = None,
    brake_force: Sequence[float] | None = None,
    controller: str | None = None,
    start: Literal["loaded", "rest"] = "loaded",
    transient: float = 40.0,
    window: float = 40.0,
    settle_horizon: float = 60.0,
    wob_regulation: Literal["auto", "on", "off"] | None = None,
    observer: bool = False,
    params: Mapping[str, ParamValue] | None = None,
) -> MapPlan:
    """A map laid out as `drill_sim map` lays it out, checked as it checks its flags, not run:
    the controller's name, the CSV's comment lines and every cell in map order as
    (setpoint index, setpoint, mu, wob, brake_force)."""

class SweepPlan(TypedDict):
    controller: str
    comments: list[str]
    cases: list[tuple[float, Literal["none", "sudden", "ramp"]]]

def sweep_plan(
    params_file: ParamsFiles = None,
    /,
    *,
    rpm: Sequence[float] = ...,
    controller: str = "open_loop",
    brake_force: float = 1.0,
    brake_at: float = 10.0,
    ramp_time: float = 7.0,
    duration: float = 60.0,
    window_from: float = 20.0,
    sample_rate: float = 1000.0,
    dt: float | None = None,
    integrator: Literal["rk4", "dopri5", "rodas3", "rodas4"] | None = None,
    params: Mapping[str, ParamValue] | None = None,
) -> SweepPlan:
    """`drill_sim sweep` with the same flags, checked as it checks them (ValueError names the
    flag), not run: the controller, the CSV's comment lines and every case in row order as
    (rpm, brake mode). ``rpm`` defaults to Table 4.4's speeds."""

def sweep_case(
    params_file: ParamsFiles = None,
    /,
    *,
    rpm: float,
    brake: Literal["none", "sudden", "ramp", "ramped"],
    controller: str = "open_loop",
    brake_force: float = 1.0,
    brake_at: float = 10.0,
    ramp_time: float = 7.0,
    duration: float = 60.0,
    window_from: float = 20.0,
    sample_rate: float = 1000.0,
    dt: float | None = None,
    integrator: Literal["rk4", "dopri5", "rodas3", "rodas4"] | None = None,
    params: Mapping[str, ParamValue] | None = None,
) -> dict[str, float | bool | str]:
    """One run of `drill_sim sweep` with the same flags: a dict keyed by SWEEP_COLUMNS, and
    ``row``, the run's line of the sweep CSV."""

#: A tune's controller as its jobs carry it: (mode, schedule.variable, schedule.interpolation,
#: breakpoints, kp, ki, kd, derivative_filter, top_drive_speed_limit).
Controls = tuple[str, str, str, list[float], list[float], list[float], list[float], float, float]
#: ("score", controls) | ("check", controls, "loaded" | "rest") |
#: ("case", controls, (setpoint, brake_force, ramp_time or None for a sudden brake)).
TuneJob = tuple
#: ("score", (unsettled, stick_slip, stalls, severity, stall_time, settle, settle_mean)) |
#: ("line", text) | ("outcome", (case, severity_before, amplitude_after, dip, recovery or None)).
TuneResult = tuple

class Tune:
    """`drill_sim tune` with the same flags (None: its default), its simulations handed out in
    batches of independent jobs while the decisions between them are made in the caller's
    thread."""

    def __init__(
        self,
        params_file: ParamsFiles = None,
        /,
        *,
        mu: Sequence[float] | None = None,
        setpoints: Sequence[float] | None = None,
        derivative_filter: float | None = None,
        no_verify: bool = False,
        check_only: bool = False,
        refine: int = 6,
        passes: int = 2,
        brake_forces: Sequence[float] | None = None,
        ramp_time: float | None = None,
        hold_out: Sequence[str] | None = None,
        brake_at: float | None = None,
        duration: float | None = None,
        kp: Sequence[float] | None = None,
        ki: Sequence[float] | None = None,
        params: Mapping[str, ParamValue] | None = None,
    ) -> None:
        """Loads the parameters and checks the options (ValueError names the flag)."""
    @property
    def setpoints(self) -> list[float]:
        """The setpoints of the design and check conditions [rad/s]."""
    def run(self, evaluate: Callable[[list[TuneJob]], list[TuneResult]], out: Callable[[str], object]) -> None:
        """The whole tune: ``out`` gets every line `drill_sim tune` prints, as it comes;
        ``evaluate`` gets each step's jobs and returns their results (Tune.job's, from any
        process with a Tune of the same arguments) in the same order. An exception it raises
        ends the tune and propagates."""
    def job(self, job: TuneJob) -> TuneResult:
        """One job, on one thread, the GIL released."""
