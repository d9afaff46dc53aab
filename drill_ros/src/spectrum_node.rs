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
use super::topics;
use drill_core::nodes::spectrum::{param_set, SpectrumParams, NODE_NAME, READ_ONLY};
use drill_core::spectra::SlidingWindow;
use drill_msgs::builtin_interfaces::msg::Time;
use drill_msgs::msg::{Spectrum, StringTorsion};
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::Header;
use ros2_client::log::LogLevel;
use ros2_client::{Publisher, Subscription};
use std::time::Duration;

fn msg(
    t: f64,
    signal: u8,
    name: &str,
    spec: &drill_core::spectra::Spectrum,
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
    let mut n = RosNode::start(NODE_NAME, argv, param_set(), READ_ONLY)?;
    let mut sp = SpectrumParams::from_set(&n.params);
    // Deep reader queues: a spectrum needs every sample, and a burst (a replay at speed, or a
    // writer's resend of the samples sent before this reader matched it) must not overflow.
    let s = qos::stream().history(ros2_client::qos::History::KeepLast { depth: 10_000 });
    let mut js: Subscription<JointState> =
        n.subscription::<JointState>(topics::JOINT_STATES.relative(), &s)?;
    let mut tor: Subscription<StringTorsion> =
        n.subscription::<StringTorsion>(topics::DRILL_STRING_TORSION.relative(), &s)?;
    let mut wake = n.wake_on(&mut [&mut js, &mut tor])?;
    let s = qos::spectra();
    let out_bit: Publisher<Spectrum> =
        n.publisher::<Spectrum>(topics::DRILL_SPECTRUM_BIT_SPEED.relative(), &s)?;
    let out_tor: Publisher<Spectrum> =
        n.publisher::<Spectrum>(topics::DRILL_SPECTRUM_STRING_TORSION.relative(), &s)?;
    let len = |p: &SpectrumParams| p.window_length as usize;
    let (mut bit, mut torsion) = (SlidingWindow::new(len(&sp)), SlidingWindow::new(len(&sp)));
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
            if let Some((t, spec, ssi)) = bit.due(sp.period, sp.window) {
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
            if let Some((t, spec, _)) = torsion.due(sp.period, sp.window) {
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
            // Until a sample or a parameter request; the timeout bounds how late a stop is seen.
            wake.wait(Duration::from_millis(50));
        }
    }
    n.log(
        LogLevel::Info,
        &format!("shutting down ({dropped} samples dropped as out of order or not finite)"),
    );
    Ok(())
}
