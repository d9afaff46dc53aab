"""drill_service: `ros2 service` list and call for the drill graph, from the venv.

A call goes through rclpy_tools.call, which resends a request a fresh RustDDS server dropped
(the first-call race it documents) instead of waiting seconds for Fast DDS to repeat it. The
tool exits 0 once the server answers, whatever the answer says, as `ros2 service call` does;
the response is printed as YAML (`success: false` and the server's reason for a refusal).
"""

from __future__ import annotations

import argparse
import sys

from . import common
from .common import ToolError, absolute
from .messages import fill, interface_type, parse_values, to_plain, type_name, yaml_text

PROG = "drill_service"


def cmd_list(a, node) -> int:
    common.settle(node, a.timeout, quiet=a.spin_time)
    for name, types in sorted(node.get_service_names_and_types()):
        print(f"{name} [{', '.join(types)}]" if a.show_types else name)
    return 0


def cmd_call(a, node) -> int:
    from ..live.rclpy_tools import call
    service = absolute(a.service)
    srv_type = interface_type(a.type, "srv")
    request = fill(srv_type.Request(), parse_values(a.values))
    client = node.create_client(srv_type, service)
    if not client.wait_for_service(timeout_sec=a.timeout):
        # The client just made shows the name in the graph too; it has no server.
        seen = sorted(n for n, _ in node.get_service_names_and_types() if n != service)
        drill = [n for n in seen if n.startswith("/drill/")]
        raise ToolError(f"no service {service} within {a.timeout:g} s (the graph's /drill/ services: "
                        f"{', '.join(drill) or 'none'}; `{PROG} list` shows all)")
    offered = dict(node.get_service_names_and_types()).get(service, [])
    if offered and type_name(srv_type) not in offered:
        raise ToolError(f"{service} is a {', '.join(offered)}, not a {type_name(srv_type)}")
    print(f"requester: making request:\n{yaml_text(to_plain(request))}\n", flush=True)
    try:
        response = call(node, client, request, timeout=a.timeout)
    except TimeoutError as e:
        raise ToolError(str(e)) from None
    print(f"response:\n{yaml_text(to_plain(response))}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description="The drill graph's services from the venv: "
                                 "ros2 service's list and call (ros2cli is not on PyPI).")
    sub = ap.add_subparsers(dest="verb", required=True, metavar="{list,call}")

    p = sub.add_parser("list", help="the graph's services")
    p.add_argument("-t", "--show-types", action="store_true", help="each service's type as well")
    p.add_argument("--spin-time", type=float, default=0.5, metavar="S",
                   help="the listing is printed once the graph has not changed for S s (default: %(default)s)")
    common.add_timeout(p, 5.0, "the graph's nodes to be discovered")
    p.set_defaults(body=cmd_list)

    p = sub.add_parser("call", help="call a service and print its response",
                       description="Calls SERVICE of type TYPE with the request fields VALUES (YAML); an "
                                   "integer field also takes the name of one of the type's constants.",
                       epilog='example: drill_service call /drill/trigger_brake drill_msgs/srv/TriggerBrake '
                              '"{mode: MODE_RAMP, force: 200.0, ramp_time: 2.0}"')
    p.add_argument("service", metavar="SERVICE")
    p.add_argument("type", metavar="TYPE", help="pkg/srv/Type, e.g. drill_msgs/srv/TriggerBrake")
    p.add_argument("values", nargs="?", metavar="VALUES", help='request fields as YAML (default: {})')
    common.add_timeout(p, common.DEFAULT_TIMEOUT, "the service and its answer")
    p.set_defaults(body=cmd_call)
    return ap


def main(argv: list[str] | None = None) -> int:
    own, ros_args = common.split_ros_args(list(sys.argv[1:] if argv is None else argv))
    a = parser().parse_args(own)
    return common.run(PROG, a.body, a, ros_args)


if __name__ == "__main__":
    sys.exit(main())
