"""The thesis's programme has one source: the Rust core, printed by `drill_sim programme
--format json`, which the live experiment scripts and the bag analysis read or agree with."""

from __future__ import annotations

import json
import subprocess

import pytest

from drill_experiments.analysis import bagdata
from drill_experiments.programme import definition
from drill_experiments.programme.thesis_values import TABLE_4_6_PEAK_HZ


def drill_sim_json() -> dict:
    r = subprocess.run(["drill_sim", "programme", "--format", "json"], capture_output=True,
                       text=True, check=True)
    return json.loads(r.stdout)


def scenario_names_listed() -> list[str]:
    r = subprocess.run(["drill_sim", "scenario", "--list"], capture_output=True, text=True,
                       check=True)
    return [line.split()[0] for line in r.stdout.splitlines() if line.strip()]


def test_the_json_is_table_3_2_and_table_4_4():
    doc = drill_sim_json()
    sc = doc["scenarios"]
    names = [c["name"] for c in sc["cases"]]
    assert names == scenario_names_listed()[:-1] and scenario_names_listed()[-1] == "all"
    assert sc["setpoint"] == 6 and sc["settling"] == {"band": 0.02, "hold": 2, "horizon": 60}
    steps = {c["name"]: [(s["delay"], s["fraction"]) for s in c["load_steps"]]
             for c in sc["cases"]}
    assert steps["closed_loop_load_2s_20s"] == [(sc["load_delay"], 0.5),
                                                (sc["second_step_delay"], 1)]
    assert steps["open_loop_load_2s"] == [(2, 1)] and steps["open_loop_startup"] == []
    assert {c["feedback"] for c in sc["cases"]} == {"open_loop", "closed_loop"}
    sw = doc["sweep"]
    assert sw["brakes"] == ["none", "sudden", "ramp"] and sw["brake_aliases"] == {"ramped": "ramp"}
    assert (sw["brake_force"], sw["brake_at"], sw["ramp_time"]) == (1, 10, 7)


def test_the_sweep_defaults_are_drill_sim_sweeps_own():
    """The JSON's sweep defaults are those `drill_sim sweep --help` shows for its flags."""
    sw = drill_sim_json()["sweep"]
    help_text = subprocess.run(["drill_sim", "sweep", "--help"], capture_output=True, text=True,
                               check=True).stdout
    flags = {"--rpm": ",".join(f"{r:g}" for r in sw["rpm"]), "--brake-force": sw["brake_force"],
             "--brake-at": sw["brake_at"], "--ramp-time": sw["ramp_time"],
             "--duration": sw["duration"], "--window-from": sw["window_from"],
             "--sample-rate": sw["sample_rate"], "--controller": sw["controller"]}
    for flag, value in flags.items():
        line = next(l for l in help_text.splitlines() if l.strip().startswith(flag + " "))
        assert f"[default: {value}]" in line, line


def test_python_reads_the_programme_and_agrees_with_the_analysis():
    doc = definition.programme()
    assert doc == drill_sim_json()
    # The analysis's brake modes and Table 4.6's rows are the sweep's.
    assert tuple(doc["sweep"]["brakes"]) == bagdata.BRAKE_MODES
    assert sorted(TABLE_4_6_PEAK_HZ) == sorted(int(r) for r in doc["sweep"]["rpm"])
    for row in TABLE_4_6_PEAK_HZ.values():
        assert tuple(row) == bagdata.BRAKE_MODES
    assert definition.brake_mode("ramped") == "ramp" and definition.brake_mode("ramp") == "ramp"
    with pytest.raises(KeyError):
        definition.brake_mode("slam")


def test_a_missing_drill_sim_is_named(monkeypatch, tmp_path):
    definition.programme.cache_clear()
    monkeypatch.setenv("DRILL_SIM", str(tmp_path / "no_such_drill_sim"))
    try:
        with pytest.raises(definition.ProgrammeError, match="no_such_drill_sim"):
            definition.programme()
    finally:
        definition.programme.cache_clear()


def test_old_bags_ramped_brake_reads_as_ramp(tmp_path):
    (tmp_path / "experiment.yaml").write_text(
        "experiment: sweep\nname: sweep_47rpm_ramped\nrpm: 47\n"
        "brake: {mode: ramped, force: 1.0, ramp_time: 7.0, applied_at: 20.0}\n")
    assert bagdata.read_experiment(tmp_path).brake_mode == "ramp"


# --- the live programme (needs drill_msgs: `source env.sh`, as `make test` does) ---------------

def live_programme():
    try:
        from drill_experiments.programme import experiments, speed_sweep
    except ImportError as e:
        pytest.skip(f"the live programme needs `source env.sh` ({e})")
    return experiments, speed_sweep


def test_live_scenarios_are_drill_sims_table():
    experiments, _ = live_programme()
    table = drill_sim_json()["scenarios"]
    cases = experiments.scenarios()
    assert [c.name for c in cases] == [c["name"] for c in table["cases"]]
    for c, row in zip(cases, table["cases"]):
        assert c.setpoint == table["setpoint"] and c.description == row["description"]
        assert c.load_plan == row["load_plan"] and c.load_steps == row["load_steps"]
        assert (c.transient, c.window) == (table["transient"], table["window"])
        closed = row["feedback"] == "closed_loop"
        assert c.controlled == closed
        assert (c.controller, c.wob_regulation) == (("gain_scheduled", None) if closed
                                                    else ("open_loop", "off"))
    with pytest.raises(KeyError, match="one of: open_loop_load_2s"):
        experiments.scenario("nope")


def test_live_sweep_names_the_ramp_brake_ramp_and_accepts_ramped():
    experiments, speed_sweep = live_programme()
    sw = drill_sim_json()["sweep"]
    cases = experiments.sweep_cases()
    assert [(c.rpm, c.brake_mode) for c in cases] == [(r, b) for r in sw["rpm"]
                                                       for b in sw["brakes"]]
    ramp = [c for c in cases if c.brake_mode == "ramp"]
    assert ramp and all(c.ramp_time == sw["ramp_time"] and c.brake_force == sw["brake_force"]
                        and c.name.endswith("rpm_ramp") for c in ramp)
    old = experiments.sweep_cases(rpms=[47], brakes=["ramped"])
    assert [(c.name, c.brake_mode) for c in old] == [("sweep_47rpm_ramp", "ramp")]
    assert speed_sweep.parser().parse_args([]).brakes == "none,sudden,ramp"
    with pytest.raises(SystemExit) as e:
        speed_sweep.main(["--brakes", "none,slam"])
    assert e.value.code == 2


class FakeGraph:
    """The graph's interface as run_case uses it, on a clock that jumps to each wait's end."""

    def __init__(self, hold_confirmed_at: float):
        self.state = type("S", (), {"t": 0.0})()
        self.confirmed = hold_confirmed_at
        self.wob: list[tuple[float, float]] = []

    def set_params(self, node, values): pass
    def come_to_rest(self): pass
    def get_params(self, node, names=None):
        return {"bit_rock.weight_on_bit": 1000.0}
    def wait_for(self, dt):
        self.state.t += dt
        return self.state.t
    def set_speed(self, w): pass
    def wait_settled(self, setpoint, band, hold, horizon):
        assert (band, hold, horizon) == (0.02, 2, 60)
        self.state.t = self.confirmed
        return True, self.confirmed
    def wait_until(self, t):
        self.state.t = max(self.state.t, t)
    def set_wob(self, w):
        self.wob.append((self.state.t, w))


def test_live_two_step_load_lands_when_drill_sims_does(tmp_path, monkeypatch):
    """drill_sim times the steps from the start of the settled hold (2 s before the graph
    confirms it): half the WOB at +2 s, the full WOB at +20 s, window 10 s after for 40 s."""
    experiments, _ = live_programme()
    import contextlib
    monkeypatch.setattr(experiments, "Recorder", lambda g, out: contextlib.nullcontext())
    g = FakeGraph(hold_confirmed_at=6.0)
    tmp_path.joinpath("bag").mkdir()
    r = experiments.run_case(g, experiments.scenario("closed_loop_load_2s_20s"), tmp_path / "bag")
    assert g.wob == [(6.0, 500.0), (24.0, 1000.0)]
    assert r["window"] == [34.0, 74.0] and r["load"]["applied_at"] == 6.0
