"""The graph's topics and services, read from its one table, drill_ros/topics.yaml (the nodes,
the recorder and the keystore read the same file).

`topics.yaml` beside this module is a link to that file in the repository, and a copy of it in
an installed package (package data, and share/drill_experiments/ for ROS users). The names are
absolute, as the nodes resolve them in the root namespace; `in_namespace` moves one into a
graph started under a namespace. The constants below are the names the Python side uses, so a
name that leaves the table fails at import rather than as a silent subscription to nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

TABLE = Path(__file__).with_name("topics.yaml")


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    qos: str
    publishers: tuple[str, ...]
    subscribers: tuple[str, ...]
    record: bool
    description: str


@dataclass(frozen=True)
class Service:
    name: str
    type: str
    server: str
    clients: tuple[str, ...]
    description: str


def load(path: Path = TABLE) -> tuple[dict[str, Topic], dict[str, Service]]:
    """The table's topics and services, each by its absolute name, in the table's order."""
    doc = yaml.safe_load(path.read_text())
    topics = {t["name"]: Topic(t["name"], t["type"], t["qos"], tuple(t["publishers"]),
                               tuple(t["subscribers"]), bool(t["record"]), t["description"])
              for t in doc["topics"]}
    services = {s["name"]: Service(s["name"], s["type"], s["server"], tuple(s["clients"]),
                                   s["description"])
                for s in doc["services"]}
    return topics, services


TOPICS, SERVICES = load()


def topic(name: str) -> str:
    """The absolute name of a topic or service of the table; `name` may omit the leading
    slash ("drill/speed_setpoint"). Raises KeyError naming the table's entries."""
    full = name if name.startswith("/") else "/" + name
    if full not in TOPICS and full not in SERVICES:
        raise KeyError(f"{full} is not in {TABLE} (it has: {', '.join([*TOPICS, *SERVICES])})")
    return full


def in_namespace(name: str, namespace: str = "") -> str:
    """`name` (absolute) as it is called in a graph started under `namespace` ("" or "/" for
    the root)."""
    ns = namespace.strip("/")
    return f"/{ns}{name}" if ns else name


# Topics
JOINT_STATES = topic("joint_states")
TORQUE_ON_BIT = topic("drill/torque_on_bit")
STRING_TORSION = topic("drill/string_torsion")
WEIGHT_ON_BIT = topic("drill/weight_on_bit")
SPECTRUM_BIT_SPEED = topic("drill/spectrum/bit_speed")
SPECTRUM_STRING_TORSION = topic("drill/spectrum/string_torsion")
STRING_PROFILE = topic("drill/string_profile")
SPEED_SETPOINT = topic("drill/speed_setpoint")
WOB_COMMAND = topic("drill/wob_command")
DRIVE_COMMAND = topic("drill/drive_command")
WOB_APPLIED = topic("drill/wob_applied")
BRAKE_RELIEF = topic("drill/brake_relief")
ACTIVE_SCHEDULE = topic("drill/active_schedule")
SAFETY = topic("drill/safety")
CLOCK = topic("clock")
# Services
TRIGGER_BRAKE = topic("drill/trigger_brake")
RESET_TRIP = topic("drill/reset_trip")
