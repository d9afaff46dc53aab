"""The plant of drill_nodes/src/model/ in plain Python, for scipy's solve_ivp.

The same state x = [w1, phi, w2, i, theta1], equations, friction laws (thesis_tob, karnopp,
coulomb_viscous), two-level damping and brake force profile as `DrillString::derivatives`,
read from the same params file (the `drill_plant` section). The open-loop drive is the
constant armature voltage of `OpenLoop` (the one that holds the unloaded string at the
setpoint); the weight on bit steps from 0 to its value at `load_at`, and a brake command steps
or ramps the brake force, as `drill_sim run --controller open_loop --load-at --brake` does.

The right-hand side is scalar Python on floats (no per-call numpy temporaries), the fastest
plain form for solve_ivp; every discontinuity in time (load, brake) is a restart of the solver,
as a careful scipy user would write it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.integrate import solve_ivp


def load_plant_params(path: str | Path) -> dict:
    """The `drill_plant: ros__parameters:` mapping of a params file."""
    doc = yaml.safe_load(Path(path).read_text())
    return dict(doc["drill_plant"]["ros__parameters"])


def _friction(p: dict, prefix: str):
    """The law `prefix.friction_law` as f(omega, scale, applied), mirroring model/friction.rs."""
    law = p[f"{prefix}.friction_law"]
    if law == "thesis_tob":
        k = float(p["bit_rock.velocity_threshold"])  # both contacts use the bit-rock threshold
        kk = k * k

        def thesis_tob(w, scale, applied):
            return scale * 2.0 * k * w / (w * w + kk)

        return thesis_tob
    if law in ("karnopp", "coulomb_viscous"):
        stick = float(p[f"{prefix}.stick_velocity"])
        visc = float(p[f"{prefix}.viscous"])
        if law == "karnopp":
            ratio = float(p[f"{prefix}.static_ratio"])
            vs = float(p[f"{prefix}.stribeck_velocity"])
        else:
            ratio, vs = 1.0, 1.0
        exp = math.exp

        def karnopp(w, scale, applied):
            stat = ratio * scale
            if abs(w) < stick:
                return min(max(applied, -stat), stat)
            level = scale * (1.0 + (ratio - 1.0) * exp(-abs(w) / vs))
            return math.copysign(level, w) + visc * w

        return karnopp
    raise ValueError(f"unknown friction law {law!r}")


@dataclass(frozen=True)
class ForceProfile:
    """Brake normal force: `start` at t0, linear to `end` at t1 (brake.rs ForceProfile)."""

    t0: float = 0.0
    t1: float = 0.0
    start: float = 0.0
    end: float = 0.0

    def at(self, t: float) -> float:
        if t >= self.t1:
            return self.end
        if t <= self.t0:
            return self.start
        return self.start + (self.end - self.start) * (t - self.t0) / (self.t1 - self.t0)


class Plant:
    """The drill string of model/plant.rs."""

    def __init__(self, p: dict):
        self.p = p
        self.j1 = float(p["top_drive.inertia"])
        self.j2 = float(p["bit.inertia"])
        self.c1 = (float(p["top_drive.damping_low"]), float(p["top_drive.damping_high"]))
        self.c2 = (float(p["bit.damping_low"]), float(p["bit.damping_high"]))
        self.switch = float(p["damping.switch_speed"])
        self.k = float(p["string.stiffness"])
        self.kt = float(p["motor.torque_constant"])
        self.ke = float(p["motor.back_emf_constant"])
        self.r = float(p["motor.resistance"])
        self.l = float(p["motor.inductance"])
        self.bit_radius = float(p["bit.radius"])
        self.bit_rock = _friction(p, "bit_rock")
        self.brake = _friction(p, "brake")
        self.brake_per_newton = (
            int(p["brake.contact_points"]) * float(p["brake.pad_friction"]) * float(p["brake.effective_radius"])
        )

    def damping(self, c: tuple[float, float], w: float) -> float:
        return c[0] if abs(w) < self.switch else c[1]

    def steady_voltage_unloaded(self, omega: float) -> float:
        """OpenLoop's voltage: va = R (c1 + c2) w / kt + ke w."""
        c = self.damping(self.c1, omega) + self.damping(self.c2, omega)
        return self.r * c * omega / self.kt + self.ke * omega

    def rhs(self, va: float, wob: float, mu: float, brake: ForceProfile):
        """f(t, x) with the inputs held, as `DrillString::derivatives`."""
        j1, j2, k, kt, ke, r, l = self.j1, self.j2, self.k, self.kt, self.ke, self.r, self.l
        (c1l, c1h), (c2l, c2h), sw = self.c1, self.c2, self.switch
        tob_scale = mu * wob * self.bit_radius
        bit_rock, brake_law, per_newton = self.bit_rock, self.brake, self.brake_per_newton
        force_at = brake.at
        constant_force = brake.start if brake.t1 <= brake.t0 and brake.start == brake.end else None

        def f(t, x):
            w1, phi, w2, i = x[0], x[1], x[2], x[3]
            c1 = c1l if abs(w1) < sw else c1h
            c2 = c2l if abs(w2) < sw else c2h
            applied = -k * phi - c2 * w2
            tob = bit_rock(w2, tob_scale, applied)
            force = constant_force if constant_force is not None else force_at(t)
            tb = brake_law(w2, force * per_newton, applied - tob)
            return [
                (kt * i + k * phi - c1 * w1) / j1,
                w2 - w1,
                (applied - tob - tb) / j2,
                (va - r * i - ke * w1) / l,
                w1,
            ]

        return f


@dataclass
class Result:
    t: np.ndarray
    x: np.ndarray  # shape (5, len(t))
    wall: float  # seconds spent in solve_ivp
    nfev: int


def simulate_open_loop(
    plant: Plant,
    setpoint: float,
    duration: float,
    t_eval: np.ndarray,
    *,
    mu: float = 0.0,
    wob: float = 0.0,
    load_at: float | None = None,
    brake_at: float | None = None,
    brake_force: float = 0.0,
    brake_ramp: float = 0.0,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> Result:
    """Open loop from rest; the solver restarts at the load and at the brake command (and at
    the end of a brake ramp). Only the solve_ivp calls are timed."""
    va = plant.steady_voltage_unloaded(setpoint)
    breaks = sorted({b for b in (load_at, brake_at) if b is not None and 0.0 < b < duration})
    if brake_at is not None and brake_ramp > 0.0 and brake_at + brake_ramp < duration:
        breaks = sorted(set(breaks) | {brake_at + brake_ramp})
    edges = [0.0, *breaks, duration]
    if brake_at is None:
        profile = ForceProfile()
    elif brake_ramp > 0.0:
        profile = ForceProfile(brake_at, brake_at + brake_ramp, 0.0, brake_force)
    else:
        profile = ForceProfile(brake_at, brake_at, brake_force, brake_force)
    x = [0.0] * 5
    ts, xs, wall, nfev = [], [], 0.0, 0
    for a, b in zip(edges[:-1], edges[1:]):
        loaded = load_at is not None and a >= load_at
        braked = brake_at is not None and a >= brake_at
        f = plant.rhs(va, wob if loaded else 0.0, mu, profile if braked else ForceProfile())
        # Output times in [a, b), then b itself: the next segment's start (and the end time).
        te = np.append(t_eval[(t_eval >= a) & (t_eval < b)], b)
        started = time.perf_counter()
        sol = solve_ivp(f, (a, b), x, method=method, rtol=rtol, atol=atol, t_eval=te)
        wall += time.perf_counter() - started
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp {method} failed on [{a}, {b}]: {sol.message}")
        nfev += sol.nfev
        keep = len(te) if b == edges[-1] and np.any(np.isclose(t_eval, b)) else len(te) - 1
        ts.append(sol.t[:keep])
        xs.append(sol.y[:, :keep])
        x = list(sol.y[:, -1])
    return Result(np.concatenate(ts), np.concatenate(xs, axis=1), wall, nfev)
