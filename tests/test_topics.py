"""The Python side's topic names come from the graph's one table, drill_ros/topics.yaml.

drill_experiments.live.topics loads the table (through the link live/topics.yaml in the work
tree, a copy in a built package); these tests check that the table parses into absolute,
unique names with ROS types, that a built package carries the same table, and that every
graph topic or service a Python file of the repository names is one of the table's.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import ROOT
from drill_experiments.live import topics

TABLE = ROOT / "drill_ros" / "topics.yaml"
PKG_DIR = ROOT / "ros_ws" / "src" / "drill_experiments"
# Python files that may name the graph's topics: the package, the tests, the scripts (not this
# file, whose made-up names are there to be rejected).
SOURCES = sorted({*PKG_DIR.rglob("*.py"), *(ROOT / "tests").rglob("*.py"),
                  *(ROOT / "scripts").rglob("*.py")} - {Path(__file__).resolve()})
# A name in the root namespace of the drill graph: /joint_states, /clock, or under /drill/.
# Remapped or namespaced names (/rig/joint_states, /tob_remapped) are a test's own, not the table's.
GRAPH_NAME = re.compile(r"^/(?:joint_states|clock|drill(?:/[A-Za-z0-9_]+)+)$")
# Names in the /drill namespace that are not the graph's topics: the DDS Security enclaves, and the stand-in topic of tests/ros/test_security.py for probes that
# must refuse to start before they publish anything.
# The keystore's enclaves: the list its `for e in ...; do enclave "$e"` loop makes.
ENCLAVES = set(re.search(r"^for e in ((?:/drill/[a-z_]+ ?)+); do", (ROOT / "scripts/security/make_keystore.sh").read_text(),
                         re.M).group(1).split())
# Names the tests use to show what happens to a topic or service that does not exist.
NOT_TOPICS = ENCLAVES | {"/drill/x", "/drill/no_such"}
# REP-144: tokens of letters, digits and underscores, not starting with a digit, no "//".
ROS_NAME = re.compile(r"^(?:/[A-Za-z_][A-Za-z0-9_]*)+$")


def test_the_table_parses_into_absolute_unique_names_with_ros_types():
    raw = yaml.safe_load(TABLE.read_text())
    names = [e["name"] for e in raw["topics"]] + [e["name"] for e in raw["services"]]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    assert len(topics.TOPICS) == len(raw["topics"]) and len(topics.SERVICES) == len(raw["services"])
    for name, t in topics.TOPICS.items():
        assert ROS_NAME.match(name), name
        assert re.fullmatch(r"[a-z_]+/msg/[A-Z][A-Za-z0-9]*", t.type), (name, t.type)
        assert t.qos in {"stream", "spectra", "latched", "clock"}, (name, t.qos)
        assert t.publishers, f"{name} has no publisher"
    for name, s in topics.SERVICES.items():
        assert ROS_NAME.match(name), name
        assert re.fullmatch(r"[a-z_]+/srv/[A-Z][A-Za-z0-9]*", s.type), (name, s.type)
        assert s.server, f"{name} has no server"


def test_the_module_reads_the_repository_table():
    assert topics.TABLE.resolve() == TABLE.resolve()
    assert topics.load(TABLE) == (topics.TOPICS, topics.SERVICES)
    # The constants are the table's names; one that is not there fails at lookup.
    consts = {k: v for k, v in vars(topics).items() if k.isupper() and isinstance(v, str)}
    assert consts and all(v in topics.TOPICS or v in topics.SERVICES for v in consts.values()), consts
    assert topics.topic("drill/speed_setpoint") == topics.SPEED_SETPOINT == "/drill/speed_setpoint"
    with pytest.raises(KeyError, match="/drill/no_such_topic is not in"):
        topics.topic("drill/no_such_topic")
    assert topics.in_namespace(topics.JOINT_STATES, "") == "/joint_states"
    assert topics.in_namespace(topics.JOINT_STATES, "/rig/") == "/rig/joint_states"
    assert topics.in_namespace(topics.TRIGGER_BRAKE, "rig") == "/rig/drill/trigger_brake"


def test_a_built_package_carries_the_table(tmp_path: Path):
    """What a wheel or a plain (non-editable) install copies: package data from build_py."""
    r = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "-d", str(tmp_path)],
                       cwd=PKG_DIR, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    copy = tmp_path / "drill_experiments" / "live" / "topics.yaml"
    assert copy.is_file() and not copy.is_symlink()
    assert copy.read_bytes() == TABLE.read_bytes()
    assert topics.load(copy) == (topics.TOPICS, topics.SERVICES)


def graph_names_in(source: str) -> set[str]:
    """Every string constant (f-string parts included) in `source` that names a topic or
    service of the drill graph's root namespace."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            for word in re.split(r"[^A-Za-z0-9_/]+", node.value):
                if GRAPH_NAME.match(word):
                    found.add(word)
    return found


def test_the_scan_finds_names_in_code_and_messages():
    src = ('pub("/drill/speed_setpoint")\nx = f"no /drill/bogus for {t} s"\n'
           'sub("/rig/joint_states")\n"""Docs naming `/clock` and /drill/safety."""\n')
    assert graph_names_in(src) == {"/drill/speed_setpoint", "/drill/bogus", "/clock", "/drill/safety"}


def test_every_topic_the_python_side_names_is_in_the_table():
    known = set(topics.TOPICS) | set(topics.SERVICES)
    used: dict[str, set[str]] = {}
    for path in SOURCES:
        for name in graph_names_in(path.read_text()):
            used.setdefault(name, set()).add(str(path.relative_to(ROOT)))
    # The scan reaches the package (its docstrings name /joint_states) and the graph tests.
    assert "/joint_states" in used and len(SOURCES) > 20, (sorted(used), len(SOURCES))
    assert {"/drill/plant", "/drill/operator"} <= ENCLAVES, ENCLAVES
    unknown = {n: sorted(files) for n, files in used.items() if n not in known | NOT_TOPICS}
    assert not unknown, f"names not in {TABLE.relative_to(ROOT)}: {unknown}"
