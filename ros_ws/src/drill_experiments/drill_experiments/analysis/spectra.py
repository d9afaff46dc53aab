"""Amplitude spectra of a sampled signal: the thesis's method and a properly sampled one.

* ``thesis_spectrum``: what the rig's data acquisition did (thesis Appendix D). The signal is
  read at fs = 30 Hz with no anti-alias filter, exactly as a 30 Hz DAQ would: every n-th
  sample when the recorded rate is a multiple of 30 Hz, else every n-th sample of the
  recording interpolated to a common multiple of the two rates (see ``daq_samples``). The mean is removed so
  the DC bin does not dominate, then the single-sided |FFT| magnitude (rectangular window,
  2|X_k|/N, the form of MATLAB's ``fft`` example) is taken over the whole window. Anything
  above 15 Hz folds back: a 22 Hz torsional mode (Table 4.5's stiffness) appears near 8 Hz.
* ``welch_spectrum``: Welch's averaged periodogram with a Hann window on the full-rate
  samples (``scipy.signal.welch``), 50 % overlap, segments as long as the wanted resolution
  needs (or the whole window if it is shorter), expressed as a single-sided amplitude in the
  signal's unit (and as a PSD).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy import signal as sps


@dataclass(frozen=True)
class Peak:
    frequency: float  # [Hz]
    amplitude: float  # in the signal's unit
    # The largest bin is the lowest one searched: the spectrum falls from low frequencies (a
    # slow transient or drift in the window), so this is no spectral line.
    at_lower_bound: bool = False


@dataclass(frozen=True)
class Spectrum:
    """A single-sided amplitude spectrum: a sinusoid of amplitude A on a bin reads A there."""

    method: str
    fs: float                 # [Hz] rate of the samples transformed
    frequencies: np.ndarray   # [Hz]
    amplitude: np.ndarray     # signal unit
    segment_length: int       # samples per FFT
    segments: int             # FFTs averaged
    window: str
    enbw_bins: float          # equivalent noise bandwidth of the window, in bins

    @property
    def resolution(self) -> float:
        """[Hz] bin spacing fs / N."""
        return self.fs / self.segment_length

    @property
    def psd(self) -> np.ndarray:
        """Power spectral density [unit^2/Hz] (one-sided), from the amplitude."""
        return self.amplitude ** 2 / 2.0 / (self.enbw_bins * self.resolution)

    def peak(self, fmin: float = 0.05, fmax: float | None = None) -> Peak:
        """Largest bin in [fmin, fmax]; NaN if the band holds no bin."""
        band = self.frequencies >= fmin
        if fmax is not None:
            band &= self.frequencies <= fmax
        if not band.any():
            return Peak(float("nan"), float("nan"))
        idx = np.flatnonzero(band)
        k = idx[np.argmax(self.amplitude[idx])]
        return Peak(float(self.frequencies[k]), float(self.amplitude[k]), bool(k == idx[0]))

    def line_amplitude(self, frequency: float, half_width_bins: int = 3) -> float:
        """Amplitude of a sinusoid near ``frequency`` from the power within a few bins of it.

        A bin's height depends on where the tone falls between bins (scalloping, up to 15 % for
        Hann); the power summed over the main lobe, divided by the window's noise bandwidth,
        does not.
        """
        k = int(np.argmin(np.abs(self.frequencies - frequency)))
        lo, hi = max(k - half_width_bins, 1), k + half_width_bins + 1
        return float(np.sqrt(np.sum(self.amplitude[lo:hi] ** 2) / self.enbw_bins))


def sample_rate(t: np.ndarray) -> float:
    """[Hz] the rate the stamps were taken at: 1 / median spacing (robust to a few gaps)."""
    dt = np.diff(np.asarray(t, dtype=float))
    dt = dt[dt > 0]
    if dt.size == 0:
        raise ValueError("fewer than two distinct time stamps")
    return float(1.0 / np.median(dt))


def to_uniform(t: np.ndarray, x: np.ndarray, fs: float | None = None
               ) -> tuple[np.ndarray, np.ndarray, int]:
    """The samples on a uniform grid at ``fs`` (default: their own rate), and how many grid
    points had no recorded sample (dropped messages, filled by linear interpolation)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    t, first = np.unique(t, return_index=True)  # a repeated stamp would break interpolation
    x = x[first]
    fs = fs or sample_rate(t)
    n = int(np.floor((t[-1] - t[0]) * fs + 1e-6)) + 1
    grid = t[0] + np.arange(n) / fs
    if n == len(t) and np.max(np.abs(t - grid)) < 0.01 / fs:
        return t, x, 0
    return grid, np.interp(grid, t, x), max(n - len(t), 0)


def daq_samples(t: np.ndarray, x: np.ndarray, fs_daq: float) -> tuple[np.ndarray, np.ndarray]:
    """What an ideal DAQ ticking at ``fs_daq`` reads: the signal's value at each tick, with no
    anti-alias filter, so everything above fs_daq / 2 folds back as it did on the rig.

    If the recorded rate is a multiple of ``fs_daq`` the ticks fall on recorded samples and
    this is every n-th sample. Otherwise (100 Hz is not a multiple of 30 Hz) the recording is
    first interpolated up to a common multiple of both rates (100 -> 300 Hz) by a polyphase
    filter that passes everything up to the recording's own Nyquist frequency, and every n-th
    sample of that is taken. Straight-line interpolation or taking the latest sample instead
    would put images of the aliased lines at 10 Hz +- f into the 30 Hz spectrum.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    fs = sample_rate(t)
    if fs_daq > fs * (1 + 1e-6):
        raise ValueError(f"recorded at {fs:.4g} Hz, below the {fs_daq:g} Hz to sample at")
    tu, xu, _ = to_uniform(t, x, fs)
    ratio = Fraction(fs_daq / fs).limit_denominator(1000)  # up / down, e.g. 3 / 10
    up, down = ratio.numerator, ratio.denominator
    if abs(up / down - fs_daq / fs) > 1e-6 * fs_daq / fs:
        raise ValueError(f"no simple ratio between {fs:.6g} Hz and {fs_daq:g} Hz")
    if up == 1:
        return tu[::down], xu[::down]
    mean = float(np.mean(xu))  # the filter's start and end transients are smaller without DC
    fine = sps.resample_poly(xu - mean, up, 1) + mean
    n = (len(xu) - 1) * up + 1  # the fine grid ends on the last recorded sample
    idx = np.arange(0, n, down)
    return tu[0] + idx / (fs * up), fine[idx]


def thesis_spectrum(t: np.ndarray, x: np.ndarray, fs_daq: float = 30.0) -> Spectrum:
    """Single-sided |FFT| of the mean-removed signal read at ``fs_daq`` (thesis Appendix D)."""
    _, xd = daq_samples(t, x, fs_daq)
    n = len(xd)
    if n < 4:
        raise ValueError(f"{n} samples at {fs_daq:g} Hz, too few for a spectrum")
    amp = np.abs(np.fft.rfft(xd - xd.mean())) / n
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0  # the Nyquist bin has no mirror image
    return Spectrum(method=f"thesis |FFT| at {fs_daq:g} Hz", fs=fs_daq,
                    frequencies=np.fft.rfftfreq(n, 1.0 / fs_daq), amplitude=amp,
                    segment_length=n, segments=1, window="rectangular", enbw_bins=1.0)


def welch_spectrum(t: np.ndarray, x: np.ndarray, resolution: float = 0.05) -> Spectrum:
    """Welch amplitude spectrum (Hann, 50 % overlap) at the recorded rate, bins ``resolution``
    apart or as fine as the window allows."""
    tu, xu, _ = to_uniform(t, x)
    fs = sample_rate(tu)
    n = len(xu)
    if n < 8:
        raise ValueError(f"{n} samples, too few for a Welch spectrum")
    nper = min(n, int(round(fs / resolution)))
    nover = nper // 2
    f, p = sps.welch(xu, fs=fs, window="hann", nperseg=nper, noverlap=nover,
                     detrend="constant", scaling="spectrum")
    w = sps.get_window("hann", nper)
    enbw = nper * np.sum(w ** 2) / np.sum(w) ** 2
    return Spectrum(method="Welch, Hann", fs=fs, frequencies=f, amplitude=np.sqrt(2.0 * p),
                    segment_length=nper, segments=1 + (n - nper) // (nper - nover),
                    window="hann", enbw_bins=float(enbw))


def alias_frequency(f: float, fs: float) -> float:
    """[Hz] where a tone at ``f`` appears when sampled at ``fs`` without an anti-alias filter."""
    return float(abs(f - fs * np.round(f / fs)))
