"""Numbers the thesis publishes, to print beside ours (never to tune against).

Source: "Oscillatory Behaviour and Strategy to Reduce Drilling Vibration", PhD thesis, Brunel
University London, 2017 (digest: docs/model.md of the shared docs).
"""

from __future__ import annotations

import math

# Table 4.6 of the thesis: measured peak frequency [Hz] of the bit-speed spectrum on the rig
# (single-sided |FFT| at fs = 30 Hz, Appendix D), per set speed [rpm] and brake mode. The
# thesis's "force brake" (linear actuator) is our "ramp" mode.
TABLE_4_6_PEAK_HZ: dict[int, dict[str, float]] = {
    47: {"none": 1.32, "sudden": 1.37, "ramp": 1.72},
    100: {"none": 2.74, "sudden": 3.88, "ramp": 3.97},
    170: {"none": 3.88, "sudden": 3.96, "ramp": 4.21},
    216: {"none": 4.60, "sudden": 4.62, "ramp": 4.38},
    260: {"none": 5.20, "sudden": 5.25, "ramp": 5.46},
    340: {"none": 5.81, "sudden": 5.81, "ramp": 5.96},
}
# Table 4.4 lists 215 and 216 rpm for the same row; rpm within this many of a row match it.
TABLE_4_6_RPM_TOLERANCE = 2.0

# Section 4.12 of the thesis (rig, 1 N brake after the speed settles, Figs. 4.30-4.35).
RIG_UNCONTROLLED_100RPM = {"frequency_hz": 0.212, "amplitude_rad_s": 6.58}
# Change uncontrolled -> controlled [%] of (oscillation frequency, amplitude); negative = cut.
RIG_CONTROL_CHANGE_PCT: dict[int, tuple[float, float]] = {100: (-40.0, -58.0), 150: (-41.0, -71.0)}
RIG_RPMS = (50, 100, 150)

# Fig. 3.13 / 3.15 of the thesis: open-loop field string with load, setpoint 6 rad/s.
FIG_3_13 = {
    "frequency_hz": 0.2,             # stick-slip at about 0.2 Hz
    "bit_peak_over_motor": 4.0,      # bit speed peaks at more than 4x the motor speed
    "backward_rad_s": -0.12,         # it briefly turns backwards, about 0.12 rad/s
    "torsion_over_steady": 5.0,      # string torsion about 5x what steady drilling needs
}

# Rig parameters of Table 4.5, for the linear torsional mode when no params file is at hand.
RIG_J1, RIG_J2, RIG_K = 0.004615, 0.00192148, 26.32


def torsional_mode_hz(j1: float = RIG_J1, j2: float = RIG_J2, k: float = RIG_K) -> float:
    """[Hz] natural frequency of the free two-inertia string, sqrt(k (J1 + J2) / (J1 J2)) / 2 pi."""
    return math.sqrt(k * (j1 + j2) / (j1 * j2)) / (2.0 * math.pi)


def table_4_6_row(rpm: float) -> int | None:
    """The Table 4.6 row a set speed belongs to, or None."""
    for row in TABLE_4_6_PEAK_HZ:
        if abs(rpm - row) <= TABLE_4_6_RPM_TOLERANCE:
            return row
    return None
