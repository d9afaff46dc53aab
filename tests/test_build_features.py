"""One feature set per dependency, whichever command builds the Rust code.

`make setup` builds the workspace's binaries once; colcon then builds drill_nodes alone,
maturin drill_py alone, and `cargo test` adds the dev-dependencies. Cargo resolves features per
command, and a crate whose feature set differs compiles again with everything above it, so a
command that resolves differently costs minutes of CI. workspace_hack/Cargo.toml asks for the
union; this test fails, naming the crate and the features, when a dependency change leaves it
incomplete."""

from __future__ import annotations

import subprocess
from collections import defaultdict

import pytest

from conftest import ROOT


def _feature_sets(*args: str) -> dict[str, set[str]]:
    """Registry package "name vX.Y.Z" -> the feature sets `cargo tree` resolves it with."""
    out = subprocess.run(
        ["cargo", "tree", "--prefix", "none", "-f", "{p}|{f}", *args],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    sets: dict[str, set[str]] = defaultdict(set)
    for line in out.splitlines():
        if "|" not in line:
            continue
        package, features = line.split("|", 1)
        package = package.replace("(proc-macro)", "").strip()
        if "(/" in package:
            continue  # a workspace (path) package: it rebuilds only if a dependency does
        sets[package].add(features.replace("(*)", "").strip())
    return sets


@pytest.fixture(scope="module")
def workspace() -> dict[str, set[str]]:
    return _feature_sets("--workspace", "-e", "normal,build")


@pytest.mark.parametrize("command, args", [
    ("colcon's build of drill_nodes", ("-p", "drill_nodes", "-e", "normal,build")),
    ("maturin's build of drill_py",
     ("-p", "drill_py", "--features", "drill_py/extension-module", "-e", "normal,build")),
    ("cargo test --workspace", ("--workspace", "-e", "normal,build,dev")),
    ("make security-build", ("-p", "drill_nodes", "--no-default-features", "--features", "security", "-e",
                             "normal,build")),
])
def test_a_dependency_resolves_as_in_the_workspace_build(workspace, command, args):
    differ = {package: sorted(sets - workspace[package])
              for package, sets in _feature_sets(*args).items()
              if package in workspace and sets - workspace[package]}
    # pyo3's own crates take extension-module only in maturin's build; nothing else depends on them.
    differ = {p: f for p, f in differ.items() if not p.startswith("pyo3")}
    if command == "make security-build":  # the feature itself, and the OID names its certificates use
        differ = {p: f for p, f in differ.items() if p.split()[0] not in ("rustdds", "ros2-client", "const-oid")}
    assert not differ, (
        f"{command} resolves these crates with features the workspace build does not; add them "
        f"to workspace_hack/Cargo.toml: {differ} (workspace: "
        f"{ {p: sorted(workspace[p]) for p in differ} })")
