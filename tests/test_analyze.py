"""analyze: spectra, thesis tables, report and plots from small synthetic bags.

The bags are written with rosbags' writer (rosbag2 version 9, MCAP, definitions embedded) in the
layout our recorder uses, with known sinusoids in the bit speed, so every number analyze
reports has a value to be checked against.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drill_experiments.analysis import analyze
from drill_experiments.analysis.bag_analysis import analyze_bag, rig_pairs, table_4_6
from drill_experiments.analysis.bagdata import find_bags, read_bag
from drill_experiments.analysis.oscillation import percent_change
from drill_experiments.live.topics import (JOINT_STATES, SPEED_SETPOINT, STRING_TORSION,
                                          TORQUE_ON_BIT)
from drill_experiments.programme.thesis_values import TABLE_4_6_PEAK_HZ

ROOT = Path(__file__).resolve().parent.parent

MSG_DIR = ROOT / "drill_msgs" / "msg"
WALL0 = 1_700_000_000  # [s] a wall-clock start for log times, unrelated to the stamps


def typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for msg in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(msg.read_text(), f"drill_msgs/msg/{msg.stem}"))
    ts.register(types)  # at once, so one drill_msgs type may use another
    return ts


def write_bag(bag: Path, t: np.ndarray, omega_bit: np.ndarray, *, omega_top=None,
              string_torque=None, motor_torque=None, bit_torque=None,
              experiment: dict | None = None) -> Path:
    """A bag like the recorder's: /joint_states, /drill/string_torsion, /drill/torque_on_bit
    and /drill/speed_setpoint, stamps = t, log times = t on a wall clock."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    ts = typestore()
    T = ts.types
    omega_top = np.full_like(t, float(np.mean(omega_bit))) if omega_top is None else omega_top
    string_torque = -0.05 * np.ones_like(t) if string_torque is None else string_torque
    motor_torque = np.full_like(t, 0.06) if motor_torque is None else motor_torque
    bit_torque = np.full_like(t, 0.05) if bit_torque is None else bit_torque
    setpoint = float((experiment or {}).get("setpoint") or np.mean(omega_top))
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        js = w.add_connection(JOINT_STATES, "sensor_msgs/msg/JointState", typestore=ts)
        tor = w.add_connection(STRING_TORSION, "drill_msgs/msg/StringTorsion", typestore=ts)
        tob = w.add_connection(TORQUE_ON_BIT, "drill_msgs/msg/TorqueOnBit", typestore=ts)
        sp = w.add_connection(SPEED_SETPOINT, "std_msgs/msg/Float64", typestore=ts)
        theta_top = theta_bit = 0.0
        for i, ti in enumerate(t):
            sec = int(math.floor(ti))
            header = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((ti - sec) * 1e9))),
                frame_id="")
            log = int((WALL0 + ti) * 1e9)
            dt = t[i] - t[i - 1] if i else 0.0
            theta_top += omega_top[i] * dt
            theta_bit += omega_bit[i] * dt
            msg = T["sensor_msgs/msg/JointState"](
                header=header, name=["top_drive_joint", "bit_joint"],
                position=np.array([theta_top, theta_bit]),
                velocity=np.array([omega_top[i], omega_bit[i]]),
                effort=np.array([motor_torque[i], bit_torque[i]]))
            w.write(js, log, ts.serialize_cdr(msg, msg.__msgtype__))
            m = T["drill_msgs/msg/StringTorsion"](header=header, twist_angle=string_torque[i] / 26.32,
                                                  string_torque=string_torque[i])
            w.write(tor, log, ts.serialize_cdr(m, m.__msgtype__))
            m = T["drill_msgs/msg/TorqueOnBit"](header=header, torque_on_bit=bit_torque[i],
                                                weight_on_bit=0.0,
                                                friction_coefficient=0.0, bit_speed=omega_bit[i],
                                                brake_command=0.0, brake_force=0.0)
            w.write(tob, log, ts.serialize_cdr(m, m.__msgtype__))
            if i % 10 == 0:
                m = T["std_msgs/msg/Float64"](data=setpoint)
                w.write(sp, log, ts.serialize_cdr(m, m.__msgtype__))
    if experiment is not None:
        from ruamel.yaml import YAML
        with (bag / "experiment.yaml").open("w") as f:
            YAML(typ="safe", pure=True).dump(experiment, f)
    return bag


def sine_bag(bag: Path, *, f: float, amp: float, mean: float = 6.0, fs: float = 100.0,
             duration: float = 90.0, experiment: dict | None = None, **kw) -> Path:
    t = np.arange(int(round(duration * fs))) / fs
    return write_bag(bag, t, mean + amp * np.sin(2 * np.pi * f * t), experiment=experiment, **kw)


def exp(kind: str, name: str, **extra) -> dict:
    doc = {"experiment": kind, "name": name, "params_file": "params/lab_rig.yaml",
           "controller": "open_loop", "controlled": False, "setpoint": 6.0,
           "brake": {"mode": "sudden", "force": 1.0, "ramp_time": 0.0, "applied_at": 20.0},
           "window": [25.0, 85.0]}
    doc.update(extra)
    return doc


# --- spectra and amplitude of a known sinusoid ------------------------------------------------

def test_peaks_and_amplitude_of_a_known_sinusoid(tmp_path: Path):
    bag = sine_bag(tmp_path / "sine", f=0.7, amp=2.0, experiment=exp("sweep", "sine", rpm=100))
    r = analyze_bag(read_bag(bag))
    assert r.fs == pytest.approx(100.0, rel=1e-6)  # from the stamps
    assert r.window == (25.0, 85.0)
    th, we = r.spectra["bit_speed"]["thesis"], r.spectra["bit_speed"]["welch"]
    assert th.fs == 30.0 and th.resolution == pytest.approx(1 / 60, rel=0.01)
    assert we.resolution == pytest.approx(0.05, rel=0.01) and we.segments >= 3
    assert abs(r.peaks["bit_speed"]["thesis"].frequency - 0.7) <= th.resolution
    assert abs(r.peaks["bit_speed"]["welch"].frequency - 0.7) <= we.resolution
    assert r.peaks["bit_speed"]["thesis"].amplitude == pytest.approx(2.0, rel=0.03)
    assert r.welch_line_amplitude == pytest.approx(2.0, rel=0.03)
    assert r.bit.amplitude == pytest.approx(2.0, rel=0.01)  # half peak-to-peak
    assert r.bit.mean == pytest.approx(6.0, abs=0.01)
    assert r.bit.cycle_frequency == pytest.approx(0.7, rel=0.01)
    # The mean is removed: DC must not dominate.
    assert th.amplitude[0] < 1e-6


def test_thesis_method_aliases_the_22_hz_mode_and_welch_does_not(tmp_path: Path):
    # 1 kHz recording; 22.17 Hz is the rig's torsional mode, above the 15 Hz Nyquist of 30 Hz.
    fs = 1000.0
    t = np.arange(int(60 * fs)) / fs + 20.0
    w = 10.0 + 0.5 * np.sin(2 * np.pi * 22.17 * t)
    bag = write_bag(tmp_path / "mode", t, w, experiment=exp("sweep", "mode", rpm=100,
                                                          window=[21.0, 79.0]))
    r = analyze_bag(read_bag(bag))
    assert r.fs == pytest.approx(1000.0, rel=1e-6)
    th = r.peaks["bit_speed"]["thesis"].frequency
    assert abs(th - (30.0 - 22.17)) <= r.spectra["bit_speed"]["thesis"].resolution
    assert abs(r.peaks["bit_speed"]["welch"].frequency - 22.17) <= 0.05
    assert r.bit.cycle_frequency == pytest.approx(22.17, rel=0.01)


# --- Table 4.6 and the rig comparison ---------------------------------------------------------

def test_table_4_6_places_each_sweep_bag_in_its_cell(tmp_path: Path):
    # Older bags' experiment.yaml names the ramp brake "ramped": it is read as "ramp".
    specs = [(100, "none", 2.0), (100, "sudden", 2.5), (215, "ramped", 3.0)]
    canonical = {"none": "none", "sudden": "sudden", "ramped": "ramp"}
    results = []
    for rpm, mode, f in specs:
        e = exp("sweep", f"sweep_{rpm}_{mode}", rpm=rpm,
                brake={"mode": mode, "force": 1.0, "ramp_time": 7.0, "applied_at": 20.0})
        results.append(analyze_bag(read_bag(sine_bag(tmp_path / e["name"], f=f, amp=1.0,
                                                     experiment=e))))
    rows = table_4_6(results)
    assert [r.rpm for r in rows] == [47, 100, 170, 216, 260, 340]
    assert rows[1].rotary_hz == pytest.approx(100 / 60)
    by = {r.rpm: r for r in rows}
    assert [r.bag.experiment.brake_mode for r in results] == ["none", "sudden", "ramp"]
    for rpm, mode, f in specs:
        row = 216 if rpm == 215 else rpm  # Table 4.4's 215 rpm is Table 4.6's 216 row
        cell = by[row].cells[canonical[mode]]
        assert cell.published == TABLE_4_6_PEAK_HZ[row][canonical[mode]]
        assert len(cell.thesis_method) == len(cell.welch) == 1
        assert abs(cell.thesis_method[0] - f) <= 1 / 60 and abs(cell.welch[0] - f) <= 0.05
    assert by[100].cells["ramp"].welch == [] and by[47].cells["none"].bags == []
    assert by[100].cells["sudden"].published == 3.88


def test_rig_percent_change_of_a_known_pair(tmp_path: Path):
    # Built to the thesis's 100 rpm numbers: 0.212 Hz, 6.58 rad/s, then -40 % and -58 %.
    e = dict(setpoint=10.472, rpm=100, controller="open_loop")
    unc = sine_bag(tmp_path / "unc", f=0.212, amp=6.58, mean=10.472,
                   experiment=exp("rig", "rig_100_unc", controlled=False, **e))
    ctl = sine_bag(tmp_path / "ctl", f=0.212 * 0.60, amp=6.58 * 0.42, mean=10.472,
                   experiment=exp("rig", "rig_100_ctl", **{**e, "controlled": True,
                                                          "controller": "gain_scheduled"}))
    pairs = rig_pairs([analyze_bag(read_bag(b)) for b in (unc, ctl)])
    assert len(pairs) == 1 and pairs[0].rpm == 100
    p = pairs[0]
    assert p.uncontrolled.name == "rig_100_unc" and p.controlled.name == "rig_100_ctl"
    assert p.frequency(p.uncontrolled) == pytest.approx(0.212, rel=0.01)
    assert p.amplitude(p.uncontrolled) == pytest.approx(6.58, rel=0.01)
    assert p.frequency_change_pct == pytest.approx(-40.0, abs=1.0)
    assert p.amplitude_change_pct == pytest.approx(-58.0, abs=1.0)
    assert p.published_change_pct == (-40.0, -58.0)
    assert percent_change(10.0, 6.0) == pytest.approx(-40.0)
    assert percent_change(4.0, 5.0) == pytest.approx(25.0)


# --- the CLI: report, plots, and damaged bags -------------------------------------------------

def make_run(run: Path) -> None:
    """A run directory with every kind of experiment, plus one bag per kind of damage."""
    for rpm, f in ((47, 1.1), (100, 2.2)):
        for mode in ("none", "sudden", "ramp"):
            e = exp("sweep", f"sweep_{rpm}rpm_{mode}", rpm=rpm,
                    brake={"mode": mode, "force": 1.0, "ramp_time": 7.0, "applied_at": 20.0})
            sine_bag(run / e["name"], f=f, amp=0.5, experiment=e, duration=50.0)
    for ctl, f, a in ((False, 0.212, 6.58), (True, 0.13, 2.8)):
        name = f"rig_100rpm_{'controlled' if ctl else 'uncontrolled'}"
        sine_bag(run / name, f=f, amp=a, mean=10.472,
                 experiment=exp("rig", name, rpm=100, setpoint=10.472, controlled=ctl))
    t = np.arange(9000) / 100.0
    bit = 6.0 + 5.0 * np.sin(2 * np.pi * 0.2 * t)
    write_bag(run / "scenario_open_loop_load", t, bit, omega_top=np.full_like(t, 6.0),
              string_torque=-(1000.0 + 500.0 * np.sin(2 * np.pi * 0.2 * t)),
              experiment={"experiment": "scenario", "name": "open_loop_load",
                          "params_file": "params/field.yaml", "controller": "open_loop",
                          "setpoint": 6.0, "brake": {"mode": "none"},
                          "load": {"weight_on_bit": 97347.0, "applied_at": 10.0},
                          "window": [20.0, 85.0]})


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drill_experiments.analysis.analyze", *args],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("bags") / "run1"
    make_run(run)
    return run


def test_report_and_plots_for_a_run_directory(run_dir: Path, tmp_path: Path):
    out = tmp_path / "out"
    r = run_cli(str(run_dir), "--out", str(out))
    assert r.returncode == 0, r.stderr
    report = out / "report.md"
    assert r.stdout.strip().splitlines()[-1] == str(report)
    text = report.read_text()
    assert "Table 4.6" in text and "Differences from the thesis" in text
    # Our peaks and the thesis's side by side in the 100 rpm row (ours: 2.2 Hz injected).
    row = next(line for line in text.splitlines() if line.startswith("| 100 |"))
    assert "2.74" in row and "3.88" in row and "3.97" in row and "2.2" in row
    # Rig: the thesis's numbers and our change.
    assert "0.212" in text and "6.58" in text and "-40" in text
    figures = [line.split("](", 1)[1].split(")", 1)[0] for line in text.splitlines()
               if line.startswith("![")]
    assert len(figures) >= 5
    for rel in figures:
        png = out / rel
        assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000, rel
    assert (out / "figures" / "peaks_vs_rpm.png").exists()
    assert any("sweep_spectra_100rpm" in f for f in figures) and any("rig_100" in f for f in figures)


def test_rig_prediction_section_takes_in_make_rigs_tables_and_figure(run_dir: Path, tmp_path: Path):
    """--rig-prediction DIR puts rig_targets' tables.md into the report under its own heading,
    its headings one level down, and the figure it links copied beside the report's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pred = tmp_path / "rig"
    pred.mkdir()
    plt.imsave(pred / "section_4_12.png", np.zeros((4, 4)))
    (pred / "tables.md").write_text("## Uncontrolled\n\n| rpm | amplitude |\n|---|---|\n| 100 | 0.024 |\n\n"
                                    "![the runs](section_4_12.png)\n")
    out = tmp_path / "out"
    r = run_cli(str(run_dir / "rig_100rpm_uncontrolled"), "--out", str(out), "--no-plots",
                "--rig-prediction", str(pred))
    assert r.returncode == 0, r.stderr
    text = (out / "report.md").read_text()
    section = text[text.index(analyze.RIG_PREDICTION_TITLE):]
    assert "### Uncontrolled" in section and "| 100 | 0.024 |" in section
    assert "](figures/rig_as_built_section_4_12.png)" in section
    assert (out / "figures" / "rig_as_built_section_4_12.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("broken", ["no_tables", "missing_figure"])
def test_a_rig_prediction_without_its_files_is_refused_and_names_them(run_dir: Path, tmp_path: Path,
                                                                     broken: str):
    pred = tmp_path / "rig"
    pred.mkdir()
    if broken == "missing_figure":
        (pred / "tables.md").write_text("## Uncontrolled\n\n![the runs](section_4_12.png)\n")
    out = tmp_path / "out"
    r = run_cli(str(run_dir / "rig_100rpm_uncontrolled"), "--out", str(out), "--no-plots",
                "--rig-prediction", str(pred))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert ("no tables.md" if broken == "no_tables" else "section_4_12.png") in r.stderr, r.stderr
    assert not (out / "report.md").exists()


def test_default_out_is_the_run_directory(run_dir: Path, tmp_path: Path):
    # Only a few bags, and --no-plots, so this stays quick.
    import shutil
    run = tmp_path / "copy"
    for name in ("rig_100rpm_uncontrolled", "rig_100rpm_controlled"):
        shutil.copytree(run_dir / name, run / name)
    r = run_cli(str(run / "rig_100rpm_uncontrolled"), str(run / "rig_100rpm_controlled"),
                "--no-plots")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == str(run / "report.md")
    assert not (run / "figures").exists()


def test_damaged_bags_give_one_line_errors_and_the_others_are_analysed(run_dir: Path,
                                                                       tmp_path: Path):
    import shutil
    run = tmp_path / "damaged"
    shutil.copytree(run_dir / "rig_100rpm_uncontrolled", run / "good")
    # metadata.yaml cut short, as by a full disk.
    shutil.copytree(run_dir / "rig_100rpm_controlled", run / "truncated_meta")
    meta = run / "truncated_meta" / "metadata.yaml"
    meta.write_text(meta.read_text()[:40])
    # A valid metadata.yaml but the MCAP file overwritten with junk.
    shutil.copytree(run_dir / "rig_100rpm_controlled", run / "junk_mcap")
    for f in (run / "junk_mcap").glob("*.mcap"):
        f.write_bytes(b"\x00" * 4096)
    # A killed recorder: no metadata.yaml, the MCAP file cut in its data (no footer/summary).
    shutil.copytree(run_dir / "scenario_open_loop_load", run / "killed")
    (run / "killed" / "metadata.yaml").unlink()
    mcap = next((run / "killed").glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(len(data) * 0.8)])

    r = run_cli(str(run), "--out", str(tmp_path / "out"), "--no-plots")
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    errors = [line for line in r.stderr.splitlines() if "error" in line]
    assert len(errors) == 2, r.stderr
    assert any(str(run / "truncated_meta") in e and "metadata.yaml" in e for e in errors)
    assert any(str(run / "junk_mcap") in e for e in errors)
    report = tmp_path / "out" / "report.md"
    assert r.stdout.strip().splitlines()[-1] == str(report)
    text = report.read_text()
    assert "good" in text and "open_loop_load" in text  # the killed bag is read up to its cut
    assert "truncated_meta" in text  # listed among the bags that could not be read


@pytest.mark.parametrize("keep_metadata", [False, True])
def test_killed_bag_is_read_up_to_its_cut(run_dir: Path, tmp_path: Path, keep_metadata: bool):
    import shutil
    bag = tmp_path / "killed"
    shutil.copytree(run_dir / "scenario_open_loop_load", bag)
    if not keep_metadata:  # what our recorder leaves when killed
        (bag / "metadata.yaml").unlink()
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(len(data) * 0.8)])
    b = read_bag(bag)
    assert 1000 < len(b.joints["t"]) < 9000
    assert np.all(np.diff(b.joints["t"]) > 0)
    assert b.joints["omega_bit"][100] == pytest.approx(6.0 + 5.0 * np.sin(2 * np.pi * 0.2 * 1.0))
    note = "rosbags refused" if keep_metadata else "no metadata.yaml"
    assert any(note in n for n in b.notes), b.notes


def test_daq_samples_are_every_nth_sample_or_the_signal_at_the_ticks():
    from drill_experiments.analysis.spectra import daq_samples
    t = np.arange(3000) / 300.0
    x = np.sin(2 * np.pi * 22.17 * t)
    td, xd = daq_samples(t, x, 30.0)
    assert np.array_equal(td, t[::10]) and np.array_equal(xd, x[::10])
    # 100 Hz is no multiple of 30 Hz: the values at the ticks are the signal's, 22 Hz included.
    t = np.arange(3000) / 100.0
    td, xd = daq_samples(t, np.sin(2 * np.pi * 22.17 * t), 30.0)
    assert np.allclose(np.diff(td), 1 / 30.0)
    inner = slice(30, -30)  # the interpolating filter's start and end transients
    assert np.max(np.abs(xd[inner] - np.sin(2 * np.pi * 22.17 * td[inner]))) < 0.01


def test_scenario_metrics_of_a_known_signal(run_dir: Path):
    from drill_experiments.analysis.bag_analysis import scenario_metrics
    r = analyze_bag(read_bag(run_dir / "scenario_open_loop_load"))
    m = scenario_metrics(r)
    assert m["bit_max"] == pytest.approx(11.0, abs=0.01) and m["bit_min"] == pytest.approx(1.0, abs=0.01)
    assert m["severity"] == pytest.approx(10.0 / 12.0, rel=0.01)
    assert m["bit_peak_over_motor"] == pytest.approx(11.0 / 6.0, rel=0.01)
    assert m["torsion_over_steady"] == pytest.approx(1.5, rel=0.01)
    assert m["cycle_frequency_hz"] == pytest.approx(0.2, rel=0.01)
    assert m["backward_rad_s"] == 0.0  # never below zero


def test_find_bags_and_help(run_dir: Path):
    bags = find_bags([run_dir])
    assert len(bags) == 9 and all((b / "metadata.yaml").exists() for b in bags)
    assert find_bags([run_dir / "rig_100rpm_controlled"]) == [run_dir / "rig_100rpm_controlled"]
    r = run_cli("--help")
    assert r.returncode == 0 and "Welch" in r.stdout and "30 Hz" in r.stdout
    r = run_cli(str(run_dir / "nonexistent"))
    assert r.returncode == 1 and "nonexistent" in r.stderr and "Traceback" not in r.stderr
    assert callable(analyze.main)


def test_a_bag_of_several_params_files_takes_the_mode_of_them_all(tmp_path):
    """experiment.yaml names the files the graph was started with, in order: the rig as built's
    11.06 Hz mode is that of lab_rig.yaml with lab_rig_as_built.yaml over it (GJ/L), not
    lab_rig.yaml's 22.17 Hz; a params_file that is neither a name nor a list is refused."""
    from drill_experiments.analysis.bag_analysis import params_torsional_mode
    from drill_experiments.analysis.bagdata import BagError, read_experiment
    bag = tmp_path / "rig_100rpm"
    bag.mkdir()
    files = ["params/lab_rig.yaml", "params/lab_rig_as_built.yaml"]
    (bag / "experiment.yaml").write_text(f"experiment: rig\nparams_file: [{files[0]}, {files[1]}]\n")
    e = read_experiment(bag)
    assert e.params_files == tuple(files) and e.params_file == " + ".join(files)
    hz, where = params_torsional_mode(e.params_files, bag)
    assert abs(hz - 11.0588) < 1e-3, hz
    assert abs(params_torsional_mode(files[:1], bag)[0] - 22.17) < 0.01
    assert params_torsional_mode([files[0], "params/missing.yaml"], bag) is None
    (bag / "experiment.yaml").write_text("experiment: rig\nparams_file: {a: 1}\n")
    with pytest.raises(BagError, match="params_file must be"):
        read_experiment(bag)
