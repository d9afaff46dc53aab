"""plot_run: a real plot from a real run, and clear errors for bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from drill_experiments.batch.timeseries import read_run


def run_sim(csv: Path, *extra: str) -> None:
    subprocess.run(
        ["drill_sim", "run", "--duration", "20", "--load-at", "2", "--csv", str(csv), *extra],
        check=True, capture_output=True,
    )


def test_reads_what_drill_sim_writes(tmp_path: Path):
    csv = tmp_path / "run.csv"
    run_sim(csv)
    run = read_run(csv)
    assert len(run["t"]) == 20001
    assert run["wob"][0] == 0.0 and run["wob"][-1] == 97347.0
    # twist is theta_bit - theta_top, as documented.
    assert abs(run["twist"][-1] - (run["theta_bit"][-1] - run["theta_top"][-1])) < 1e-9


def test_plots_a_png(tmp_path: Path):
    csv = tmp_path / "run.csv"
    run_sim(csv, "--brake", "5:ramp:10:2")
    png = tmp_path / "out" / "run.png"
    r = subprocess.run(
        [sys.executable, "-m", "drill_experiments.batch.plot_run", str(csv), "-o", str(png),
         "--title", "test"], capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(png)
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000


def test_malformed_csv_names_the_line(tmp_path: Path):
    csv = tmp_path / "bad.csv"
    csv.write_text("t,omega_top,omega_bit,twist,tob,motor_torque,wob\n0,1,2,3,4,5,6\n0.1,1,x,3,4,5,6\n")
    r = subprocess.run(
        [sys.executable, "-m", "drill_experiments.batch.plot_run", str(csv)], capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert f"{csv}:3:" in r.stderr
    missing = tmp_path / "missing.csv"
    missing.write_text("t,omega_top\n0,1\n")
    r = subprocess.run(
        [sys.executable, "-m", "drill_experiments.batch.plot_run", str(missing)], capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "missing columns" in r.stderr
