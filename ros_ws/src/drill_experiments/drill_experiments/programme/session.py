"""What `run_scenario`, `speed_sweep` and `well_run` share: their common options, one rclpy node on the
graph, and a loop over cases with a progress bar and one bag per case."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import rclpy
from tqdm import tqdm

from ..live.graph import CONTROLLER, PLANT, DrillGraph, GraphError
from .experiments import Case, run_case


def add_common_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out", type=Path, default=Path(default_out),
                   help="run directory; each case is recorded into OUT/<case>/ (a rosbag2 bag with "
                        "its experiment.yaml) (default: %(default)s)")
    p.add_argument("--namespace", default="", help="namespace of the drill graph (default: root)")
    p.add_argument("--real-time-factor", type=float, default=None, metavar="X",
                   help="set the plant's node.real_time_factor first (simulated seconds per wall "
                        "second; the physics is the same at any factor). Default: leave it")
    p.add_argument("--lockstep", action="store_true",
                   help="set the plant's node.lockstep: it waits for the controller's answer to "
                        "each sample, so a run faster than real time gives the same physics "
                        "whatever the machine's load")
    p.add_argument("--params-file", action="append", default=None, metavar="FILE",
                   help="the params file the graph was started with, noted in each "
                        "experiment.yaml (the plant's live parameters are recorded anyway); "
                        "repeat it for several, in the order the graph applied them")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def start_node(prog: str):
    """The script's rclpy node, with a note when DDS is not kept on this machine."""
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") is None:
        print(f"{prog}: note: ROS_AUTOMATIC_DISCOVERY_RANGE is unset; `source env.sh` keeps DDS "
              "on this machine", file=sys.stderr)
    rclpy.init()
    return rclpy.create_node(prog)


def connect(node, args: argparse.Namespace) -> DrillGraph:
    """The drill graph once it is ready, with the plant's real-time factor and lockstep set as
    the common options ask."""
    g = DrillGraph(node, args.namespace)
    g.wait_ready()
    plant_node = {}
    if args.real_time_factor is not None:
        plant_node["node.real_time_factor"] = float(args.real_time_factor)
    if args.lockstep:
        plant_node["node.lockstep"] = True
    g.set_params(PLANT, plant_node)
    return g


def run_cases(cases: list[Case], args: argparse.Namespace, prog: str) -> int:
    """Runs every case in order; returns the process exit status."""
    node = start_node(prog)
    try:
        g = connect(node, args)
        mode = g.get_params(CONTROLLER, ["controller.mode"])["controller.mode"]
        args.out.mkdir(parents=True, exist_ok=True)
        bar = tqdm(cases, unit="run", disable=args.no_progress or len(cases) < 2,
                   file=sys.stderr, dynamic_ncols=True)
        for case in bar:
            bar.set_description(case.name)
            out = args.out / case.name
            if out.exists():
                raise GraphError(f"{out} exists; choose another --out or remove it "
                                 "(a recorded bag is never overwritten)")
            r = run_case(g, case, out, params_file=args.params_file)
            tqdm.write(f"{case.name}: recorded {out} (window {r['window'][0]:.1f}-"
                       f"{r['window'][1]:.1f} s, {'settled' if r['settled'] else 'NOT settled'} "
                       f"at {r['settled_at']:.1f} s)", file=sys.stderr)
        g.set_params(CONTROLLER, {"controller.mode": "open_loop"})
        g.come_to_rest()
        g.set_params(CONTROLLER, {"controller.mode": mode})  # as the user left it
        print(args.out)
        return 0
    except (GraphError, TimeoutError) as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; the bags recorded so far are complete", file=sys.stderr)
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
