"""drill_msgs as the real ROS 2 Jazzy toolchain builds it, against the shared fixtures.

drill_msgs/tests/fixtures/rosbags_jazzy.json holds, for every type, a sample value, its CDR
bytes and its RIHS01 hash; drill_msgs/tests/cdr_and_hash.rs proves the Rust crate produces
exactly those. Here the other side: the Python types that colcon + rosidl generated from the
same .msg/.srv files (ros_ws/install/drill_msgs, `make setup-ros`), serialised by rclpy
(Fast CDR through rmw_fastrtps_cpp), must give the same bytes and read them back to the same
values; and the hashes rosidl wrote into the installed type description JSON files must equal
the fixtures'. Together: Rust CDR == rclpy CDR, and the Rust hash == the ROS toolchain's hash.

"The same bytes" has one qualification. CDR alignment padding is a don't-care region, and Fast
CDR skips over it without writing: rclpy's serialize_message hands it a malloc'd buffer, so
padding bytes carry leftover heap contents (e.g. 0x55 or "Even" between a uint8 and the next
int32) and differ from run to run. The Rust crate and rosbags write zeros there. So the
comparison zeroes the padding of rclpy's output, at offsets computed here from the type layout
alone (classic CDR: each primitive aligned to its size, counted after the 4-byte encapsulation
header; the layout must span the fixture exactly, with zeros at those offsets), and then
requires equality of every byte.

Needs `make setup-ros` and a shell that sourced env.sh (`make test-python` does both):

    source env.sh && python -m pytest -q tests/test_rclpy_cdr.py

Without them the tests fail, on purpose, rather than skip. (The overlay cannot be added from
inside this process: rosidl's type support dispatch dlopen()s libdrill_msgs__*.so by name, and
the dynamic loader reads LD_LIBRARY_PATH only when the process starts.)
"""

from __future__ import annotations

import array
import importlib
import json
import os
import subprocess
from pathlib import Path

import pytest

# Only (de)serialisation happens here, no node and no DDS traffic; keep discovery local anyway.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

try:
    import numpy as np
    from ament_index_python.packages import get_package_share_directory
    from rclpy.serialization import deserialize_message, serialize_message
    from rosidl_parser.definition import (
        AbstractNestedType,
        AbstractSequence,
        AbstractString,
        Array,
        BasicType,
        NamespacedType,
    )

    import drill_msgs.msg  # noqa: F401  (the colcon-built interface package)
    import drill_msgs.srv  # noqa: F401

    _IMPORT_ERROR = None
except ImportError as exc:  # reported by the `ros` fixture, in every test
    _IMPORT_ERROR = exc

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / "ros_ws" / "install"
FIXTURES = json.loads((ROOT / "drill_msgs" / "tests" / "fixtures" / "rosbags_jazzy.json").read_text())
INSTALL_SHARE = INSTALL / "drill_msgs" / "share" / "drill_msgs"

DRILL_TYPES = [
    "drill_msgs/msg/TorqueOnBit",
    "drill_msgs/msg/StringTorsion",
    "drill_msgs/msg/Spectrum",
    "drill_msgs/msg/SafetyState",
    "drill_msgs/msg/StringProfile",
    "drill_msgs/srv/TriggerBrake_Request",
    "drill_msgs/srv/TriggerBrake_Response",
    "drill_msgs/srv/ResetTrip_Request",
    "drill_msgs/srv/ResetTrip_Response",
]
# The standard types the fixtures also cover and the Rust nodes put on the wire; rclpy has them
# from the Jazzy wheels. (drill_test_msgs, the Rust generator's test package, is not built.)
STD_TYPES = [
    "builtin_interfaces/msg/Duration",
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "std_msgs/msg/Float64",
    "rosgraph_msgs/msg/Clock",
    "sensor_msgs/msg/JointState",
    "service_msgs/msg/ServiceEventInfo",
]
MESSAGE_TYPES = DRILL_TYPES + STD_TYPES
SERVICES = ["drill_msgs/srv/TriggerBrake", "drill_msgs/srv/ResetTrip"]


# rosidl_parser's lark 0.12 imports sre_parse; not ours to fix.
pytestmark = pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")


@pytest.fixture(scope="module")
def ros():
    problem = None
    if _IMPORT_ERROR is not None:
        problem = f"rclpy or the colcon-built drill_msgs does not import ({_IMPORT_ERROR})"
    elif INSTALL not in Path(os.path.abspath(getattr(drill_msgs, "__file__", None) or ROOT)).parents:
        # no __file__: the repo's own drill_msgs/ directory, imported as a namespace package
        problem = f"drill_msgs imports from {list(drill_msgs.__path__)}, not from ros_ws/install"
    elif str(INSTALL / "drill_msgs" / "lib") not in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep):
        problem = "ros_ws/install/drill_msgs/lib is not on LD_LIBRARY_PATH (no type support for rmw)"
    if problem:
        pytest.fail(
            f"{problem}; run `make setup-ros`, then `source env.sh` before pytest "
            "(`make test-python` does both)",
            pytrace=False,
        )


def interface_class(typename: str):
    """`pkg/msg/Name` -> the rclpy message class; `pkg/srv/Name_Request` -> Name.Request."""
    pkg, kind, name = typename.split("/")
    module = importlib.import_module(f"{pkg}.{kind}")
    if kind == "srv":
        for part in ("Request", "Response", "Event"):
            if name.endswith("_" + part):
                return getattr(getattr(module, name[: -len(part) - 1]), part)
    return getattr(module, name)


def nested_class(slot: NamespacedType):
    return getattr(importlib.import_module(".".join(slot.namespaces)), slot.name)


def build(cls, plain: dict):
    """An instance of `cls` holding the fixture's plain (JSON) sample."""
    msg = cls()
    fields = list(cls.get_fields_and_field_types())
    assert sorted(fields) == sorted(plain), f"{cls.__name__}: fields differ from the fixture's"
    for name, slot in zip(fields, cls.SLOT_TYPES):
        value = plain[name]
        if isinstance(slot, NamespacedType):
            value = build(nested_class(slot), value)
        elif isinstance(slot, AbstractNestedType) and isinstance(slot.value_type, NamespacedType):
            value = [build(nested_class(slot.value_type), v) for v in value]
        setattr(msg, name, value)
    return msg


def to_plain(value):
    """The inverse of build(): nested messages to dicts, arrays to lists."""
    if hasattr(type(value), "get_fields_and_field_types"):
        fields = type(value).get_fields_and_field_types()
        return {name: to_plain(getattr(value, name)) for name in fields}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, (array.array, np.ndarray)):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


# Classic CDR (XCDR1, what ROS 2 puts on the wire): sizes, which are also the alignments.
CDR_SIZES = {
    "boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1,
    "uint16": 2, "int16": 2, "uint32": 4, "int32": 4, "float": 4,
    "uint64": 8, "int64": 8, "double": 8,
}
ENCAPSULATION = 4  # 00 01 00 00: CDR little-endian; alignment counts from after it


class PaddingMap:
    """Walks a plain sample through its type as a CDR writer would, recording which byte
    offsets are alignment padding."""

    def __init__(self):
        self.offset = 0  # relative to the end of the encapsulation header
        self.padding: list[int] = []

    def align(self, size: int) -> None:
        while self.offset % size:
            self.padding.append(ENCAPSULATION + self.offset)
            self.offset += 1

    def primitive(self, size: int) -> None:
        self.align(size)
        self.offset += size

    def value(self, slot, plain) -> None:
        if isinstance(slot, BasicType):
            self.primitive(CDR_SIZES[slot.typename])
        elif isinstance(slot, AbstractString):  # uint32 length (with the NUL), bytes, NUL
            self.primitive(4)
            self.offset += len(plain.encode()) + 1
        elif isinstance(slot, NamespacedType):
            self.message(nested_class(slot), plain)
        elif isinstance(slot, (Array, AbstractSequence)):
            if isinstance(slot, AbstractSequence):
                self.primitive(4)  # element count; the elements align themselves
            for item in plain:
                self.value(slot.value_type, item)
        else:
            raise NotImplementedError(f"no CDR layout for {slot!r}")

    def message(self, cls, plain: dict) -> None:
        for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
            self.value(slot, plain[name])


def padding_offsets(cls, plain: dict) -> tuple[list[int], int]:
    """(padding byte offsets in the serialised message, its total length)."""
    layout = PaddingMap()
    layout.message(cls, plain)
    return layout.padding, ENCAPSULATION + layout.offset


def ros_toolchain_hashes(typename: str) -> dict[str, str]:
    """type_name -> RIHS01 hash, from the type description JSON that rosidl installed next to
    the interface file (`share/<pkg>/msg/Name.json`, or `srv/Name.json` for all of a service's
    types). Found through the ament index, as ROS tools find them."""
    pkg, kind, name = typename.split("/")
    for part in ("_Request", "_Response", "_Event"):
        if kind == "srv" and name.endswith(part):
            name = name[: -len(part)]
    share = Path(get_package_share_directory(pkg))
    if pkg == "drill_msgs":  # our build, not some other drill_msgs on AMENT_PREFIX_PATH
        assert share.resolve() == INSTALL_SHARE.resolve(), f"drill_msgs resolves to {share}"
    doc = json.loads((share / kind / f"{name}.json").read_text())
    return {entry["type_name"]: entry["hash_string"] for entry in doc["type_hashes"]}


# What env.sh sets (and the wheels' bootstrapper marks), removed to start from a plain shell.
ENV_SH_VARS = {
    "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "LD_LIBRARY_PATH",
    "PYTHONPATH", "VIRTUAL_ENV", "ROS_AUTOMATIC_DISCOVERY_RANGE", "_ROS_WHEELS_BOOTSTRAP_COMPLETE",
}


def test_env_sh_gives_rclpy_and_drill_msgs():
    """What a user's shell gets from `source env.sh`, in a fresh interpreter."""
    r = subprocess.run(
        ["bash", "-c", ". ./env.sh && python3 -c 'import rclpy, drill_msgs.msg, drill_msgs.srv; "
         "drill_msgs.msg.TorqueOnBit, drill_msgs.srv.TriggerBrake' "
         "&& printenv ROS_AUTOMATIC_DISCOVERY_RANGE"],
        cwd=ROOT, capture_output=True, text=True,
        env={k: v for k, v in os.environ.items() if k not in ENV_SH_VARS},
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "LOCALHOST"


def test_every_drill_msgs_type_is_covered():
    """A new .msg/.srv in drill_msgs must join the lists above (and the fixtures)."""
    pkg = ROOT / "drill_msgs"
    files = sorted(pkg.glob("msg/*.msg")) + sorted(pkg.glob("srv/*.srv"))
    names = set()
    for path in files:
        kind = path.parent.name
        if kind == "srv":
            names |= {f"drill_msgs/srv/{path.stem}_Request", f"drill_msgs/srv/{path.stem}_Response"}
        else:
            names.add(f"drill_msgs/msg/{path.stem}")
    assert names == set(DRILL_TYPES)
    assert {f"drill_msgs/srv/{p.stem}" for p in files if p.parent.name == "srv"} == set(SERVICES)


@pytest.mark.parametrize("typename", MESSAGE_TYPES)
def test_rclpy_serializes_the_fixture_bytes(ros, typename):
    fixture = FIXTURES["messages"][typename]
    cls = interface_class(typename)
    expected = bytes.fromhex(fixture["cdr"])
    padding, length = padding_offsets(cls, fixture["sample"])
    # The layout is right: it spans the fixture exactly, whose padding is all zeros.
    assert length == len(expected)
    assert all(expected[i] == 0 for i in padding)

    got = bytearray(serialize_message(build(cls, fixture["sample"])))
    for i in padding:  # don't-care bytes; Fast CDR leaves heap contents there
        got[i] = 0
    assert got.hex() == fixture["cdr"]


def test_padding_map_of_a_known_layout(ros):
    """The offsets masked above are alignment gaps and nothing else."""
    fixture = FIXTURES["messages"]["drill_msgs/msg/TorqueOnBit"]
    padding, length = padding_offsets(interface_class("drill_msgs/msg/TorqueOnBit"), fixture["sample"])
    # header (stamp 8, frame_id 4 + 8 = 20 bytes) then six float64 at 8-byte boundaries
    assert padding == list(range(ENCAPSULATION + 20, ENCAPSULATION + 24))
    assert length == ENCAPSULATION + 24 + 6 * 8


@pytest.mark.parametrize("typename", MESSAGE_TYPES)
def test_rclpy_deserializes_the_fixture_bytes(ros, typename):
    fixture = FIXTURES["messages"][typename]
    cls = interface_class(typename)
    msg = deserialize_message(bytes.fromhex(fixture["cdr"]), cls)
    assert to_plain(msg) == fixture["sample"]
    assert msg == build(cls, fixture["sample"])


@pytest.mark.parametrize("typename", MESSAGE_TYPES)
def test_ros_toolchain_hash_equals_the_fixture(ros, typename):
    assert ros_toolchain_hashes(typename)[typename] == FIXTURES["messages"][typename]["hash"]


@pytest.mark.parametrize("service", SERVICES)
def test_ros_toolchain_service_hashes_equal_the_fixture(ros, service):
    hashes = ros_toolchain_hashes(service + "_Request")
    fixture = FIXTURES["services"][service]
    assert hashes[service] == fixture["hash"]
    assert hashes[fixture["event_type"]] == fixture["event_hash"]
    # Every type the service's description names (Request, Response, Event, ServiceEventInfo,
    # Time) that the fixtures know has the fixture's hash too.
    messages = FIXTURES["messages"]
    known = {name: messages[name]["hash"] for name in hashes if name in messages}
    assert known and {name: hashes[name] for name in known} == known
