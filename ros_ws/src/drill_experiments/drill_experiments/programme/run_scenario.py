"""`run_scenario NAME|all`: the five scenarios of thesis Table 3.2 against a running drill graph
on the field set (start it with `make up`), one bag per scenario.

Each scenario starts from rest and is driven only through the graph's interface: the controller
mode (a parameter), the speed setpoint, then the weight on bit 2 s after the start-up has
settled (bit within 2 % of 6 rad/s for 2 s), as `drill_sim scenario` does in batch.
"""

from __future__ import annotations

import argparse
import sys

from .experiments import SCENARIOS, scenario
from .session import add_common_options, run_cases


def parser() -> argparse.ArgumentParser:
    names = "\n".join(f"  {c.name:<26} {c.description}" for c in SCENARIOS)
    p = argparse.ArgumentParser(
        prog="run_scenario", formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__.split("\n\n")[0].replace("`", ""),
        epilog=f"scenarios (thesis Table 3.2, setpoint 6 rad/s):\n{names}\n\n"
               "Example: source env.sh; make up &  run_scenario all --real-time-factor 10")
    p.add_argument("name", nargs="+", help="scenario name(s), or `all`")
    add_common_options(p, "bags/scenarios")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        cases = list(SCENARIOS) if args.name == ["all"] else [scenario(n) for n in args.name]
    except KeyError as e:
        print(f"run_scenario: {e.args[0]}", file=sys.stderr)
        return 2
    return run_cases(cases, args, "run_scenario")


if __name__ == "__main__":
    sys.exit(main())
