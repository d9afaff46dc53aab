"""The distributed string's runs (`well_run`, experiment ``well``): the string cell by cell
from ``/drill/string_profile``, and the stick-slip figures a drilling engineer reads off a run.

Only the bags that carry the profile pay for reading it: ``bagdata``'s readers skip the topic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..live import topics
from .bag_analysis import BagResult
from .bagdata import BagError

# The bit is stuck below this speed [rad/s]; the same threshold as drill_core's Well B tests.
STUCK_SPEED = 0.1
# Slip onsets are counted from here on [s after the window opens]: the start-up is not a cycle.
SKIP_START = 10.0


@dataclass
class StringProfileData:
    """The string along its length over time: rows are messages, columns cells."""

    t: np.ndarray              # [s] sim time, shape (n,)
    measured_depth: np.ndarray  # [m] cell centres, shape (m,)
    angular_speed: np.ndarray  # [rad/s] shape (n, m)
    torque: np.ndarray         # [N m] shape (n, m)
    stuck: np.ndarray          # bool, shape (n, m)


def read_string_profile(bag_dir: Path) -> StringProfileData | None:
    """The bag's ``/drill/string_profile``, or None if it has none; BagError if the cells
    change from one message to the next (a profile of another string)."""
    from rosbags.highlevel import AnyReader
    rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    depth = None
    with AnyReader([Path(bag_dir)]) as reader:
        conns = [c for c in reader.connections if c.topic == topics.STRING_PROFILE]
        if not conns:
            return None
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            d = np.asarray(m.measured_depth, dtype=float)
            if depth is None:
                depth = d
            elif d.shape != depth.shape or not np.array_equal(d, depth):
                raise BagError(f"{topics.STRING_PROFILE}: the cells changed at "
                               f"t = {m.header.stamp.sec + m.header.stamp.nanosec * 1e-9:.3f} s")
            rows.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                         np.asarray(m.angular_speed, dtype=float),
                         np.asarray(m.torque, dtype=float), np.asarray(m.stuck, dtype=bool)))
    if not rows:
        return None
    order = np.argsort([r[0] for r in rows], kind="stable")
    return StringProfileData(t=np.asarray([rows[i][0] for i in order]), measured_depth=depth,
                             angular_speed=np.stack([rows[i][1] for i in order]),
                             torque=np.stack([rows[i][2] for i in order]),
                             stuck=np.stack([rows[i][3] for i in order]))


@dataclass
class WellMetrics:
    period: float          # [s] mean time between slip onsets, NaN with fewer than two
    onsets: int            # slip onsets counted
    stuck_share: float     # share of the window with the bit below STUCK_SPEED
    bit_max: float         # [rad/s]
    surface_torque_max: float  # [N m] the largest torque the top drive transmitted


def well_metrics(r: BagResult) -> WellMetrics:
    """Stick-slip of a well run in its window: period from the bit speed's up-crossings of the
    setpoint after SKIP_START, the share of time stuck, the peaks."""
    j, e = r.bag.joints, r.bag.experiment
    lo, hi = r.window
    inside = (j["t"] >= lo) & (j["t"] <= hi)
    t, w = j["t"][inside], j["omega_bit"][inside]
    level = e.setpoint if e.setpoint is not None else float(np.mean(w))
    up = np.nonzero((w[:-1] < level) & (w[1:] >= level))[0]
    crossings = t[up] + (level - w[up]) / (w[up + 1] - w[up]) * (t[up + 1] - t[up])
    crossings = crossings[crossings > lo + SKIP_START]
    period = (float((crossings[-1] - crossings[0]) / (len(crossings) - 1))
              if len(crossings) >= 2 else math.nan)
    tor = r.bag.torsion
    in_t = (tor["t"] >= lo) & (tor["t"] <= hi)
    # StringTorsion's sign is k φ: minus the surface torque.
    surface = -tor["string_torque"][in_t]
    return WellMetrics(period=period, onsets=len(crossings),
                       stuck_share=float(np.mean(np.abs(w) < STUCK_SPEED)) if w.size else math.nan,
                       bit_max=float(np.max(w)) if w.size else math.nan,
                       surface_torque_max=float(np.max(surface)) if surface.size else math.nan)
