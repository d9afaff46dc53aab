"""params/aarsnes_shor_well_a.yaml, the source's Well A (the paper's field well "Well B"), against
what Aarsnes & Shor (J. Petroleum Sci. Eng. 163 (2018) 712-721, preprint page numbers) report.

Three checks, each able to fail: the MAIN.m case sticks and slips with its period and break-off
torque inside the paper's closed-form bounds (eqs. 27 and 40); the rebuilt survey carries the
static friction torque of the paper's Fig. 15 (p. 10, dashed line); and the file, run at that
figure's fitted friction, gives the period and break-off torque of the paper's simulated curve.
docs/distributed.md gives the figures and how they were read.
"""

from __future__ import annotations

import io
import math
import subprocess

import numpy as np
import pytest
import yaml

from conftest import ROOT

WELL_A = "params/aarsnes_shor_well_a.yaml"
MAIN_SETPOINT = 40.0 / 60.0 * 2.0 * math.pi  # MAIN.m line 36
G = 9.81

# The paper's Fig. 15 (p. 10): Well B at 1733 m (the title; the caption says 1714 m), fitted
# with mu_s 0.885, mu_d 0.425 (read as the dynamic factor: f_rat = 0.425/0.885) and
# omega_threshold 0.9 rad/s. The model's top-drive speed, read from the figure's vector paths,
# averages 70.0 rpm from 12 to 60 s (it follows the field setpoint between 55 and 85 rpm).
FIG15_MD = 1733.0
FIG15 = [f"distributed.section_length=[{FIG15_MD - 230.0}, 230.0]", "distributed.wall_friction=0.885",
         f"distributed.wall_kinetic_ratio={0.425 / 0.885!r}", "distributed.wall_speed_threshold=0.9"]
FIG15_SETPOINT = 70.0 / 60.0 * 2.0 * math.pi
# From the same paths, with slips() and break_off() below on the simulated (blue) curves
# resampled at 10 ms: 14 slips, a mean period of 3.81 s over the 13 cycles (each 3.32-4.16 s),
# motor torque before each slip 23.5 kN m on average (19.9-27.3). The dashed line, the
# break-off torque of eq. 27 the source draws (setFigs.m line 78), is at 29.4 kN m.
FIG15_PERIOD = 3.81
FIG15_BREAK_OFF = 23.5e3
FIG15_LINE = 29.4e3


def plant() -> dict:
    return yaml.safe_load((ROOT / WELL_A).read_text())["drill_plant"]["ros__parameters"]


def drill_sim(setpoint: float, duration: float, *overrides: str) -> np.ndarray:
    cmd = ["drill_sim", "run", "--params", WELL_A, "--setpoint", repr(setpoint), "--duration", str(duration),
           "--csv", "-"]
    for kv in overrides:
        cmd += ["-p", kv]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    return np.genfromtxt(io.StringIO(r.stdout), delimiter=",", names=True)


def slips(t: np.ndarray, w: np.ndarray, setpoint: float, after: float) -> np.ndarray:
    """Slip onsets: the bit speed rising through 1.5 x the setpoint, counted again only after it
    has fallen below a quarter of the setpoint. The hysteresis keeps the bit's swings within one
    slip from counting as slips of their own, in the inertia-dominated cycles of Fig. 15 as in
    the stick phases of the MAIN.m case."""
    hi, lo = 1.5 * setpoint, 0.25 * setpoint
    armed, out = False, []
    for i in range(1, len(t)):
        armed = armed or w[i] < lo
        if armed and w[i - 1] < hi <= w[i]:
            out.append(t[i - 1] + (hi - w[i - 1]) / (w[i] - w[i - 1]) * (t[i] - t[i - 1]))
            armed = False
    out = np.array(out)
    return out[out > after]


def break_off(t: np.ndarray, torque: np.ndarray, onsets: np.ndarray) -> np.ndarray:
    """The highest torque in the 3 s before each slip onset."""
    return np.array([torque[(t > x - 3.0) & (t <= x)].max() for x in onsets])


def mean_period(onsets: np.ndarray) -> float:
    return float((onsets[-1] - onsets[0]) / (len(onsets) - 1))


def paper_estimates(p: dict, lengths: list[float], mu: float, f_rat: float, omega_td: float) -> dict:
    """The paper's break-off torque (eq. 27), build-up time (eqs. 33-34) and fundamental period
    (Fig. 8's t_fp) for the file's string with `lengths`, at static friction mu."""
    # float(): PyYAML reads 61.0e9 (no exponent sign) as a string; drill_sim reads it as a number.
    arr = lambda name: [float(v) for v in p[f"distributed.{name}"]]  # noqa: E731
    area, radius, jj, gg, rho = (arr(n) for n in ("section_area", "section_contact_radius", "section_polar_moment",
                                                  "section_shear_modulus", "section_density"))
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    x = np.linspace(0.0, edges[-1], 200_001)
    xm, dx = 0.5 * (x[1:] + x[:-1]), x[1] - x[0]
    sec = np.searchsorted(edges, xm) - 1
    inc = np.interp(xm, arr("survey_md"), arr("survey_inclination"))
    f_c = mu * G * np.take(rho, sec) * np.take(area, sec) * np.take(radius, sec) * np.sin(inc) * dx
    below = np.cumsum(f_c[::-1])[::-1]
    twist = np.sum((below - 0.5 * f_c) / (np.take(gg, sec) * np.take(jj, sec)) * dx)
    # Top fixed, bit free, pipe over collars: zeta_p cos(W Tp) cos(W Tc) = zeta_c sin(W Tp) sin(W Tc),
    # with T the travel times and zeta = J sqrt(G rho) each section's impedance.
    tp, tc = (lengths[i] / math.sqrt(gg[i] / rho[i]) for i in (0, 1))
    zp, zc = (jj[i] * math.sqrt(gg[i] * rho[i]) for i in (0, 1))
    lo, hi = 1e-9, math.pi / (2.0 * tp)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if zp * math.cos(mid * tp) * math.cos(mid * tc) > zc * math.sin(mid * tp) * math.sin(mid * tc):
            lo = mid
        else:
            hi = mid
    return dict(break_off=float(below[0]), t_bu=2.0 * (1.0 - f_rat) * twist / omega_td, t_fp=4.0 * math.pi / (lo + hi))


def stuck_for(t: np.ndarray, w: np.ndarray, t0: float, t1: float) -> float:
    """The longest run of exactly zero bit speed between t0 and t1."""
    longest, start = 0.0, None
    for ti, wi in zip(t, w):
        if not t0 < ti < t1:
            continue
        if wi == 0.0 and start is None:
            start = ti
        elif wi != 0.0 and start is not None:
            longest, start = max(longest, ti - start), None
    return longest


@pytest.fixture(scope="module")
def main_case() -> np.ndarray:
    # The file as it stands: MAIN.m's 2500 m, 40 rpm, mu 0.3, f_rat 0.65, 1.5 rad/s; 60 s as
    # MAIN.m line 62.
    return drill_sim(MAIN_SETPOINT, 60.0)


def test_main_case_sticks_and_slips_inside_the_paper_bounds(main_case):
    p = plant()
    est = paper_estimates(p, p["distributed.section_length"], p["distributed.wall_friction"],
                          p["distributed.wall_kinetic_ratio"], MAIN_SETPOINT)
    # The paper's estimates for this string, as docs/distributed.md quotes them.
    assert est["break_off"] == pytest.approx(15.06e3, rel=2e-3)
    assert (est["t_bu"], est["t_fp"]) == (pytest.approx(3.06, abs=0.01), pytest.approx(4.42, abs=0.01))
    d = main_case
    t, w = d["t"], d["omega_bit"]
    onsets = slips(t, w, MAIN_SETPOINT, after=10.0)
    assert len(onsets) >= 6, onsets
    # Stick-slip, not a decaying start-up: the bit stops outright for a second or more in every
    # cycle.
    for a, b in zip(onsets[:-1], onsets[1:]):
        assert stuck_for(t, w, a, b) >= 1.0, (a, b)
    period = mean_period(onsets)
    # Each cycle is one free swing of the string plus a stick phase, so the period exceeds the
    # fundamental period; it stays below t_bu + t_fp (eq. 40), which assumes the full static
    # profile is wound in and swung all the way back, where the paper (p. 6) expects an earlier
    # break-off and a shorter period.
    assert est["t_fp"] < period < est["t_bu"] + est["t_fp"], (period, est)
    # Our own figure, 5.38 s: 500, 1500 and 3000 cells give 5.42, 5.38 and 5.43 s, and the
    # damping rate of Well B's grid (1/12 instead of 1/17 per second) 5.41 s, so 3 % holds the
    # scheme's resolution and the damping choice and no more. The source's collar polar moment
    # (line 36's extra pi) gives 7.15 s.
    assert period == pytest.approx(5.38, rel=0.03)
    assert np.ptp(np.diff(onsets)) < 0.1 * period, np.diff(onsets)
    # The surface torque before each slip against eq. 27's 15.06 kN m: the string cannot store
    # more than the static limits below it, up to the torque that accelerates the stretch
    # breaking loose (+0.3 % at most here, 3 % allowed); and start-up waves free it before the
    # last of the profile is wound in (p. 6; here down to -7 %, -15 % allowed).
    peaks = break_off(t, d["string_torque"], onsets)
    assert np.all(peaks < 1.03 * est["break_off"]) and np.all(peaks > 0.85 * est["break_off"]), peaks


def test_the_rebuilt_survey_carries_the_static_torque_of_fig15():
    # Eq. 27 at Fig. 15's depth and mu_s on the file's string and survey, against the dashed
    # line the paper draws there (29.4 kN m, read to 0.1 kN m): 30.94 kN m, 5.3 % above. The
    # survey is the sketch's nominal build rates and angles (Fig. 12a, p. 8), not the field
    # survey the code loads, and the figure's depth is 1733 m in its title and 1714 m in its
    # caption (1 %): 8 % allows those. It is one number, so it cannot tell surveys of the same
    # weight along the hole apart (Well B's file's survey gives -3 %, the angles 5 deg lower
    # -5 %), but it fails the paper's synthetic survey of Fig. 4 (-86 %), Well C's of Fig. 12b
    # (-10 %), the angles 5 deg higher (+15 %), pipe down to the bit (-30 %) and Well B's
    # heavier collars (+40 %).
    p = plant()
    est = paper_estimates(p, [FIG15_MD - 230.0, 230.0], 0.885, 0.425 / 0.885, FIG15_SETPOINT)
    assert est["break_off"] == pytest.approx(FIG15_LINE, rel=0.08), est


@pytest.fixture(scope="module")
def fig15_case() -> np.ndarray:
    return drill_sim(FIG15_SETPOINT, 60.0, *FIG15)


def fig15_figures(d: np.ndarray) -> tuple[np.ndarray, float, float]:
    onsets = slips(d["t"], d["omega_bit"], FIG15_SETPOINT, after=8.0)
    # The paper plots the motor torque, so that is what is compared.
    return onsets, mean_period(onsets), float(break_off(d["t"], d["motor_torque"], onsets).mean())


def test_fig15_period_and_break_off_are_the_paper_simulation(fig15_case):
    onsets, period, peak = fig15_figures(fig15_case)
    # Stick-slip to the end of the run, as in the figure (14 slips there).
    assert len(onsets) >= 12 and onsets[-1] > 55.0, onsets
    # 10 %: the paper's model follows the field setpoint (55-85 rpm) where ours holds its 70 rpm
    # mean, and 66 rpm here gives 3.51 s and 21.7 kN m (-8 %); 3000 cells give 3.58 s; the
    # paper's own cycles scatter from 3.32 to 4.16 s. Measured: 3.69 s (-3 %), 22.8 kN m (-3 %).
    assert period == pytest.approx(FIG15_PERIOD, rel=0.10), onsets
    assert peak == pytest.approx(FIG15_BREAK_OFF, rel=0.10), peak


def test_fig15_tells_the_source_collar_polar_moment_apart():
    # parameters_WellA.m line 36 as written: the collars' polar moment pi times the mean of
    # pi (OD^4 - ID^4)/32. The period comes out 6.18 s, 62 % above the paper's simulated 3.81 s:
    # the check above would fail, so the paper's Fig. 15 was not computed with that factor.
    p = plant()
    jj = p["distributed.section_polar_moment"]
    d = drill_sim(FIG15_SETPOINT, 60.0, *FIG15, f"distributed.section_polar_moment=[{jj[0]!r}, {math.pi * jj[1]!r}]")
    _, period, _ = fig15_figures(d)
    assert period > 1.3 * FIG15_PERIOD, period
