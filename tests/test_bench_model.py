"""The benchmark's SciPy model (drill_experiments.bench.scipy_model) is drill_sim's model.

Both integrate the same open-loop run tightly and independently; their trajectories must agree
far below the errors the benchmark compares at (1e-3 and 1e-5 rad/s), and a model that differs
by 0.1 % in one parameter must fail the same check.
"""

from __future__ import annotations

import io
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from drill_experiments.bench.scipy_model import Plant, load_plant_params, simulate_open_loop

GRID = 0.01
COLUMNS = ("omega_top", "twist", "omega_bit", "current")


def drill_sim(params: str, args: list[str], duration: float) -> np.ndarray:
    cmd = ["drill_sim", "run", "--params", params, "--controller", "open_loop", "--duration", str(duration),
           "--integrator", "dopri5", "-p", "sim.rel_tol=1e-12", "-p", "sim.abs_tol=1e-12",
           "--dt", str(GRID), "--csv", "-", *args]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    return np.genfromtxt(io.StringIO(r.stdout), delimiter=",", names=True)


def scipy_run(params: str, duration: float, plant: Plant | None = None, **kw):
    p = load_plant_params(ROOT / params)
    t_eval = np.round(np.arange(0.0, duration + GRID / 2, GRID), 10)
    res = simulate_open_loop(plant or Plant(p), duration=duration, t_eval=t_eval,
                             method="DOP853", rtol=1e-12, atol=1e-12, **kw)
    return res, p


def gaps(res, data) -> dict[str, float]:
    assert np.allclose(res.t, data["t"])
    return {c: float(np.max(np.abs(res.x[i] - data[c]))) for i, c in enumerate(COLUMNS)}


@pytest.fixture(scope="module")
def field_stick_slip():
    """Fig. 3.13's run for 20 s: load at 2 s, the bit sticks and slips from about 8 s on."""
    data = drill_sim("params/field.yaml", ["--setpoint", "6", "--mu", "0.4", "--load-at", "2"], 20.0)
    return data


def field_kw(p):
    return dict(setpoint=6.0, mu=0.4, wob=float(p["bit_rock.weight_on_bit"]), load_at=2.0)


def test_field_stick_slip_trajectory_matches_drill_sim(field_stick_slip):
    p = load_plant_params(ROOT / "params/field.yaml")
    res, _ = scipy_run("params/field.yaml", 20.0, **field_kw(p))
    g = gaps(res, field_stick_slip)
    # The run covers the stuck branch and the slip peaks, not only steady drilling.
    assert field_stick_slip["omega_bit"].min() < 0.1 and field_stick_slip["omega_bit"].max() > 20.0
    assert g["omega_bit"] < 1e-6 and g["omega_top"] < 1e-6, g
    assert g["twist"] < 1e-7, g
    # Currents are kA on the field string.
    assert g["current"] < 1e-6 * np.abs(field_stick_slip["current"]).max(), g


def test_a_slightly_different_model_fails_the_check(field_stick_slip):
    p = load_plant_params(ROOT / "params/field.yaml")
    p["string.stiffness"] = float(p["string.stiffness"]) * 1.001
    res, _ = scipy_run("params/field.yaml", 20.0, plant=Plant(p), **field_kw(p))
    assert gaps(res, field_stick_slip)["omega_bit"] > 1e-3


@pytest.mark.parametrize("rpm,brake", [(100, "sudden"), (47, "ramp")])
def test_lab_rig_brake_and_two_level_damping_match_drill_sim(rpm: int, brake: str):
    """The rig: Karnopp brake (sudden or ramped) and the damping switch at 70 rpm."""
    setpoint = rpm * 2 * np.pi / 60
    spec = "1:sudden:1" if brake == "sudden" else "1:ramp:1:2"
    data = drill_sim("params/lab_rig.yaml", ["--setpoint", repr(setpoint), "--brake", spec], 5.0)
    res, _ = scipy_run("params/lab_rig.yaml", 5.0, setpoint=setpoint, brake_at=1.0, brake_force=1.0,
                       brake_ramp=2.0 if brake == "ramp" else 0.0)
    g = gaps(res, data)
    # The brake slows the bit by over 1 rad/s, so a missing or wrong brake law shows.
    assert data["omega_bit"][-1] < setpoint - 1.0
    assert g["omega_bit"] < 1e-6 and g["omega_top"] < 1e-6, g


def test_every_tool_is_tried_on_the_same_tolerance_grid():
    """Each tool's fastest setting that meets an error target is found on one grid of
    tolerances, four to a decade: where the ranges overlap, drill_sim's and SciPy's candidates
    are the very same numbers, so neither side is searched more finely than the other."""
    from drill_experiments.bench import bench
    grid = bench.tolerance_grid(1e-4, 1e-12)
    assert len(grid) == 33 and grid[0] == 1e-4 and grid[-1] == 1e-12
    ratios = np.array(grid[:-1]) / np.array(grid[1:])
    assert np.allclose(ratios, 10 ** 0.25, rtol=3e-3)
    for tols in bench.SCIPY.values():
        lo, hi = max(tols), min(tols)
        assert tols == [t for t in bench.DRILL_DOPRI_TOL if hi <= t <= lo]
    assert bench.DRILL_STIFF_TOL == bench.DRILL_DOPRI_TOL
