"""The figures of ``analyze``'s report, in the style of plot_run (legends above the axes).

* ``plot_timeseries``: top-drive and bit speed of one run (thesis Figs. 3.12-3.19, 4.30-4.35),
  with the string torque below, the analysis window shaded and the disturbance marked.
* ``plot_sweep_spectra``: bit speed and string torque spectra of one set speed, the three brake
  modes overlaid, by both methods, with rpm/60 marked (thesis Figs. 4.36-4.41).
* ``plot_peaks_vs_rpm``: peak frequency against set speed, ours beside Table 4.6 and rpm/60.
* ``plot_depth_time``: a distributed string's angular speed and torque against measured depth
  and time (``/drill/string_profile``), stuck stretches of string visible as bands at 0.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .analysis_report import is_flat  # noqa: E402
from .bag_analysis import BagResult, SweepRow  # noqa: E402
from .spectra import alias_frequency  # noqa: E402

DPI = 150
MODE_STYLE = {"none": ("tab:blue", "no brake"), "sudden": ("tab:red", "sudden brake"),
              "ramp": ("tab:green", "ramp (force) brake")}


def _legend_above(ax, ncol: int) -> None:
    # Above the axes, so a legend never hides the peaks it explains.
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=ncol, fontsize=9, frameon=False,
              borderaxespad=0.2)


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _torque_scale(values: np.ndarray) -> tuple[float, str]:
    """A unit that keeps the torque axis in readable numbers: the rig is mN m, the field kN m."""
    peak = float(np.nanmax(np.abs(values))) if values.size else 0.0
    if peak >= 1e3:
        return 1e-3, "kN m"
    if 0 < peak < 1.0:
        return 1e3, "mN m"
    return 1.0, "N m"


def plot_timeseries(r: BagResult, path: Path, title: str) -> Path:
    b, e = r.bag, r.bag.experiment
    fig, (ax_w, ax_t) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                     gridspec_kw={"height_ratios": [3, 2]})
    t = b.joints["t"]
    ax_w.plot(t, b.joints["omega_bit"], color="tab:red", lw=0.9, label=r"bit $\omega_2$")
    ax_w.plot(t, b.joints["omega_top"], color="tab:blue", lw=1.1, label=r"top drive $\omega_1$")
    if b.setpoint["t"].size:
        ax_w.step(b.setpoint["t"], b.setpoint["setpoint"], where="post", color="k", lw=0.8,
                  ls="--", label="setpoint")
    elif e.setpoint is not None:
        ax_w.axhline(e.setpoint, color="k", lw=0.8, ls="--", label="setpoint")
    ax_w.axhline(0.0, color="0.6", lw=0.6)
    ax_w.set_ylabel("angular velocity [rad/s]")

    if b.torsion["t"].size:
        scale, unit = _torque_scale(b.torsion["string_torque"])
        ax_t.plot(b.torsion["t"], -b.torsion["string_torque"] * scale, color="tab:purple", lw=0.9,
                  label=r"string torque $-k\varphi$")
    else:
        scale, unit = _torque_scale(b.joints["bit_torque"])
    if np.isfinite(b.joints["bit_torque"]).any():
        ax_t.plot(t, b.joints["bit_torque"] * scale, color="tab:orange", lw=0.8,
                  label="bit contact torque (TOB + brake)")
    if np.isfinite(b.joints["motor_torque"]).any():
        ax_t.plot(t, b.joints["motor_torque"] * scale, color="tab:green", lw=0.8, alpha=0.8,
                  label="motor torque")
    ax_t.set_ylabel(f"torque [{unit}]")
    ax_t.set_xlabel("simulated time [s]")

    for ax in (ax_w, ax_t):
        ax.axvspan(*r.window, color="0.85", alpha=0.5, lw=0, zorder=0,
                   label="analysis window" if ax is ax_w else None)
        for at, what in ((e.brake_at, f"{e.brake_mode} brake"), (e.load_at, "load")):
            if at is not None:
                ax.axvline(at, color="0.3", lw=0.8, ls=":",
                           label=f"{what} at {at:g} s" if ax is ax_w else None)
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(t[0], t[-1])
    _legend_above(ax_w, 3)
    _legend_above(ax_t, 3)
    fig.suptitle("\n".join(textwrap.wrap(title, 95)), fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def _log_limits(ax, curves: list[np.ndarray], level: float, decades: float = 6.0) -> bool:
    """A log axis spanning ``decades`` below the tallest curve; False (and said so on the axes)
    if the curves are only rounding noise beside the signal's mean ``level``."""
    top = max((float(np.max(c)) for c in curves if c.size), default=0.0)
    if not top > 1e-9 * abs(level):
        ax.set_yscale("linear")
        ax.set_ylim(-1, 1)
        ax.text(0.5, 0.5, "no variation in the window", transform=ax.transAxes, ha="center",
                va="center", color="0.4")
        return False
    ax.set_ylim(top * 10 ** -decades, top * 3)
    return True


def plot_sweep_spectra(rpm: float, by_mode: dict[str, BagResult], path: Path,
                       published: dict[str, float] | None, fmax_thesis: float = 15.0) -> Path:
    """2 x 2: rows bit speed / string torque, columns thesis method / Welch."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex="col")
    any_r = next(iter(by_mode.values()))
    th_fs = any_r.spectra["bit_speed"]["thesis"].fs
    welch0 = any_r.spectra["bit_speed"]["welch"]
    fmax_welch = min(30.0, welch0.fs / 2)
    handles: dict[str, object] = {}
    for row, signal, unit in ((0, "bit_speed", "rad/s"), (1, "string_torque", "N m")):
        for col, method in ((0, "thesis"), (1, "welch")):
            ax = axes[row, col]
            fmax = fmax_thesis if col == 0 else fmax_welch
            curves, levels, drawn = [], [0.0], []
            for mode in MODE_STYLE:
                r = by_mode.get(mode)
                sp = r.spectra.get(signal, {}).get(method) if r else None
                if sp is None:
                    continue
                color, label = MODE_STYLE[mode]
                keep = (sp.frequencies > 0) & (sp.frequencies <= fmax)
                # Zero bins (an exactly constant signal) have no place on a log axis.
                amp = np.where(sp.amplitude[keep] > 0, sp.amplitude[keep], np.nan)
                (h,) = ax.semilogy(sp.frequencies[keep], amp, color=color, lw=0.9, label=label)
                handles.setdefault(label, h)
                curves.append(np.nan_to_num(amp))
                drawn.append(mode)
                levels.append(float(np.nan_to_num(r.bit.mean if signal == "bit_speed" else r.torque_mean)))
                pk = r.peaks[signal][method]
                if pk.amplitude > 0:
                    ax.plot([pk.frequency], [pk.amplitude], "v", color=color, ms=7, mec="k",
                            mew=0.5)
            h = ax.axvline(rpm / 60.0, color="k", lw=1.0, ls="--")
            handles.setdefault(f"rpm/60 = {rpm / 60:.3g} Hz", h)
            if published and row == 0:
                for mode, f in published.items():
                    h = ax.axvline(f, color=MODE_STYLE[mode][0], lw=1.2, ls=":")
                    handles.setdefault(f"Table 4.6 peak, {MODE_STYLE[mode][1]}", h)
            if _log_limits(ax, curves, max(levels, key=abs)):
                low = ax.get_ylim()[0]
                hidden = [f"{MODE_STYLE[m][1]}: max {np.max(c):.1e} {unit}"
                          for m, c in zip(drawn, curves) if np.max(c) < low]
                if hidden:
                    ax.text(0.98, 0.03, "below the axis: " + "; ".join(hidden),
                            transform=ax.transAxes, ha="right", va="bottom", fontsize=8,
                            color="0.3")
            ax.set_xlim(0, fmax)
            ax.grid(True, which="major", lw=0.4, alpha=0.6)
            ax.set_ylabel(f"{signal.replace('_', ' ')} amplitude [{unit}]")
            if row == 1:
                ax.set_xlabel("frequency [Hz]")
            else:
                ax.set_title(f"thesis method: |FFT| of samples at {th_fs:g} Hz, no anti-alias filter"
                             if col == 0 else
                             f"Welch, Hann: {any_r.fs:.4g} Hz samples, {welch0.resolution:.3g} Hz "
                             f"bins, {welch0.segments} segment(s)", fontsize=10)
    fig.suptitle(f"Speed sweep at {rpm:g} rpm: spectra of bit speed and string torque in the "
                 "analysis window (▼ peak)", y=0.99)
    fig.legend(list(handles.values()), list(handles.keys()), loc="upper center",
               bbox_to_anchor=(0.5, 0.96), ncol=4, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.91))
    return _save(fig, path)


def plot_peaks_vs_rpm(rows: list[SweepRow], results: dict[str, BagResult], path: Path,
                      mode_hz: float | None, fs_thesis: float) -> Path:
    """Peak frequency per set speed. Our peaks that are no spectral line -- a flat spectrum
    (rounding noise) or the lowest bin searched (a transient) -- are drawn apart, or not at all,
    so they cannot be mistaken for the thesis's lines."""
    fig, ax = plt.subplots(figsize=(12, 6.5))
    rpms = np.array([r.rpm for r in rows], dtype=float)
    line = np.linspace(0, rpms.max() * 1.05, 50)
    ax.plot(line, line / 60.0, color="k", lw=1.0, ls="--", label="rpm/60 (eq. 3.22)")
    offsets = {"none": -4.0, "sudden": 0.0, "ramp": 4.0}  # rpm, so markers do not overlap
    flat = 0
    edge_x: list[float] = []
    edge_y: list[float] = []
    for mode, (color, label) in MODE_STYLE.items():
        ax.plot(rpms + offsets[mode], [r.cells[mode].published for r in rows], "o", mfc="none",
                mec=color, ms=9, mew=1.6, label=f"thesis Table 4.6, {label}")
        for method, key, marker, what in (
                ("thesis", "thesis_method", "s", f"ours, |FFT| at {fs_thesis:g} Hz"),
                ("welch", "welch", "x", "ours, Welch")):
            xs, ys = [], []
            for row in rows:
                cell = row.cells[mode]
                for f, name in zip(getattr(cell, key), cell.bags):
                    r = results[name]
                    if is_flat(r, method):
                        flat += 1
                    elif r.peaks["bit_speed"][method].at_lower_bound:
                        edge_x.append(row.rpm + offsets[mode])
                        edge_y.append(f)
                    else:
                        xs.append(row.rpm + offsets[mode])
                        ys.append(f)
            if xs:
                ax.plot(xs, ys, marker, color=color, ms=7, mew=1.8, ls="none",
                        label=f"{what}, {label}")
    if edge_x:
        ax.plot(edge_x, edge_y, "v", color="0.5", ms=6, ls="none",
                label="ours, peak at the lower bound (a transient, no line)")
    if mode_hz:
        ax.axhline(mode_hz, color="0.4", lw=0.8, ls=":",
                   label=f"torsional mode {mode_hz:.1f} Hz (Welch sees it here)")
        if mode_hz > fs_thesis / 2:
            ax.axhline(alias_frequency(mode_hz, fs_thesis), color="0.4", lw=0.8, ls="-.",
                       label=f"its alias at {fs_thesis:g} Hz sampling, "
                             f"{alias_frequency(mode_hz, fs_thesis):.2f} Hz")
    ax.set_xlabel("set speed [rpm]")
    ax.set_ylabel("peak frequency of bit speed [Hz]")
    ax.set_xlim(0, rpms.max() * 1.08)
    ax.set_ylim(bottom=0)
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    title = "Spectral peak of bit speed against set speed: ours vs thesis Table 4.6"
    if flat:
        title += (f"\n(not drawn: {flat} of our peaks (bag x method) from flat spectra, "
                  "the speed constant to within 1 ppm)")
    ax.set_title(title, fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def plot_depth_time(p, path: Path, title: str, max_rows: int = 1500) -> Path:
    """``p``: a ``well.StringProfileData``. Depth increases downwards, as on a well log."""
    step = max(1, int(np.ceil(len(p.t) / max_rows)))
    t, md = p.t[::step], p.measured_depth
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    scale, unit = _torque_scale(p.torque)
    extent = (float(t[0]), float(t[-1]), float(md[-1]), float(md[0]))
    for ax, data, label, cmap in (
            (axes[0], p.angular_speed[::step].T, "angular speed [rad/s]", "viridis"),
            (axes[1], p.torque[::step].T * scale, f"torque [{unit}]", "magma")):
        im = ax.imshow(data, aspect="auto", extent=extent, cmap=cmap, interpolation="nearest")
        fig.colorbar(im, ax=ax, label=label, pad=0.01)
        ax.set_ylabel("measured depth [m]")
    axes[1].set_xlabel("simulated time [s]")
    fig.suptitle("\n".join(textwrap.wrap(title, 95)), fontsize=11)
    fig.tight_layout()
    return _save(fig, path)
