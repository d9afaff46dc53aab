"""The thesis's experimental programme on a live drill graph: the cases, and one function that
runs a case against the graph and leaves a bag with its `experiment.yaml` beside it.

- Table 3.2: five scenarios at 6 rad/s on the field set (`scenarios()`), timed like
  `drill_sim scenario`: the load lands 2 s after the start-up has settled (the bit within 2 %
  of the setpoint for 2 s), the metrics window opens 10 s after the last load step and lasts
  40 s.
- Table 4.4: the lab rig's speed sweep, 47-340 rpm, each with no brake, a sudden (solenoid)
  brake and a ramp (linear-actuator, "force") brake (`sweep_cases`).
- Section 4.12: the rig at 50/100/150 rpm with a 1 N brake load once the speed has settled,
  uncontrolled and controlled (`rig_cases`).

Tables 3.2 and 4.4 are the Rust core's (`drill_sim programme --format json`, read by
`definition`); what is here is how a case runs live. A case is run only through the graph's
public interface (setpoint, WOB command, brake service, parameters), so the same script drives
the rig.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from ..live.graph import CONTROLLER, PLANT, DrillGraph, Recorder
from .definition import brake_mode, scenario_table, sweep_defaults

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

# Section 4.12 (the batch programme has no counterpart: it is run on the graph only).
RIG_RPM = (50, 100, 150)
# The live graph's closed loop: the controller.mode the closed-loop scenarios set. drill_sim
# runs the params file's controller.mode (gain_scheduled in params/field.yaml) or --controller.
CLOSED_LOOP_CONTROLLER = "gain_scheduled"
# Recorded time after each sweep brake (ramp included) [s]. The live graph's own: a live case
# brakes once the speed has settled and records this long after, where drill_sim's batch case
# brakes at a fixed time and ends at a fixed duration.
SWEEP_WINDOW = 60.0


@dataclass
class Case:
    experiment: str  # scenario | sweep | rig
    name: str
    controller: str  # controller.mode
    setpoint: float  # rad/s
    controlled: bool
    rpm: float | None = None
    # brake: none | sudden | ramp, applied once the speed has settled
    brake_mode: str = "none"
    brake_force: float = 0.0
    ramp_time: float = 0.0
    # scenarios: the load plan of Table 3.2 (none | after_settling | two_steps) and its steps,
    # [{delay [s] after the start of the settled hold, fraction of the full WOB}]
    load_plan: str = "none"
    load_steps: list = field(default_factory=list)
    # seconds after the last disturbance before the window, and the window's length
    transient: float = 0.0
    window: float = 40.0
    wob_regulation: str | None = None
    description: str = ""
    extra_params: dict = field(default_factory=dict)


def scenarios() -> list[Case]:
    """Table 3.2's five scenarios, in its order, from `drill_sim programme`."""
    t = scenario_table()
    out = []
    for sc in t["cases"]:
        closed = sc["feedback"] == "closed_loop"
        out.append(Case(
            "scenario", sc["name"], CLOSED_LOOP_CONTROLLER if closed else "open_loop",
            float(t["setpoint"]), closed, load_plan=sc["load_plan"],
            load_steps=[{"delay": float(s["delay"]), "fraction": float(s["fraction"])}
                        for s in sc["load_steps"]],
            transient=float(t["transient"]), window=float(t["window"]),
            # drill_sim's open-loop scenarios run without WOB regulation; closed loop keeps
            # the graph's.
            wob_regulation=None if closed else "off", description=sc["description"]))
    return out


def scenario(name: str) -> Case:
    cases = scenarios()
    for c in cases:
        if c.name == name:
            return c
    raise KeyError(f"no scenario {name!r}; one of: {', '.join(c.name for c in cases)}")


def sweep_cases(rpms=None, brakes=None, force=None, ramp_time=None, window=SWEEP_WINDOW,
                controller=None) -> list[Case]:
    """Table 4.4: each speed with each brake, uncontrolled (the rig's open loop). Unset
    arguments are drill_sim's sweep defaults; a brake may be named by an alias (`ramped`)."""
    d = sweep_defaults()
    rpms = d["rpm"] if rpms is None else rpms
    brakes = [brake_mode(b) for b in (d["brakes"] if brakes is None else brakes)]
    force = float(d["brake_force"]) if force is None else force
    ramp_time = float(d["ramp_time"]) if ramp_time is None else ramp_time
    controller = d["controller"] if controller is None else controller
    out = []
    for rpm in rpms:
        for b in brakes:
            out.append(Case("sweep", f"sweep_{rpm:g}rpm_{b}", controller, rpm * RPM, False, rpm=rpm,
                            brake_mode=b, brake_force=force if b != "none" else 0.0,
                            ramp_time=ramp_time if b == "ramp" else 0.0, transient=0.0,
                            window=window,
                            description=f"{rpm:g} rpm, {'no' if b == 'none' else b} brake"))
    return out


def rig_cases(rpms=RIG_RPM, force=None, window=40.0,
              controller=CLOSED_LOOP_CONTROLLER) -> list[Case]:
    """Section 4.12: a 1 N sudden brake once the speed has settled, without and with control
    (the force defaults to the sweep's, which is section 4.12's)."""
    force = float(sweep_defaults()["brake_force"]) if force is None else force
    out = []
    for rpm in rpms:
        for controlled in (False, True):
            mode = controller if controlled else "open_loop"
            label = "controlled" if controlled else "uncontrolled"
            out.append(Case("rig", f"rig_{rpm:g}rpm_{label}", mode, rpm * RPM, controlled, rpm=rpm,
                            brake_mode="sudden", brake_force=force, transient=0.0, window=window,
                            description=f"{rpm:g} rpm, {force:g} N brake, {label} ({mode})"))
    return out


def run_case(g: DrillGraph, case: Case, out: Path, params_file: str | list[str] | None = None,
             settle_horizon: float | None = None) -> dict:
    """Runs `case` on the graph and records it into the bag directory `out`; returns (and
    writes as out/experiment.yaml) what happened, in the plant's clock. Settling is Table
    3.2's (band, hold and, unless `settle_horizon` is given, horizon)."""
    settling = scenario_table()["settling"]
    horizon = float(settling["horizon"]) if settle_horizon is None else settle_horizon
    ctrl = {"controller.mode": case.controller, **case.extra_params}
    if case.wob_regulation:
        ctrl["wob_regulation.mode"] = case.wob_regulation
    # Rest is reached in open loop (0 V for setpoint 0): it always gets there, whatever the
    # case's controller does at zero speed, and the case's loop then starts fresh from rest.
    g.set_params(CONTROLLER, {"controller.mode": "open_loop"})
    g.come_to_rest()
    g.set_params(CONTROLLER, ctrl)
    plant = g.get_params(PLANT)
    controller = g.get_params(CONTROLLER)
    wob_full = float(plant.get("bit_rock.weight_on_bit") or 0.0)
    events: list[dict] = []
    with Recorder(g, out):
        t0 = g.wait_for(1.0)  # a still baseline at the head of every bag
        g.set_speed(case.setpoint)
        events.append({"t": t0, "what": f"setpoint {case.setpoint:.4f} rad/s"})
        settled, t_settled = g.wait_settled(case.setpoint, band=float(settling["band"]),
                                            hold=float(settling["hold"]), horizon=horizon)
        events.append({"t": t_settled, "what": "settled" if settled else "not settled (horizon)"})
        t_last = t_settled
        brake = {"mode": case.brake_mode, "force": case.brake_force, "ramp_time": case.ramp_time,
                 "applied_at": None}
        load = None
        if case.load_steps:
            # Table 3.2 times the load from the start of the settled hold (the graph reports
            # when the hold was confirmed); a start-up that never settled, from the horizon.
            t_hold = t_settled - float(settling["hold"]) if settled else t_settled
            load = {"weight_on_bit": wob_full, "steps": []}
            for step in case.load_steps:
                g.wait_until(t_hold + step["delay"])
                wob = wob_full * step["fraction"]
                g.set_wob(wob)
                load["steps"].append({"t": g.state.t, "weight_on_bit": wob})
                events.append({"t": g.state.t, "what": f"WOB {wob:g} N"})
                t_last = g.state.t
            load["applied_at"] = load["steps"][0]["t"]
        if case.brake_mode != "none":
            # The brake service's modes are the sweep's: sudden, ramp.
            msg = g.brake(case.brake_mode, case.brake_force, case.ramp_time)
            # The plant says when it applied the command; the reply reaches us a little later.
            m = re.search(r"at t = ([-+0-9.eE]+) s", msg)
            brake["applied_at"] = float(m.group(1)) if m else g.state.t
            events.append({"t": g.state.t, "what": f"brake: {msg}"})
            t_last = g.state.t + case.ramp_time
        # Undisturbed start-ups are judged from settling on, as `drill_sim scenario` does.
        disturbed = bool(case.load_steps) or case.brake_mode != "none"
        w0 = t_last + case.transient if disturbed else t_settled
        g.wait_until(w0 + case.window)
        t_end = g.state.t
        if case.brake_mode != "none":
            g.brake("release")
    record = {
        **{k: v for k, v in asdict(case).items()
           if k not in ("extra_params", "brake_mode", "brake_force", "ramp_time")},
        "params_file": params_field(params_file),
        "settled": settled,
        "settled_at": t_settled,
        "brake": brake,
        "load": load,
        "window": [w0, min(w0 + case.window, t_end)],
        "events": events,
        "plant_parameters": dict(sorted(plant.items())),
        "controller_parameters": dict(sorted(controller.items())),
    }
    write_experiment(out, record)
    return record


def params_field(params_file: str | list[str] | None) -> str | list[str] | None:
    """experiment.yaml's `params_file`: one file as a string; several, applied in order, as a
    list."""
    if isinstance(params_file, list) and len(params_file) == 1:
        return params_file[0]
    return params_file or None


def write_experiment(out: Path, record: dict) -> None:
    """Writes `record` as out/experiment.yaml, the bag's account of its run."""
    (out / "experiment.yaml").write_text(
        "# Written by drill_experiments after the run; times are the plant's clock [s].\n"
        + yaml.safe_dump(record, sort_keys=False))
