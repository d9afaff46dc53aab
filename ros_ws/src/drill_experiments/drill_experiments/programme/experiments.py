"""The thesis's experimental programme as data, and one function that runs a case against a
live drill graph and leaves a bag with its `experiment.yaml` beside it.

- Table 3.2: five scenarios at 6 rad/s on the field set (`SCENARIOS`), timed like
  `drill_sim scenario`: the load lands 2 s after the start-up has settled (the bit within 2 %
  of the setpoint for 2 s), the metrics window opens 10 s after the last load step and lasts
  40 s.
- Table 4.4: the lab rig's speed sweep, 47-340 rpm, each with no brake, a sudden (solenoid)
  brake and a ramped (linear-actuator) brake (`sweep_cases`).
- Section 4.12: the rig at 50/100/150 rpm with a 1 N brake load once the speed has settled,
  uncontrolled and controlled (`rig_cases`).

A case is run only through the graph's public interface (setpoint, WOB command, brake service,
parameters), so the same script drives the rig.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from ..live.graph import CONTROLLER, PLANT, DrillGraph, Recorder

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

# Table 4.4 of the thesis (the 215/216 rpm row is taken as 216, as in Table 4.6).
SWEEP_RPM = (47, 100, 170, 216, 260, 340)
# Section 4.12.
RIG_RPM = (50, 100, 150)
# The brake load of section 4.12 [N]; used for the sweep too, whose force the thesis does not
# state for the rig (the multibody model's 70 N of Table 3.5 is far beyond the rig's 116 mN m
# motor: 1 N through the pads is about its full torque).
BRAKE_FORCE = 1.0
# Table 3.5: the ramped brake rises over 7 s (STEP(time, 0, 0, 7, 10)), the sudden one over 1 s;
# the service's sudden mode is a step, the solenoid's sub-second closing.
RAMP_TIME = 7.0


@dataclass
class Case:
    experiment: str  # scenario | sweep | rig
    name: str
    controller: str  # controller.mode
    setpoint: float  # rad/s
    controlled: bool
    rpm: float | None = None
    # brake: none | sudden | ramped, applied once the speed has settled
    brake_mode: str = "none"
    brake_force: float = 0.0
    ramp_time: float = 0.0
    # scenarios: the load plan of Table 3.2 (none | after_settling | two_steps)
    load_plan: str = "none"
    # seconds after the last disturbance before the window, and the window's length
    transient: float = 10.0
    window: float = 40.0
    wob_regulation: str | None = None
    description: str = ""
    extra_params: dict = field(default_factory=dict)


SCENARIOS = [
    Case("scenario", "open_loop_load_2s", "open_loop", 6.0, False, load_plan="after_settling",
         wob_regulation="off",
         description="open loop; load (WOB) applied 2 s after the start-up has settled"),
    Case("scenario", "open_loop_startup", "open_loop", 6.0, False, wob_regulation="off",
         description="open loop; start-up 0 -> setpoint, no load"),
    Case("scenario", "closed_loop_startup", "gain_scheduled", 6.0, True,
         description="closed loop; start-up 0 -> setpoint, no load"),
    Case("scenario", "closed_loop_load_2s", "gain_scheduled", 6.0, True, load_plan="after_settling",
         description="closed loop; load (WOB) applied 2 s after the start-up has settled"),
    Case("scenario", "closed_loop_load_2s_20s", "gain_scheduled", 6.0, True, load_plan="two_steps",
         description="closed loop; half the WOB 2 s after settling, the full WOB 20 s after"),
]


def scenario(name: str) -> Case:
    for c in SCENARIOS:
        if c.name == name:
            return c
    raise KeyError(f"no scenario {name!r}; one of: {', '.join(c.name for c in SCENARIOS)}")


def sweep_cases(rpms=SWEEP_RPM, brakes=("none", "sudden", "ramped"), force=BRAKE_FORCE,
                ramp_time=RAMP_TIME, window=60.0, controller="open_loop") -> list[Case]:
    """Table 4.4: each speed with each brake, uncontrolled (the rig's open loop)."""
    out = []
    for rpm in rpms:
        for b in brakes:
            out.append(Case("sweep", f"sweep_{rpm:g}rpm_{b}", controller, rpm * RPM, False, rpm=rpm,
                            brake_mode=b, brake_force=force if b != "none" else 0.0,
                            ramp_time=ramp_time if b == "ramped" else 0.0, transient=0.0,
                            window=window,
                            description=f"{rpm:g} rpm, {'no' if b == 'none' else b} brake"))
    return out


def rig_cases(rpms=RIG_RPM, force=BRAKE_FORCE, window=40.0,
              controller="gain_scheduled") -> list[Case]:
    """Section 4.12: a 1 N sudden brake once the speed has settled, without and with control."""
    out = []
    for rpm in rpms:
        for controlled in (False, True):
            mode = controller if controlled else "open_loop"
            label = "controlled" if controlled else "uncontrolled"
            out.append(Case("rig", f"rig_{rpm:g}rpm_{label}", mode, rpm * RPM, controlled, rpm=rpm,
                            brake_mode="sudden", brake_force=force, transient=0.0, window=window,
                            description=f"{rpm:g} rpm, {force:g} N brake, {label} ({mode})"))
    return out


def run_case(g: DrillGraph, case: Case, out: Path, params_file: str | None = None,
             settle_horizon: float = 60.0) -> dict:
    """Runs `case` on the graph and records it into the bag directory `out`; returns (and
    writes as out/experiment.yaml) what happened, in the plant's clock."""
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
        settled, t_settled = g.wait_settled(case.setpoint, horizon=settle_horizon)
        events.append({"t": t_settled, "what": "settled" if settled else "not settled (horizon)"})
        t_last = t_settled
        brake = {"mode": case.brake_mode, "force": case.brake_force, "ramp_time": case.ramp_time,
                 "applied_at": None}
        load = None
        if case.load_plan != "none":
            # Table 3.2 times the load from settling; the hold of 2 s was just confirmed.
            steps = [(t_settled, 1.0)] if case.load_plan == "after_settling" else \
                [(t_settled, 0.5), (t_settled + 18.0, 1.0)]
            load = {"weight_on_bit": wob_full, "steps": []}
            for t, frac in steps:
                g.wait_until(t)
                g.set_wob(wob_full * frac)
                load["steps"].append({"t": g.state.t, "weight_on_bit": wob_full * frac})
                events.append({"t": g.state.t, "what": f"WOB {wob_full * frac:g} N"})
                t_last = g.state.t
            load["applied_at"] = load["steps"][0]["t"]
        if case.brake_mode != "none":
            mode = "sudden" if case.brake_mode == "sudden" else "ramp"
            msg = g.brake(mode, case.brake_force, case.ramp_time)
            # The plant says when it applied the command; the reply reaches us a little later.
            m = re.search(r"at t = ([-+0-9.eE]+) s", msg)
            brake["applied_at"] = float(m.group(1)) if m else g.state.t
            events.append({"t": g.state.t, "what": f"brake: {msg}"})
            t_last = g.state.t + case.ramp_time
        # Undisturbed start-ups are judged from settling on, as `drill_sim scenario` does.
        disturbed = case.load_plan != "none" or case.brake_mode != "none"
        w0 = t_last + case.transient if disturbed else t_settled
        g.wait_until(w0 + case.window)
        t_end = g.state.t
        if case.brake_mode != "none":
            g.brake("release")
    record = {
        **{k: v for k, v in asdict(case).items()
           if k not in ("extra_params", "brake_mode", "brake_force", "ramp_time")},
        "params_file": params_file,
        "settled": settled,
        "settled_at": t_settled,
        "brake": brake,
        "load": load,
        "window": [w0, min(w0 + case.window, t_end)],
        "events": events,
        "plant_parameters": dict(sorted(plant.items())),
        "controller_parameters": dict(sorted(controller.items())),
    }
    (out / "experiment.yaml").write_text(
        "# Written by drill_experiments after the run; times are the plant's clock [s].\n"
        + yaml.safe_dump(record, sort_keys=False))
    return record
