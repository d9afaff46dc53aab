"""The Rust nodes as ROS installs them: what `make colcon-build` leaves in ros_ws/install.

`make colcon-build` runs `colcon build` in ros_ws on drill_msgs, drill_experiments and
drill_nodes (ros_ws/src/drill_nodes -> ../../drill_nodes, build type ament_cargo, built by
colcon-ros-cargo through `cargo ament-build`). A ROS user then sources
ros_ws/install/setup.bash and types `ros2 run drill_nodes drill_plant`. These tests check the
install layout that command relies on: the executables in <prefix>/lib/drill_nodes/, the
package's ament index entries and its package.xml under share/.

The `ros2` CLI (ros2cli, ros2run) is not on PyPI, so the wheels in .venv do not have it.
`ros2_run_executable()` below does what ros2run does instead: ament_index's get_package_prefix
(the first prefix on AMENT_PREFIX_PATH with share/ament_index/resource_index/packages/<pkg>),
then <prefix>/lib/<pkg>/<exe>, which must be an executable file. It resolves against the
environment of a bash that sourced ros_ws/install/setup.bash (and nothing else that sets
AMENT_PREFIX_PATH), and the executable found is run in that environment. The run is a real one
that ends at argument validation (an undeclared parameter: exit status 2), before the node
opens any DDS socket; discovery is pinned to localhost and to a random ROS_DOMAIN_ID in 100-199
anyway.

Needs `make colcon-build` (`make test-python` runs it first); without it the tests fail, on
purpose, rather than skip:

    make colcon-build && source env.sh && python -m pytest -q tests/test_colcon_install.py
"""

from __future__ import annotations

import os
import random
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / "ros_ws" / "install"
PKG = "drill_nodes"
PREFIX = INSTALL / PKG
NODES = ["drill_plant", "drill_controller", "drill_spectrum"]
# Every binary of the crate (Cargo finds them as src/bin/*.rs; drill_nodes/Cargo.toml names only
# drill_sim), so that one added later is checked too.
EXECUTABLES = sorted(p.stem for p in (ROOT / PKG / "src" / "bin").glob("*.rs"))
RESOURCE_INDEX = PREFIX / "share" / "ament_index" / "resource_index"


def _need_install() -> None:
    if not (PREFIX / "lib" / PKG).is_dir() or not (INSTALL / "setup.bash").is_file():
        pytest.fail(f"no colcon install of {PKG} in {INSTALL}: run `make colcon-build` first")


def sourced_env() -> dict[str, str]:
    """The environment of a bash that sourced ros_ws/install/setup.bash.

    Whatever the test runner's shell put on the ament/colcon paths (env.sh overlays the same
    install) is dropped first, so what resolves below resolves through setup.bash alone.
    """
    base = {k: v for k, v in os.environ.items()
            if k not in ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH", "CMAKE_PREFIX_PATH")}
    base["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    base["ROS_DOMAIN_ID"] = str(random.randint(100, 199))
    r = subprocess.run(
        ["bash", "-c", 'source "$1" >&2 && env -0', "bash", str(INSTALL / "setup.bash")],
        env=base, capture_output=True, timeout=60,
    )
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    env = dict(entry.split("=", 1) for entry in r.stdout.decode().split("\0") if "=" in entry)
    env.pop("_", None)
    return env


def ros2_run_executable(package: str, executable: str, env: dict[str, str]) -> Path:
    """Where `ros2 run <package> <executable>` finds the executable, as ros2run looks it up."""
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes:
        marker = Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package
        if marker.is_file():
            break
    else:
        raise LookupError(f"Package '{package}' not found (AMENT_PREFIX_PATH={prefixes})")
    candidate = Path(prefix) / "lib" / package / executable
    if not (candidate.is_file() and os.access(candidate, os.X_OK)):
        raise LookupError(f"No executable found: {candidate}")
    return candidate


def test_the_crate_has_the_nodes_and_drill_sim():
    assert set(NODES) | {"drill_sim"} <= set(EXECUTABLES), EXECUTABLES


@pytest.mark.parametrize("exe", EXECUTABLES)
def test_executable_is_installed_where_ros2_run_looks(exe: str):
    _need_install()
    path = PREFIX / "lib" / PKG / exe
    assert path.is_file(), f"{path} is missing"
    assert os.access(path, os.X_OK), f"{path} is not executable"


def test_ament_index_registers_the_package():
    _need_install()
    # `packages/<pkg>` is what ament_index (and so ros2 run, ros2 pkg list) finds a package by;
    # `rust_packages/<pkg>` is colcon-ros-cargo's own, for Cargo [patch] lookups by dependents.
    for resource in ("packages", "rust_packages"):
        marker = RESOURCE_INDEX / resource / PKG
        assert marker.is_file(), f"no ament index entry {marker}"
    # colcon's own record, which `setup.bash` chains through, and the hook that puts the prefix
    # on AMENT_PREFIX_PATH.
    assert (PREFIX / "share" / "colcon-core" / "packages" / PKG).is_file()
    assert (PREFIX / "share" / PKG / "hook" / "ament_prefix_path.sh").is_file()


def test_package_xml_is_installed():
    _need_install()
    installed = PREFIX / "share" / PKG / "package.xml"
    assert installed.is_file(), f"{installed} is missing"
    root = ET.parse(installed).getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == PKG
    assert root.findtext("export/build_type") == "ament_cargo"
    assert installed.read_bytes() == (ROOT / PKG / "package.xml").read_bytes()


def test_setup_bash_puts_the_package_on_ament_prefix_path():
    _need_install()
    env = sourced_env()
    assert str(PREFIX) in env["AMENT_PREFIX_PATH"].split(os.pathsep)
    assert ros2_run_executable(PKG, "drill_plant", env) == PREFIX / "lib" / PKG / "drill_plant"
    with pytest.raises(LookupError):
        ros2_run_executable(PKG, "no_such_node", env)
    with pytest.raises(LookupError):
        ros2_run_executable("no_such_package", "drill_plant", env)


@pytest.mark.parametrize("node", NODES)
def test_ros2_run_node_rejects_an_undeclared_parameter(node: str):
    """`ros2 run drill_nodes <node> --ros-args -p nosuch:=1`: exit 2 before any DDS traffic."""
    _need_install()
    env = sourced_env()
    exe = ros2_run_executable(PKG, node, env)
    r = subprocess.run(
        [str(exe), "--ros-args", "-p", "nosuch:=1"],
        env=env, capture_output=True, text=True, timeout=30,
    )
    assert r.returncode == 2, f"{exe}: exit {r.returncode}\n{r.stderr}"
    assert "not declared" in r.stderr or "unknown" in r.stderr, r.stderr
    assert "nosuch" in r.stderr, r.stderr


def test_ros2_run_drill_sim():
    _need_install()
    env = sourced_env()
    r = subprocess.run(
        [str(ros2_run_executable(PKG, "drill_sim", env)), "--help"],
        env=env, capture_output=True, text=True, timeout=30,
    )
    assert r.returncode == 0, r.stderr
    assert "Usage: drill_sim" in r.stdout
