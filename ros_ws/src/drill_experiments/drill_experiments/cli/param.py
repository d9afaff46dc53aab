"""drill_param: `ros2 param` list, get, set and describe against the drill nodes' parameter
services (rcl_interfaces), from the venv.

A VALUE is read as YAML, as `ros2 param set` reads it (`0.5`, `true`, `[1.0, 2.0]`, `gain_scheduled`).
One difference: an integer given for a parameter the node declares as a double (or a list of
integers for a double array) is sent as a double, where ros2 would send an integer and the
node would refuse the type. A refused set prints the node's reason and exits 1; the node then
keeps its old value.
"""

from __future__ import annotations

import argparse
import sys

from . import common
from .common import ToolError, absolute

PROG = "drill_param"

TYPE_NAMES = {0: "not set", 1: "boolean", 2: "integer", 3: "double", 4: "string", 5: "byte array",
              6: "boolean array", 7: "integer array", 8: "double array", 9: "string array"}
# What `ros2 param get` calls each type in its "X value is:" line.
GET_WORDS = {1: "Boolean", 2: "Integer", 3: "Double", 4: "String", 5: "Byte", 6: "Boolean",
             7: "Integer", 8: "Double", 9: "String"}


def plain_value(v):
    """A ParameterValue as a Python value (None when not set)."""
    return {1: lambda: v.bool_value, 2: lambda: v.integer_value, 3: lambda: v.double_value,
            4: lambda: v.string_value, 5: lambda: [int(b) for b in v.byte_array_value],
            6: lambda: list(v.bool_array_value), 7: lambda: list(v.integer_array_value),
            8: lambda: list(v.double_array_value), 9: lambda: list(v.string_array_value),
            }.get(v.type, lambda: None)()


def parameter_value(text: str, declared: int | None = None):
    """VALUE (YAML) as a ParameterValue; `declared` is the node's type for the parameter."""
    import yaml
    from rcl_interfaces.msg import ParameterType as T, ParameterValue
    try:
        v = yaml.safe_load(text)
    except yaml.YAMLError:
        v = text
    if isinstance(v, int) and not isinstance(v, bool) and declared == T.PARAMETER_DOUBLE:
        v = float(v)
    if isinstance(v, list) and declared == T.PARAMETER_DOUBLE_ARRAY and v and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        v = [float(x) for x in v]
    if isinstance(v, bool):
        return ParameterValue(type=T.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=T.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=T.PARAMETER_DOUBLE, double_value=v)
    if isinstance(v, list) and v:
        if all(isinstance(x, bool) for x in v):
            return ParameterValue(type=T.PARAMETER_BOOL_ARRAY, bool_array_value=v)
        if all(isinstance(x, int) and not isinstance(x, bool) for x in v):
            return ParameterValue(type=T.PARAMETER_INTEGER_ARRAY, integer_array_value=v)
        if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            return ParameterValue(type=T.PARAMETER_DOUBLE_ARRAY, double_array_value=[float(x) for x in v])
        if all(isinstance(x, str) for x in v):
            return ParameterValue(type=T.PARAMETER_STRING_ARRAY, string_array_value=v)
    if isinstance(v, list) and not v and declared in (6, 7, 8, 9):
        return ParameterValue(type=declared)
    return ParameterValue(type=T.PARAMETER_STRING, string_value=text if not isinstance(v, str) else v)


class Parameters:
    """One node's parameter services, each found within `timeout` or a ToolError that says
    whether the node is missing or only its service."""

    def __init__(self, node, target: str, timeout: float):
        self.node, self.target, self.timeout = node, absolute(target), timeout
        self._clients = {}

    def call(self, srv: str, srv_type, request):
        from ..live.rclpy_tools import call
        if srv not in self._clients:
            client = self.node.create_client(srv_type, f"{self.target}/{srv}")
            if not client.wait_for_service(timeout_sec=self.timeout):
                seen = common.other_nodes(self.node)
                if self.target in seen:
                    raise ToolError(f"node {self.target} serves no {self.target}/{srv} (within {self.timeout:g} s)")
                raise ToolError(f"no node {self.target} in the graph within {self.timeout:g} s "
                                f"(nodes seen: {', '.join(seen) or 'none'})")
            self._clients[srv] = client
        try:
            return call(self.node, self._clients[srv], request, timeout=self.timeout)
        except TimeoutError as e:
            raise ToolError(str(e)) from None

    def names(self) -> list[str]:
        from rcl_interfaces.srv import ListParameters
        return sorted(self.call("list_parameters", ListParameters, ListParameters.Request()).result.names)

    def values(self, names: list[str]):
        from rcl_interfaces.srv import GetParameters
        return list(self.call("get_parameters", GetParameters, GetParameters.Request(names=names)).values)

    def describe(self, names: list[str]):
        from rcl_interfaces.srv import DescribeParameters
        r = self.call("describe_parameters", DescribeParameters, DescribeParameters.Request(names=names))
        return list(r.descriptors)

    def known(self, name: str) -> None:
        """Raises unless the node declares `name`."""
        if name not in self.names():
            raise ToolError(f"node {self.target} has no parameter {name!r} (`{PROG} list {self.target}`)")


def cmd_list(a, node) -> int:
    if a.node is not None:
        targets = [absolute(a.node)]
    else:
        common.settle(node, a.timeout)
        services = {n for n, _ in node.get_service_names_and_types()}
        targets = [n for n in common.other_nodes(node) if f"{n}/list_parameters" in services]
    for target in targets:
        p = Parameters(node, target, a.timeout)
        names = p.names()
        types = {}
        if a.param_type and names:
            types = {n: TYPE_NAMES.get(d.type, str(d.type)) for n, d in zip(names, p.describe(names))}
        if a.node is None:
            print(f"{target}:")
        for n in names:
            print(f"  {n} (type: {types[n]})" if a.param_type else f"  {n}")
    return 0


def cmd_get(a, node) -> int:
    p = Parameters(node, a.node, a.timeout)
    values = p.values([a.name])
    if not values or values[0].type == 0:
        p.known(a.name)
        raise ToolError(f"parameter {a.name} of {p.target} is not set")
    v = values[0]
    shown = plain_value(v)
    text = str(shown).lower() if isinstance(shown, bool) else str(shown)
    if a.hide_type:
        print(text)
    else:
        print(f"{GET_WORDS[v.type]} {'values are' if v.type >= 5 else 'value is'}: {text}")
    return 0


def cmd_set(a, node) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    p = Parameters(node, a.node, a.timeout)
    p.known(a.name)
    declared = p.describe([a.name])[0].type
    value = parameter_value(a.value, declared)
    r = p.call("set_parameters", SetParameters,
               SetParameters.Request(parameters=[Parameter(name=a.name, value=value)]))
    result = r.results[0]
    if not result.successful:
        raise ToolError(f"setting {a.name} on {p.target} failed: {result.reason or 'no reason given'}")
    print("Set parameter successful")
    return 0


def cmd_describe(a, node) -> int:
    p = Parameters(node, a.node, a.timeout)
    for name in a.names:
        p.known(name)
    for d in p.describe(a.names):
        print(f"Parameter name: {d.name}")
        print(f"  Type: {TYPE_NAMES.get(d.type, str(d.type))}")
        if d.description:
            print(f"  Description: {d.description}")
        print("  Constraints:")
        print(f"    Read only: {'true' if d.read_only else 'false'}")
        if getattr(d, "dynamic_typing", False):
            print("    Dynamic typing: true")
        for r in list(d.floating_point_range) + list(d.integer_range):
            print(f"    Min value: {r.from_value}")
            print(f"    Max value: {r.to_value}")
            print(f"    Step: {r.step}")
        if d.additional_constraints:
            print(f"    Additional constraints: {d.additional_constraints}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description="The drill nodes' parameters from the venv: "
                                 "ros2 param's list, get, set and describe (ros2cli is not on PyPI).")
    sub = ap.add_subparsers(dest="verb", required=True, metavar="{list,get,set,describe}")
    node_help = "node name, e.g. /drill_controller (a relative name is in the root namespace)"

    p = sub.add_parser("list", help="a node's parameter names (every node's without NODE)")
    p.add_argument("node", nargs="?", metavar="NODE", help=node_help)
    p.add_argument("--param-type", action="store_true", help="each parameter's type as well")
    common.add_timeout(p)
    p.set_defaults(body=cmd_list)

    p = sub.add_parser("get", help="a parameter's value")
    p.add_argument("node", metavar="NODE", help=node_help)
    p.add_argument("name", metavar="NAME")
    p.add_argument("--hide-type", action="store_true", help="print the value only")
    common.add_timeout(p)
    p.set_defaults(body=cmd_get)

    p = sub.add_parser("set", help="set a parameter; a refusal prints the node's reason and exits 1",
                       epilog="example: drill_param set /drill_controller wob_regulation.threshold 0.8")
    p.add_argument("node", metavar="NODE", help=node_help)
    p.add_argument("name", metavar="NAME")
    p.add_argument("value", metavar="VALUE", help="YAML: 0.8, true, [1.0, 2.0], a word")
    common.add_timeout(p)
    p.set_defaults(body=cmd_set)

    p = sub.add_parser("describe", help="type, description, range and read-only flag of parameters")
    p.add_argument("node", metavar="NODE", help=node_help)
    p.add_argument("names", nargs="+", metavar="NAME")
    common.add_timeout(p)
    p.set_defaults(body=cmd_describe)
    return ap


def main(argv: list[str] | None = None) -> int:
    own, ros_args = common.split_ros_args(list(sys.argv[1:] if argv is None else argv))
    a = parser().parse_args(own)
    return common.run(PROG, a.body, a, ros_args)


if __name__ == "__main__":
    sys.exit(main())
