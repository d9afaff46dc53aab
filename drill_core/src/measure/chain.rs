//! The whole chain from the discs' angles to what LabVIEW showed and fed its PID.

use super::{Encoder, Fir, MovingAverage};

/// The chain's specification (`sensors.*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainConfig {
    /// fs [Hz]: how often the encoders are polled and the controller runs.
    pub sample_rate: f64,
    pub counts_per_rev: u32,
    /// Order of the FIR input filter on each speed (0 = no filter).
    pub fir_order: usize,
    /// The FIR's cutoff as a fraction of fs.
    pub fir_cutoff_ratio: f64,
    /// Points of the moving average on the twist.
    pub twist_average: usize,
}

impl ChainConfig {
    /// Ts [s].
    pub fn period(&self) -> f64 {
        1.0 / self.sample_rate
    }
}

/// One poll's result.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measured {
    /// Top-disc speed, Δθ/Ts through the FIR [rad/s].
    pub omega_top: f64,
    /// Lower-disc (bit) speed, the same way [rad/s].
    pub omega_bit: f64,
    /// Angle between the discs from the counts, through the moving average [rad].
    pub twist: f64,
}

/// The encoders, the speed estimate, the filters and their memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    cfg: ChainConfig,
    encoder: Encoder,
    last_counts: Option<(i64, i64)>,
    fir_top: Fir,
    fir_bit: Fir,
    twist: MovingAverage,
}

impl Chain {
    pub fn new(cfg: ChainConfig) -> Self {
        let fir = Fir::lowpass(cfg.fir_order, cfg.fir_cutoff_ratio);
        Self {
            cfg,
            encoder: Encoder {
                counts_per_rev: cfg.counts_per_rev,
            },
            last_counts: None,
            fir_top: fir.clone(),
            fir_bit: fir,
            twist: MovingAverage::new(cfg.twist_average),
        }
    }

    pub fn config(&self) -> &ChainConfig {
        &self.cfg
    }

    /// The delay of a slow speed change through the chain [s]: half a period for the
    /// backward difference, and the FIR's group delay.
    pub fn delay(&self) -> f64 {
        (0.5 + self.fir_top.group_delay()) * self.cfg.period()
    }

    /// One poll of both encoders at the discs' true angles [rad]. The first poll has no
    /// earlier count to difference against and reports standstill.
    pub fn poll(&mut self, theta_top: f64, theta_bit: f64) -> Measured {
        let counts = (self.encoder.count(theta_top), self.encoder.count(theta_bit));
        let q = self.encoder.resolution();
        let fs = self.cfg.sample_rate;
        let (raw_top, raw_bit) = match self.last_counts {
            Some((c1, c2)) => (
                (counts.0 - c1) as f64 * q * fs,
                (counts.1 - c2) as f64 * q * fs,
            ),
            None => (0.0, 0.0),
        };
        self.last_counts = Some(counts);
        Measured {
            omega_top: self.fir_top.step(raw_top),
            omega_bit: self.fir_bit.step(raw_bit),
            twist: self.twist.step((counts.1 - counts.0) as f64 * q),
        }
    }

    pub fn reset(&mut self) {
        self.last_counts = None;
        self.fir_top.reset();
        self.fir_bit.reset();
        self.twist.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    fn rig() -> ChainConfig {
        ChainConfig {
            sample_rate: 30.0,
            counts_per_rev: 2048,
            fir_order: 5,
            fir_cutoff_ratio: 0.1,
            twist_average: 5,
        }
    }

    #[test]
    fn a_steady_speed_reads_within_one_count_per_period() {
        let mut c = Chain::new(rig());
        let w = 100.0 * TAU / 60.0; // 100 rpm
        let q = TAU / 2048.0;
        let mut last = Measured::default();
        for k in 0..300 {
            let t = f64::from(k) / 30.0;
            last = c.poll(w * t, w * t - 0.01);
        }
        // A count per period is 0.092 rad/s at 30 Hz: the reading's resolution.
        assert!((last.omega_top - w).abs() <= q * 30.0, "{}", last.omega_top);
        assert!((last.omega_bit - w).abs() <= q * 30.0);
        assert!((last.twist + 0.01).abs() <= q);
    }

    #[test]
    fn a_slow_oscillation_passes_and_a_string_mode_is_cut() {
        // 0.212 Hz at 6.58 rad/s (the thesis's §4.12 oscillation) against 11 Hz at the same
        // amplitude: the chain keeps the first, not the second.
        let amplitude = |f: f64| {
            let mut c = Chain::new(rig());
            let w0 = 10.0;
            let a = 6.58;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..3000 {
                let t = f64::from(k) / 30.0;
                let th = w0 * t - a / (2.0 * PI * f) * (2.0 * PI * f * t).cos();
                let m = c.poll(th, th);
                if t > 20.0 {
                    lo = lo.min(m.omega_bit);
                    hi = hi.max(m.omega_bit);
                }
            }
            (hi - lo) / 2.0
        };
        let slow = amplitude(0.212);
        assert!((slow - 6.58).abs() < 0.1 * 6.58, "0.212 Hz read as {slow}");
        assert!(amplitude(11.0) < 0.15 * 6.58);
        assert!((Chain::new(rig()).delay() - 3.0 / 30.0).abs() < 1e-12);
    }
}
