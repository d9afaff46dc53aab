//! The stick-slip metrics of a window of a run (`shared/docs/peers.md`), and the rule that
//! calls a window stick-slip. Maps, scenarios, sweeps and `drill_sim run`'s summary all use
//! these, so a threshold is stated once.

use super::record::Sample;
use crate::spectra::{amplitude_spectrum, stick_slip_severity, stick_time_fraction, Window};

/// |ω_bit| below this counts as stuck [rad/s].
pub const STICK_THRESHOLD: f64 = 0.1;
/// Severity above which a cell counts as stick-slip even if the bit never sticks.
pub const SEVERITY_LIMIT: f64 = 0.5;
/// The rule that flags a cell as stick-slip: the bit sticks (|ω_bit| < `stick_threshold`
/// for any sample of the window) or the severity exceeds `severity_limit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickSlipRule {
    pub stick_threshold: f64,
    pub severity_limit: f64,
}

impl Default for StickSlipRule {
    fn default() -> Self {
        Self {
            stick_threshold: STICK_THRESHOLD,
            severity_limit: SEVERITY_LIMIT,
        }
    }
}

impl StickSlipRule {
    pub fn applies(&self, m: &Metrics) -> bool {
        m.stick_fraction > 0.0 || !(m.severity <= self.severity_limit)
    }

    /// The rule in words, for CSV headers and help texts.
    pub fn describe(&self) -> String {
        format!(
            "stick_slip = stick_fraction > 0 (|omega_bit| < {} rad/s at any sample) or severity > {}",
            self.stick_threshold, self.severity_limit
        )
    }
}

/// The metrics of one window of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// First and last sample time of the window [s].
    pub from: f64,
    pub to: f64,
    /// Bit speed extremes and mean over the window [rad/s].
    pub omega_min: f64,
    pub omega_max: f64,
    pub omega_mean: f64,
    /// SSI = (ω_max − ω_min) / (2 ω_mean).
    pub severity: f64,
    /// Share of the window with |ω_bit| below the stick threshold.
    pub stick_fraction: f64,
    /// Peak of the single-sided amplitude spectrum of ω_bit (Hann window, mean removed) [Hz]
    /// and its amplitude [rad/s].
    pub dominant_frequency: f64,
    pub dominant_amplitude: f64,
    /// Largest |motor torque| in the window [N m].
    pub max_motor_torque: f64,
    /// Largest |string torque| in the window [N m].
    pub max_string_torque: f64,
}

/// The metrics over the samples with `from <= t <= to` (`to` = infinity for "to the end").
/// `None` when the window holds fewer than four samples.
pub fn window_metrics(
    samples: &[Sample],
    from: f64,
    to: f64,
    stick_threshold: f64,
) -> Option<Metrics> {
    let w: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.t >= from && s.t <= to)
        .collect();
    if w.len() < 4 {
        return None;
    }
    let omega: Vec<f64> = w.iter().map(|s| s.omega_bit).collect();
    let dt = w[1].t - w[0].t;
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    let mean = omega.iter().sum::<f64>() / omega.len() as f64;
    let (f, a) = amplitude_spectrum(&omega, 1.0 / dt, Window::Hann).peak();
    Some(Metrics {
        from: w[0].t,
        to: w[w.len() - 1].t,
        omega_min: lo,
        omega_max: hi,
        omega_mean: mean,
        severity: stick_slip_severity(&omega),
        stick_fraction: stick_time_fraction(&omega, stick_threshold),
        dominant_frequency: f,
        dominant_amplitude: a,
        max_motor_torque: w.iter().map(|s| s.motor_torque.abs()).fold(0.0, f64::max),
        max_string_torque: w.iter().map(|s| s.string_torque.abs()).fold(0.0, f64::max),
    })
}

/// An oscillation of the bit speed as the rig's instruments saw it. Thesis §4.12 compares
/// "amplitude" and frequency without defining them, so these definitions are fixed here, before
/// any comparison, and every comparison with §4.12 uses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredOscillation {
    /// Half the span between the 5th and 95th percentiles of the chain-measured bit speed
    /// [rad/s]: robust to the chain's single-sample steps, and equal to the amplitude of a
    /// sinusoid times sin(0.45 pi) = 0.988.
    pub amplitude: f64,
    /// The peak of its single-sided amplitude spectrum (Hann window, mean removed) [Hz].
    pub frequency: f64,
    /// Mean of the chain-measured bit speed [rad/s].
    pub mean: f64,
}

/// [`MeasuredOscillation`] of `omega_bit_measured` over the samples at and after `from`; `None`
/// when fewer than four samples are there.
pub fn measured_oscillation(samples: &[Sample], from: f64) -> Option<MeasuredOscillation> {
    let w: Vec<&Sample> = samples.iter().filter(|s| s.t >= from).collect();
    if w.len() < 4 {
        return None;
    }
    let omega: Vec<f64> = w.iter().map(|s| s.omega_bit_measured).collect();
    let mut scratch = omega.clone();
    let (f, _) = amplitude_spectrum(&omega, 1.0 / (w[1].t - w[0].t), Window::Hann).peak();
    Some(MeasuredOscillation {
        amplitude: 0.5
            * (selected_percentile(&mut scratch, 95.0) - selected_percentile(&mut scratch, 5.0)),
        frequency: f,
        mean: omega.iter().sum::<f64>() / omega.len() as f64,
    })
}

/// How the bit took a brake applied at some time: how far it fell and when it came back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeResponse {
    /// Deepest fall of the true bit speed at or after the brake, as a fraction of the setpoint
    /// (0 when it never fell below it).
    pub dip: f64,
    /// Seconds from the brake until the true bit speed is within the band of the setpoint for
    /// good, 0 if it never left it; `None` if it is still outside in the last second recorded.
    pub recovery: Option<f64>,
}

/// [`BrakeResponse`] of the samples at and after `brake_at`, with the band a fraction of
/// `setpoint` (> 0); `None` when no sample is there.
pub fn brake_response(
    samples: &[Sample],
    brake_at: f64,
    setpoint: f64,
    band: f64,
) -> Option<BrakeResponse> {
    let after = samples.iter().filter(|s| s.t >= brake_at);
    let end = after.clone().next_back()?.t;
    let low = after
        .clone()
        .map(|s| s.omega_bit)
        .fold(f64::INFINITY, f64::min);
    let tol = band * setpoint;
    let last_out = after
        .filter(|s| (s.omega_bit - setpoint).abs() > tol)
        .map(|s| s.t)
        .next_back();
    Some(BrakeResponse {
        dip: ((setpoint - low) / setpoint).max(0.0),
        recovery: match last_out {
            None => Some(0.0),
            Some(t) if t < end - 1.0 => Some(t - brake_at),
            Some(_) => None,
        },
    })
}

/// The `q`-th percentile of `values` (in any order) by linear interpolation between closest
/// ranks (numpy's default), so that figures agree with the Python analysis. Found by selection
/// rather than a sort (a run's window is some 10^5 samples, and sorting them cost more than the
/// rest of the summary's statistics); reorders `values`.
fn selected_percentile(values: &mut [f64], q: f64) -> f64 {
    let pos = q / 100.0 * (values.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    let (_, &mut at, above) = values.select_nth_unstable_by(i, f64::total_cmp);
    match above.iter().copied().min_by(f64::total_cmp) {
        Some(next) => at + frac * (next - at),
        None => at,
    }
}

/// The same percentile read off ascending `sorted`: what [`selected_percentile`] is held to, to
/// the bit (both read the same two order statistics).
#[cfg(test)]
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q / 100.0 * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    match sorted.get(i + 1) {
        Some(next) => sorted[i] + frac * (next - sorted[i]),
        None => sorted[i],
    }
}

/// Time with |ω_bit| < `threshold` among the samples with `from <= t < to`, counted from the
/// first sample there at which the bit turns [s]. A bit that starts at rest under load is
/// breaking away, not stalling, so its first stuck stretch does not count.
pub fn stuck_time(samples: &[Sample], from: f64, to: f64, threshold: f64) -> f64 {
    let mut total = 0.0;
    let mut turned = false;
    for w in samples.windows(2) {
        if w[0].t < from || w[0].t >= to {
            continue;
        }
        let stuck = w[0].omega_bit.abs() < threshold;
        turned |= !stuck;
        if turned && stuck {
            total += w[1].t - w[0].t;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_selected_percentile_is_the_sorted_ones_to_the_bit() {
        // Ties, negative zero and a spread of magnitudes, in a scrambled order.
        let mut x: Vec<f64> = (0..1001)
            .map(|i| ((i * 7919) % 1001) as f64 * 0.37 - 120.0)
            .chain([0.0, -0.0, 5.5, 5.5, 5.5, 1e-300, -1e9])
            .collect();
        let mut sorted = x.clone();
        sorted.sort_by(f64::total_cmp);
        for q in [0.0, 0.1, 5.0, 33.3, 50.0, 95.0, 99.9, 100.0] {
            assert_eq!(
                selected_percentile(&mut x, q).to_bits(),
                percentile(&sorted, q).to_bits(),
                "q = {q}"
            );
        }
        assert_eq!(selected_percentile(&mut [4.0], 95.0), 4.0);
    }

    #[test]
    fn percentile_interpolates_between_ranks_as_numpy_does() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&x, 0.0), 1.0);
        assert_eq!(percentile(&x, 100.0), 5.0);
        assert!((percentile(&x, 95.0) - 4.8).abs() < 1e-12);
        assert!((percentile(&x, 5.0) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn measured_oscillation_of_a_sinusoid_is_its_amplitude_and_frequency() {
        // 0.2 Hz, 3 rad/s about 10 rad/s, 100 Hz for 100 s: 20 whole periods.
        let mut s = samples(
            |t| 10.0 + 3.0 * (std::f64::consts::TAU * 0.2 * t).sin(),
            10_000,
            0.01,
        );
        for x in &mut s {
            x.omega_bit_measured = x.omega_bit;
        }
        let o = measured_oscillation(&s, 0.0).unwrap();
        // Half the 5-95 % span of a sinusoid is A sin(0.45 pi), to the resolution of 500
        // samples a period (a step of 2 pi / 500 in phase moves the value by up to 0.2 % of A
        // where the percentiles lie).
        let expect = 3.0 * (0.45 * std::f64::consts::PI).sin();
        assert!((o.amplitude - expect).abs() < 5e-3, "{o:?}");
        assert!((o.frequency - 0.2).abs() < 0.011, "{o:?}");
        assert!((o.mean - 10.0).abs() < 1e-6, "{o:?}");
        // From 50 s on, only that part counts; three samples are too few.
        assert!((measured_oscillation(&s, 50.0).unwrap().mean - 10.0).abs() < 1e-3);
        assert!(measured_oscillation(&s, 99.975).is_none());
    }

    fn samples(omega: impl Fn(f64) -> f64, n: usize, dt: f64) -> Vec<Sample> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                Sample {
                    t,
                    omega_bit: omega(t),
                    motor_torque: -2.0 * omega(t),
                    ..Default::default()
                }
            })
            .collect()
    }

    #[test]
    fn window_metrics_of_a_tone() {
        let s = samples(
            |t| 6.0 + 3.0 * (2.0 * std::f64::consts::PI * 0.5 * t).sin(),
            40_000,
            0.001,
        );
        let m = window_metrics(&s, 10.0, f64::INFINITY, 0.1).unwrap();
        assert!((m.severity - 0.5).abs() < 1e-3, "{}", m.severity);
        assert_eq!(m.stick_fraction, 0.0);
        assert!((m.dominant_frequency - 0.5).abs() < 0.05);
        assert!((m.max_motor_torque - 18.0).abs() < 1e-3);
        assert_eq!(m.from, 10.0);
        let rule = StickSlipRule::default();
        assert!(!rule.applies(&m), "SSI 0.5 is at the limit, not over it");
    }

    #[test]
    fn a_stuck_bit_is_stick_slip_and_a_short_window_has_no_metrics() {
        let s = samples(|_| 0.0, 100, 0.01);
        let m = window_metrics(&s, 0.0, f64::INFINITY, 0.1).unwrap();
        assert_eq!(m.stick_fraction, 1.0);
        assert!(StickSlipRule::default().applies(&m));
        assert!(window_metrics(&s, 0.975, f64::INFINITY, 0.1).is_none());
    }

    #[test]
    fn stuck_time_counts_only_the_stuck_samples_in_its_interval() {
        // Stuck for 1 <= t < 3 s, turning otherwise; 10 ms samples.
        let s = samples(
            |t| if (1.0..3.0).contains(&t) { 0.0 } else { 5.0 },
            500,
            0.01,
        );
        assert!((stuck_time(&s, 0.0, 5.0, 0.1) - 2.0).abs() < 0.011);
        assert!((stuck_time(&s, 0.5, 2.0, 0.1) - 1.0).abs() < 0.011);
        assert_eq!(stuck_time(&s, 3.5, 5.0, 0.1), 0.0);
        // From rest: the first stuck stretch is the break-away, not a stall.
        assert_eq!(stuck_time(&s, 1.5, 5.0, 0.1), 0.0);
    }
}
