"""The thesis's programme as the Rust core defines it, read from `drill_sim programme --format
json`: Table 3.2's scenarios (names, setpoint, feedback, load steps, settling, window) and
Table 4.4's sweep defaults (speeds, brake modes and their aliases, brake force, ramp time).
The live runs (`experiments`) and the batch runs (`drill_sim scenario`, `drill_sim sweep`) so
share one definition. Needs no ROS 2.

`drill_sim` is the one on PATH (`source env.sh` puts target/release there), or $DRILL_SIM.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
from typing import Any


class ProgrammeError(RuntimeError):
    """drill_sim could not be found or run, or printed no programme."""


def drill_sim() -> str:
    exe = os.environ.get("DRILL_SIM") or shutil.which("drill_sim")
    if not exe:
        raise ProgrammeError("drill_sim is not on PATH (run `source env.sh` after `make build`, "
                             "or set DRILL_SIM to the binary)")
    return exe


@functools.cache
def programme() -> dict[str, Any]:
    """`drill_sim programme --format json`, parsed (once per process)."""
    exe = drill_sim()
    try:
        r = subprocess.run([exe, "programme", "--format", "json"], capture_output=True,
                           text=True, timeout=30, check=False)
    except OSError as e:
        raise ProgrammeError(f"{exe}: {e}") from None
    if r.returncode != 0:
        raise ProgrammeError(f"{exe} programme --format json: exit {r.returncode}: "
                             f"{r.stderr.strip()}")
    try:
        doc = json.loads(r.stdout)
    except json.JSONDecodeError as e:
        raise ProgrammeError(f"{exe} programme --format json: not JSON ({e})") from None
    if not isinstance(doc, dict) or not {"scenarios", "sweep"} <= doc.keys():
        raise ProgrammeError(f"{exe} programme --format json: no scenarios and sweep")
    return doc


def scenario_table() -> dict[str, Any]:
    """Table 3.2: setpoint, settling, load delays, transient, window and the five cases."""
    return programme()["scenarios"]


def sweep_defaults() -> dict[str, Any]:
    """Table 4.4: controller, rpm, brakes, brake_aliases, brake_force, ramp_time, ..."""
    return programme()["sweep"]


def brake_mode(name: str) -> str:
    """The canonical name of a sweep brake mode (`ramped` -> `ramp`); KeyError if unknown."""
    sw = sweep_defaults()
    name = sw["brake_aliases"].get(name, name)
    if name not in sw["brakes"]:
        raise KeyError(name)
    return name
