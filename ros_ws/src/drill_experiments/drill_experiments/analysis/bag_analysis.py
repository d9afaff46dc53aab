"""The numbers ``analyze`` reports: per bag, and gathered into the thesis's tables.

Per bag (``analyze_bag``): the analysis window, spectra of bit speed and string torque by both
methods of ``spectra``, their peaks, and the time-domain oscillation measures of
``oscillation``. Across bags: the Table 4.6 grid of the speed sweep (``table_4_6``), the
controlled/uncontrolled pairs of the rig experiment (``rig_pairs``), and per-scenario claims of
Fig. 3.13 (``scenario_metrics``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..live import topics
from ..programme.thesis_values import (RIG_CONTROL_CHANGE_PCT, RIG_UNCONTROLLED_100RPM,
                                       TABLE_4_6_PEAK_HZ, table_4_6_row, torsional_mode_hz)
from .bagdata import BRAKE_MODES, BagData, BagError
from .oscillation import Oscillation, oscillation, percent_change
from .spectra import Peak, Spectrum, sample_rate, thesis_spectrum, to_uniform, welch_spectrum

SIGNALS = ("bit_speed", "string_torque")
METHODS = ("thesis", "welch")
MIN_WINDOW_S = 2.0


@dataclass(frozen=True)
class Settings:
    fs_thesis: float = 30.0         # [Hz] the rig DAQ's rate (Appendix D)
    welch_resolution: float = 0.05  # [Hz] wanted Welch bin spacing
    fmin: float = 0.05              # [Hz] peaks are searched above this


@dataclass
class BagResult:
    bag: BagData
    window: tuple[float, float]
    fs: float                                  # [Hz] recorded /joint_states rate
    filled: int                                # samples missing from the grid (interpolated)
    spectra: dict[str, dict[str, Spectrum]]    # signal -> method -> spectrum
    peaks: dict[str, dict[str, Peak]]
    bit: Oscillation
    top: Oscillation
    welch_line_amplitude: float                # bit speed, at the Welch peak
    torque_max_abs: float = math.nan           # [N m] max |string torque| in the window
    torque_mean: float = math.nan              # [N m] mean string torque in the window
    notes: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.bag.experiment.name

    @property
    def rpm(self) -> float | None:
        """Nominal set speed [rpm], from experiment.yaml or else from its setpoint."""
        e = self.bag.experiment
        if e.rpm is not None:
            return e.rpm
        return e.setpoint * 60.0 / (2.0 * math.pi) if e.setpoint is not None else None

    @property
    def torsion_ratio(self) -> float:
        """max |string torque| over |mean string torque| in the window (see the report)."""
        return self.torque_max_abs / abs(self.torque_mean) if self.torque_mean else math.nan

    @property
    def bit_peak_over_motor(self) -> float:
        return self.bit.maximum / self.top.mean if self.top.mean else math.nan


def _window(bag: BagData) -> tuple[tuple[float, float], list[str]]:
    t = bag.joints["t"]
    e = bag.experiment
    notes: list[str] = []
    if e.window is not None:
        lo, hi = e.window
    elif e.disturbance_at is not None:
        lo, hi = e.disturbance_at, t[-1]
        notes.append("no window in experiment.yaml: analysed from the disturbance to the end")
    else:
        lo, hi = t[0], t[-1]
        notes.append("no window in experiment.yaml: analysed the whole bag")
    clipped = (max(lo, t[0]), min(hi, t[-1]))
    if clipped[1] - clipped[0] < MIN_WINDOW_S:
        raise BagError(f"window [{lo:g}, {hi:g}] s holds {max(clipped[1] - clipped[0], 0):.3g} s "
                       f"of data (the bag covers {t[0]:.3g}-{t[-1]:.3g} s)")
    if clipped != (lo, hi):
        notes.append(f"window [{lo:g}, {hi:g}] s clipped to the data, "
                     f"[{clipped[0]:.3f}, {clipped[1]:.3f}] s")
    return clipped, notes


def _cut(series: dict[str, np.ndarray], name: str, window: tuple[float, float]
         ) -> tuple[np.ndarray, np.ndarray]:
    t = series["t"]
    sel = (t >= window[0]) & (t <= window[1]) & np.isfinite(series[name])
    return t[sel], series[name][sel]


def analyze_bag(bag: BagData, settings: Settings = Settings()) -> BagResult:
    """Spectra and oscillation measures of one bag over its window; BagError if unusable."""
    window, notes = _window(bag)
    t, w_bit = _cut(bag.joints, "omega_bit", window)
    _, w_top = _cut(bag.joints, "omega_top", window)
    if len(t) < 16:
        raise BagError(f"{len(t)} bit-speed samples in the window, need at least 16")
    fs = sample_rate(bag.joints["t"])
    _, _, filled = to_uniform(t, w_bit, fs)
    if filled:
        notes.append(f"{filled} {topics.JOINT_STATES} samples missing in the window "
                     "(filled by linear interpolation for Welch)")
    try:
        spectra = {"bit_speed": {"thesis": thesis_spectrum(t, w_bit, settings.fs_thesis),
                                 "welch": welch_spectrum(t, w_bit, settings.welch_resolution)}}
    except ValueError as e:
        raise BagError(f"bit speed: {e}") from None
    tt, torque = _cut(bag.torsion, "string_torque", window)
    result_torque = (math.nan, math.nan)
    if len(tt) >= 16:
        spectra["string_torque"] = {"thesis": thesis_spectrum(tt, torque, settings.fs_thesis),
                                    "welch": welch_spectrum(tt, torque, settings.welch_resolution)}
        result_torque = (float(np.max(np.abs(torque))), float(np.mean(torque)))
    else:
        notes.append(f"no {topics.STRING_TORSION} in the window: no torsion spectra")
    peaks = {s: {m: sp.peak(settings.fmin) for m, sp in by.items()} for s, by in spectra.items()}
    welch = spectra["bit_speed"]["welch"]
    return BagResult(
        bag=bag, window=window, fs=fs, filled=filled, spectra=spectra, peaks=peaks,
        bit=oscillation(t, w_bit), top=oscillation(t, w_top),
        welch_line_amplitude=welch.line_amplitude(peaks["bit_speed"]["welch"].frequency),
        torque_max_abs=result_torque[0], torque_mean=result_torque[1],
        notes=bag.notes + notes,
    )


# --- Table 4.6: the speed sweep -------------------------------------------------------------

@dataclass
class SweepCell:
    """One rpm x brake-mode cell: our peaks (one per bag found) and the thesis's value."""

    published: float
    thesis_method: list[float] = field(default_factory=list)
    welch: list[float] = field(default_factory=list)
    bags: list[str] = field(default_factory=list)


@dataclass
class SweepRow:
    rpm: int
    cells: dict[str, SweepCell]

    @property
    def rotary_hz(self) -> float:
        """Critical rotary frequency rpm/60 (eq. 3.22)."""
        return self.rpm / 60.0


def sweep_results(results: list[BagResult]) -> list[BagResult]:
    return [r for r in results if r.bag.experiment.kind == "sweep"]


def table_4_6(results: list[BagResult]) -> list[SweepRow]:
    """Rows 47...340 rpm of Table 4.6, every brake mode, with our sweep bags filled in."""
    rows = {rpm: SweepRow(rpm, {m: SweepCell(TABLE_4_6_PEAK_HZ[rpm][m]) for m in BRAKE_MODES})
            for rpm in TABLE_4_6_PEAK_HZ}
    for r in sweep_results(results):
        row = table_4_6_row(r.rpm) if r.rpm is not None else None
        if row is None:
            continue
        cell = rows[row].cells[r.bag.experiment.brake_mode]
        cell.thesis_method.append(r.peaks["bit_speed"]["thesis"].frequency)
        cell.welch.append(r.peaks["bit_speed"]["welch"].frequency)
        cell.bags.append(r.name)
    return list(rows.values())


# --- Section 4.12: the rig, controlled vs uncontrolled ---------------------------------------

@dataclass
class RigPair:
    rpm: float
    uncontrolled: BagResult | None
    controlled: BagResult | None
    published_change_pct: tuple[float, float] | None  # (frequency, amplitude), thesis

    @staticmethod
    def frequency(r: BagResult | None) -> float:
        """The oscillation frequency compared: the bit speed's cycle frequency (mean crossings)."""
        return r.bit.cycle_frequency if r is not None else math.nan

    @staticmethod
    def amplitude(r: BagResult | None) -> float:
        """The amplitude compared: half peak-to-peak bit speed in the window."""
        return r.bit.amplitude if r is not None else math.nan

    @property
    def frequency_change_pct(self) -> float:
        return percent_change(self.frequency(self.uncontrolled), self.frequency(self.controlled))

    @property
    def amplitude_change_pct(self) -> float:
        return percent_change(self.amplitude(self.uncontrolled), self.amplitude(self.controlled))

    @property
    def published_uncontrolled(self) -> dict[str, float] | None:
        return RIG_UNCONTROLLED_100RPM if round(self.rpm) == 100 else None


def rig_pairs(results: list[BagResult]) -> list[RigPair]:
    """Rig bags paired by nominal rpm (the last bag wins if a run has two of one kind)."""
    by_rpm: dict[int, dict[bool, BagResult]] = {}
    for r in results:
        e = r.bag.experiment
        if e.kind != "rig" or r.rpm is None:
            continue
        by_rpm.setdefault(int(round(r.rpm)), {})[bool(e.controlled)] = r
    return [RigPair(rpm, d.get(False), d.get(True), RIG_CONTROL_CHANGE_PCT.get(rpm))
            for rpm, d in sorted(by_rpm.items())]


# --- Fig. 3.13: scenarios ---------------------------------------------------------------------

def scenario_metrics(r: BagResult) -> dict[str, float]:
    """The measures Fig. 3.13 / 3.15 of the thesis make claims about."""
    return {
        "bit_mean": r.bit.mean, "bit_min": r.bit.minimum, "bit_max": r.bit.maximum,
        "severity": r.bit.severity,
        "cycle_frequency_hz": r.bit.cycle_frequency,
        "welch_peak_hz": r.peaks["bit_speed"]["welch"].frequency,
        "bit_peak_over_motor": r.bit_peak_over_motor,
        "torsion_over_steady": r.torsion_ratio,
        "backward_rad_s": min(r.bit.minimum, 0.0),
    }



# --- the model's own torsional mode, for the report --------------------------------------------

def params_torsional_mode(params_files: tuple[str, ...] | list[str], bag_dir: Path) -> tuple[float, str] | None:
    """(mode [Hz], paths) from a bag's params files, applied in order as the graph did, each
    searched from the working directory and from the bag's folder upwards; None if one cannot be
    found or together they lack the three values."""
    if not params_files:
        return None
    from ruamel.yaml import YAML
    merged: dict = {}
    found = []
    for name in params_files:
        candidates = [Path(name)] + [d / name for d in [bag_dir, *bag_dir.resolve().parents]]
        path = next((c for c in candidates if c.is_file()), None)
        if path is None:
            return None
        try:
            doc = YAML(typ="safe", pure=True).load(path.read_text())
            merged.update(doc["drill_plant"]["ros__parameters"])
        except Exception:  # a params file of another shape: fall back to the thesis's values
            return None
        found.append(str(path))
    try:
        return torsional_mode_hz(float(merged["top_drive.inertia"]), float(merged["bit.inertia"]),
                                 float(merged["string.stiffness"])), " + ".join(found)
    except (KeyError, TypeError, ValueError):
        return None
