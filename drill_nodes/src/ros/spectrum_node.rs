//! `drill_spectrum`: a sliding-window FFT of bit speed and string torsion, published as
//! `drill_msgs/Spectrum` with the peak and the stick-slip severity of the window.
//!
//! | direction | name | type |
//! |---|---|---|
//! | sub | `joint_states` | sensor_msgs/JointState (bit speed = `bit_joint` velocity) |
//! | sub | `drill/string_torsion` | drill_msgs/StringTorsion |
//! | pub | `drill/spectrum/bit_speed` | drill_msgs/Spectrum |
//! | pub | `drill/spectrum/string_torsion` | drill_msgs/Spectrum |
//!
//! The window is in samples; the sample rate is measured from the stamps in the window, so the
//! spectrum is right at any publish rate and on sim time. Publishing is timed on the stamps too
//! (every `spectrum.period` simulated seconds), so a bag replayed at any speed gives the same
//! spectra.

use super::node::{RosNode, StartError};
use super::qos;
use crate::declare_params;
use crate::params::{ParamSet, Range};
use crate::spectra::{amplitude_spectrum, stick_slip_severity, Window};
use drill_msgs::builtin_interfaces::msg::Time;
use drill_msgs::msg::{Spectrum, StringTorsion};
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::Header;
use ros2_client::log::LogLevel;
use ros2_client::{Publisher, Subscription};
use std::collections::VecDeque;
use std::time::Duration;

pub const NODE_NAME: &str = "drill_spectrum";

declare_params! {
    /// The sliding-window spectrum.
    pub struct SpectrumParams {
        /// Samples per window (a power of two is fastest).
        window_length: i64 = "spectrum.window_length", default 4096, unit "-", range Range::Integer { min: 16, max: 1048576 };
        /// Window function: hann, or rectangular (the thesis's plain FFT).
        window: String = "spectrum.window", default "hann", unit "-", range Range::OneOf(&["hann", "rectangular"]);
        /// Time between published spectra, on the message stamps.
        period: f64 = "spectrum.period", default 1.0, unit "s", range Range::Float { min: 0.001, max: 3600.0 };
    }
}

/// One signal's sliding window.
pub struct Window1 {
    samples: VecDeque<(f64, f64)>,
    capacity: usize,
    /// The last published slot, floor(stamp / period).
    next_publish: Option<f64>,
}

impl Window1 {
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
    pub fn due(
        &mut self,
        period: f64,
        window: Window,
    ) -> Option<(f64, crate::spectra::Spectrum, f64)> {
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

fn msg(
    t: f64,
    signal: u8,
    name: &str,
    spec: &crate::spectra::Spectrum,
    ssi: f64,
    n: usize,
) -> Spectrum {
    let (pf, pm) = spec.peak();
    let ns = (t.max(0.0) * 1e9).round() as i64;
    Spectrum {
        header: Header {
            stamp: Time {
                sec: (ns / 1_000_000_000) as i32,
                nanosec: (ns % 1_000_000_000) as u32,
            },
            frame_id: String::new(),
        },
        signal,
        signal_name: name.into(),
        sample_rate: spec.sample_rate,
        window: spec.window.name().into(),
        window_length: n as u32,
        frequencies: spec.frequencies.clone(),
        magnitudes: spec.magnitudes.clone(),
        peak_frequency: pf,
        peak_magnitude: pm,
        stick_slip_severity: ssi,
    }
}

pub fn run(argv: impl IntoIterator<Item = String>) -> Result<(), StartError> {
    let mut n = RosNode::start(NODE_NAME, argv, ParamSet::new(SpectrumParams::SPECS), &[])?;
    let mut sp = SpectrumParams::from_set(&n.params);
    // Deep reader queues: a spectrum needs every sample, and a burst (a replay at speed, or a
    // writer's resend of the samples sent before this reader matched it) must not overflow.
    let s = qos::stream().history(ros2_client::qos::History::KeepLast { depth: 10_000 });
    let js: Subscription<JointState> = n.subscription::<JointState>("joint_states", &s)?;
    let tor: Subscription<StringTorsion> =
        n.subscription::<StringTorsion>("drill/string_torsion", &s)?;
    let s = qos::spectra();
    let out_bit: Publisher<Spectrum> = n.publisher::<Spectrum>("drill/spectrum/bit_speed", &s)?;
    let out_tor: Publisher<Spectrum> =
        n.publisher::<Spectrum>("drill/spectrum/string_torsion", &s)?;
    let len = |p: &SpectrumParams| p.window_length as usize;
    let win = |p: &SpectrumParams| {
        if p.window == "hann" {
            Window::Hann
        } else {
            Window::Rectangular
        }
    };
    let (mut bit, mut torsion) = (Window1::new(len(&sp)), Window1::new(len(&sp)));
    let mut dropped = 0u64;
    // After every endpoint exists, as the other nodes' ready lines: a script may wait for it.
    n.log(
        LogLevel::Info,
        &format!(
            "spectrum ready: window {} samples ({}), every {} s, of /joint_states and /drill/string_torsion",
            sp.window_length, sp.window, sp.period
        ),
    );
    while n.running() {
        if !n.poll_params().is_empty() {
            sp = SpectrumParams::from_set(&n.params);
            bit.resize(len(&sp));
            torsion.resize(len(&sp));
            n.log(
                LogLevel::Info,
                &format!(
                    "window {} samples ({}), every {} s",
                    sp.window_length, sp.window, sp.period
                ),
            );
        }
        let mut got = false;
        while let Ok(Some((m, _))) = js.take() {
            got = true;
            let t = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
            let Some(i) = m.name.iter().position(|x| x == "bit_joint") else {
                continue;
            };
            let Some(&w) = m.velocity.get(i) else {
                continue;
            };
            if bit.push(t, w).is_err() {
                dropped += 1;
            }
            if let Some((t, spec, ssi)) = bit.due(sp.period, win(&sp)) {
                let _ = out_bit.publish(msg(
                    t,
                    Spectrum::SIGNAL_BIT_SPEED,
                    "bit_speed",
                    &spec,
                    ssi,
                    len(&sp),
                ));
            }
        }
        while let Ok(Some((m, _))) = tor.take() {
            got = true;
            let t = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
            if torsion.push(t, m.string_torque).is_err() {
                dropped += 1;
            }
            if let Some((t, spec, _)) = torsion.due(sp.period, win(&sp)) {
                // Severity is a bit-speed measure; for torsion the field says nothing (0).
                let _ = out_tor.publish(msg(
                    t,
                    Spectrum::SIGNAL_STRING_TORSION,
                    "string_torque",
                    &spec,
                    0.0,
                    len(&sp),
                ));
            }
        }
        if !got {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
    n.log(
        LogLevel::Info,
        &format!("shutting down ({dropped} samples dropped as out of order or not finite)"),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_window_gives_the_tone_and_publishes_on_the_stamp_period() {
        let mut w = Window1::new(1024);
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
