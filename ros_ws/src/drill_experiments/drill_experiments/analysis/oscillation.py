"""Time-domain measures of a (stick-slip) oscillation over an analysis window.

Amplitude here is always half the peak-to-peak excursion, (max - min) / 2, of the signal in the
window: for stick-slip, where the bit speed swings between about zero and twice its mean, it is
what one reads off a time plot such as the thesis's Figs. 4.30-4.35, and it needs no choice of
spectral window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Below this severity the speed stays within +-2 % of its mean, the thesis's own criterion of
# a held speed (section 3.7): no oscillation to give a frequency for.
STEADY_SEVERITY = 0.02
# Cycles that cover less than this fraction of the window are a decaying transient (the ring
# after a brake is applied), not a sustained oscillation.
SUSTAINED_FRACTION = 0.5


@dataclass(frozen=True)
class Oscillation:
    mean: float
    minimum: float
    maximum: float
    amplitude: float        # half peak-to-peak
    severity: float         # (max - min) / (2 mean), the stick-slip severity of drill_msgs/Spectrum
    cycle_frequency: float  # [Hz] from mean crossings; NaN if steady, transient or < 2 cycles
    cycles: int
    cycles_span: float      # [s] from the first counted crossing to the last

    @property
    def steady(self) -> bool:
        return not self.severity > STEADY_SEVERITY


def cycle_frequency(t: np.ndarray, x: np.ndarray, hysteresis: float = 0.25
                    ) -> tuple[float, int, float]:
    """Frequency [Hz] of a periodic signal from its upward crossings of the mean.

    A crossing counts only after the signal has dipped below mean - h and then risen above
    mean + h (h = ``hysteresis`` x standard deviation), so ripple riding on the crossing, such
    as the rig's 22 Hz torsional mode, is not counted as extra cycles. Frequency =
    (crossings - 1) / (time from first to last crossing); NaN with fewer than two. Returns
    (frequency, cycles, time from first to last crossing).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    m, h = float(np.mean(x)), hysteresis * float(np.std(x))
    crossings: list[float] = []
    armed = False
    for i in range(1, len(x)):
        if x[i] < m - h:
            armed = True
        elif armed and x[i] > m + h:
            # Interpolate where the segment before the trigger crossed the mean itself.
            j = i
            while j > 0 and x[j - 1] > m:
                j -= 1
            if j > 0 and x[j] != x[j - 1]:
                crossings.append(t[j - 1] + (m - x[j - 1]) * (t[j] - t[j - 1]) / (x[j] - x[j - 1]))
            else:
                crossings.append(t[j])
            armed = False
    if len(crossings) < 2:
        return math.nan, 0, 0.0
    span = crossings[-1] - crossings[0]
    return (len(crossings) - 1) / span, len(crossings) - 1, span


def oscillation(t: np.ndarray, x: np.ndarray) -> Oscillation:
    """Mean, extremes, half peak-to-peak amplitude, severity and cycle frequency of ``x``."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        raise ValueError("no samples in the window")
    mean, lo, hi = float(np.mean(x)), float(np.min(x)), float(np.max(x))
    severity = (hi - lo) / (2.0 * mean) if mean != 0 else math.inf
    t = np.asarray(t, dtype=float)
    freq, cycles, span = cycle_frequency(t, x)
    if not severity > STEADY_SEVERITY or span < SUSTAINED_FRACTION * (t[-1] - t[0]):
        freq = math.nan
    return Oscillation(mean=mean, minimum=lo, maximum=hi, amplitude=(hi - lo) / 2.0,
                       severity=severity, cycle_frequency=freq, cycles=cycles, cycles_span=span)


def percent_change(before: float, after: float) -> float:
    """[%] change from ``before`` to ``after``: -40 means ``after`` is 40 % lower."""
    if before == 0 or not math.isfinite(before) or not math.isfinite(after):
        return math.nan
    return 100.0 * (after - before) / abs(before)
