"""Plots one ``drill_sim run`` CSV like the thesis's Figs. 3.13 and 3.15.

Three stacked panels on one time axis: top-drive and bit speed with the setpoint, string and
bit torque, and the weight on bit.

    python -m drill_experiments.batch.plot_run RUN.csv -o RUN.png --title "Open loop, load at 2 s"
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

from .timeseries import read_run  # noqa: E402


def _legend_above(ax, ncol: int) -> None:
    # Above the axes, so a legend never hides the stick-slip peaks it explains.
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=ncol, fontsize=9, frameon=False,
              borderaxespad=0.2)


def plot(csv_path: Path, png_path: Path, title: str | None,
         max_motor_torque: float | None = None) -> None:
    run = read_run(csv_path)
    t = run["t"]
    fig, (ax_w, ax_t, ax_f) = plt.subplots(
        3, 1, figsize=(9, 7.5), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]}
    )
    ax_w.plot(t, run["omega_bit"], color="tab:red", lw=1.0, label=r"bit $\omega_2$")
    ax_w.plot(t, run["omega_top"], color="tab:blue", lw=1.2, label=r"top drive $\omega_1$")
    if "setpoint" in run:
        ax_w.plot(t, run["setpoint"], color="k", lw=0.8, ls="--", label="setpoint")
    ax_w.axhline(0.0, color="0.6", lw=0.6)
    ax_w.set_ylabel("angular velocity [rad/s]")
    _legend_above(ax_w, 3)

    if "string_torque" in run:
        ax_t.plot(t, -run["string_torque"] / 1e3, color="tab:purple", lw=1.0,
                  label=r"string torque $-k\varphi$")
    ax_t.plot(t, run["tob"] / 1e3, color="tab:orange", lw=1.0, label="torque on bit")
    ax_t.plot(t, run["motor_torque"] / 1e3, color="tab:green", lw=0.8, alpha=0.8,
              label="motor torque")
    if max_motor_torque:
        ax_t.axhline(max_motor_torque / 1e3, color="tab:green", lw=0.8, ls=":",
                     label="max motor torque")
    ax_t.set_ylabel("torque [kN m]")
    _legend_above(ax_t, 4)

    ax_f.plot(t, run["wob"] / 1e3, color="tab:brown", lw=1.2, label="weight on bit")
    if "brake_force" in run and run["brake_force"].any():
        ax_f.plot(t, run["brake_force"], color="tab:gray", lw=1.2, label="brake force [N]")
    ax_f.set_ylabel("WOB [kN]")
    ax_f.set_xlabel("time [s]")
    _legend_above(ax_f, 2)

    for ax in (ax_w, ax_t, ax_f):
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(t[0], t[-1])
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="plot_run", description=__doc__.splitlines()[0])
    ap.add_argument("csv", type=Path, help="CSV written by drill_sim run --csv")
    ap.add_argument("-o", "--output", type=Path, help="PNG to write (default: beside the CSV)")
    ap.add_argument("--title", help="figure title")
    ap.add_argument("--max-motor-torque", type=float, metavar="NM",
                    help="draw the motor's torque limit [N m] on the torque panel")
    a = ap.parse_args(argv)
    out = a.output or a.csv.with_suffix(".png")
    try:
        plot(a.csv, out, a.title, a.max_motor_torque)
    except (OSError, ValueError) as e:
        print(f"plot_run: error: {e}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
