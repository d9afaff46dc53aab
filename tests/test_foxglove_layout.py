"""The Foxglove layout we ship (drill_bridge/layouts/operator_station.json) names only what the
graph has: every topic and service is in the one topic table, every message path's fields are
in the type's definition, the publish panels publish the table's types, and every panel the
layout places is configured (and every configured one placed)."""

from __future__ import annotations

import json
import re

from drill_experiments.live.topics import SERVICES, TOPICS
from drill_experiments.repo import ROOT

LAYOUT = ROOT / "drill_bridge" / "layouts" / "operator_station.json"

# Fields of the message types outside drill_msgs that the layout reads (their Jazzy definitions).
FOREIGN = {"sensor_msgs/msg/JointState": {"header", "name", "position", "velocity", "effort"},
           "std_msgs/msg/Float64": {"data"}}


def fields(type_name: str) -> set[str]:
    if type_name in FOREIGN:
        return FOREIGN[type_name]
    pkg, _, name = type_name.split("/")
    text = (ROOT / pkg / "msg" / f"{name}.msg").read_text()
    out = set()
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line and "=" not in line:
            out.add(line.split()[1])
    return out


def placed(node) -> list[str]:
    return [node] if isinstance(node, str) else placed(node["first"]) + placed(node["second"])


def paths(config) -> list[str]:
    found = []
    for v in config.values():
        if isinstance(v, dict):
            found += paths(v)
        elif isinstance(v, list):
            found += [p for x in v if isinstance(x, dict) for p in paths(x)]
    if isinstance(config.get("value"), str) and config["value"].startswith("/"):
        found.append(config["value"])
    return found


def test_the_layout_names_only_topics_fields_and_services_the_graph_has():
    layout = json.loads(LAYOUT.read_text())
    cfg = layout["configById"]
    assert sorted(placed(layout["layout"])) == sorted(cfg)
    checked = 0
    for pid, c in cfg.items():
        for path in paths(c):
            m = re.fullmatch(r"(/[\w/]+)\.(\w+)(\[\d+\])?", path)
            assert m, (pid, path)
            topic, field = m[1], m[2]
            assert topic in TOPICS, (pid, topic)
            assert field in fields(TOPICS[topic].type), (pid, path, TOPICS[topic].type)
            checked += 1
        if pid.startswith("Publish!"):
            assert TOPICS[c["topicName"]].type == c["datatype"], pid
            assert "operator" in TOPICS[c["topicName"]].publishers, pid
            json.loads(c["value"])
        if pid.startswith("CallService!"):
            assert c["serviceName"] in SERVICES, pid
            json.loads(c["requestPayload"])
        if pid.startswith("RawMessages!"):
            assert c["topicPath"] in TOPICS, pid
    assert checked >= 10, checked
    kinds = {pid.split("!")[0] for pid in cfg}
    assert {"Plot", "Publish", "CallService", "Parameters"} <= kinds, kinds
