//! Amplitude spectra and the stick-slip metrics of `../shared/docs/peers.md`.

mod sliding;

pub use sliding::SlidingWindow;

use rustfft::{num_complex::Complex, FftPlanner};

crate::param_enum! {
    /// Window applied before the FFT.
    pub enum Window {
        Hann = "hann",
        /// No window: the thesis's method (Appendix D).
        Rectangular = "rectangular",
    }
}

impl Window {
    fn weights(self, n: usize) -> Vec<f64> {
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n)
                .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
                .collect(),
        }
    }
}

/// A single-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub sample_rate: f64,
    pub window: Window,
    pub frequencies: Vec<f64>,
    /// Amplitude in the unit of the signal: a sinusoid of amplitude A shows a peak of ≈A.
    pub magnitudes: Vec<f64>,
}

impl Spectrum {
    /// The largest bin above DC: (frequency [Hz], amplitude).
    pub fn peak(&self) -> (f64, f64) {
        self.frequencies
            .iter()
            .zip(&self.magnitudes)
            .skip(1)
            .fold(
                (0.0, 0.0),
                |best, (&f, &m)| if m > best.1 { (f, m) } else { best },
            )
    }
}

thread_local! {
    /// Plans by length, kept for the thread: planning an FFT of a length with large prime
    /// factors (a run's window of 60 001 samples is 29 x 2069) costs several times the
    /// transform, and a run's summary transforms the same length more than once.
    static PLANNER: std::cell::RefCell<FftPlanner<f64>> = std::cell::RefCell::new(FftPlanner::new());
}

fn plan_forward(n: usize) -> std::sync::Arc<dyn rustfft::Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// Single-sided amplitude spectrum of `signal` (mean removed) sampled at `sample_rate` [Hz].
/// Amplitudes are corrected for the window's coherent gain.
pub fn amplitude_spectrum(signal: &[f64], sample_rate: f64, window: Window) -> Spectrum {
    let n = signal.len();
    if n < 2 {
        return Spectrum {
            sample_rate,
            window,
            frequencies: vec![0.0; n],
            magnitudes: vec![0.0; n],
        };
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let w = window.weights(n);
    let gain: f64 = w.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = signal
        .iter()
        .zip(&w)
        .map(|(x, w)| Complex::new((x - mean) * w, 0.0))
        .collect();
    plan_forward(n).process(&mut buf);
    let bins = n / 2 + 1;
    let scale = 2.0 / (n as f64 * gain);
    let frequencies = (0..bins)
        .map(|k| k as f64 * sample_rate / n as f64)
        .collect();
    let magnitudes = (0..bins)
        .map(|k| {
            // DC and Nyquist appear once in a real signal's spectrum, not twice.
            let s = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                scale / 2.0
            } else {
                scale
            };
            buf[k].norm() * s
        })
        .collect();
    Spectrum {
        sample_rate,
        window,
        frequencies,
        magnitudes,
    }
}

/// Stick-slip severity SSI = (ω_max − ω_min) / (2 ω_mean) over the given samples.
/// Zero for an empty window; infinite if the mean speed is zero while the speed varies.
pub fn stick_slip_severity(omega: &[f64]) -> f64 {
    if omega.is_empty() {
        return 0.0;
    }
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &w| {
            (lo.min(w), hi.max(w))
        });
    let mean = omega.iter().sum::<f64>() / omega.len() as f64;
    if hi == lo {
        0.0
    } else {
        (hi - lo) / (2.0 * mean.abs())
    }
}

/// Share of samples with |ω| below `threshold` [rad/s].
pub fn stick_time_fraction(omega: &[f64], threshold: f64) -> f64 {
    if omega.is_empty() {
        return 0.0;
    }
    omega.iter().filter(|w| w.abs() < threshold).count() as f64 / omega.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn tone(f: f64, amp: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| 3.0 + amp * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn finds_a_tone_on_a_bin_with_its_amplitude() {
        let fs = 100.0;
        let x = tone(5.0, 2.0, fs, 1000);
        for w in [Window::Rectangular, Window::Hann] {
            let s = amplitude_spectrum(&x, fs, w);
            let (f, m) = s.peak();
            assert_relative_eq!(f, 5.0, epsilon = 1e-9);
            assert_relative_eq!(m, 2.0, max_relative = 1e-6);
            // Mean removed: DC is empty.
            assert!(s.magnitudes[0] < 1e-9);
        }
    }

    #[test]
    fn severity_of_a_sinusoid_is_its_relative_amplitude() {
        let x = tone(1.0, 1.5, 1000.0, 1000);
        assert_relative_eq!(stick_slip_severity(&x), 0.5, max_relative = 1e-6);
        assert_eq!(stick_slip_severity(&[2.0, 2.0]), 0.0);
        assert_eq!(stick_time_fraction(&[0.0, 0.05, 1.0, 2.0], 0.1), 0.5);
    }
}
