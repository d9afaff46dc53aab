"""The Markdown report of ``analyze``: tables with the thesis's numbers beside ours."""

from __future__ import annotations

import datetime as _dt
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..live import topics
from ..programme.thesis_values import FIG_3_13, TABLE_4_6_PEAK_HZ, table_4_6_row
from .bag_analysis import (BagResult, RigPair, Settings, rig_pairs, scenario_metrics,
                           sweep_results, table_4_6)
from .bagdata import BRAKE_MODES
from .spectra import alias_frequency

# A spectral peak below this fraction of the signal's mean is the largest ripple of a flat
# spectrum -- integration and rounding noise of a speed that is constant to within 1 ppm --
# so its frequency means nothing and is flagged. Real transients are orders of magnitude above.
FLAT_FRACTION = 1e-6


@dataclass
class Figures:
    """Paths (relative to the report) of the figures drawn, by what they show."""

    timeseries: dict[str, str] = field(default_factory=dict)   # bag name -> path
    sweep_spectra: dict[int, str] = field(default_factory=dict)  # rpm -> path
    peaks_vs_rpm: str | None = None
    depth_time: dict[str, str] = field(default_factory=dict)  # bag name -> path


@dataclass
class Failure:
    bag: Path
    reason: str


def fmt(x: float | None, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{x:.{digits}g}"


def pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{x:+.0f} %"


def is_flat(r: BagResult, method: str, signal: str = "bit_speed") -> bool:
    level = r.bit.mean if signal == "bit_speed" else r.torque_mean
    return r.peaks[signal][method].amplitude < FLAT_FRACTION * max(abs(level), 1e-12)


def is_line(r: BagResult, method: str) -> bool:
    """The bit-speed peak is a spectral line: not flat, not the low-frequency edge."""
    return not (is_flat(r, method) or r.peaks["bit_speed"][method].at_lower_bound)


def _peak(r: BagResult, method: str, signal: str = "bit_speed") -> str:
    if signal not in r.peaks:
        return "–"
    p = r.peaks[signal][method]
    flag = "\\*" if is_flat(r, method, signal) else ("↓" if p.at_lower_bound else "")
    amp = r.welch_line_amplitude if (method == "welch" and signal == "bit_speed") else p.amplitude
    return f"{fmt(p.frequency)}{flag} / {fmt(amp)}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _brake(r: BagResult) -> str:
    e = r.bag.experiment
    if e.brake_mode == "none":
        return "none"
    parts = [e.brake_mode]
    if e.brake_force is not None:
        parts.append(f"{e.brake_force:g} N")
    if e.brake_mode == "ramp" and e.brake_ramp_time:
        parts.append(f"over {e.brake_ramp_time:g} s")
    if e.brake_at is not None:
        parts.append(f"at {e.brake_at:g} s")
    return " ".join(parts)


def _cells(values: list[float], flags: list[str]) -> str:
    return ", ".join(fmt(v) + f for v, f in zip(values, flags)) if values else "–"


def _flag(r: BagResult, method: str) -> str:
    if is_flat(r, method):
        return "\\*"
    return "↓" if r.peaks["bit_speed"][method].at_lower_bound else ""


def _fig(lines: list[str], caption: str, rel: str | None) -> None:
    if rel:
        lines += [f"![{caption}]({rel})", ""]


def _header(results: list[BagResult], failures: list[Failure], settings: Settings,
            root: Path, mode_hz: float) -> list[str]:
    kinds: dict[str, int] = {}
    for r in results:
        kinds[r.bag.experiment.kind] = kinds.get(r.bag.experiment.kind, 0) + 1
    rates = sorted({round(r.fs, 3) for r in results})
    params = sorted({r.bag.experiment.params_file or "?" for r in results})
    welch = [r.spectra["bit_speed"]["welch"] for r in results]
    res = sorted({round(w.resolution, 4) for w in welch})
    lines = [
        f"# Bag analysis: {root.name}",
        "",
        f"Written by `analyze` on {_dt.date.today().isoformat()} from {len(results)} bag(s) under "
        f"`{root}`" + (f" ({len(failures)} more could not be read, see the end)" if failures else "")
        + ".",
        "",
        "- Experiments: " + ", ".join(f"{k} × {n}" for k, n in sorted(kinds.items()))
        + "; parameter files: " + ", ".join(f"`{p}`" for p in params) + ".",
        f"- Time axis: the header stamps of `{topics.JOINT_STATES}` (the plant's simulated time), "
        "not the recorder's log time. Sample rate from the stamps: "
        + ", ".join(f"{x:g} Hz" for x in rates) + ".",
        "- Analysis window: each bag's `window` from `experiment.yaml` (after the disturbance), "
        "listed in the table of all bags.",
        f"- **Thesis method** (Appendix D): bit speed read at fs = {settings.fs_thesis:g} Hz as the "
        f"rig's DAQ did, with no anti-alias filter (every n-th sample when the recorded rate is a "
        f"multiple of {settings.fs_thesis:g} Hz, otherwise the value at each tick on the line "
        "between the two recorded samples around it); mean removed so the DC bin does not "
        "dominate; single-sided |FFT| magnitude 2|X_k|/N, rectangular window, one FFT over the "
        f"whole window. Everything above {settings.fs_thesis / 2:g} Hz folds back: "
        + (f"the rig's {mode_hz:.1f} Hz torsional mode appears at "
           f"{alias_frequency(mode_hz, settings.fs_thesis):.2f} Hz."
           if mode_hz > settings.fs_thesis / 2 else
           f"the rig's {mode_hz:.1f} Hz torsional mode lies below that and appears where it is."),
        f"- **Welch**: `scipy.signal.welch` on the full-rate samples, Hann window, 50 % overlap, "
        f"segments for {settings.welch_resolution:g} Hz resolution or the whole window if shorter "
        "(bins: " + ", ".join(f"{x:g} Hz" for x in res) + "); as a single-sided amplitude in "
        "rad/s. Its amplitude column is the line amplitude (power within ±3 bins of the peak over "
        "the window's noise bandwidth), free of scalloping.",
        f"- Peaks: the largest bin above {settings.fmin:g} Hz. A peak marked \\* is below "
        f"{FLAT_FRACTION:.0e} × the signal's mean: the spectrum is flat (numerical noise) and "
        "its frequency means nothing. A peak marked ↓ is the lowest bin searched: the spectrum "
        "falls from the lowest frequencies, because the window holds a slow transient (the speed "
        "settling after the disturbance) rather than a periodic oscillation; `--fmin 0.5` shows "
        "the largest line above it.",
        "- Amplitude of an oscillation (rig, scenarios): half the peak-to-peak bit speed in the "
        "window, (max − min)/2. Oscillation frequency: from upward crossings of the mean with a "
        "hysteresis of ±0.25 standard deviations, so ripple is not counted as cycles; no "
        "frequency (–) where the speed stays within ±2 % of its mean, or where the cycles cover "
        "less than half the window (a transient ringing down, not a sustained oscillation). "
        "A window that starts at the disturbance holds its transient, which the half "
        "peak-to-peak includes.",
        "",
    ]
    return lines


def _all_bags(results: list[BagResult]) -> list[str]:
    rows = []
    for r in results:
        e = r.bag.experiment
        ctl = e.controller or "?"
        if e.kind == "rig" and e.controlled is not None:
            ctl += " (controlled)" if e.controlled else " (uncontrolled)"
        rows.append([
            f"`{r.bag.path.name}`", e.kind, ctl, fmt(r.rpm), _brake(r),
            f"{r.window[0]:g}–{r.window[1]:g}", fmt(r.fs, 4), fmt(r.bit.mean), fmt(r.bit.amplitude),
            fmt(r.bit.severity, 2), _peak(r, "thesis"), _peak(r, "welch"),
            _peak(r, "thesis", "string_torque"), _peak(r, "welch", "string_torque"),
        ])
    return ["## All bags", "",
            "Peaks as frequency [Hz] / amplitude (bit speed in rad/s, string torque in N m).", ""] + \
        _table(["bag", "experiment", "controller", "rpm", "brake", "window [s]", "fs [Hz]",
                "bit mean [rad/s]", "bit half p-p [rad/s]", "severity",
                "bit peak, thesis method", "bit peak, Welch", "torque peak, thesis method",
                "torque peak, Welch"], rows) + [""]


def _sweep(results: list[BagResult], figures: Figures, settings: Settings) -> list[str]:
    rows = table_4_6(results)
    found = sweep_results(results)
    by_name = {r.name: r for r in found}
    fs = f"{settings.fs_thesis:g} Hz"
    header = ["rpm", "rpm/60 [Hz]"]
    for m in BRAKE_MODES:
        header += [f"{m}: ours, FFT {fs}", f"{m}: ours, Welch", f"{m}: thesis"]
    body = []
    for row in rows:
        cells = [str(row.rpm), f"{row.rotary_hz:.3f}"]
        for m in BRAKE_MODES:
            c = row.cells[m]
            rs = [by_name[b] for b in c.bags]
            cells += [_cells(c.thesis_method, [_flag(r, "thesis") for r in rs]),
                      _cells(c.welch, [_flag(r, "welch") for r in rs]), f"{c.published:.2f}"]
        body.append(cells)
    lines = ["## Speed sweep against Table 4.6", "",
             f"{len(found)} sweep bag(s). Peak frequency [Hz] of the bit-speed spectrum per set "
             "speed and brake mode, ours by both methods, beside the thesis's measured values "
             "(Table 4.6 of the thesis; its \"force brake\" is our ramp brake). – : no bag; "
             "\\* and ↓ as above.", ""]
    lines += _table(header, body) + [""]
    _fig(lines, "Peak frequency against set speed", figures.peaks_vs_rpm)
    for rpm, rel in sorted(figures.sweep_spectra.items()):
        _fig(lines, f"Spectra at {rpm} rpm", rel)
    return lines


def _rig(pairs: list[RigPair], figures: Figures) -> list[str]:
    lines = ["## Rig experiment (section 4.12): controlled vs uncontrolled", "",
             "Bit speed in the window after the brake. Frequency: cycle frequency from mean "
             "crossings; amplitude: half peak-to-peak; change = (controlled − uncontrolled) / "
             "uncontrolled. Thesis: uncontrolled at 100 rpm 0.212 Hz and 6.58 rad/s; control "
             "changed frequency/amplitude by −40 %/−58 % at 100 rpm and −41 %/−71 % at 150 rpm.",
             ""]
    body = []
    for p in pairs:
        pub = p.published_uncontrolled
        ch = p.published_change_pct
        body.append([
            fmt(p.rpm),
            fmt(p.frequency(p.uncontrolled)), fmt(p.amplitude(p.uncontrolled)),
            fmt(p.frequency(p.controlled)), fmt(p.amplitude(p.controlled)),
            pct(p.frequency_change_pct), pct(p.amplitude_change_pct),
            fmt(pub["frequency_hz"]) if pub else "–", fmt(pub["amplitude_rad_s"]) if pub else "–",
            pct(ch[0]) if ch else "–", pct(ch[1]) if ch else "–",
            (fmt(p.uncontrolled.peaks["bit_speed"]["welch"].frequency) if p.uncontrolled else "–")
            + " / " + (fmt(p.controlled.peaks["bit_speed"]["welch"].frequency) if p.controlled else "–"),
        ])
    lines += _table(["rpm", "uncontrolled f [Hz]", "uncontrolled A [rad/s]", "controlled f [Hz]",
                     "controlled A [rad/s]", "Δf ours", "ΔA ours", "thesis f unc. [Hz]",
                     "thesis A unc. [rad/s]", "Δf thesis", "ΔA thesis",
                     "Welch peak unc. / ctl. [Hz]"], body) + [""]
    for p in pairs:
        for r in (p.uncontrolled, p.controlled):
            if r is not None:
                _fig(lines, f"Rig {r.name}", figures.timeseries.get(r.name))
    return lines


def _scenarios(results: list[BagResult], figures: Figures) -> list[str]:
    scen = [r for r in results if r.bag.experiment.kind == "scenario"]
    lines = ["## Scenarios against Fig. 3.13", "",
             "Bit speed in the window. Torsion ratio = max |string torque| / |mean string torque| "
             "in the window: the mean is the average torque the string transmits over the window, "
             "our stand-in for what steady drilling needs (the thesis compares with a smooth run "
             "instead). Welch peak flags \\* and ↓ as in the method. Backward rotation = the lowest bit speed "
             "if below zero. The thesis's claims (open loop, with load, Figs. 3.13 and 3.15): "
             "stick-slip at about 0.2 Hz, bit peak more than 4 × motor speed, backwards about "
             "0.12 rad/s, torsion about 5 × steady.", ""]
    body = []
    for r in scen:
        m = scenario_metrics(r)
        body.append([r.name, r.bag.experiment.controller or "?", fmt(m["bit_mean"]),
                     fmt(m["bit_min"]), fmt(m["bit_max"]), fmt(m["severity"], 2),
                     fmt(m["cycle_frequency_hz"]), fmt(m["welch_peak_hz"]) + _flag(r, "welch"),
                     fmt(m["bit_peak_over_motor"]), fmt(m["torsion_over_steady"]),
                     fmt(m["backward_rad_s"])])
    body.append(["**thesis, Fig. 3.13** (open loop, load)", "open loop", "6 (setpoint)", "",
                 "", "", f"≈{FIG_3_13['frequency_hz']:g}", "",
                 f"> {FIG_3_13['bit_peak_over_motor']:g}", f"≈{FIG_3_13['torsion_over_steady']:g}",
                 f"≈{FIG_3_13['backward_rad_s']:g}"])
    lines += _table(["scenario", "controller", "bit mean [rad/s]", "bit min", "bit max",
                     "severity", "cycle f [Hz]", "Welch peak [Hz]", "bit max / motor mean",
                     "torsion ratio", "backward [rad/s]"], body) + [""]
    for r in scen:
        _fig(lines, f"Scenario {r.name}", figures.timeseries.get(r.name))
    return lines


def _wells(results: list[BagResult], figures: Figures) -> list[str]:
    from .well import SKIP_START, STUCK_SPEED, well_metrics
    wells = [r for r in results if r.bag.experiment.kind == "well"]
    lines = ["## The distributed string, live", "",
             "Runs of `well_run` on a plant running the distributed string (`string.model: "
             "distributed`), from rest. Period: mean time between the bit speed's up-crossings "
             f"of the setpoint, counted from {SKIP_START:g} s into the window. Stuck: share of "
             f"the window with the bit below {STUCK_SPEED:g} rad/s. Surface torque: the largest "
             "torque the top drive transmitted. The depth-time maps are `/drill/string_profile`; "
             "a stuck stretch of string is a band at 0 rad/s.", ""]
    body = []
    for r in wells:
        m = well_metrics(r)
        body.append([r.name, r.bag.experiment.controller or "?",
                     r.bag.experiment.params_file or "?", fmt(m.period), str(m.onsets),
                     f"{100 * m.stuck_share:.0f} %", fmt(m.bit_max), fmt(m.surface_torque_max / 1e3)])
    lines += _table(["run", "controller", "params", "period [s]", "slip onsets", "bit stuck",
                     "bit max [rad/s]", "surface torque max [kN m]"], body) + [""]
    for r in wells:
        _fig(lines, f"Well run {r.name}", figures.timeseries.get(r.name))
        _fig(lines, f"Well run {r.name}: the string against depth and time",
             figures.depth_time.get(r.name))
    return lines


def _differences(results: list[BagResult], pairs: list[RigPair], settings: Settings,
                 mode: tuple[float, str] | None) -> list[str]:
    mode_hz, mode_src = mode if mode else (22.0, "thesis Table 4.5 (≈22 Hz)")
    alias = alias_frequency(mode_hz, settings.fs_thesis)
    lines = ["## Differences from the thesis", "",
             f"- **The model is purely torsional.** Two inertias, a string spring and bit-rock "
             f"friction; nothing in it turns once per revolution (no disc imbalance, misalignment, "
             f"angle-dependent brake contact or encoder eccentricity). The linear torsional mode "
             f"of the rig string is {mode_hz:.1f} Hz (from {mode_src}). At constant set speed "
             f"such a model has no forcing near rpm/60, so it cannot produce Table 4.6's peaks, "
             f"which track rpm/60 plus about 0.5–1 Hz. We report what the model gives and have "
             f"tuned nothing to match."]
    sweep = sweep_results(results)
    if sweep:
        th = [r.peaks["bit_speed"]["thesis"].frequency for r in sweep]
        we = [r.peaks["bit_speed"]["welch"].frequency for r in sweep]
        published = [v for row in TABLE_4_6_PEAK_HZ.values() for v in row.values()]
        above = [v - rpm / 60 for rpm, row in TABLE_4_6_PEAK_HZ.items() for v in row.values()]
        flat = sum(is_flat(r, "thesis") for r in sweep)
        edge = sum(r.peaks["bit_speed"]["thesis"].at_lower_bound and not is_flat(r, "thesis")
                   for r in sweep)
        lines_th = [(r, r.peaks["bit_speed"]["thesis"].frequency) for r in sweep if is_line(r, "thesis")]
        lines_we = [(r, r.peaks["bit_speed"]["welch"].frequency) for r in sweep if is_line(r, "welch")]
        near_alias = sum(abs(f - alias) <= 0.25 for _, f in lines_th)
        near_mode = sum(abs(f - mode_hz) <= 0.5 for _, f in lines_we)
        near_rot = sum(r.rpm is not None and abs(f - r.rpm / 60) <= 0.25 for r, f in lines_th)
        agree = sum(_published(r) is not None and abs(f - _published(r)) <= 0.25
                    for r, f in lines_th)
        lines.append(
            f"- **Speed sweep.** Table 4.6's peaks lie at {_span(published)} Hz, each "
            f"{_span(above)} Hz above rpm/60. "
            f"Ours, thesis method: {_span(th)} Hz; Welch: {_span(we)} Hz. Of {len(sweep)} sweep "
            f"bags, {flat} have a flat bit-speed spectrum (\\*: the speed is constant to within 1 ppm, "
            f"as a torsional model at constant speed with no brake must be) and {edge} are "
            f"dominated by the slow settling after the brake (↓). Of the {len(lines_th)} with a "
            f"spectral line (thesis method), {agree} lie within 0.25 Hz of the published value, "
            f"{near_rot} within 0.25 Hz of rpm/60 and {near_alias} at the torsional mode"
            + (f"'s alias ({alias:.2f} Hz at {settings.fs_thesis:g} Hz sampling)"
               if mode_hz > settings.fs_thesis / 2 else f" ({alias:.2f} Hz)")
            + f"; {near_mode} of "
            f"{len(lines_we)} Welch lines are the mode itself ({mode_hz:.1f} Hz).")
    if mode_hz > settings.fs_thesis / 2:
        sampling = (f"the {mode_hz:.1f} Hz mode folds to {alias:.2f} Hz; a peak there in the thesis "
                    "method is the string's vibration seen through the DAQ, not a vibration at that "
                    "frequency. The Welch spectra show it where it is.")
    else:
        sampling = (f"only what lies above {settings.fs_thesis / 2:g} Hz folds back; the "
                    f"{mode_hz:.1f} Hz mode lies below, so both methods see it where it is.")
    lines.append(
        f"- **Sampling.** At {settings.fs_thesis:g} Hz with no anti-alias filter, {sampling} The "
        "thesis's published peaks carry whatever such folding its DAQ did.")
    for p in pairs:
        pub = p.published_uncontrolled
        ch = p.published_change_pct
        text = f"- **Rig, {p.rpm:g} rpm.** Uncontrolled: {_state(p.uncontrolled)}; controlled: " \
               f"{_state(p.controlled)}."
        if pub:
            text += (f" The thesis's uncontrolled rig oscillated at {pub['frequency_hz']:g} Hz "
                     f"with {pub['amplitude_rad_s']:g} rad/s.")
        if ch:
            text += (f" Change with control: frequency {pct(p.frequency_change_pct)}, amplitude "
                     f"{pct(p.amplitude_change_pct)} (thesis {pct(ch[0])}, {pct(ch[1])}).")
        lines.append(text)
    # Fig. 3.13's claims are about the open loop under load; the other scenarios are in the
    # table above and have no published figure to compare with.
    for r in (r for r in results if r.bag.experiment.kind == "scenario"
              and r.bag.experiment.controlled is False and r.bag.experiment.load_wob):
        m = scenario_metrics(r)
        lines.append(
            f"- **Scenario {r.name}.** Cycle frequency {fmt(m['cycle_frequency_hz'])} Hz "
            f"(thesis ≈0.2), bit peak {fmt(m['bit_peak_over_motor'])} × motor speed (thesis > 4), "
            f"lowest bit speed {fmt(m['bit_min'])} rad/s (thesis ≈−0.12), torsion ratio "
            f"{fmt(m['torsion_over_steady'])} (thesis ≈5; its 'steady' is a smooth run, ours the "
            "window's mean, so the two ratios are not quite the same measure).")
    lines.append("")
    return lines


def _state(r: BagResult | None) -> str:
    """The bit's motion in the window in a few words."""
    if r is None:
        return "no bag"
    o = r.bit
    if math.isfinite(o.cycle_frequency):
        return (f"the bit oscillates at {fmt(o.cycle_frequency)} Hz, between "
                f"{fmt(o.minimum)} and {fmt(o.maximum)} rad/s (half peak-to-peak "
                f"{fmt(o.amplitude)})")
    if o.steady:
        return f"the bit turns steadily at {fmt(o.mean)} rad/s (within ±2 %)"
    return (f"no sustained oscillation: the bit settles, mean {fmt(o.mean)} rad/s, half "
            f"peak-to-peak {fmt(o.amplitude)} rad/s from the transient at the window's start")


def _span(xs: list[float]) -> str:
    xs = [x for x in xs if math.isfinite(x)]
    return f"{min(xs):.3g}–{max(xs):.3g}" if xs else "–"


def _published(r: BagResult) -> float | None:
    row = table_4_6_row(r.rpm) if r.rpm is not None else None
    return TABLE_4_6_PEAK_HZ[row][r.bag.experiment.brake_mode] if row else None


def _notes(results: list[BagResult], failures: list[Failure]) -> list[str]:
    lines = []
    noted = [(r, n) for r in results for n in r.notes]
    if noted:
        lines += ["## Notes on the bags", ""] + [f"- `{r.bag.path.name}`: {n}" for r, n in noted] + [""]
    if failures:
        lines += ["## Bags that could not be read", ""]
        lines += [f"- `{f.bag}`: {f.reason}" for f in failures] + [""]
    return lines


def write_report(path: Path, results: list[BagResult], failures: list[Failure],
                 settings: Settings, figures: Figures, root: Path,
                 mode: tuple[float, str] | None, rig_prediction: list[str] | None = None) -> Path:
    """Writes report.md; figure paths in ``figures`` are relative to its folder.
    ``rig_prediction``: the lines of the batch prediction's section, placed after the live rig's."""
    pairs = rig_pairs(results)
    lines = _header(results, failures, settings, root, mode[0] if mode else 22.0)
    lines += _all_bags(results)
    if sweep_results(results):
        lines += _sweep(results, figures, settings)
    if pairs:
        lines += _rig(pairs, figures)
    lines += rig_prediction or []
    if any(r.bag.experiment.kind == "scenario" for r in results):
        lines += _scenarios(results, figures)
    if any(r.bag.experiment.kind == "well" for r in results):
        lines += _wells(results, figures)
    other = [r for r in results
             if r.bag.experiment.kind not in ("sweep", "rig", "scenario", "well")]
    for r in other:
        _fig(lines, f"Run {r.name}", figures.timeseries.get(r.name))
    lines += _differences(results, pairs, settings, mode)
    lines += _notes(results, failures)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    return path


def relpath(target: Path, start: Path) -> str:
    return Path(os.path.relpath(target, start)).as_posix()
