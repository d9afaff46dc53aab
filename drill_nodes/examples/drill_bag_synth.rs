//! Test tool: writes a bag of at least SIZE_MB megabytes into DIR with `drill_bag`'s writer, as
//! a long recording would be: 1 kHz joint states and string torsion with a 4096-bin spectrum
//! every second, in sim time. For measuring the readers on bags larger than memory should hold
//! (`make bench`). `drill_bag_synth DIR SIZE_MB`.

use drill_bag::metadata::Qos;
use drill_bag::{BagWriter, TopicInfo};
use drill_msgs::builtin_interfaces::msg::Time;
use drill_msgs::msg::{Spectrum, StringTorsion};
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::Header;
use std::path::PathBuf;
use std::process::ExitCode;

fn header(ns: u64) -> Header {
    Header {
        stamp: Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        },
        frame_id: String::new(),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(dir), Some(mb)) = (
        args.first(),
        args.get(1).and_then(|s| s.parse::<u64>().ok()),
    ) else {
        eprintln!("usage: drill_bag_synth DIR SIZE_MB");
        return ExitCode::from(2);
    };
    match write(PathBuf::from(dir), mb * 1_000_000) {
        Ok(n) => {
            println!("wrote {n} messages to {dir}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("drill_bag_synth: {e}");
            ExitCode::FAILURE
        }
    }
}

fn write(dir: PathBuf, bytes: u64) -> Result<u64, String> {
    let mut bag = BagWriter::create(&dir).map_err(|e| e.to_string())?;
    let qos = || vec![Qos::reliable(10, false)];
    let js = bag
        .add_topic(TopicInfo::of::<JointState>("/joint_states", qos()))
        .map_err(|e| e.to_string())?;
    let tor = bag
        .add_topic(TopicInfo::of::<StringTorsion>(
            "/drill/string_torsion",
            qos(),
        ))
        .map_err(|e| e.to_string())?;
    let sp = bag
        .add_topic(TopicInfo::of::<Spectrum>(
            "/drill/spectrum/bit_speed",
            qos(),
        ))
        .map_err(|e| e.to_string())?;
    let t0 = 1_798_000_000_000_000_000u64;
    let bins = 4096;
    let mut i = 0u64;
    loop {
        let ns = i * 1_000_000;
        let t = i as f64 * 1e-3;
        // A stick-slip-like bit speed, so that chunks compress as real data does.
        let w =
            6.0 + 5.0 * (t * 0.2 * std::f64::consts::TAU).sin() + 1e-3 * ((i * 7919) % 1000) as f64;
        let m = JointState {
            header: header(ns),
            name: vec!["top_drive_joint".into(), "bit_joint".into()],
            position: vec![6.0 * t, 6.0 * t - 0.1],
            velocity: vec![6.0, w],
            effort: vec![1e4, 1.2e4],
        };
        let cdr = drill_msgs::to_cdr(&m);
        bag.write(js, t0 + ns, ns, &cdr)
            .map_err(|e| e.to_string())?;
        let s = StringTorsion {
            header: header(ns),
            twist_angle: -0.1 * w,
            string_torque: -473.0 * w,
        };
        bag.write(tor, t0 + ns, ns, &drill_msgs::to_cdr(&s))
            .map_err(|e| e.to_string())?;
        if i % 1000 == 0 {
            let spec = Spectrum {
                header: header(ns),
                signal: Spectrum::SIGNAL_BIT_SPEED,
                signal_name: "bit_speed".into(),
                sample_rate: 1000.0,
                window: "hann".into(),
                window_length: (2 * bins) as u32,
                frequencies: (0..bins)
                    .map(|k| k as f64 * 1000.0 / (2 * bins) as f64)
                    .collect(),
                magnitudes: (0..bins)
                    .map(|k| 1.0 / (1.0 + ((k + i as usize) % 97) as f64))
                    .collect(),
                peak_frequency: 0.2,
                peak_magnitude: 5.0,
                stick_slip_severity: 0.9,
            };
            bag.write(sp, t0 + ns, ns, &drill_msgs::to_cdr(&spec))
                .map_err(|e| e.to_string())?;
            bag.flush_if_due().map_err(|e| e.to_string())?;
            let size = std::fs::metadata(bag.file_path())
                .map(|m| m.len())
                .unwrap_or(0);
            if size >= bytes {
                break;
            }
        }
        i += 1;
    }
    let n = bag.message_count();
    bag.finish().map_err(|e| e.to_string())?;
    Ok(n)
}
