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


def fill(msg, values: dict, where: str = ""):
    """Sets the fields of `msg` from `values` (nested mappings for nested messages) and returns
    it. An integer goes into a float field as a float, and a constant's name (MODE_RAMP) into an
    integer field as its value, which is what a user typing YAML means; anything else must fit
    the field as rclpy checks it."""
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        name = f"{where}{key}"
        if key not in fields:
            raise ToolError(f"no field {name!r} in {type_name(type(msg))} (its fields: {', '.join(fields)})")
        current = getattr(msg, key)
        if _is_message(current):
            if not isinstance(value, dict):
                raise ToolError(f"{name} is a {fields[key]} message: give it a mapping, like {{...}}")
            fill(current, value, name + ".")
            continue
        ftype = fields[key]
        if isinstance(value, list) and ("<" in ftype or "[" in ftype):
            elem = ftype.split("<", 1)[1].rstrip(">").split(",")[0] if "<" in ftype else ftype.split("[")[0]
            if "/" in elem:  # a sequence of messages
                mod, cls = elem.split("/")[0], elem.split("/")[-1]
                t = interface_type(f"{mod}/msg/{cls}", "msg")
                value = [fill(t(), v, f"{name}[{i}].") if isinstance(v, dict) else v for i, v in enumerate(value)]
            elif elem in ("float", "double"):
                value = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
        elif isinstance(value, int) and not isinstance(value, bool) and ftype in ("float", "double"):
            value = float(value)
        elif isinstance(value, str) and isinstance(current, int) and not isinstance(current, bool):
            if not hasattr(type(msg), value):
                consts = [c for c in dir(type(msg)) if c.isupper() and c != "SLOT_TYPES"]
                raise ToolError(f"{name} is an integer ({ftype}); {value!r} is not one of "
                                f"{type_name(type(msg))}'s constants ({', '.join(consts) or 'it has none'})")
            value = getattr(type(msg), value)
        try:
            setattr(msg, key, value)
        except (AssertionError, TypeError, ValueError) as e:
            raise ToolError(f"{name} ({ftype}) cannot be {value!r}: {e}") from None
    return msg
