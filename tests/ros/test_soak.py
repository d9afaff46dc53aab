"""drill_experiments.soak (`make soak`) on a short run: it drives the real graph at 1 kHz, and each of
its checks can fail on what it measures (a node that died, left normal service, grew, slowed,
or a gap in the bag). The long run's figures are in docs/results/soak.md."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_soak_script_runs_the_graph_and_passes_its_checks(tmp_path):
    r = subprocess.run([sys.executable, "-m", "drill_experiments.soak", "--sim-hours", "0.02",
                        "--step-every", "20", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    table = (tmp_path / "soak.md").read_text()
    assert table.count("| pass |") == 9 and "FAIL" not in table, table
    assert "0 off the 1 ms grid" in table and "1000.00-1000.00 Hz" in table, table
    # The samples behind the memory and rate checks: one row every 2 s of wall time, sim time
    # rising to the run's end, every node's CPU and VmRSS.
    rows = (tmp_path / "soak_samples.csv").read_text().splitlines()
    assert rows[0].startswith("wall_s,sim_s,plant_cpu_s,plant_rss_kib,"), rows[0]
    sims = [float(r.split(",")[1]) for r in rows[1:]]
    assert len(sims) >= 10 and sims == sorted(sims) and sims[-1] >= 0.02 * 3600, sims
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows[1:])


def test_soak_script_refuses_bad_arguments():
    r = subprocess.run([sys.executable, "-m", "drill_experiments.soak", "--sim-hours", "-1"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "must be positive" in r.stderr
