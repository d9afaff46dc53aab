"""`run_scenario NAME|all`: the five scenarios of thesis Table 3.2 against a running drill graph
on the field set (start it with `make up`), one bag per scenario.

Each scenario starts from rest and is driven only through the graph's interface: the controller
mode (a parameter), the speed setpoint, then the weight on bit 2 s after the start-up has
settled (bit within 2 % of 6 rad/s for 2 s), as `drill_sim scenario` does in batch.
"""

from __future__ import annotations

import argparse
import sys

from .definition import ProgrammeError
from .experiments import scenarios
from .session import add_common_options, run_cases


def parser() -> argparse.ArgumentParser:
    # Table 3.2 as drill_sim defines it (drill_sim programme).
    names = "\n".join(f"  {c.name:<26} {c.description}" for c in scenarios())
    p = argparse.ArgumentParser(
        prog="run_scenario", formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__.split("\n\n")[0].replace("`", ""),
        epilog=f"scenarios (thesis Table 3.2, setpoint 6 rad/s):\n{names}\n\n"
               "Example: source env.sh; make up &  run_scenario all --real-time-factor 10")
    p.add_argument("name", nargs="+", help="scenario name(s), or `all`")
    add_common_options(p, "bags/scenarios")
    return p


def main(argv=None) -> int:
    try:
        args = parser().parse_args(argv)
        table = scenarios()
    except ProgrammeError as e:
        print(f"run_scenario: {e}", file=sys.stderr)
        return 2
    by_name = {c.name: c for c in table}
    if args.name == ["all"]:
        cases = table
    else:
        unknown = [n for n in args.name if n not in by_name]
        if unknown:
            print(f"run_scenario: no scenario {unknown[0]!r}; one of: {', '.join(by_name)}",
                  file=sys.stderr)
            return 2
        cases = [by_name[n] for n in args.name]
    return run_cases(cases, args, "run_scenario")


if __name__ == "__main__":
    sys.exit(main())
