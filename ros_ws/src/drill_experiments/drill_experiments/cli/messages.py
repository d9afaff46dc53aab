"""ROS 2 interface types by name, and messages to and from YAML, for the command-line tools.

ros2cli does this with rosidl_runtime_py, which is not among the PyPI wheels; the rosidl-generated
Python classes carry what is needed (`get_fields_and_field_types`, their constants), so this
module reads them directly. Nothing here talks to the graph.
"""

from __future__ import annotations

import array
import importlib

import yaml

from .common import ToolError


def interface_type(name: str, kind: str):
    """The Python class of `pkg/msg/Type` (`kind` "msg") or `pkg/srv/Type` ("srv"); the
    middle part may be left out, as `ros2` allows (`std_msgs/Float64`)."""
    parts = name.strip("/").split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or parts[1] != kind or not all(parts):
        raise ToolError(f"{name!r} is not a {kind} type name (expected pkg/{kind}/Type, "
                        f"e.g. {'std_msgs/msg/Float64' if kind == 'msg' else 'drill_msgs/srv/TriggerBrake'})")
    pkg, _, cls = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError:
        raise ToolError(f"no Python interfaces for package {pkg!r} ({pkg}.{kind} is not importable; "
                        "`source env.sh` puts drill_msgs and the ROS wheels on the path)") from None
    t = getattr(module, cls, None)
    if t is None or not hasattr(t, "__slots__" if kind == "msg" else "Request"):
        raise ToolError(f"{pkg}/{kind} has no type {cls!r}")
    return t


def type_name(t) -> str:
    """`pkg/msg/Type` of a message class (the name the graph reports)."""
    pkg, kind = t.__module__.split(".")[:2]
    return f"{pkg}/{kind}/{t.__name__}"


def _is_message(v) -> bool:
    return hasattr(v, "get_fields_and_field_types")


def to_plain(msg, no_arr: bool = False):
    """A message as dicts, lists and scalars in field order, ready for `yaml.safe_dump`. With
    `no_arr`, each array is replaced by a note of its type and length (`ros2 topic echo --no-arr`)."""
    if _is_message(msg):
        out = {}
        for field, ftype in msg.get_fields_and_field_types().items():
            v = getattr(msg, field)
            if no_arr and _is_sequence(v):
                out[field] = f"<{ftype}, length: {len(v)}>"
            else:
                out[field] = to_plain(v, no_arr)
        return out
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    if _is_sequence(msg):
        return [to_plain(x, no_arr) for x in msg]
    if hasattr(msg, "tolist"):  # a numpy scalar
        return msg.tolist()
    return msg


def _is_sequence(v) -> bool:
    # rclpy holds numeric arrays as array.array (sequences) or numpy arrays (fixed size).
    return isinstance(v, (list, tuple, array.array)) or type(v).__name__ == "ndarray"


def yaml_text(value) -> str:
    """`value` as block YAML without the end-of-document marker a bare scalar gets."""
    # No line width: a server's reason stays on one line, as a script reading it expects.
    text = yaml.safe_dump(value, sort_keys=False, default_flow_style=False, allow_unicode=True,
                          width=1 << 30)
    return text[:-len("...\n")].rstrip("\n") if text.endswith("...\n") else text.rstrip("\n")


def field_of(msg, path: str):
    """The value at `a.b.c` inside `msg`; raises ToolError naming the fields there are."""
    v = msg
    for i, part in enumerate(path.split(".")):
        if not _is_message(v) or part not in v.get_fields_and_field_types():
            where = ".".join(path.split(".")[:i]) or type_name(type(msg))
            have = ", ".join(v.get_fields_and_field_types()) if _is_message(v) else "none: not a message"
            raise ToolError(f"no field {part!r} in {where} (its fields: {have})")
        v = getattr(v, part)
    return v


def parse_values(text: str | None) -> dict:
    """The VALUES argument of `pub` and `call`: a YAML mapping such as "{data: 8.0}"."""
    if text is None or not text.strip():
        return {}
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ToolError(f"VALUES is not YAML: {e}") from None
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise ToolError(f"VALUES must be a YAML mapping of field names, like \"{{data: 8.0}}\"; got {text!r}")
    return values


INT_RANGES = {f"{s}int{b}": ((-(1 << (b - 1)), (1 << (b - 1)) - 1) if s == "" else (0, (1 << b) - 1))
              for b in (8, 16, 32, 64) for s in ("", "u")}
INT_RANGES.update(octet=(0, 255), byte=(0, 255), char=(0, 255))


def _element(ftype: str) -> tuple[str, bool]:
    """(element type, is an array) of a field type: "sequence<double, 5>" and "double[3]" are
    arrays of "double"; "string<=8" is a string."""
    if ftype.startswith("sequence<"):
        return ftype[len("sequence<"):-1].split(",")[0].strip(), True
    if ftype.endswith("]"):
        return ftype[:ftype.rindex("[")], True
    return ftype, False


def _scalar(msg_cls, elem: str, value, name: str):
    """`value` as the element type `elem` wants it, or a ToolError saying why it cannot be."""
    def bad(why: str):
        return ToolError(f"{name} ({elem}) cannot be {value!r}: {why}")

    if elem in ("float", "double", "long double"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad("not a number")
        return float(value)
    if elem in INT_RANGES:
        if isinstance(value, str):
            if not hasattr(msg_cls, value) or value == "SLOT_TYPES":
                consts = [c for c in dir(msg_cls) if c.isupper() and c != "SLOT_TYPES"]
                raise bad(f"not one of {type_name(msg_cls)}'s constants ({', '.join(consts) or 'it has none'})")
            value = getattr(msg_cls, value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("not an integer")
        lo, hi = INT_RANGES[elem]
        if not lo <= value <= hi:
            raise bad(f"outside [{lo}, {hi}]")
        return value
    if elem == "boolean":
        if not isinstance(value, bool):
            raise bad("not true or false")
        return value
    if elem.startswith(("string", "wstring")):
        if not isinstance(value, str):
            raise bad("not a string (quote it)")
        return value
    return value


def fill(msg, values: dict, where: str = ""):
    """Sets the fields of `msg` from `values` (nested mappings for nested messages) and returns
    it. An integer goes into a float field as a float, and a constant's name (MODE_RAMP) into an
    integer field as its value, which is what a user typing YAML means. The checks are made
    here: the wheels' rclpy checks no field types on assignment (ROS_PYTHON_CHECK_FIELDS is off),
    so a wrong value would otherwise fail at publish time or go out as something else."""
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        name = f"{where}{key}"
        if key not in fields:
            raise ToolError(f"no field {name!r} in {type_name(type(msg))} (its fields: {', '.join(fields)})")
        elem, is_array = _element(fields[key])
        nested = "/" in elem
        if is_array:
            if not isinstance(value, list):
                raise ToolError(f"{name} is a {fields[key]}: give it a list, like [...]")
            if nested:
                t = interface_type(f"{elem.split('/')[0]}/msg/{elem.split('/')[-1]}", "msg")
                bad = [v for v in value if not isinstance(v, dict)]
                if bad:
                    raise ToolError(f"{name} is a {fields[key]}: each item a mapping, like {{...}}")
                value = [fill(t(), v, f"{name}[{i}].") for i, v in enumerate(value)]
            else:
                value = [_scalar(type(msg), elem, v, f"{name}[{i}]") for i, v in enumerate(value)]
        elif nested:
            if not isinstance(value, dict):
                raise ToolError(f"{name} is a {fields[key]} message: give it a mapping, like {{...}}")
            fill(getattr(msg, key), value, name + ".")
            continue
        else:
            value = _scalar(type(msg), elem, value, name)
        try:
            setattr(msg, key, value)
        except (AssertionError, TypeError, ValueError) as e:
            raise ToolError(f"{name} ({fields[key]}) cannot be {value!r}: {e}") from None
    return msg
