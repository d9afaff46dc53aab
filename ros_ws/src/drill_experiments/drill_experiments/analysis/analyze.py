"""analyze: spectra, thesis tables and plots from recorded drill bags.

    analyze bags/run1                       # every bag under the run directory
    analyze bags/run1/sweep_100rpm_* --out /tmp/report --no-plots

Reads rosbag2 bag directories (metadata.yaml + MCAP, with ``experiment.yaml`` beside) and
writes ``report.md`` and ``figures/*.png`` into the output directory. The report's path is the
last line printed. A bag that cannot be read is named on stderr in one line and skipped; the
exit status is then 1.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from ..programme.thesis_values import TABLE_4_6_PEAK_HZ, table_4_6_row
from .analysis_report import Failure, Figures, relpath, write_report
from .bag_analysis import (BagResult, Settings, analyze_bag, params_torsional_mode, rig_pairs,
                           sweep_results, table_4_6)
from .bagdata import BagError, find_bags, read_bag

PROG = "analyze"
FIGURES = "figures"

EPILOG = """\
inputs:
  Each BAG is a rosbag2 directory (metadata.yaml and .mcap files, ros2 profile, definitions
  embedded) or a run directory holding such bags (every folder under it with metadata.yaml,
  experiment.yaml or an .mcap file is taken as a bag). experiment.yaml beside metadata.yaml
  says what the run was: experiment (sweep | rig | scenario), name, controller, controlled,
  setpoint [rad/s], rpm, brake {mode none|sudden|ramp (or ramped), force, ramp_time,
  applied_at}, load {weight_on_bit, applied_at} and window [start, end] (sim time [s] to
  analyse). Time comes from the header stamps (simulated time), never from the bag's log
  time. A bag whose recorder was killed (no metadata.yaml, MCAP without summary) is read up
  to its last complete chunk.

outputs (in --out, default the bags' common run directory):
  report.md    method, a table of all bags, the speed sweep against thesis Table 4.6, the
               rig's controlled vs uncontrolled change against section 4.12, scenario
               metrics against Fig. 3.13, and the differences from the thesis; with
               --rig-prediction DIR also make rig's section 4.12 prediction on the rig as
               built (DIR/tables.md)
  figures/     timeseries_<bag>.png (rig and scenario runs), sweep_spectra_<rpm>rpm.png,
               peaks_vs_rpm.png, rig_as_built_*.png (the figures tables.md links)

methods:
  thesis    bit speed read at --fs-thesis (30 Hz, Appendix D) with no anti-alias filter, as
            the rig's DAQ did (a mode above 15 Hz folds back: Table 4.5's 22 Hz to 8 Hz), mean removed,
            single-sided |FFT| magnitude of the whole window, rectangular window
  Welch     scipy.signal.welch on the full-rate samples, Hann window, 50 % overlap, segments
            for --welch-resolution Hz bins (or the whole window if shorter)
  amplitude of an oscillation: half the peak-to-peak bit speed in the window

exit status: 0 all bags analysed, 1 some bag could not be read (the others are reported),
2 bad arguments.
"""


@dataclass
class Outcome:
    report: Path | None
    results: list[BagResult] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)


def _error(bag: Path, reason: str) -> None:
    # One line, however the reason was worded: the bag's path first, so it can be grepped.
    reason = " ".join(str(reason).split())
    tqdm.write(f"{PROG}: error: {bag}: {reason}", file=sys.stderr)


def default_out(bags: list[Path]) -> Path:
    """The common run directory of the bags: the deepest folder holding all of them."""
    parents = [str(Path(b).resolve().parent) for b in bags]
    return Path(os.path.commonpath(parents)) if parents else Path.cwd()


def _title(r: BagResult) -> str:
    e = r.bag.experiment
    what = {"rig": "Rig", "scenario": "Scenario", "sweep": "Sweep", "well": "Well"}.get(e.kind, "Run")
    parts = [f"{what} {e.name}"]
    if e.kind == "rig" and e.controlled is not None:
        parts.append("controlled" if e.controlled else "uncontrolled")
    if e.controller:
        parts.append(e.controller)
    if e.setpoint is not None:
        parts.append(f"setpoint {e.setpoint:.4g} rad/s" + (f" ({e.rpm:g} rpm)" if e.rpm else ""))
    if e.brake_mode != "none":
        parts.append(f"{e.brake_mode} brake" + (f" {e.brake_force:g} N" if e.brake_force else "")
                     + (f" at {e.brake_at:g} s" if e.brake_at is not None else ""))
    if e.load_at is not None:
        parts.append(f"load at {e.load_at:g} s")
    return ", ".join(parts)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def draw_figures(results: list[BagResult], out: Path, settings: Settings,
                 mode_hz: float | None) -> Figures:
    """All figures of the report into ``out/figures``; paths returned relative to ``out``."""
    # matplotlib is loaded only when there is something to draw (`--no-plots` never does).
    from . import analysis_figures as af

    figs = Figures()
    fig_dir = out / FIGURES
    for r in results:
        if r.bag.experiment.kind != "sweep":
            png = af.plot_timeseries(r, fig_dir / f"timeseries_{_safe(r.name)}.png", _title(r))
            figs.timeseries[r.name] = relpath(png, out)
        if r.bag.experiment.kind == "well":
            from .well import read_string_profile
            profile = read_string_profile(r.bag.path)
            if profile is not None:
                png = af.plot_depth_time(profile, fig_dir / f"depth_time_{_safe(r.name)}.png",
                                         _title(r))
                figs.depth_time[r.name] = relpath(png, out)
    sweep = sweep_results(results)
    by_rpm: dict[int, dict[str, BagResult]] = {}
    for r in sweep:
        if r.rpm is None:
            continue
        row = table_4_6_row(r.rpm)
        by_rpm.setdefault(row if row is not None else int(round(r.rpm)), {})[
            r.bag.experiment.brake_mode] = r
    for rpm, by_mode in sorted(by_rpm.items()):
        png = af.plot_sweep_spectra(rpm, by_mode, fig_dir / f"sweep_spectra_{rpm}rpm.png",
                                    TABLE_4_6_PEAK_HZ.get(rpm), settings.fs_thesis / 2)
        figs.sweep_spectra[rpm] = relpath(png, out)
    if sweep:
        png = af.plot_peaks_vs_rpm(table_4_6(results), {r.name: r for r in sweep},
                                   fig_dir / "peaks_vs_rpm.png", mode_hz, settings.fs_thesis)
        figs.peaks_vs_rpm = relpath(png, out)
    return figs


RIG_PREDICTION_TITLE = ("## The rig as built, in batch (section 4.12, Figs. 4.30-4.32): the thesis beside "
                        "our prediction")


def rig_prediction_section(directory: Path, out: Path) -> list[str]:
    """The report's section made of `make rig`'s output in ``directory`` (its tables.md and the
    figure it links), the figure copied into ``out``/figures; a ValueError names what is
    missing."""
    tables = Path(directory) / "tables.md"
    if not tables.is_file():
        raise ValueError(f"--rig-prediction {directory}: no tables.md there "
                         "(python -m drill_experiments.batch.rig_targets --out DIR writes it)")
    text = tables.read_text()
    fig_dir = out / "figures"
    for name in re.findall(r"!\[[^\]]*\]\(([^)/]+\.png)\)", text):
        src = Path(directory) / name
        if not src.is_file():
            raise ValueError(f"{tables}: links {name}, which is not in {directory}")
        fig_dir.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, fig_dir / f"rig_as_built_{name}")
        text = text.replace(f"]({name})", f"](figures/rig_as_built_{name})")
    body = re.sub(r"^## ", "### ", text, flags=re.M).strip()
    return [RIG_PREDICTION_TITLE, "",
            "Written by `drill_experiments.batch.rig_targets` (`make rig`): `drill_sim run` on "
            "params/lab_rig.yaml + params/lab_rig_as_built.yaml, brake `30:sudden:1`, 100 s, metrics "
            "from 40 s on the chain-measured bit speed; nothing in it is fitted to section 4.12.", "",
            body, ""]


def run(paths: list[Path], out: Path | None = None, settings: Settings = Settings(),
        plots: bool = True, progress: bool = True, traceback: bool = False,
        rig_prediction: Path | None = None) -> Outcome:
    """Analyses the bags under ``paths`` and writes the report, with `make rig`'s prediction in
    ``rig_prediction`` as a section of it; errors go to stderr."""
    bags = find_bags(paths)
    outcome = Outcome(report=None)
    bar = tqdm(bags, desc="bags", unit="bag", file=sys.stderr,
               disable=(not progress or len(bags) <= 3) or None)
    for bag in bar:
        try:
            outcome.results.append(analyze_bag(read_bag(bag), settings))
        except BagError as e:
            outcome.failures.append(Failure(bag, str(e)))
            _error(bag, str(e))
        except Exception as e:  # a bug or a bag shaped in a way we did not foresee
            if traceback:
                raise
            reason = f"unexpected {e.__class__.__name__}: {e} (rerun with --traceback)"
            outcome.failures.append(Failure(bag, reason))
            _error(bag, reason)
    if not outcome.results:
        return outcome
    out = Path(out) if out is not None else default_out([r.bag.path for r in outcome.results])
    out.mkdir(parents=True, exist_ok=True)
    mode = rig_mode(outcome.results)
    figs = draw_figures(outcome.results, out, settings, mode[0] if mode else None) if plots \
        else Figures()
    extra = rig_prediction_section(rig_prediction, out) if rig_prediction is not None else []
    outcome.report = write_report(out / "report.md", outcome.results, outcome.failures, settings,
                                  figs, default_out([r.bag.path for r in outcome.results]), mode, extra)
    return outcome


def rig_mode(results: list[BagResult]) -> tuple[float, str] | None:
    """(linear torsional mode [Hz], where from) of the rig runs' params file, if one is found.

    Only sweep and rig bags run the lab rig; a scenario's field string has its own, much lower
    mode, which says nothing about Table 4.6.
    """
    for r in results:
        if r.bag.experiment.kind in ("sweep", "rig"):
            found = params_torsional_mode(r.bag.experiment.params_files, r.bag.path)
            if found is not None:
                return found[0], f"`{found[1]}`"
    return None


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Spectra of bit speed and string torque (the thesis's 30 Hz method and\n"
                    "Welch), the thesis's Table 4.6, rig and scenario comparisons, PNG plots\n"
                    "and a Markdown report, from recorded drill bags.")
    ap.add_argument("bags", nargs="+", type=Path, metavar="BAG",
                    help="bag directory, or a run directory holding bag directories")
    ap.add_argument("--out", "-o", type=Path, metavar="DIR",
                    help="where report.md and figures/ go (default: the bags' run directory)")
    ap.add_argument("--fs-thesis", type=float, default=30.0, metavar="HZ",
                    help="sample rate of the thesis method, the rig DAQ's (default: 30)")
    ap.add_argument("--welch-resolution", type=float, default=0.05, metavar="HZ",
                    help="wanted Welch bin spacing; longer segments, fewer averages "
                         "(default: 0.05)")
    ap.add_argument("--fmin", type=float, default=0.05, metavar="HZ",
                    help="peaks are searched above this frequency (default: 0.05)")
    ap.add_argument("--rig-prediction", type=Path, metavar="DIR",
                    help="add make rig's section 4.12 prediction (DIR/tables.md and its figure, from "
                         "python -m drill_experiments.batch.rig_targets --out DIR) to the report")
    ap.add_argument("--no-plots", action="store_true", help="write the report without figures")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--traceback", action="store_true",
                    help="let an unexpected error end the run with its traceback (debugging)")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    for name in ("fs_thesis", "welch_resolution"):
        if not getattr(a, name) > 0:
            ap.error(f"--{name.replace('_', '-')} must be positive")
    if a.fmin < 0:
        ap.error("--fmin must not be negative")
    settings = Settings(fs_thesis=a.fs_thesis, welch_resolution=a.welch_resolution, fmin=a.fmin)
    if a.rig_prediction is not None and not (a.rig_prediction / "tables.md").is_file():
        ap.error(f"--rig-prediction {a.rig_prediction}: no tables.md there "
                 "(python -m drill_experiments.batch.rig_targets --out DIR writes it)")
    try:
        outcome = run(a.bags, a.out, settings, plots=not a.no_plots, progress=not a.no_progress,
                      traceback=a.traceback, rig_prediction=a.rig_prediction)
    except ValueError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    if outcome.report is None:
        print(f"{PROG}: error: no bag could be analysed", file=sys.stderr)
        return 1
    pairs = rig_pairs(outcome.results)
    print(f"{len(outcome.results)} bag(s) analysed, {len(outcome.failures)} skipped; "
          f"{len(sweep_results(outcome.results))} sweep, {len(pairs)} rig speed(s)")
    print(outcome.report)
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(main())
