//! The sliding window of the spectrum node: the last `capacity` samples of one signal and the
//! instants, fixed in stamp time, at which its spectrum is due.

use super::{amplitude_spectrum, stick_slip_severity, Spectrum, Window};
use std::collections::VecDeque;

/// One signal's sliding window.
pub struct SlidingWindow {
    samples: VecDeque<(f64, f64)>,
    capacity: usize,
    /// The last published slot, floor(stamp / period).
    next_publish: Option<f64>,
}

impl SlidingWindow {
    pub fn new(capacity: usize) -> Self {
        Self {
            samples: VecDeque::with_capacity(capacity),
            capacity,
            next_publish: None,
        }
    }

    pub fn resize(&mut self, capacity: usize) {
        self.capacity = capacity;
        while self.samples.len() > capacity {
            self.samples.pop_front();
        }
    }

    /// Adds a sample; out-of-order or non-finite samples are dropped and reported.
    pub fn push(&mut self, t: f64, x: f64) -> Result<(), String> {
        if !x.is_finite() || !t.is_finite() {
            return Err(format!("sample {x} at {t} s is not finite"));
        }
        if let Some(&(t_last, _)) = self.samples.back() {
            if t <= t_last {
                if t_last - t > 1.0 {
                    // The source restarted (a new run or a replayed bag): start a new window.
                    self.samples.clear();
                    self.next_publish = None;
                } else {
                    return Err(format!(
                        "stamp {t} s is not after {t_last} s; sample dropped"
                    ));
                }
            }
        }
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back((t, x));
        Ok(())
    }

    /// The spectrum if the window is full and the newest stamp has crossed a multiple of
    /// `period` since the last one published: the instants are fixed in stamp time, so a bag
    /// replayed into the node (from any point, at any speed) gives the spectra of the live run.
    pub fn due(&mut self, period: f64, window: Window) -> Option<(f64, Spectrum, f64)> {
        let &(t, _) = self.samples.back()?;
        let slot = (t / period).floor();
        if self.samples.len() < self.capacity || self.next_publish.is_some_and(|last| slot <= last)
        {
            return None;
        }
        self.next_publish = Some(slot);
        let t0 = self.samples.front().expect("full").0;
        let fs = (self.samples.len() - 1) as f64 / (t - t0);
        let x: Vec<f64> = self.samples.iter().map(|s| s.1).collect();
        let spec = amplitude_spectrum(&x, fs, window);
        Some((t, spec, stick_slip_severity(&x)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_window_gives_the_tone_and_publishes_on_the_stamp_period() {
        let mut w = SlidingWindow::new(1024);
        let fs = 100.0;
        let mut out = vec![];
        for i in 0..3000 {
            let t = i as f64 / fs;
            w.push(t, 6.0 + 2.0 * (2.0 * std::f64::consts::PI * 0.5 * t).sin())
                .unwrap();
            if let Some((t, s, ssi)) = w.due(2.0, Window::Hann) {
                out.push((t, s.peak().0, ssi));
            }
        }
        // First full at sample 1023 (t = 10.23 s), then on the 2 s grid of stamp time (12, 14,
        // ... s): the same instants whatever speed or start a bag is replayed at.
        assert_eq!(out.len(), 10, "{out:?}");
        assert!(
            (out[1].0 - 12.0).abs() < 0.011 && (out[2].0 - out[1].0 - 2.0).abs() < 0.011,
            "{out:?}"
        );
        assert!((out[0].1 - 0.5).abs() < 0.1, "{out:?}");
        assert!((out[0].2 - 2.0 / 6.0).abs() < 0.01);
        assert!(
            w.push(5.0, 1.0).is_err() == false,
            "a jump back of > 1 s restarts the window"
        );
        assert!(w.push(4.995, 1.0).is_err());
        assert!(w.push(6.0, f64::NAN).is_err());
    }
}
