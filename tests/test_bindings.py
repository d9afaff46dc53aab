"""The Python bindings (drill_py/, the module drill_core) against drill_sim itself: the same
settings must give the same CSV, byte for byte, the same summary and the same errors."""

from __future__ import annotations

import ast
import math
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

drill_core = pytest.importorskip("drill_core", reason="make setup installs the bindings (drill_py/)")

FIELD = str(ROOT / "params" / "field.yaml")
LAB = str(ROOT / "params" / "lab_rig.yaml")
FIG_3_13 = dict(controller="open_loop", setpoint=6.0, mu=0.4, load_at=2.0, duration=100.0)


def drill_sim(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(["drill_sim", *args], capture_output=True, text=True, cwd=cwd)


def cli_csv(tmp_path: Path, *args: str) -> tuple[str, str]:
    """drill_sim run's CSV text and standard error."""
    out = tmp_path / "cli.csv"
    r = drill_sim("run", *args, "--csv", str(out))
    assert r.returncode == 0, r.stderr
    return out.read_text(), r.stderr


def assert_same_as_cli(tmp_path: Path, run, *args: str) -> str:
    """The run's CSV is drill_sim's, and each array holds the CSV's column bit for bit."""
    text, stderr = cli_csv(tmp_path, *args)
    ours = tmp_path / "py.csv"
    run.to_csv(ours)
    assert ours.read_text() == text
    header, *rows = text.splitlines()
    assert run.columns == header.split(",")
    assert len(run) == len(rows)
    table = np.array([[float(v) for v in r.split(",")] for r in rows])
    for i, name in enumerate(run.columns):
        # Bits, not values: torque_command is NaN for a voltage command, and NaN != NaN.
        assert np.array_equal(run[name].view(np.uint64), table[:, i].view(np.uint64)), name
    return stderr


def test_the_readme_example_is_drill_sim_run_to_the_bit(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    run = drill_core.simulate("params/field.yaml", controller="open_loop", setpoint=6.0, mu=0.4, load_at=2.0, duration=100.0)
    omega = run["omega_bit"]
    assert isinstance(omega, np.ndarray) and omega.dtype == np.float64 and omega.shape == (len(run),)
    assert run.columns[:7] == ["t", "omega_top", "omega_bit", "twist", "tob", "motor_torque", "wob"]
    assert len(run) == 100_001  # 1 ms control period, both ends
    stderr = assert_same_as_cli(
        tmp_path, run, "--params", FIELD, "--controller", "open_loop", "--setpoint", "6", "--mu", "0.4",
        "--load-at", "2", "--duration", "100",
    )
    # The metric lines drill_sim prints after its two lines about the run and the string.
    assert run.summary == "\n".join(stderr.splitlines()[2:])
    m = run.metrics
    assert f"severity (max-min)/(2 mean) = {m['severity']:.3f}" in stderr
    assert f"= {100 * m['stick_fraction']:.1f} %" in stderr
    assert f"= {m['dominant_frequency']:.3f} Hz" in stderr
    assert m["window_from"] == 12.0 and m["severity"] > 1.0  # Fig. 3.13 sticks and slips


def test_overrides_by_name_are_the_p_flag(tmp_path):
    run = drill_core.simulate(FIELD, **FIG_3_13, params={"bit.radius": 0.2})
    assert_same_as_cli(
        tmp_path, run, "--params", FIELD, "--controller", "open_loop", "--setpoint", "6", "--mu", "0.4",
        "--load-at", "2", "--duration", "100", "-p", "bit.radius=0.2",
    )
    plain = drill_core.simulate(FIELD, **FIG_3_13)
    assert not np.array_equal(run["omega_bit"], plain["omega_bit"])


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(params_file=LAB, setpoint=10.472, brake="10:ramp:1:3", duration=30.0),
         ["--params", LAB, "--setpoint", "10.472", "--brake", "10:ramp:1:3", "--duration", "30"]),
        (dict(params_file=FIELD, mu=0.4, load_at=2.0, duration=40.0, integrator="dopri5", dt=0.01),
         ["--params", FIELD, "--mu", "0.4", "--load-at", "2", "--duration", "40", "--integrator", "dopri5", "--dt", "0.01"]),
        (dict(params_file=FIELD, controller="stiff_pi", wob=50000.0, load_at=5.0, duration=30.0, record_every=7,
              params={"bit_rock.friction_law": "karnopp"}),
         ["--params", FIELD, "--controller", "stiff_pi", "--wob", "50000", "--load-at", "5", "--duration", "30",
          "--record-every", "7", "-p", "bit_rock.friction_law=karnopp"]),
        (dict(params_file=[LAB, str(ROOT / "params" / "lab_rig_as_built.yaml")], setpoint=10.472, duration=20.0,
              brake=["5:sudden:1", "12:release"], observer=True),
         ["--params", LAB, "--params", str(ROOT / "params" / "lab_rig_as_built.yaml"), "--setpoint", "10.472",
          "--duration", "20", "--brake", "5:sudden:1", "--brake", "12:release", "--observer"]),
    ],
    ids=["lab-ramp-brake", "dopri5", "stiff-pi-karnopp-every-7", "as-built-observer"],
)
def test_options_are_drill_sim_runs(tmp_path, kwargs, flags):
    params_file = kwargs.pop("params_file")
    assert_same_as_cli(tmp_path, drill_core.simulate(params_file, **kwargs), *flags)


def test_stepping_plant_and_controller_by_hand_is_the_batch_run():
    """The batch runner's loop, written in Python: read, control, record, advance."""
    sp, mu, load_at, duration = 6.0, 0.4, 2.0, 20.0
    batch = drill_core.simulate(FIELD, controller="stiff_pi", setpoint=sp, mu=mu, load_at=load_at, duration=duration)
    plant = drill_core.Plant(FIELD, mu=mu)
    ctrl = drill_core.Controller(FIELD, controller="stiff_pi")
    assert ctrl.name == "stiff_pi"
    dt = plant.dt
    weight = float(batch["wob_command"][-1])
    omega, volts = [], []
    for n in range(round(duration / dt) + 1):
        t = n * dt
        command = weight if t >= load_at - 0.5 * dt else 0.0
        act = ctrl.step(plant.sensors(), sp, command, dt)
        omega.append(plant.state["omega_bit"])
        volts.append(act["voltage"])
        plant.step(act["voltage"], dt, wob=act["weight_on_bit"])
    assert np.array_equal(np.array(omega), batch["omega_bit"])
    assert np.array_equal(np.array(volts), batch["voltage"])
    assert plant.t == pytest.approx(duration + dt)


def test_metrics_spectrum_and_severity_are_the_cores():
    run = drill_core.simulate(FIELD, **FIG_3_13)
    m = run.metrics
    t, omega = run["t"], run["omega_bit"]
    window, tw = omega[t >= m["window_from"]], t[t >= m["window_from"]]
    assert drill_core.severity(window) == m["severity"]
    assert drill_core.stick_fraction(window) == m["stick_fraction"]
    # The core takes the rate from the window's first two samples.
    f, a = drill_core.spectrum(window, 1.0 / (tw[1] - tw[0]))
    k = 1 + int(np.argmax(a[1:]))
    assert (f[k], a[k]) == (m["dominant_frequency"], m["dominant_amplitude"])
    tone = np.sin(2 * np.pi * 5.0 * np.arange(1000) / 100.0)
    f, a = drill_core.spectrum(tone, 100.0, window="rectangular")
    assert f[np.argmax(a)] == 5.0 and a.max() == pytest.approx(1.0)
    assert run.metrics_window(20.0, 40.0)["window_to"] == 40.0


def test_a_map_cell_is_drill_sims_map_row(tmp_path):
    r = drill_sim("map", "--params", FIELD, "--controller", "stiff_pi", "--setpoints", "8", "--mu", "0.3",
                  "--out", str(tmp_path), "--no-png")
    assert r.returncode == 0, r.stderr
    rows = [line for line in (tmp_path / "map_field_stiff_pi.csv").read_text().splitlines() if not line.startswith("#")]
    assert rows[0].split(",") == drill_core.MAP_COLUMNS
    cell = drill_core.map_cell(FIELD, controller="stiff_pi", setpoint=8.0, mu=0.3)
    assert cell["row"] == rows[1]
    assert cell["setpoint"] == 8.0 and cell["start"] == "loaded" and isinstance(cell["stick_slip"], bool)


def test_columns_are_views_of_the_runs_buffer_not_copies():
    run = drill_core.simulate(FIELD, duration=5.0)
    a, t = run["omega_bit"], run["t"]
    assert a.base is run and t.base is run  # the array keeps the run (its memory) alive
    # One sample is a row of the 22 columns: each column steps over whole samples.
    assert a.strides == t.strides == (8 * len(run.columns),)
    assert a.__array_interface__["data"][0] - t.__array_interface__["data"][0] in range(8, 8 * 22, 8)
    assert not a.flags.writeable
    with pytest.raises(ValueError):
        a[0] = 1.0
    with pytest.raises(KeyError, match="no column 'omega'"):
        run["omega"]
    del run
    assert np.isfinite(a).all() and a.shape == (5001,)  # still valid without the Run object


def test_bad_params_file_names_its_line_as_the_cli_does(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("drill_plant:\n  ros__parameters:\n    string.stiffness: -3.0\n")
    r = drill_sim("run", "--params", str(bad), "--duration", "1")
    assert r.returncode == 2
    cli_message = r.stderr.strip().removeprefix("drill_sim: error: ")
    with pytest.raises(drill_core.ParamsFileError) as e:
        drill_core.simulate(str(bad), duration=1.0)
    assert str(e.value) == cli_message and "bad.yaml:3" in cli_message
    assert isinstance(e.value, ValueError)
    with pytest.raises(drill_core.ParamsFileError, match="missing.yaml"):
        drill_core.Plant(str(tmp_path / "missing.yaml"))


def test_unknown_parameter_and_bad_options_raise_the_cli_message():
    r = drill_sim("run", "--params", FIELD, "-p", "bit.radiu=0.2", "--duration", "1")
    with pytest.raises(ValueError) as e:
        drill_core.simulate(FIELD, duration=1.0, params={"bit.radiu": 0.2})
    assert str(e.value) == r.stderr.strip().removeprefix("drill_sim: error: ")
    r = drill_sim("run", "--params", FIELD, "--controller", "nope", "--duration", "1")
    with pytest.raises(ValueError) as e:
        drill_core.simulate(FIELD, controller="nope", duration=1.0)
    assert str(e.value) == r.stderr.strip().removeprefix("drill_sim: error: ")
    with pytest.raises(ValueError, match="--brake '10:slow:1'"):
        drill_core.simulate(FIELD, brake="10:slow:1")
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        drill_core.Controller(FIELD, params={"nope": 1})


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(duration=math.nan), "--duration: 'NaN' must be a finite number greater than zero"),
        (dict(duration=-1.0), "--duration: '-1' must be a finite number greater than zero"),
        (dict(duration=math.inf), "--duration: 'inf' must be"),
        (dict(setpoint=math.nan), "--setpoint: 'NaN' is not a finite number"),
        (dict(mu=math.inf), "--mu: 'inf' is not a finite number"),
        (dict(load_at=-2.0), "--load-at: '-2' must be a finite number, not negative"),
        (dict(dt=0.0), "--dt: '0' must be"),
        (dict(record_every=0), "--record-every: 0 must be at least 1"),
        (dict(duration=1e-6), "--duration 0.000001 s is shorter than one period"),
        (dict(params={"bit.radius": math.nan}), "'bit.radius' = NaN is not a finite number"),
    ],
)
def test_nan_inf_negative_and_empty_are_value_errors(kwargs, message):
    with pytest.raises(ValueError) as e:
        drill_core.simulate(FIELD, **kwargs)
    assert message in str(e.value)


def test_array_inputs_refuse_empty_nan_and_garbage():
    with pytest.raises(ValueError, match="signal: the array is empty"):
        drill_core.spectrum(np.array([]), 100.0)
    with pytest.raises(ValueError, match="element 1 is NaN"):
        drill_core.severity([1.0, math.nan])
    with pytest.raises(ValueError, match="sample_rate"):
        drill_core.spectrum([1.0, 2.0], -1.0)
    with pytest.raises(ValueError, match="expected a 1-D array"):
        drill_core.stick_fraction("abc")
    plant = drill_core.Plant(FIELD)
    with pytest.raises(ValueError, match="dt"):
        plant.step(1.0, math.nan)
    with pytest.raises(ValueError, match="command"):
        plant.step(math.inf, 0.001)
    with pytest.raises(KeyError, match="torque_on_bit"):
        drill_core.Controller(FIELD).step({"t": 0, "omega_top": 0, "omega_bit": 0, "motor_current": 0}, 6.0, 0.0, 0.001)


def test_the_gil_is_released_while_rust_simulates():
    span = {}

    def long_run():
        started = time.perf_counter()
        drill_core.simulate(FIELD, duration=5000.0, record_every=1000)
        span["wall"] = time.perf_counter() - started

    th = threading.Thread(target=long_run)
    th.start()
    turns = 0
    while th.is_alive():
        turns += 1
    th.join()
    assert span["wall"] > 0.3, "too short a run to tell"
    # Measured on 2 loaded cores: about 500,000 turns a second with the GIL released during
    # the run, 3,000 with it held (this thread then only gets it between the other's bytecodes).
    assert turns / span["wall"] > 50_000, (turns, span["wall"])


def test_the_stubs_name_what_the_module_has():
    stub = ast.parse((ROOT / "drill_py" / "drill_core.pyi").read_text())
    stubbed = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stubbed |= {n.target.id for n in stub.body if isinstance(n, ast.AnnAssign)}
    public = {n for n in dir(drill_core) if not n.startswith("_")} - {"drill_core"}
    assert public - stubbed == set()
    assert {"Metrics", "MapPlan"} <= stubbed - public  # TypedDicts of the stub only
    for name in ("simulate", "Run", "Plant", "Controller", "spectrum", "map_cell"):
        assert getattr(drill_core, name).__doc__, name
    installed = Path(drill_core.__file__).parent
    assert (installed / "py.typed").exists() and (installed / "__init__.pyi").exists()


def test_the_notebook_example_runs_and_its_map_is_drill_sims(tmp_path):
    import sys

    r = subprocess.run([sys.executable, str(ROOT / "docs" / "examples" / "fig_3_13.py"), str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "severity 2.608, stick 49.2 %, dominant 0.193 Hz" in r.stdout
    png = (tmp_path / "fig_3_13.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 20_000
    cli = tmp_path / "cli"
    m = drill_sim("map", "--params", FIELD, "--controller", "stiff_pi", "--setpoints", "4,8,12", "--mu", "0.2,0.4",
                  "--out", str(cli), "--no-png")
    assert m.returncode == 0, m.stderr
    rows = [line for line in (cli / "map_field_stiff_pi.csv").read_text().splitlines() if not line.startswith("#")]
    assert (tmp_path / "map_field_stiff_pi.csv").read_text().splitlines() == rows


def test_a_tune_hands_out_its_jobs_and_refuses_results_or_jobs_of_another_kind():
    tune = drill_core.Tune(mu=[0.3], setpoints=[5.0, 9.0], refine=1, passes=1)
    batches = []

    def evaluate(jobs):
        batches.append(jobs)
        return [("line", "not a score")] * len(jobs)

    lines = []
    with pytest.raises(ValueError, match="evaluate: a score job's result is Line"):
        tune.run(evaluate, lines.append)
    # The linear design is printed, then its score is the first batch: one job.
    assert lines[0].startswith("linear design: 2 conditions")
    ((job,),) = batches
    assert job[0] == "score" and job[1][0] == "gain_scheduled"
    rig = drill_core.Tune([LAB, str(ROOT / "params" / "lab_rig_as_built.yaml")], setpoints=[10.472],
                          brake_forces=[0.5], kp=[1.0], ki=[0.0])
    with pytest.raises(ValueError, match="score is not a job of this tune"):
        rig.job(job)
