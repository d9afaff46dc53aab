"""The distributed torsional string of drill_core::model::distributed in NumPy, for the bench.

The same scheme at the same resolution as `drill_sim run` with `string.model: distributed`:
Godunov finite volumes on the Riemann invariants, cells shared among the sections by wave
travel time, whole sub-steps at the CFL limit inside each control period, Coulomb wall friction
per cell from the survey (the normal force g sin(inclination) (rho - rho_fluid) A, the
threshold law, a cell held at exactly zero when the static limit covers the torque that stops
it, no twist between two held cells), implicit viscous damping at the rate k_t, the top drive
as a motor torque on its inertia (implicit against the string's load), and a free bit. The
control loop is `pid_motor` as ControlStack runs it: the setpoint rate limit and first-order
setpoint filter, then a PI on top-drive speed whose integrator adds ki e dt before the output,
clamped at motor.max_torque. One sample every control period, as drill_sim records it.

It reads the same params file (both nodes' sections) with the same keys, and `-p NAME=VALUE`
overrides as drill_sim takes them. Each sub-step is vectorised over the cells, and the time
loop is Python's, as a NumPy user would write it. The arithmetic follows the Rust code's
operation for operation (the same products in the same order), so that the two agree to
rounding; tests/test_numpy_distributed.py holds it to drill_sim.

    python -m drill_experiments.bench.numpy_distributed --params params/aarsnes_shor_well_b.yaml \\
        --setpoint 4.18879 --duration 20 -p distributed.cells=200 --csv run.csv --timing
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

GRAVITY = 9.81  # [m/s^2], drill_core::model::string_params::GRAVITY

# drill_core's defaults for the keys this model reads, where a params file leaves them out.
DEFAULTS = {
    "sim.dt": 0.001, "top_drive.inertia": 79.0, "motor.max_torque": 12474.0,
    "sensors.sample_rate": 0.0, "string.model": "two_dof", "drive.kind": "dc_motor",
    "distributed.section_length": [2270.0, 230.0],
    "distributed.section_area": [0.004976159663905091, 0.02286618845760419],
    "distributed.section_polar_moment": [2.2769446378550664e-05, 0.00014981927743832943],
    "distributed.section_shear_modulus": [61e9, 67e9],
    "distributed.section_density": [7850.0, 7850.0],
    "distributed.section_contact_radius": [0.0732645, 0.09712894106067624],
    "distributed.survey_md": [0.0, 500.0, 1600.0, 4000.0],
    "distributed.survey_inclination": [0.0, 0.0, 1.0471975511965976, 1.0471975511965976],
    "distributed.wall_friction": 0.3, "distributed.wall_kinetic_ratio": 0.65,
    "distributed.wall_speed_threshold": 1.5, "distributed.fluid_density": 0.0,
    "distributed.damping_rate": 0.08333333333333334, "distributed.cells": 1000,
    "distributed.courant": 0.99, "distributed.bit": "off_bottom",
    "controller.mode": "gain_scheduled", "pid_motor.kp": 2000.0, "pid_motor.ki": 1000.0,
    "pid_motor.kd": 0.0, "limits.setpoint_rate": 0.0, "setpoint.filter_time_constant": 0.0,
}


def load_params(path: str | Path, overrides: dict | None = None) -> dict:
    """Both nodes' parameters of a params file, over the defaults, then `overrides` (name to
    value, or to the text after `=` of a `-p NAME=VALUE`, read as YAML as drill_sim reads it)."""
    doc = yaml.safe_load(Path(path).read_text()) or {}
    p = dict(DEFAULTS)
    for node in ("drill_plant", "drill_controller"):
        p.update((doc.get(node) or {}).get("ros__parameters") or {})
    for name, value in (overrides or {}).items():
        p[name] = yaml.safe_load(value) if isinstance(value, str) else value
    return p


def share_cells(cells: int, travel_times: list[float]) -> list[int]:
    """Cells per section in proportion to travel time L/c, each at least one, by largest
    remainder so that the total is exact (scheme.rs share_cells)."""
    total = sum(travel_times)
    spare = cells - len(travel_times)
    ideal = [spare * t / total for t in travel_times]
    k = [1 + math.floor(x) for x in ideal]
    order = sorted(range(len(k)), key=lambda i: -(ideal[i] - math.floor(ideal[i])))
    left, j = cells - sum(k), 0
    while left > 0:
        k[order[j % len(order)]] += 1
        left, j = left - 1, j + 1
    return k


def inclination_at(md: np.ndarray, st_md: np.ndarray, st_inc: np.ndarray) -> np.ndarray:
    """Inclination linear between survey stations, held beyond them (survey.rs)."""
    k = np.clip(np.searchsorted(st_md, md, side="right"), 1, max(len(st_md) - 1, 1))
    if len(st_md) == 1:
        return np.full_like(md, st_inc[0])
    a_md, b_md, a_inc, b_inc = st_md[k - 1], st_md[k], st_inc[k - 1], st_inc[k]
    inner = a_inc + (b_inc - a_inc) * (md - a_md) / (b_md - a_md)
    return np.where(md <= st_md[0], st_inc[0], np.where(md >= st_md[-1], st_inc[-1], inner))


class String:
    """The string's per-cell constants and state; `step` advances one control period."""

    def __init__(self, p: dict):
        if p["string.model"] != "distributed" or p["drive.kind"] != "torque_source":
            raise ValueError("needs string.model distributed with drive.kind torque_source")
        if p["distributed.bit"] != "off_bottom":
            raise ValueError("only distributed.bit off_bottom (a free bit) is modelled here")
        get = lambda name: [float(v) for v in p[f"distributed.section_{name}"]]  # noqa: E731
        length, area, polar, shear, density, radius = (
            get(n) for n in ("length", "area", "polar_moment", "shear_modulus", "density", "contact_radius"))
        speed = [math.sqrt(g / r) for g, r in zip(shear, density)]
        impedance = [j * math.sqrt(g * r) for j, g, r in zip(polar, shear, density)]
        cells, courant = int(p["distributed.cells"]), float(p["distributed.courant"])
        rho_fluid = float(p["distributed.fluid_density"])
        self.section_cells = share_cells(cells, [L / c for L, c in zip(length, speed)])
        self.dt_max = min(courant * (L / k) / c for L, k, c in zip(length, self.section_cells, speed))

        # Per cell, section by section: depth of the centre, 1/zeta, inertia rho J dx, stiffness
        # G J / dx, buoyed weight per metre, dx and contact radius.
        cols = {k: [] for k in ("depth", "inv_zeta", "inertia", "stiffness", "weight", "dx", "radius")}
        top = 0.0
        for i, k in enumerate(self.section_cells):
            dx = length[i] / k
            cols["depth"] += [top + (j + 0.5) * dx for j in range(k)]
            cols["inv_zeta"] += [1.0 / impedance[i]] * k
            cols["inertia"] += [density[i] * polar[i] * dx] * k
            cols["stiffness"] += [shear[i] * polar[i] / dx] * k
            cols["weight"] += [(density[i] - rho_fluid) * area[i] * GRAVITY] * k
            cols["dx"] += [dx] * k
            cols["radius"] += [radius[i]] * k
            top += length[i]
        c = {k: np.array(v) for k, v in cols.items()}
        inc = inclination_at(c["depth"], np.array(p["distributed.survey_md"], float),
                             np.array(p["distributed.survey_inclination"], float))
        # math.sin (the C library's, as Rust's f64::sin) rather than NumPy's own SIMD sin.
        normal = np.abs(c["weight"] * np.array([math.sin(x) for x in inc]))
        mu = float(p["distributed.wall_friction"])
        self.static_limit = mu * normal * c["radius"] * c["dx"]
        # Sliding (above the threshold) is at the kinetic level, S * f_rat: the same number as
        # Rust's sign(w) * S * slip_fraction(|w|).
        self.kinetic_limit = self.static_limit * float(p["distributed.wall_kinetic_ratio"])
        # The hold test's limit: the static limit where the wall grips, -1 where it has no
        # grip (vertical hole), so that such a cell is never held, as scheme.rs skips it.
        self.hold_limit = np.where(self.static_limit > 0.0, self.static_limit, -1.0)
        self.threshold = float(p["distributed.wall_speed_threshold"])  # slip law and stick band
        self.inv_zeta, self.inertia, self.stiffness = c["inv_zeta"], c["inertia"], c["stiffness"]
        self.inv_inertia = 1.0 / self.inertia
        za = 1.0 / self.inv_zeta
        self.z0 = za[0]
        self.coupling = za[:-1] * za[1:] / (za[:-1] + za[1:])
        self.damping_rate = float(p["distributed.damping_rate"])
        self.top_inertia = float(p["top_drive.inertia"])

        n = len(self.inertia)
        self.omega, self.tau = np.zeros(n), np.zeros(n)
        self.top_speed = self.top_angle = self.bit_angle = 0.0
        self.top_torque = self.bit_speed = 0.0  # the top face's torque, the bit face's speed
        self._period = None  # the control period _prepare last formed the sub-step constants for

    @property
    def cells(self) -> int:
        return len(self.omega)

    def substeps_for(self, dt: float) -> tuple[int, float]:
        """The fewest whole sub-steps of a period no longer than the CFL limit, and their length."""
        n = max(math.ceil(dt / self.dt_max), 1)
        while dt / n > self.dt_max:
            n += 1
        return n, dt / n

    def step(self, motor_torque: float, dt_control: float) -> None:
        if self._period != dt_control:
            self._prepare(dt_control)
        for _ in range(self._substeps):
            self.substep(motor_torque)

    def _prepare(self, dt_control: float) -> None:
        """The sub-step and the products of it that every sub-step uses, formed as scheme.rs
        forms them (m * (1/dt), then the speed; dt * G J/dx, then the face speeds)."""
        self._period = dt_control
        self._substeps, dt = self.substeps_for(dt_control)
        self.dt = dt
        self._inertia_rate = self.inertia * (1.0 / dt)
        self._dt_stiffness = dt * self.stiffness
        self._damp = 1.0 / (1.0 + dt * self.damping_rate)
        n = self.cells
        self._face_tau, self._face_w = np.zeros(n + 1), np.zeros(n + 1)

    def substep(self, motor_torque: float) -> None:
        dt, w, t, iz = self.dt, self.omega, self.tau, self.inv_zeta
        face_tau, face_w = self._face_tau, self._face_w

        # The invariants of every cell, from the old state: alpha = w + tau/zeta goes down,
        # beta = w - tau/zeta goes up.
        t_iz = t * iz
        alpha, beta = w + t_iz, w - t_iz

        # Top face: the first cell's beta against the top drive, whose speed is integrated
        # implicitly against the string's load zeta0 (w_td - beta0).
        z0, i_td = self.z0, self.top_inertia
        w_top = (i_td * self.top_speed + dt * (motor_torque + z0 * beta[0])) / (i_td + dt * z0)
        self.top_speed = w_top
        face_tau[0], face_w[0] = z0 * (w_top - beta[0]), w_top
        # Interior faces: alpha from the cell above meets beta from the cell below.
        inner_tau, inner_w = face_tau[1:-1], face_w[1:-1]
        np.subtract(alpha[:-1], beta[1:], out=inner_tau)
        inner_tau *= self.coupling
        np.multiply(inner_tau, iz[:-1], out=inner_w)
        np.subtract(alpha[:-1], inner_w, out=inner_w)
        # Bit face, off bottom: no torque, so the bit turns at the last cell's alpha.
        face_tau[-1], face_w[-1] = 0.0, alpha[-1]

        # Wall friction per cell (WallFriction::resolve with the threshold law): `required`
        # is the friction that stops the cell within the sub-step. Above the threshold a cell
        # slides at the kinetic level if it keeps turning the same way; otherwise it is held
        # if the static limit covers `required`, else it breaks away at the static level.
        q = face_tau[:-1] - face_tau[1:]
        required = q + self._inertia_rate * w
        sliding = np.copysign(self.kinetic_limit, w)
        slides = (np.abs(w) > self.threshold) & ((required - sliding) * w > 0.0)
        held = (np.abs(required) <= self.hold_limit) & ~slides
        f = np.where(slides, sliding, np.where(held, required, np.copysign(self.static_limit, required)))
        # Momentum with implicit damping; a held cell is at exactly 0.
        self.omega = np.where(held, 0.0, (w + dt * (q - f) * self.inv_inertia) * self._damp)

        # Twist from the face speeds; a face between two held cells is at rest, and so is the
        # bit face below a held last cell.
        inner_w[held[:-1] & held[1:]] = 0.0
        if held[-1]:
            face_w[-1] = 0.0
        self.tau = t - self._dt_stiffness * (face_w[1:] - face_w[:-1])

        self.top_torque, self.bit_speed = face_tau[0], face_w[-1]
        self.top_angle += w_top * dt
        self.bit_angle += self.bit_speed * dt


class PidMotor:
    """`pid_motor` with kd 0 as ControlStack steps it: the setpoint's rate limit, the
    first-order setpoint filter (both starting from the measured speed), then Pid::update."""

    def __init__(self, p: dict):
        if p["controller.mode"] != "pid_motor" or float(p["pid_motor.kd"]) != 0.0:
            raise ValueError("only controller.mode pid_motor with pid_motor.kd 0 is modelled here")
        if float(p["sensors.sample_rate"]) != 0.0:
            raise ValueError("the distributed run needs sensors.sample_rate 0")
        self.kp, self.ki = float(p["pid_motor.kp"]), float(p["pid_motor.ki"])
        self.rate = float(p["limits.setpoint_rate"])
        self.time_constant = float(p["setpoint.filter_time_constant"])
        self.max = float(p["motor.max_torque"])
        self.limited = self.filtered = None
        self.integral = 0.0

    def torque(self, setpoint: float, omega_top: float, dt: float) -> float:
        v = omega_top if self.limited is None else self.limited
        if self.rate > 0.0:
            d = self.rate * max(dt, 0.0)
            setpoint = v + min(max(setpoint - v, -d), d)
        self.limited = setpoint
        if self.time_constant > 0.0:
            v = omega_top if self.filtered is None else self.filtered
            setpoint = v + (setpoint - v) * min(dt / self.time_constant, 1.0)
            self.filtered = setpoint
        e = setpoint - omega_top
        p = self.kp * e
        step = self.ki * e * dt
        unsat = p + self.integral
        if not ((unsat >= self.max and step > 0.0) or (unsat <= -self.max and step < 0.0)):
            self.integral += step
        self.integral = min(max(self.integral, -self.max - max(p, 0.0)), self.max - min(p, 0.0))
        return min(max(p + self.integral, -self.max), self.max)


COLUMNS = ("t", "omega_top", "omega_bit", "string_torque", "motor_torque", "theta_top", "theta_bit")


@dataclass
class Run:
    samples: dict[str, np.ndarray]  # COLUMNS, one row per control period from t = 0
    wall: float  # [s] the time loop alone
    cells: int
    section_cells: list[int]
    substeps: int  # per control period
    cell_steps: int


def simulate(p: dict, setpoint: float, duration: float) -> Run:
    """From rest, one control period `sim.dt` at a time: the controller reads the top-drive
    speed, its torque drives the top drive for the period, a sample is kept per period."""
    s, ctrl, dt = String(p), PidMotor(p), float(p["sim.dt"])
    steps = math.floor(duration / dt + 0.5)  # Rust's f64::round for a positive count
    rows = np.empty((steps + 1, len(COLUMNS)))
    started = time.perf_counter()
    for k in range(steps + 1):
        omega_top = s.top_speed
        torque = ctrl.torque(setpoint, omega_top, dt)
        rows[k] = (k * dt, omega_top, s.bit_speed, s.top_torque, torque, s.top_angle, s.bit_angle)
        if k < steps:
            s.step(torque, dt)
    wall = time.perf_counter() - started
    n, _ = s.substeps_for(dt)
    return Run(dict(zip(COLUMNS, rows.T)), wall, s.cells, s.section_cells, n, steps * n * s.cells)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--params", required=True, type=Path)
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--setpoint", type=float, required=True, help="[rad/s]")
    ap.add_argument("--duration", type=float, default=60.0, help="[s]")
    ap.add_argument("--csv", type=Path, help="write the samples here")
    ap.add_argument("--repeat", type=int, default=1, help="runs in this process; the fastest is timed")
    ap.add_argument("--timing", action="store_true",
                    help="a `timing:` line on standard error, with drill_sim run --timing's keys")
    a = ap.parse_args(argv)
    p = load_params(a.params, dict(kv.split("=", 1) for kv in a.param))
    runs = [simulate(p, a.setpoint, a.duration) for _ in range(max(a.repeat, 1))]
    run = runs[0]
    best = min(r.wall for r in runs)
    if a.csv:
        np.savetxt(a.csv, np.column_stack([run.samples[c] for c in COLUMNS]), delimiter=",",
                   header=",".join(COLUMNS), comments="", fmt="%.17g")
    print(f"numpy_distributed: {run.cells} cells (per section {run.section_cells}), {run.substeps} sub-steps "
          f"per period, {a.duration:g} s simulated in {best:.3f} s wall ({a.duration / best:.1f}x real time)",
          file=sys.stderr)
    if a.timing:
        print(f"timing: simulate_wall_s={best:.9f} first_wall_s={run.wall:.9f} repeats={len(runs)} "
              f"simulated_s={a.duration:g} cell_steps={run.cell_steps}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
