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

    python -m drill_experiments.batch.rig_targets [--out bags/rig] [--no-band]
"""

from __future__ import annotations

import argparse
import itertools
import math
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from .. import results
from ..programme.definition import drill_sim
from ..repo import ROOT

PARAMS = ("params/lab_rig.yaml", "params/lab_rig_as_built.yaml")
DEFAULT_OUT = ROOT / "bags" / "rig"
BRAKE = "30:sudden:1"
DURATION = 100.0
METRICS_FROM = 40.0
STUCK = 0.1  # [rad/s] drill_sim's stick threshold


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
            brake: str | None = BRAKE, duration: float = DURATION, metrics_from: float = METRICS_FROM) -> list[str]:
    cmd = [drill_sim(), "run"]
    for p in PARAMS:
        cmd += ["--params", p]
    cmd += ["--controller", controller, "--setpoint", f"{case.setpoint}"]
    if brake:
        cmd += ["--brake", brake]
    cmd += ["--duration", f"{duration:g}", "--metrics-from", f"{metrics_from:g}"]
    for k, v in (overrides or {}).items():
        cmd += ["-p", f"{k}={v}"]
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


LEGEND = ("The uncontrolled rig of section 4.12 on `params/lab_rig.yaml` + `params/lab_rig_as_built.yaml`: "
          f"open loop, brake `{BRAKE}`, {DURATION:g} s, metrics from {METRICS_FROM:g} s on the "
          "chain-measured bit speed. What the values are and where they come from: "
          "[model.md](../model.md#the-lab-rig-as-built). Below about 0.1 rad/s the measured speed "
          "is the encoders' one-count steps (2 pi / 2048 rad in 1/30 s is 0.092 rad/s), and the peak "
          "is where their pattern puts it, not an oscillation of the bit.")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"directory for tables.md (default {DEFAULT_OUT.relative_to(ROOT)}, which also "
                         "publishes docs/results/lab_rig.md)")
    ap.add_argument("--no-band", action="store_true",
                    help="only the three cases at the files' values (no band, no Table 4.6)")
    a = ap.parse_args(argv)
    try:
        text = ("## Uncontrolled, at the params files' values\n\n" + centre_table()
                + "\n\n## Controlled: the thesis's controller and ours\n\n" + controlled_table())
        if not a.no_band:
            text += "\n\n## 100 rpm over the chosen pad values' ranges\n\n" + band_table()
            text += ("\n\n## Table 4.6: once-per-revolution forcing (`bit.imbalance_torque`, `brake.runout`)\n\n"
                     + table_4_6())
        print(text)
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "tables.md").write_text(text + "\n")
        if not a.no_band:
            results.publish("lab_rig.md", "rig", __spec__.name, LEGEND + "\n\n" + text, a.out, DEFAULT_OUT)
    except (OSError, RuntimeError) as e:
        print(f"rig_targets: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
