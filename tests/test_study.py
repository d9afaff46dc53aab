"""`python -m drill_experiments.study map|sweep|tune`: drill_sim's simulations on a Dask
LocalCluster. The map's and the sweep's CSV must be drill_sim's, byte for byte, and the tune's
printed lines drill_sim tune's, for any number of workers and with a worker lost mid-study; a
task that keeps failing must be reported with its inputs, and nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

pytest.importorskip("drill_core", reason="make setup installs the bindings (drill_py/)")
pytest.importorskip("dask.distributed", reason="requirements.txt pins dask[distributed]")

FIELD = str(ROOT / "params" / "field.yaml")
LAB = str(ROOT / "params" / "lab_rig.yaml")
FIELD_GRID = ["--params", FIELD, "--controller", "stiff_pi", "--setpoints", "4:12:3", "--mu", "0.2,0.4"]


def study(*args: str, env: dict | None = None, cmd: str = "map") -> subprocess.CompletedProcess:
    import os

    return subprocess.run([sys.executable, "-m", "drill_experiments.study", cmd, "--no-progress", *args],
                          capture_output=True, text=True, cwd=ROOT, env={**os.environ, **(env or {})},
                          timeout=300)


def cli_map(out: Path, *args: str) -> Path:
    r = subprocess.run(["drill_sim", "map", *args, "--no-png", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (csv,) = out.glob("*.csv")
    return csv


@pytest.mark.parametrize("workers", ["1", "2"])
def test_the_map_is_drill_sims_for_any_number_of_workers(tmp_path, workers):
    cli = cli_map(tmp_path / "cli", *FIELD_GRID)
    r = study(*FIELD_GRID, "--workers", workers, "--out", str(tmp_path / "dask"))
    assert r.returncode == 0, r.stderr
    assert f"6 cells in" in r.stdout and f"LocalCluster of {workers} worker" in r.stdout
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()


def test_a_braked_rest_start_map_of_the_rig_is_drill_sims(tmp_path):
    args = ["--params", LAB, "--controller", "pid_bit", "--setpoints", "5,20", "--brake-force", "0,1",
            "--start", "rest", "--window", "20"]
    cli = cli_map(tmp_path / "cli", *args)
    assert cli.name == "map_lab_rig_pid_bit_rest.csv"
    r = study(*args, "--out", str(tmp_path / "dask"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()


def test_a_worker_lost_mid_map_loses_only_its_cell_which_runs_again(tmp_path):
    marker = tmp_path / "crashed"
    cli = cli_map(tmp_path / "cli", *FIELD_GRID)
    r = study(*FIELD_GRID, "--out", str(tmp_path / "dask"), env={"DRILL_STUDY_CRASH_ONCE": str(marker)})
    assert marker.exists(), "no worker died: the test proves nothing"
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()


def test_a_cell_that_keeps_failing_is_reported_with_its_inputs_and_nothing_is_written(tmp_path):
    r = study(*FIELD_GRID, "--retries", "1", "--out", str(tmp_path / "dask"), env={"DRILL_STUDY_FAIL_SETPOINT": "8"})
    assert r.returncode == 1
    failed = [line for line in r.stderr.splitlines() if line.startswith("study: cell ")]
    assert sorted(failed) == sorted(
        f"study: cell setpoint 8.0 rad/s, mu {mu}, wob 97347.0 N, brake 0.0 N failed after 1 retries: "
        "RuntimeError('DRILL_STUDY_FAIL_SETPOINT=8.0: this cell fails on purpose')" for mu in (0.2, 0.4))
    assert "2 of 6 cells failed; no map written" in r.stderr
    assert not (tmp_path / "dask").exists()


@pytest.mark.parametrize("per_task", ["2", "3", "6"])
def test_cells_batched_into_tasks_give_drill_sims_map_and_a_failing_cell_alone_is_retried(tmp_path, per_task):
    """2: a task per setpoint; 3: setpoints split, settled in a task of their own; 6: every cell
    in one task, beside the two that fail."""
    cli = cli_map(tmp_path / "cli", *FIELD_GRID)
    marker = tmp_path / "crashed"
    r = study(*FIELD_GRID, "--cells-per-task", per_task, "--out", str(tmp_path / "dask"),
              env={"DRILL_STUDY_CRASH_ONCE": str(marker)})
    assert marker.exists() and r.returncode == 0, r.stderr
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()
    r = study(*FIELD_GRID, "--cells-per-task", per_task, "--retries", "2", "--out", str(tmp_path / "bad"),
              env={"DRILL_STUDY_FAIL_SETPOINT": "8"})
    assert r.returncode == 1 and "2 of 6 cells failed; no map written" in r.stderr
    assert sorted(line.split(" failed after")[0] for line in r.stderr.splitlines() if line.startswith("study: cell ")) \
        == [f"study: cell setpoint 8.0 rad/s, mu {mu}, wob 97347.0 N, brake 0.0 N" for mu in (0.2, 0.4)]


def test_map_tasks_hold_every_cell_once_in_map_order_and_split_only_setpoints_too_big():
    from drill_experiments.study import map_tasks

    cells = [(i, float(i), mu, 1.0, 0.0) for mu in (0.1, 0.2, 0.3) for i in range(5)]
    for workers in (1, 2, 7):
        for per_task in (None, 1, 2, 3, 4, 6, 100):
            tasks, split = map_tasks(cells, workers, per_task)
            flat = [c for t in tasks for _, g in t for c in g]
            assert sorted(flat) == sorted(cells) and len(flat) == len(cells)
            size = per_task or -(-len(cells) // (8 * workers))
            assert all(sum(len(g) for _, g in t) <= size for t in tasks)
            assert split == ({i for i in range(5)} if size < 3 else set())
            for t in tasks:
                for i, g in t:
                    assert all(c[0] == i for c in g) and g == sorted(g, key=cells.index)
    assert len(map_tasks(cells, 1, 6)[0]) == 3  # two whole setpoints a task


def test_bad_input_is_the_parameters_error_before_any_cluster_starts(tmp_path):
    r = study("--params", FIELD, "-p", "bit.radiu=0.2", "--setpoints", "6", "--out", str(tmp_path))
    assert r.returncode == 2
    assert "study: error: --param: unknown parameter 'bit.radiu'" in r.stderr
    r = study("--params", FIELD, "--setpoints", "6", "--mu=-0.1", "--out", str(tmp_path))
    assert r.returncode == 2 and "study: error: --mu: '-0.1' must be a finite number, not negative" in r.stderr
    r = study("--params", FIELD, "--setpoints", "6", "--cells-per-task", "0", "--out", str(tmp_path))
    assert r.returncode == 2 and "study: error: --cells-per-task must be at least 1" in r.stderr


# Two speeds of the rig, each with no brake, a sudden and a ramped one: 6 runs of 25 s.
SWEEP = ["--params", LAB, "--rpm", "100,200", "--duration", "25", "--window-from", "15", "--brake-at", "12",
         "--ramp-time", "3"]


def cli_sweep(out: Path, *args: str) -> Path:
    r = subprocess.run(["drill_sim", "sweep", *args, "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (csv,) = out.glob("*.csv")
    return csv


@pytest.mark.parametrize("workers", ["1", "2"])
def test_the_sweep_is_drill_sims_for_any_number_of_workers(tmp_path, workers):
    cli = cli_sweep(tmp_path / "cli", *SWEEP)
    assert cli.name == "sweep_lab_rig_open_loop.csv"
    r = study(*SWEEP, "--workers", workers, "--out", str(tmp_path / "dask"), cmd="sweep")
    assert r.returncode == 0, r.stderr
    assert "6 cases in" in r.stdout and f"LocalCluster of {workers} worker" in r.stdout
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()


def test_a_worker_lost_mid_sweep_loses_only_its_case_which_runs_again(tmp_path):
    marker = tmp_path / "crashed"
    cli = cli_sweep(tmp_path / "cli", *SWEEP)
    r = study(*SWEEP, "--out", str(tmp_path / "dask"), cmd="sweep", env={"DRILL_STUDY_CRASH_ONCE": str(marker)})
    assert marker.exists(), "no worker died: the test proves nothing"
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "dask" / cli.name).read_bytes() == cli.read_bytes()


def test_a_sweep_case_that_keeps_failing_is_reported_with_its_inputs_and_nothing_is_written(tmp_path):
    r = study(*SWEEP, "--retries", "1", "--out", str(tmp_path / "dask"), cmd="sweep",
              env={"DRILL_STUDY_FAIL_SETPOINT": "200"})
    assert r.returncode == 1
    failed = [line for line in r.stderr.splitlines() if line.startswith("study: case ")]
    assert sorted(failed) == sorted(
        f"study: case rpm 200.0, brake {b} failed after 1 retries: "
        "RuntimeError('DRILL_STUDY_FAIL_SETPOINT=200.0: this case fails on purpose')" for b in ("none", "sudden", "ramp"))
    assert "3 of 6 cases failed; no sweep written" in r.stderr
    assert not (tmp_path / "dask").exists()


def cli_tune(*args: str) -> str:
    r = subprocess.run(["drill_sim", "tune", *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


# The field string's design refined by simulation on one friction and two setpoints.
DC_TUNE = ["--mu", "0.3", "--setpoints", "5,9", "--refine", "1", "--passes", "1"]
# The rig as built (a speed-loop drive): its search at two speeds, one brake force, two candidates,
# 30 s runs.
RIG_TUNE = ["--params", LAB, "--params", str(ROOT / "params" / "lab_rig_as_built.yaml"), "--setpoints", "10.472,15.708",
            "--brake-forces", "0.5", "--kp", "1,2", "--ki", "0", "--brake-at", "15", "--duration", "30"]


@pytest.mark.parametrize("workers", ["1", "2"])
@pytest.mark.parametrize("args", [DC_TUNE, RIG_TUNE], ids=["dc", "rig"])
def test_the_tune_prints_drill_sims_lines_for_any_number_of_workers(args, workers):
    cli = cli_tune(*args)
    r = study(*args, "--workers", workers, cmd="tune")
    assert r.returncode == 0, r.stderr
    assert f"LocalCluster of {workers} worker" in r.stderr
    assert r.stdout == cli
    assert "params file lines" in cli


def test_a_worker_lost_mid_tune_changes_nothing_it_prints(tmp_path):
    marker = tmp_path / "crashed"
    cli = cli_tune(*DC_TUNE)
    r = study(*DC_TUNE, cmd="tune", env={"DRILL_STUDY_CRASH_ONCE": str(marker)})
    assert marker.exists(), "no worker died: the test proves nothing"
    assert r.returncode == 0, r.stderr
    assert r.stdout == cli


def test_a_tune_job_that_keeps_failing_is_reported_with_its_inputs_and_nothing_is_printed():
    r = study(*RIG_TUNE, "--retries", "0", cmd="tune", env={"DRILL_STUDY_FAIL_SETPOINT": "15.708"})
    assert r.returncode == 1
    assert r.stdout == ""
    failed = [line for line in r.stderr.splitlines() if line.startswith("study: tune job case")]
    # The first step to reach 15.708 rad/s is its search: both candidates and the open loop, each on
    # the sudden and the ramped brake.
    assert len(failed) == 6
    for brake in ("sudden", "ramped over 5.0 s"):
        mine = [f for f in failed if f", case 15.708 rad/s, brake 0.5 N {brake} failed after 0 retries: " in f]
        assert len(mine) == 3 and all("DRILL_STUDY_FAIL_SETPOINT=15.708: this job fails on purpose" in f for f in mine)
    assert "6 of 6 jobs of a step failed; no tune result written" in r.stderr


def test_bad_sweep_and_tune_input_is_drill_sims_refusal_before_any_cluster_starts(tmp_path):
    r = study("--params", LAB, "--brake-force", "1000", "--out", str(tmp_path), cmd="sweep")
    assert r.returncode == 2 and "study: error: --brake-force 1000 N exceeds brake.max_force" in r.stderr
    r = study(*RIG_TUNE, "--mu", "0.3", cmd="tune")
    assert r.returncode == 2
    assert "study: error: --mu, --check-only and --no-verify are for DC-drive plants" in r.stderr
    r = study("--setpoints", "5,-9", cmd="tune")
    assert r.returncode == 2 and "study: error: --setpoints: give positive numbers" in r.stderr
