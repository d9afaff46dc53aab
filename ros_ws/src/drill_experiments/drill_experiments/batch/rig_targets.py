"""Section 4.12 of the thesis on the rig as built: the uncontrolled 50, 100 and 150 rpm runs
under the 1 N brake, predicted by `drill_sim run` with params/lab_rig.yaml and
params/lab_rig_as_built.yaml, beside what the thesis measured; the 100 and 150 rpm runs with
the thesis's own controller (`pid_pwm`, Table 4.2) and with ours (`gain_scheduled`, the schedule
`drill_sim tune` found on the rig with these two cases held out); then the uncontrolled 100 rpm
run over the stated ranges of the chosen pad values (the band); and Table 4.6's peaks beside what
the once-per-revolution options (disc imbalance, face runout) give.

Each run is the one the issue fixes: brake at 30 s (`--brake 30:sudden:1`), 100 s, metrics
from 40 s on the bit speed as the rig's measurement chain reports it (drill_sim's
"measured bit speed" line: amplitude = half the 5-95 % span, frequency = the Hann spectrum's
peak). Nothing here is tuned: the values come from the params files, and the band varies
only what lab_rig_as_built.yaml calls chosen, over the ranges it states.

The same runs, recorded, are drawn as Figs. 4.30-4.32 are laid out (one panel per speed, the
chain-measured bit speed of each controller, the thesis's quoted figures beside them) into
OUT/section_4_12.png, and the drive loop's mode, worked out from the params files, says what
the model lacks where it misses.

    python -m drill_experiments.batch.rig_targets [--out bags/rig] [--no-band]
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import yaml

from .. import results
from ..programme.definition import drill_sim
from ..repo import ROOT
from .timeseries import read_run

PARAMS = ("params/lab_rig.yaml", "params/lab_rig_as_built.yaml")
DEFAULT_OUT = ROOT / "bags" / "rig"
# `make rig`'s figure, as docs/results/lab_rig.md shows it.
PUBLISHED_FIGURE = ROOT / "docs" / "lab_rig_section_4_12.png"
BRAKE = "30:sudden:1"
DURATION = 100.0
METRICS_FROM = 40.0
STUCK = 0.1  # [rad/s] drill_sim's stick threshold
# One encoder count per chain sample, 2 pi / 2048 rad in 1/30 s [rad/s]: the measured speed's step.
ONE_COUNT = 2 * math.pi / 2048 * 30


@dataclass(frozen=True)
class Case:
    rpm: int
    thesis: str  # what section 4.12 reports for the uncontrolled run
    target: str  # the target, as a test asserts it

    @property
    def setpoint(self) -> float:
        return round(self.rpm * 2 * math.pi / 60, 3)


CASES = (
    Case(50, "the bit slows and stalls (L1359-1362)", "stalls and stays stopped (calibration)"),
    Case(100, "0.212 Hz, 6.58 rad/s (L1369-1379)", "0.16-0.27 Hz, 4.6-8.6 rad/s"),
    Case(150, "oscillates; the controller cuts it by 71 % (L1369-1379)", "-"),
)

CASE_BY_RPM = {c.rpm: c for c in CASES}

# The chosen pad values' ranges, as params/lab_rig_as_built.yaml states them: kinetic torque at
# 1 N of 40-64 mN m, static torque of 130-160 mN m, Stribeck velocity 0.3-3 rad/s. The drive
# loop is not in the band: the stall put it at the slow end of its range.
PADS = 2 * 0.05  # brake.contact_points x brake.effective_radius [m]
BAND = {
    "kinetic pad torque at 1 N [N m]": (0.04, 0.064),
    "static [N m]": (0.13, 0.16),
    "`brake.stribeck_velocity` [rad/s]": (0.3, 3.0),
}


def pad_overrides(kinetic: float, static: float, stribeck: float) -> dict[str, float]:
    """The params that give these pad torques at 1 N."""
    return {"brake.pad_friction": round(kinetic / PADS, 6), "brake.static_ratio": round(static / kinetic, 6),
            "brake.stribeck_velocity": stribeck}


MEASURED = re.compile(r"measured bit speed .*?: amplitude ([-\d.]+) rad/s .*?, peak ([-\d.]+) Hz .*?, "
                      r"mean ([-\d.]+) rad/s")
STICK = re.compile(r"stick time \(\|w_bit\| < [\d.]+ rad/s\) = ([\d.]+) %")
BRAKE_RESPONSE = re.compile(r"after the brake at [\d.]+ s: the bit fell ([\d.]+) % below the setpoint at most "
                            r"and (?:was back within 5 % of it for good ([\d.]+) s after the brake|was not back)")


@dataclass(frozen=True)
class Prediction:
    amplitude: float  # [rad/s]
    frequency: float  # [Hz]
    mean: float  # [rad/s]
    stuck: float  # share of the window with the true bit speed under 0.1 rad/s [%]
    dip: float  # deepest fall of the true bit speed after the brake [% of the setpoint]
    recovery: float | None  # [s] from the brake until back within 5 % for good; None: not by the end

    def recovery_text(self) -> str:
        return "not by the end" if self.recovery is None else f"{self.recovery:.1f} s"


def command(case: Case, overrides: dict[str, float] | None = None, controller: str = "open_loop",
            brake: str | None = BRAKE, duration: float = DURATION, metrics_from: float = METRICS_FROM,
            csv: Path | None = None) -> list[str]:
    cmd = [drill_sim(), "run"]
    for p in PARAMS:
        cmd += ["--params", p]
    cmd += ["--controller", controller, "--setpoint", f"{case.setpoint}"]
    if brake:
        cmd += ["--brake", brake]
    cmd += ["--duration", f"{duration:g}", "--metrics-from", f"{metrics_from:g}"]
    for k, v in (overrides or {}).items():
        cmd += ["-p", f"{k}={v}"]
    if csv is not None:
        # 100 Hz rows are enough to draw a 30 Hz chain; the tables' runs record every period,
        # because drill_sim's summary is computed on the recorded rows.
        cmd += ["--csv", str(csv), "--record-every", "100"]
    return cmd


def run(cmd: list[str]) -> str:
    """drill_sim's summary (its stderr), or an error naming the command."""
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()[-500:]}")
    return r.stderr


def predict(case: Case, overrides: dict[str, float] | None = None, controller: str = "open_loop") -> Prediction:
    cmd = command(case, overrides, controller)
    out = run(cmd)
    m, s, b = MEASURED.search(out), STICK.search(out), BRAKE_RESPONSE.search(out)
    if not m or not s or not b:
        raise RuntimeError(f"{' '.join(cmd)}: no measured-speed or brake summary in its output:\n{out[-800:]}")
    return Prediction(float(m[1]), float(m[2]), float(m[3]), float(s[1]), float(b[1]),
                      None if b[2] is None else float(b[2]))


def measured_peak(case: Case, overrides: dict[str, float], brake: str | None, duration: float,
                  metrics_from: float) -> float:
    """The peak of the chain-measured bit speed's spectrum [Hz]."""
    cmd = command(case, overrides, brake=brake, duration=duration, metrics_from=metrics_from)
    out = run(cmd)
    m = MEASURED.search(out)
    if not m:
        raise RuntimeError(f"{' '.join(cmd)}: no measured-speed summary in its output:\n{out[-800:]}")
    return float(m[2])


def row(case: Case, p: Prediction) -> str:
    return (f"| {case.rpm} | {case.thesis} | {case.target} | {p.amplitude:.3f} | {p.frequency:.3f} | "
            f"{p.mean:.3f} | {p.stuck:.1f} |")


HEAD = ("| rpm | thesis, uncontrolled | target | amplitude [rad/s] | peak [Hz] | mean [rad/s] | "
        "bit stuck [%] |\n|---|---|---|---|---|---|---|")


def centre_table() -> str:
    return "\n".join([HEAD, *(row(c, predict(c)) for c in CASES)])


# The thesis's changes of the amplitude with its controller (section 4.12, L1369-1379).
THESIS_CHANGE = {100: "-58 %", 150: "-71 %"}


# The controllers of section 4.12's controlled runs: the thesis's own and ours.
CONTROLLERS = {
    "pid_pwm": "thesis (Table 4.2 PWM gains)",
    "gain_scheduled": "ours (tuned on the rig, 4.12 held out)",
}


def amplitude_change(free: Prediction, ctl: Prediction) -> float:
    """Change of the chain-measured amplitude from the uncontrolled run [%]."""
    return 100 * (ctl.amplitude - free.amplitude) / free.amplitude


def controlled_table() -> str:
    """Section 4.12's controlled runs with the thesis's controller (`pid_pwm`) and ours
    (`gain_scheduled`), beside the uncontrolled run: amplitude and its change, how far the bit
    fell at the brake and when it was back within 5 %."""
    lines = ["| rpm | controller | thesis: change of amplitude | amplitude [rad/s] | peak [Hz] | mean [rad/s] | "
             "change from uncontrolled | fall at the brake [%] | back within 5 % after |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in CASES:
        if c.rpm not in THESIS_CHANGE:
            continue
        free = predict(c)
        lines.append(f"| {c.rpm} | uncontrolled (`open_loop`) | - | {free.amplitude:.3f} | {free.frequency:.3f} | "
                     f"{free.mean:.3f} | - | {free.dip:.1f} | {free.recovery_text()} |")
        for mode, label in CONTROLLERS.items():
            ctl = predict(c, controller=mode)
            lines.append(f"| {c.rpm} | {label} (`{mode}`) | {THESIS_CHANGE[c.rpm]} | {ctl.amplitude:.3f} | "
                         f"{ctl.frequency:.3f} | {ctl.mean:.3f} | {amplitude_change(free, ctl):+.0f} % | "
                         f"{ctl.dip:.1f} | {ctl.recovery_text()} |")
    return "\n".join(lines)


def band_table() -> str:
    """The 100 rpm case at each corner of the chosen pad values' box, and the amplitude's span."""
    case = CASES[1]
    names = list(BAND)
    lines = ["| " + " | ".join(names) + " | amplitude [rad/s] | peak [Hz] | bit stuck [%] |",
             "|" + "---|" * (len(names) + 3)]
    amps = []
    for corner in itertools.product(*(BAND[n] for n in names)):
        p = predict(case, pad_overrides(*corner))
        amps.append(p.amplitude)
        lines.append("| " + " | ".join(f"{v:g}" for v in corner)
                     + f" | {p.amplitude:.3f} | {p.frequency:.3f} | {p.stuck:.1f} |")
    lines.append("")
    lines.append(f"Amplitude at 100 rpm over the box: {min(amps):.3f}-{max(amps):.3f} rad/s "
                 "(thesis 6.58, target 4.6-8.6).")
    return "\n".join(lines)


# Table 4.6 (L1443-1456): the peak of the bit speed's spectrum at each speed, without a brake,
# with a sudden brake and with the linear actuator's force brake, beside rpm/60 (eq. 3.22).
TABLE_4_6 = (  # rpm, without brake, with brake, with force brake [Hz]
    (47, 1.32, 1.37, 1.72), (100, 2.74, 3.88, 3.97), (170, 3.88, 3.96, 4.21),
    (216, 4.60, 4.62, 4.38), (260, 5.20, 5.25, 5.46), (340, 5.81, 5.81, 5.96),
)
# The options' values, chosen before any run from physical ranges: a disc imbalance m e of 10 and
# 50 g cm on a horizontal axis (the worst case; a vertical one gives no gravity torque), T = m e g;
# a face runout that moves the pads' force by 10 and 30 %.
IMBALANCE = {"10 g cm": 0.00098, "50 g cm": 0.0049}
RUNOUT = (0.1, 0.3)


def table_4_6() -> str:
    """Table 4.6 beside the peaks the once-per-revolution options give: the imbalance without a
    brake (60 s, peak from 20 s), the runout under the 1 N sudden brake (section 4.12's run)."""
    lines = ["| rpm | rpm/60 [Hz] | thesis, without brake | "
             + " | ".join(f"imbalance {k}" for k in IMBALANCE)
             + " | thesis, with brake / force brake | "
             + " | ".join(f"runout {e:g}, 1 N brake" for e in RUNOUT) + " |",
             "|" + "---|" * (4 + len(IMBALANCE) + len(RUNOUT))]
    residuals = []
    for rpm, free, braked, forced in TABLE_4_6:
        case = Case(rpm, "", "")
        imb = [measured_peak(case, {"bit.imbalance_torque": t}, None, 60.0, 20.0) for t in IMBALANCE.values()]
        run_out = [measured_peak(case, {"brake.runout": e}, BRAKE, DURATION, METRICS_FROM) for e in RUNOUT]
        residuals += [free - rpm / 60, braked - rpm / 60, forced - rpm / 60]
        lines.append(f"| {rpm} | {rpm / 60:.3f} | {free:.2f} | " + " | ".join(f"{f:.3f}" for f in imb)
                     + f" | {braked:.2f} / {forced:.2f} | " + " | ".join(f"{f:.3f}" for f in run_out) + " |")
    lines.append("")
    lines.append("Where the forcing shows above the encoders' one-count floor it puts our peak at rpm/60, "
                 "or, where the brake holds the bit below its setpoint, at its new speed/60; where it does "
                 "not (the weaker imbalance at some speeds, the 47 rpm bit that the brake stops), the peak is "
                 f"the counts' pattern. The thesis's peaks lie {min(residuals):.2f}-{max(residuals):.2f} Hz "
                 "above rpm/60, a residual that no option here explains.")
    return "\n".join(lines)


def node_params(node: str) -> dict:
    """One node's parameters as the params files set them, the later file overriding."""
    merged: dict = {}
    for f in PARAMS:
        doc = yaml.safe_load((ROOT / f).read_text()) or {}
        merged.update(doc.get(node, {}).get("ros__parameters", {}))
    return merged


def plant_params() -> dict:
    return node_params("drill_plant")


# WOB regulation easing the brake (L1043) at the linear actuator's pace: 1 N over 7 s to ease,
# over 10 s to restore (Table 3.5's ramp of 7-10 s); the params files ease nothing, as section
# 4.12 holds its 1 N.
EASING = {"wob_regulation.reduce_rate": 0.143, "wob_regulation.restore_rate": 0.1}


@dataclass(frozen=True)
class DriveMode:
    """The drive's PI speed loop turning both discs as one body (the string's 11 Hz mode far
    above it): J s^2 + (kp + c) s + ki = 0 with J = J1 + J2 and c = c1 + c2 above 70 rpm."""
    frequency: float  # [Hz] undamped, sqrt(ki / J) / 2 pi
    damping_ratio: float  # (kp + c) / (2 sqrt(ki J))
    damping: float  # kp + c [N m s/rad]: the negative slope the pads would need to sustain it
    pad_slope: float  # the pads' d(torque)/d(speed) at 100 rpm under 1 N [N m s/rad]


def drive_mode(p: dict | None = None) -> DriveMode:
    p = plant_params() if p is None else p
    inertia = p["top_drive.inertia"] + p["bit.inertia"]
    ki, kp = p["drive.speed_ki"], p["drive.speed_kp"]
    damping = kp + p["top_drive.damping_high"] + p["bit.damping_high"]
    # drill_core's Karnopp/Stribeck pads: Tc (1 + (r - 1) exp(-w / vs)), Tc = mu n r_eff F.
    kinetic = p["brake.pad_friction"] * p["brake.contact_points"] * p["brake.effective_radius"] * 1.0
    w, vs = 100 * 2 * math.pi / 60, p["brake.stribeck_velocity"]
    slope = -kinetic * (p["brake.static_ratio"] - 1) * math.exp(-w / vs) / vs
    return DriveMode(math.sqrt(ki / inertia) / (2 * math.pi), damping / (2 * math.sqrt(ki * inertia)),
                     damping, slope)


def differences() -> str:
    """What still differs from section 4.12, and the mechanism each gap points to, in the
    figures of this run."""
    m = drive_mode()
    free = {rpm: predict(CASE_BY_RPM[rpm]) for rpm in (100, 150)}
    thesis_pid = predict(CASE_BY_RPM[100], controller="pid_pwm")
    return "\n".join([
        f"- **The frequency is there, the oscillation is not.** The drive's speed loop turning both "
        f"discs has its mode at sqrt(ki / (J1 + J2)) / 2 pi = **{m.frequency:.3f} Hz** (the thesis's "
        f"uncontrolled rig: 0.212 Hz), from values calibrated on the 50 rpm stall and Table 4.4 alone. "
        f"It is damped (ratio {m.damping_ratio:.2f}), so after the brake it rings down: the uncontrolled "
        f"150 rpm run's peak is {free[150].frequency:.3f} Hz, at {free[150].amplitude:.3f} rad/s.",
        f"- **The missing mechanism: negative damping at the operating speed.** To sustain that mode "
        f"the pads' torque would have to fall with speed by more than kp + c1 + c2 = "
        f"{m.damping * 1e3:.2f} mN m per rad/s around 100 rpm. Ours falls over `brake.stribeck_velocity` "
        f"and is flat there ({m.pad_slope * 1e3:.1e} mN m per rad/s), so the uncontrolled 100 rpm amplitude "
        f"is {free[100].amplitude:.3f} rad/s against 6.58. The thesis says only that the resistance was "
        f"higher at lower velocities (L1362). Two candidates, neither assumed nor tested here: pads that "
        f"weaken across 50-150 rpm (the shape matters: ours stretched to a Stribeck velocity of 10 rad/s "
        f"stalls the bit at 100 rpm instead), or LabVIEW's 30 Hz loop around the drive in the runs the thesis "
        f"calls uncontrolled.",
        f"- **An outer loop at 30 Hz reaches the mode.** With the thesis's own controller (`pid_pwm`, "
        f"Table 4.2's gains as printed) the 100 rpm amplitude is {thesis_pid.amplitude:.3f} rad/s at "
        f"{thesis_pid.frequency:.3f} Hz, {thesis_pid.amplitude / free[100].amplitude:.1f} times the "
        f"uncontrolled run's, where the thesis's controller cut the amplitude by 58 %.",
        f"- **So the changes of amplitude are not comparable.** The uncontrolled amplitudes "
        f"({free[100].amplitude:.3f} and {free[150].amplitude:.3f} rad/s) are below one encoder count "
        f"per sample ({ONE_COUNT:.3f} rad/s): there is nothing for a controller to cut, and the fall at "
        f"the brake and the time back within 5 % are what separate the controllers here.",
        easing(),
    ])


def easing() -> str:
    """What WOB regulation does on the rig, where it eases the brake, at the actuator's pace."""
    p, c = plant_params(), node_params("drill_controller")
    w = CASE_BY_RPM[150].setpoint
    kinetic = p["brake.pad_friction"] * p["brake.contact_points"] * p["brake.effective_radius"] * 1.0
    steady = (p["top_drive.damping_high"] + p["bit.damping_high"]) * w + kinetic
    t_max = p["motor.max_torque"]
    on, off = c["wob_regulation.threshold"] * t_max, c["wob_regulation.release"] * t_max
    ours = {rpm: predict(CASE_BY_RPM[rpm], controller="gain_scheduled") for rpm in (100, 150)}
    eased = {rpm: predict(CASE_BY_RPM[rpm], EASING, controller="gain_scheduled") for rpm in (100, 150)}
    return (
        f"- **WOB regulation, which on the rig eases the brake (L1043), does not help our controller.** "
        f"At the linear actuator's pace (1 N off in 7 s, back in 10 s: Table 3.5's ramp; `-p "
        f"wob_regulation.reduce_rate={EASING['wob_regulation.reduce_rate']} -p "
        f"wob_regulation.restore_rate={EASING['wob_regulation.restore_rate']}`) the 100 rpm amplitude "
        f"becomes {eased[100].amplitude:.3f} rad/s ({ours[100].amplitude:.3f} without easing) and the "
        f"150 rpm one {eased[150].amplitude:.3f} rad/s at {eased[150].frequency:.3f} Hz "
        f"({ours[150].amplitude:.3f}); its time back within 5 % of the setpoint: "
        f"{eased[150].recovery_text()} ({ours[150].recovery_text()}). The motor's steady torque at 150 rpm under 1 N, "
        f"{steady * 1e3:.0f} mN m, is over the regulator's threshold ({on * 1e3:.0f} mN m) and the "
        f"eased brake puts it under the release ({off * 1e3:.0f} mN m): it eases and restores in turn, "
        f"a slow cycle with the speed loop. Section 4.12 holds its 1 N, so the params files ease nothing."
    )


FIGURE = "section_4_12.png"
SLOT = "<figure>"  # where the figure's link goes: it differs between tables.md and docs/results
# What section 4.12 (L1359-1379) reports of each run, beside our panel for it.
THESIS_QUOTE = {
    50: "thesis (Fig. 4.30): the uncontrolled bit slows and stalls",
    100: "thesis (Fig. 4.31): uncontrolled 0.212 Hz, amplitude 6.58 rad/s; its controller -40 % / -58 %",
    150: "thesis (Fig. 4.32): its controller -41 % / -71 %, back at the setpoint about 15 s after the brake",
}
TRACES = (("open_loop", "uncontrolled", "0.45"), ("pid_pwm", "thesis's controller (Table 4.2)", "tab:orange"),
          ("gain_scheduled", "ours (tuned, 4.12 held out)", "tab:blue"))


def figure(path: Path) -> Path:
    """Figs. 4.30-4.32 as our model runs them: one panel per speed, the chain-measured bit speed
    under each controller, the brake, the metrics window, and the thesis's quoted figures; at
    100 rpm the thesis's uncontrolled amplitude is drawn as a band about our uncontrolled mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(CASES), 1, figsize=(10, 9), sharex=True)
    for ax, case in zip(axes, CASES):
        mean_free = None
        for mode, label, colour in TRACES:
            with tempfile.TemporaryDirectory() as tmp:
                csv = Path(tmp) / "run.csv"
                run(command(case, controller=mode, csv=csv))
                r = read_run(csv)
            t, w = r["t"], r["omega_bit_measured"]
            keep = t >= 20.0
            # The uncontrolled trace is drawn wide underneath, so that it shows where another
            # controller's lies on it (both stall at 50 rpm).
            wide = mode == "open_loop"
            ax.plot(t[keep], w[keep], color=colour, lw=2.4 if wide else 0.9, alpha=0.6 if wide else 1.0,
                    label=label, zorder=1 if wide else 2)
            if mode == "open_loop":
                mean_free = float(w[t >= METRICS_FROM].mean())
        if case.rpm == 100 and mean_free is not None:
            ax.axhspan(mean_free - 6.58, mean_free + 6.58, color="tab:red", alpha=0.08,
                       label="thesis's uncontrolled amplitude, about our mean")
        ax.axhline(case.setpoint, color="k", lw=0.7, ls="--", label="setpoint")
        ax.axvline(30.0, color="tab:gray", lw=0.8, ls=":")
        ax.axvspan(METRICS_FROM, DURATION, color="0.9", zorder=0)
        ax.set_ylabel("bit speed [rad/s]")
        ax.set_title(f"{case.rpm} rpm, 1 N brake at 30 s. {THESIS_QUOTE[case.rpm]}", fontsize=9, loc="left")
    handles: dict = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    axes[0].legend(handles.values(), handles.keys(), loc="lower left", bbox_to_anchor=(0.0, 1.12), ncol=3,
                   fontsize=8, frameon=False)
    axes[-1].set_xlabel("time [s] (shaded: the metrics window)")
    fig.suptitle("Section 4.12 on the rig as built, as the rig's encoders, Δθ/Ts and FIR report it",
                 fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


LEGEND = ("The uncontrolled rig of section 4.12 on `params/lab_rig.yaml` + `params/lab_rig_as_built.yaml`: "
          f"open loop, brake `{BRAKE}`, {DURATION:g} s, metrics from {METRICS_FROM:g} s on the "
          "chain-measured bit speed. What the values are and where they come from: "
          "[model.md](../model.md#the-lab-rig-as-built). Below about 0.1 rad/s the measured speed "
          "is the encoders' one-count steps (2 pi / 2048 rad in 1/30 s is 0.092 rad/s), and the peak "
          "is where their pattern puts it, not an oscillation of the bit.")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"directory for tables.md and {FIGURE} (default {DEFAULT_OUT.relative_to(ROOT)}, which also "
                         "publishes docs/results/lab_rig.md and docs/lab_rig_section_4_12.png)")
    ap.add_argument("--no-band", action="store_true",
                    help="only the three cases at the files' values (no band, no Table 4.6)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="drill_sim runs at once (default: the machine's cores); the output does not depend on it")
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error("--jobs must be at least 1")
    try:
        # Each section's runs are independent processes: the pool keeps the cores busy while the
        # figure (matplotlib, this thread only) draws its own runs.
        sections = [centre_table, controlled_table, differences]
        if not a.no_band:
            sections += [band_table, table_4_6]
        with ThreadPoolExecutor(max_workers=a.jobs) as pool:
            done = [pool.submit(s) for s in sections]
            fig = figure(a.out / FIGURE)
            centre, controlled, differ, *rest = [d.result() for d in done]
        text = ("## Uncontrolled, at the params files' values\n\n" + centre
                + "\n\n## Controlled: the thesis's controller and ours\n\n" + controlled
                + "\n\n## Figs. 4.30-4.32: the thesis's figures beside ours\n\n" + SLOT
                + "\n\n## What still differs, and why\n\n" + differ)
        if rest:
            band, table = rest
            text += "\n\n## 100 rpm over the chosen pad values' ranges\n\n" + band
            text += ("\n\n## Table 4.6: once-per-revolution forcing (`bit.imbalance_torque`, `brake.runout`)\n\n"
                     + table)
        alt = "Chain-measured bit speed at 50, 100 and 150 rpm under the 1 N brake, each controller"
        print(text.replace(SLOT, f"![{alt}]({fig})"))
        (a.out / "tables.md").write_text(text.replace(SLOT, f"![{alt}]({FIGURE})") + "\n")
        if not a.no_band and a.out.resolve() == DEFAULT_OUT.resolve():
            shutil.copyfile(fig, PUBLISHED_FIGURE)
            link = f"![{alt}](../{PUBLISHED_FIGURE.name})"
            results.publish("lab_rig.md", "rig", __spec__.name, LEGEND + "\n\n" + text.replace(SLOT, link),
                            a.out, DEFAULT_OUT)
    except (OSError, RuntimeError) as e:
        print(f"rig_targets: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
