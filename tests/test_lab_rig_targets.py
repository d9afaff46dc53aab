"""Thesis section 4.12 on the rig as built (params/lab_rig.yaml + params/lab_rig_as_built.yaml):
the calibration check, the targets of the uncontrolled and the controlled runs (ours was tuned
with these cases held out), each with its tolerance, and the published table
(docs/results/lab_rig.md) against a fresh run of `make rig`'s module.
Where the model misses a target the test is a strict xfail that names the missing mechanism,
so that a model which starts to meet it fails here until the mark is removed."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import ROOT
from drill_experiments.batch import rig_targets

CASE = {c.rpm: c for c in rig_targets.CASES}


def test_the_50_rpm_uncontrolled_bit_stalls_and_stays_stopped():
    """Calibration check: the static pad level and the drive loop were chosen to meet it."""
    p = rig_targets.predict(CASE[50])
    assert p.stuck == 100.0 and abs(p.mean) < rig_targets.STUCK, p


@pytest.mark.xfail(strict=True, reason=(
    "missing mechanism: the drive's speed loop under the discs' inertia rings at 0.21 Hz after the "
    "brake (the 150 rpm row's peak), but nothing in the model feeds that ring: the pads' friction is "
    "flat at 100 rpm and the loop is stable, so it decays to a few hundredths of a rad/s where the "
    "thesis measured 6.58 rad/s"))
def test_the_100_rpm_uncontrolled_rig_oscillates_as_the_thesis_measured():
    p = rig_targets.predict(CASE[100])
    assert 0.16 <= p.frequency <= 0.27 and 4.6 <= p.amplitude <= 8.6, p


@pytest.fixture(scope="module")
def held_out():
    """Section 4.12's 100 and 150 rpm cases, which `drill_sim tune` left out of our design,
    uncontrolled and under each controller."""
    return {rpm: {mode: rig_targets.predict(CASE[rpm], controller=mode)
                  for mode in ("open_loop", "pid_pwm", "gain_scheduled")} for rpm in (100, 150)}


@pytest.mark.xfail(strict=True, reason=(
    "the uncontrolled model does not oscillate (the missing mechanism above): its amplitudes, "
    "0.024 rad/s at 100 rpm and 0.011 at 150, are below the encoders' one-count step of 0.092 rad/s, "
    "so there is nothing for a controller to cut; ours measures 0.040 and 0.039"))
def test_our_controller_cuts_the_amplitude_by_40_and_55_percent(held_out):
    for rpm, least in ((100, 0.40), (150, 0.55)):
        free, ours = held_out[rpm]["open_loop"].amplitude, held_out[rpm]["gain_scheduled"].amplitude
        assert ours <= (1 - least) * free, (rpm, free, ours)


@pytest.mark.xfail(strict=True, reason=(
    "ours is back within 5 % 2.6 s after the brake, faster than the target's 8-25 s: the drive as "
    "modelled brings even the uncontrolled rig back in 3.5 s, so the thesis's ~15 s is its "
    "controller's pace (Table 4.2's gains take 10.7 s here), and a faster loop is not penalised by "
    "anything the model lacks"))
def test_our_controller_recovers_at_150_rpm_in_8_to_25_s(held_out):
    r = held_out[150]["gain_scheduled"].recovery
    assert r is not None and 8.0 <= r <= 25.0, r


def test_the_thesis_controller_recovers_at_150_rpm_in_8_to_25_s(held_out):
    """A prediction: Table 4.2's gains as printed, nothing tuned (thesis about 15 s)."""
    r = held_out[150]["pid_pwm"].recovery
    assert r is not None and 8.0 <= r <= 25.0, r


def test_our_controller_takes_the_held_out_brakes_better_than_the_open_loop(held_out):
    """Ours was designed without these cases: it must cut the bit's fall at the brake by at
    least a fifth and be back within 5 % no later than the uncontrolled rig, at both speeds."""
    for rpm in (100, 150):
        free, ours = held_out[rpm]["open_loop"], held_out[rpm]["gain_scheduled"]
        assert ours.dip <= 0.8 * free.dip, (rpm, free.dip, ours.dip)
        assert ours.recovery is not None and free.recovery is not None
        assert ours.recovery <= free.recovery + 0.5, (rpm, free.recovery, ours.recovery)


@pytest.mark.parametrize("rpm", [100, 216])
def test_an_imbalance_puts_the_peak_at_rpm_over_60_not_where_table_4_6_has_it(rpm):
    """Once-per-revolution forcing shows at rpm/60, within a bin of the 40 s window (0.025 Hz),
    so Table 4.6's offsets above rpm/60 are not what it explains."""
    row = next(r for r in rig_targets.TABLE_4_6 if r[0] == rpm)
    peak = rig_targets.measured_peak(rig_targets.Case(rpm, "", ""),
                                     {"bit.imbalance_torque": rig_targets.IMBALANCE["50 g cm"]}, None, 60.0, 20.0)
    assert abs(peak - rpm / 60) <= 0.025, peak
    assert row[1] - peak > 0.5, (row, peak)


def test_the_published_table_is_what_make_rig_writes(tmp_path):
    make = subprocess.run(["make", "-n", "--no-print-directory", "rig"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout
    assert "-m drill_experiments.batch.rig_targets" in make
    r = subprocess.run([sys.executable, "-m", "drill_experiments.batch.rig_targets", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    # The two differ only in where the figure's link points.
    fresh = (tmp_path / "tables.md").read_text().strip().replace(
        f"]({rig_targets.FIGURE})", f"](../{rig_targets.PUBLISHED_FIGURE.name})")
    published = (ROOT / "docs" / "results" / "lab_rig.md").read_text()
    assert fresh in published, "docs/results/lab_rig.md is stale: run `make rig`"
    assert (tmp_path / rig_targets.FIGURE).read_bytes()[:4] == b"\x89PNG"
    assert rig_targets.PUBLISHED_FIGURE.read_bytes()[:4] == b"\x89PNG"


def test_a_failed_run_is_reported_with_its_command(monkeypatch, capsys):
    monkeypatch.setattr(rig_targets, "PARAMS", ("params/lab_rig.yaml", "params/no_such_file.yaml"))
    assert rig_targets.main(["--no-band", "--out", "/nonexistent/never-written"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rig_targets: ") and "no_such_file.yaml" in err and "exit 2" in err
