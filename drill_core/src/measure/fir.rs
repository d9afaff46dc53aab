//! A linear-phase low-pass FIR filter, as LabVIEW's PID toolkit puts in front of its PID
//! ("a fifth-order ... finite impulse response filter", thesis L1047).
//!
//! NI documents the order and a cutoff of one tenth of the sampling rate, not the taps; the
//! taps here are a Hamming-windowed sinc normalised to unit DC gain, the textbook design for
//! that specification. Its group delay is order/2 samples.

use std::collections::VecDeque;
use std::f64::consts::PI;

#[derive(Debug, Clone, PartialEq)]
pub struct Fir {
    taps: Vec<f64>,
    history: VecDeque<f64>,
}

impl Fir {
    /// A low-pass of `order` (order + 1 taps) with cutoff `cutoff_ratio` × the sampling rate.
    pub fn lowpass(order: usize, cutoff_ratio: f64) -> Self {
        let m = order as f64;
        let wc = 2.0 * cutoff_ratio; // cutoff as a fraction of Nyquist
        let mut taps: Vec<f64> = (0..=order)
            .map(|n| {
                let x = n as f64 - m / 2.0;
                let sinc = if x == 0.0 {
                    wc
                } else {
                    (PI * wc * x).sin() / (PI * x)
                };
                let window = if order == 0 {
                    1.0
                } else {
                    0.54 - 0.46 * (2.0 * PI * n as f64 / m).cos()
                };
                sinc * window
            })
            .collect();
        let sum: f64 = taps.iter().sum();
        taps.iter_mut().for_each(|t| *t /= sum);
        Self {
            history: VecDeque::with_capacity(taps.len()),
            taps,
        }
    }

    pub fn taps(&self) -> &[f64] {
        &self.taps
    }

    /// The delay of every frequency through the filter [samples].
    pub fn group_delay(&self) -> f64 {
        (self.taps.len() - 1) as f64 / 2.0
    }

    /// Filters one sample. Until the filter has seen as many samples as it has taps, the
    /// missing history is taken equal to the first sample, so a constant input passes at once.
    pub fn step(&mut self, x: f64) -> f64 {
        if self.history.is_empty() {
            self.history.extend(std::iter::repeat_n(x, self.taps.len()));
        }
        self.history.pop_back();
        self.history.push_front(x);
        self.taps
            .iter()
            .zip(&self.history)
            .map(|(t, h)| t * h)
            .sum()
    }

    pub fn reset(&mut self) {
        self.history.clear();
    }

    /// |H(f)| at `f_ratio` × the sampling rate.
    pub fn gain_at(&self, f_ratio: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (n, t) in self.taps.iter().enumerate() {
            let ph = -2.0 * PI * f_ratio * n as f64;
            re += t * ph.cos();
            im += t * ph.sin();
        }
        re.hypot(im)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labview_fir_is_symmetric_unit_gain_and_low_pass() {
        let f = Fir::lowpass(5, 0.1);
        let t = f.taps();
        assert_eq!(t.len(), 6);
        for i in 0..3 {
            assert!(
                (t[i] - t[5 - i]).abs() < 1e-15,
                "linear phase needs symmetric taps"
            );
        }
        assert!((t.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((f.group_delay() - 2.5).abs() < 1e-15);
        // At 30 Hz: 0.2 Hz passes almost whole, the string's 11 Hz is cut hard.
        assert!(f.gain_at(0.2 / 30.0) > 0.99);
        assert!(f.gain_at(11.0 / 30.0) < 0.1);
        assert!(f.gain_at(0.5) < f.gain_at(0.1));
    }

    #[test]
    fn a_sine_comes_out_with_the_gain_and_delay_of_the_response() {
        let mut f = Fir::lowpass(5, 0.1);
        let fr = 0.05;
        let gain = f.gain_at(fr);
        let y: Vec<f64> = (0..400)
            .map(|n| f.step((2.0 * PI * fr * n as f64).sin()))
            .collect();
        for (n, &v) in y.iter().enumerate().skip(10) {
            let want = gain * (2.0 * PI * fr * (n as f64 - f.group_delay())).sin();
            assert!((v - want).abs() < 1e-12, "sample {n}: {v} vs {want}");
        }
    }

    #[test]
    fn a_constant_passes_from_the_first_sample() {
        let mut f = Fir::lowpass(5, 0.1);
        assert!((f.step(3.0) - 3.0).abs() < 1e-12);
        assert!((f.step(3.0) - 3.0).abs() < 1e-12);
    }
}
