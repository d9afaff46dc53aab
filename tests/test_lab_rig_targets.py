"""Thesis section 4.12 on the rig as built (params/lab_rig.yaml + params/lab_rig_as_built.yaml):
the calibration check and the targets of the uncontrolled runs, each with its tolerance, and
the published table (docs/results/lab_rig.md) against a fresh run of `make rig`'s module.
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


def test_the_published_table_is_what_make_rig_writes(tmp_path):
    make = subprocess.run(["make", "-n", "--no-print-directory", "rig"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout
    assert "-m drill_experiments.batch.rig_targets" in make
    r = subprocess.run([sys.executable, "-m", "drill_experiments.batch.rig_targets", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    fresh = (tmp_path / "tables.md").read_text().strip()
    published = (ROOT / "docs" / "results" / "lab_rig.md").read_text()
    assert fresh in published, "docs/results/lab_rig.md is stale: run `make rig`"


def test_a_failed_run_is_reported_with_its_command(monkeypatch, capsys):
    monkeypatch.setattr(rig_targets, "PARAMS", ("params/lab_rig.yaml", "params/no_such_file.yaml"))
    assert rig_targets.main(["--no-band", "--out", "/nonexistent/never-written"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rig_targets: ") and "no_such_file.yaml" in err and "exit 2" in err
