"""`well_run`: a published well on a running drill graph whose plant runs the distributed
string (start it with `make up PARAMS=params/aarsnes_shor_well_b.yaml`), one bag per run.

A run starts from the plant's rest, sets the controller mode and the speed setpoint (MAIN.m's
40 rpm by default), and records for `--duration` simulated seconds: the bit speed, the surface
torque and the string cell by cell (`/drill/string_profile`), which `analyze` draws as a
depth-time map. Nothing waits for the speed to settle: off bottom under a stiff PI the string
sticks and slips for as long as it turns.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import rclpy

from ..live.graph import CONTROLLER, PLANT, DrillGraph, GraphError, Recorder
from .experiments import params_field, write_experiment
from .session import add_common_options, connect, start_node

# MAIN.m line 36: 40 rpm.
DEFAULT_SETPOINT = 40.0 * 2.0 * math.pi / 60.0
# A plant this far from rest did not just start: a run would not be MAIN.m's start-up.
REST_TOLERANCE = 1e-6  # [rad/s]


def _positive(s: str) -> float:
    v = float(s)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{s!r}: must be a finite number > 0")
    return v


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="well_run", formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__.split("\n\n")[0].replace("`", ""),
        epilog="Example: source env.sh; make up PARAMS=params/aarsnes_shor_well_b.yaml &  "
               "well_run --controller ztorque --real-time-factor 10")
    p.add_argument("--name", default=None,
                   help="the run's name and bag folder under --out (default: well_CONTROLLER)")
    p.add_argument("--controller", default=None, metavar="MODE",
                   help="controller.mode for the run (default: the graph's, as its params file "
                        "set it)")
    p.add_argument("--setpoint", type=_positive, default=DEFAULT_SETPOINT, metavar="RAD_S",
                   help="top-drive speed setpoint [rad/s] (default: MAIN.m's 40 rpm, %(default).5f)")
    p.add_argument("--duration", type=_positive, default=60.0, metavar="S",
                   help="simulated seconds recorded after the setpoint (default: %(default)s)")
    add_common_options(p, "bags/well")
    return p


def run_well(g: DrillGraph, name: str, controller: str | None, setpoint: float,
             duration: float, out: Path, params_file: list[str] | None) -> dict:
    """One run from rest into the bag directory `out`; returns what experiment.yaml says."""
    if abs(g.state.omega_top) > REST_TOLERANCE or abs(g.state.omega_bit) > REST_TOLERANCE:
        raise GraphError(f"the plant is not at rest (top {g.state.omega_top:.4g}, bit "
                         f"{g.state.omega_bit:.4g} rad/s): start the graph afresh for each run, "
                         "since a stuck string keeps the twist it was left with")
    if controller is not None:
        g.set_params(CONTROLLER, {"controller.mode": controller})
    plant = g.get_params(PLANT)
    if plant.get("string.model") != "distributed":
        raise GraphError(f"the plant runs string.model {plant.get('string.model')!r}; well_run "
                         "needs a distributed string (e.g. params/aarsnes_shor_well_b.yaml)")
    ctrl = g.get_params(CONTROLLER)
    with Recorder(g, out):
        t0 = g.wait_for(1.0)  # a still baseline at the head of the bag
        g.set_speed(setpoint)
        g.wait_until(t0 + duration)
        t_end = g.state.t
    record = {
        "experiment": "well", "name": name, "controller": ctrl.get("controller.mode"),
        "controlled": True, "setpoint": setpoint,
        "params_file": params_field(params_file),
        "window": [t0, t_end],
        "events": [{"t": t0, "what": f"setpoint {setpoint:.5f} rad/s"}],
        "plant_parameters": dict(sorted(plant.items())),
        "controller_parameters": dict(sorted(ctrl.items())),
    }
    write_experiment(out, record)
    return record


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    node = start_node("well_run")
    try:
        g = connect(node, args)
        mode = args.controller or g.get_params(CONTROLLER, ["controller.mode"])["controller.mode"]
        name = args.name or f"well_{mode}"
        out = args.out / name
        if out.exists():
            raise GraphError(f"{out} exists; choose another --out or --name, or remove it "
                             "(a recorded bag is never overwritten)")
        args.out.mkdir(parents=True, exist_ok=True)
        r = run_well(g, name, args.controller, args.setpoint, args.duration, out,
                     args.params_file)
        print(f"{name}: recorded {out} ({r['window'][0]:.1f}-{r['window'][1]:.1f} s, "
              f"{r['controller']})", file=sys.stderr)
        print(args.out)
        return 0
    except (GraphError, TimeoutError) as e:
        print(f"well_run: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("well_run: interrupted; the bag recorded so far is complete", file=sys.stderr)
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
