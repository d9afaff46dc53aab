"""The benchmark's NumPy model of the distributed string (drill_experiments.bench.numpy_distributed)
is drill_sim's scheme at the same resolution.

Both run the same params file through the same control loop. The NumPy model forms every
product in the order scheme.rs does, so the two should agree to rounding, sample for sample,
through the stick phases and the slips. A reordering at rounding level moves the traces by
about 1e-14 rad/s over these runs (a 1e-15 change of the top-drive inertia: 2e-14 rad/s,
3e-11 N m over 40 s), because each stick phase holds cells at exactly 0.0. A model that
differs by 0.1 % in one parameter is 0.1 rad/s and tens of N m away within 20 s. The
tolerances sit between: 1e-9 rad/s (1e-10 of the bit's 16 rad/s peak) and 1e-6 N m
(4e-11 of the 25 kN m surface torque peak).
"""

from __future__ import annotations

import io
import os
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from drill_experiments.bench import numpy_distributed as nd

WELL_B = "params/aarsnes_shor_well_b.yaml"
SETPOINT = 4.18879  # MAIN.m's 40 rpm [rad/s]
SPEED_TOL, TORQUE_TOL = 1e-9, 1e-6
# Well B at 200 cells (3 sub-steps per 10 ms period), 40 s: start-up, then stick-slip cycles of
# about 7 s. The 3,000 m string of the bench at 300 cells, through the same -p overrides.
CASES = {
    "well_b_200_cells": ({"distributed.cells": "200"}, 40.0),
    "3000m_300_cells": ({"distributed.section_length": "[2770.0,230.0]", "distributed.cells": "300"}, 20.0),
}


def drill_sim(overrides: dict[str, str], duration: float) -> np.ndarray:
    exe = os.environ.get("DRILL_SIM") or "drill_sim"
    cmd = [exe, "run", "--params", WELL_B, "--setpoint", repr(SETPOINT), "--duration", repr(duration),
           *(a for k, v in overrides.items() for a in ("-p", f"{k}={v}")), "--csv", "-"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    return np.genfromtxt(io.StringIO(r.stdout), delimiter=",", names=True)


def numpy_run(overrides: dict[str, str], duration: float, **changed) -> nd.Run:
    p = nd.load_params(ROOT / WELL_B, overrides)
    p.update(changed)
    return nd.simulate(p, SETPOINT, duration)


def gaps(run: nd.Run, data: np.ndarray) -> dict[str, float]:
    assert np.array_equal(run.samples["t"], data["t"])
    return {c: float(np.max(np.abs(run.samples[c] - data[c]))) for c in ("omega_top", "omega_bit", "string_torque")}


def slip_onsets(t: np.ndarray, w: np.ndarray, level: float, after: float) -> np.ndarray:
    """Upward crossings of `level` after `after`, interpolated (as well_b_params_file.rs)."""
    i = np.nonzero((w[:-1] < level) & (w[1:] >= level))[0]
    tc = t[i] + (level - w[i]) / (w[i + 1] - w[i]) * (t[i + 1] - t[i])
    return tc[tc > after]


@pytest.fixture(scope="module")
def runs():
    return {name: drill_sim(ov, d) for name, (ov, d) in CASES.items()}


@pytest.mark.parametrize("case", CASES)
def test_numpy_model_follows_drill_sim_sample_for_sample(runs, case: str):
    data = runs[case]
    run = numpy_run(*CASES[case])
    assert run.section_cells == ([182, 18] if case == "well_b_200_cells" else [277, 23])
    g = gaps(run, data)
    assert g["omega_top"] < SPEED_TOL and g["omega_bit"] < SPEED_TOL, g
    assert g["string_torque"] < TORQUE_TOL, g
    # The bit is held at exactly 0.0 in the same samples: the stick phases are the same.
    assert np.array_equal(run.samples["omega_bit"] == 0.0, data["omega_bit"] == 0.0)


def test_the_runs_compared_stick_and_slip_at_the_same_period(runs):
    data = runs["well_b_200_cells"]
    run = numpy_run(*CASES["well_b_200_cells"])
    ours = slip_onsets(data["t"], data["omega_bit"], SETPOINT, 10.0)
    theirs = slip_onsets(run.samples["t"], run.samples["omega_bit"], SETPOINT, 10.0)
    # Slips of 4x the setpoint and stick phases of a second or more at exactly 0.0.
    assert len(ours) >= 3 and data["omega_bit"].max() > 3.0 * SETPOINT, ours
    assert np.count_nonzero(data["omega_bit"][1000:] == 0.0) >= 200
    assert len(theirs) == len(ours) and np.max(np.abs(theirs - ours)) < 1e-9, (ours, theirs)
    period = np.diff(ours).mean()
    assert 6.5 < period < 8.0, period


@pytest.mark.parametrize("key", ["distributed.damping_rate", "distributed.wall_kinetic_ratio"])
def test_a_slightly_different_model_fails_the_check(runs, key: str):
    """0.1 % off in one parameter: far outside the tolerances, well within the run."""
    base = nd.load_params(ROOT / WELL_B)
    ov, _ = CASES["well_b_200_cells"]
    run = numpy_run(ov, 20.0, **{key: float(base[key]) * 1.001})
    data = runs["well_b_200_cells"][: len(run.samples["t"])]
    g = gaps(run, data)
    assert g["omega_bit"] > 1e3 * SPEED_TOL and g["string_torque"] > 1e3 * TORQUE_TOL, g
