"""`speed_sweep`: the lab rig's experiments against a running drill graph on the lab rig
(params/lab_rig.yaml, and params/lab_rig_as_built.yaml over it for the rig as built), one bag per run: the resonance sweep of thesis Table 4.4 (47-340 rpm, each with no brake, a
sudden brake and a ramp brake, uncontrolled) and the rig experiment of section 4.12
(50/100/150 rpm, a 1 N brake once the speed has settled, uncontrolled and controlled).
"""

from __future__ import annotations

import argparse
import sys

from .definition import ProgrammeError, brake_mode, sweep_defaults
from .experiments import RIG_RPM, SWEEP_WINDOW, rig_cases, sweep_cases
from .session import add_common_options, run_cases


def _floats(s: str) -> list[float]:
    try:
        v = [float(x) for x in s.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r}: expected comma-separated numbers")
    if not v or any(x <= 0 for x in v):
        raise argparse.ArgumentTypeError(f"{s!r}: expected positive numbers")
    return v


def _positive(s: str) -> float:
    v = float(s)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{s!r}: must be > 0")
    return v


def parser() -> argparse.ArgumentParser:
    d = sweep_defaults()  # Table 4.4 as drill_sim defines it
    brakes = ", ".join(d["brakes"])
    aliases = ", ".join(f"{a} = {m}" for a, m in d["brake_aliases"].items())
    p = argparse.ArgumentParser(
        prog="speed_sweep", formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__.replace("`", ""),
        epilog="The sweep's speeds, brake modes, force and ramp time default to drill_sim's "
               "(drill_sim programme).\n"
               "Example: source env.sh; make up PARAMS=params/lab_rig.yaml &  "
               "speed_sweep --real-time-factor 10")
    p.add_argument("--part", choices=("all", "sweep", "rig"), default="all",
                   help="the Table 4.4 sweep, the section 4.12 runs, or both (default: %(default)s)")
    p.add_argument("--rpm", type=_floats, default=[float(r) for r in d["rpm"]],
                   help="sweep speeds [rpm] (default: Table 4.4's %(default)s)")
    p.add_argument("--rig-rpm", type=_floats, default=list(RIG_RPM),
                   help="section 4.12 speeds [rpm] (default: %(default)s)")
    p.add_argument("--brakes", default=",".join(d["brakes"]),
                   help=f"sweep brake modes, comma-separated from {brakes} (alias: {aliases}) "
                        "(default: %(default)s)")
    p.add_argument("--brake-force", type=_positive, default=float(d["brake_force"]),
                   help="brake pad force [N] (default: %(default)s, section 4.12's load)")
    p.add_argument("--ramp-time", type=_positive, default=float(d["ramp_time"]),
                   help="rise time of the ramp brake [s] (default: %(default)s, Table 3.5)")
    p.add_argument("--duration", type=_positive, default=SWEEP_WINDOW,
                   help="recorded time after each sweep brake [s] (default: %(default)s)")
    p.add_argument("--rig-duration", type=_positive, default=40.0,
                   help="recorded time after each section 4.12 brake [s] (default: %(default)s)")
    p.add_argument("--controller", default="gain_scheduled",
                   help="controller.mode of the controlled section 4.12 runs (default: %(default)s)")
    add_common_options(p, "bags/sweep")
    return p


def main(argv=None) -> int:
    try:
        p = parser()
    except ProgrammeError as e:
        print(f"speed_sweep: {e}", file=sys.stderr)
        return 2
    args = p.parse_args(argv)
    given = [b.strip() for b in args.brakes.split(",") if b.strip()]
    brakes, bad = [], []
    for b in given:
        try:
            brakes.append(brake_mode(b))
        except KeyError:
            bad.append(b)
    if bad or not brakes:
        d = sweep_defaults()
        known = ", ".join(d["brakes"] + list(d["brake_aliases"]))
        p.error(f"--brakes: unknown mode(s) {', '.join(bad) or '(none given)'}; use {known}")
    cases = []
    if args.part in ("all", "sweep"):
        cases += sweep_cases(args.rpm, brakes, args.brake_force, args.ramp_time, args.duration)
    if args.part in ("all", "rig"):
        cases += rig_cases(args.rig_rpm, args.brake_force, args.rig_duration, args.controller)
    return run_cases(cases, args, "speed_sweep")


if __name__ == "__main__":
    sys.exit(main())
