//! What the panel shows, kept by the graph thread and read by every panel client: the last
//! 60 s of samples (decimated to at most 100 a second of sim time, enough for a 20 Hz plot of
//! a stick-slip cycle of seconds), the latest spectrum, the safety state and the controller's
//! status. Each client reads what is new since its own cursor, so a slow client never holds
//! up another and a new one gets the whole history at once.

use serde::Serialize;
use serde_json::{json, Value};
use std::collections::VecDeque;

/// Sim-time spacing of the samples kept for the plots [s].
const SAMPLE_SPACING: f64 = 0.01;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub t: f64,
    pub omega_top: f64,
    pub omega_bit: f64,
    pub setpoint: Option<f64>,
    pub tob: f64,
    pub torque: Option<f64>,
    pub wob: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Schedule {
    pub variable: String,
    pub breakpoints: Vec<f64>,
    pub kp: Vec<f64>,
    pub ki: Vec<f64>,
    pub kd: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Recording {
    pub active: bool,
    pub path: Option<String>,
    pub messages: u64,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Status {
    pub mode: Option<String>,
    pub setpoint: Option<f64>,
    pub wob_command: Option<f64>,
    pub schedule: Option<Schedule>,
    pub recording: Recording,
}

/// A client's place in the stream: the next sample it has not seen and the versions of the
/// other parts it last got.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cursor {
    next_sample: u64,
    spectrum: u64,
    safety: u64,
    status: u64,
}

#[derive(Debug, Default)]
pub struct Live {
    history: f64,
    samples: VecDeque<Sample>,
    /// Sequence number of `samples[0]`.
    first_seq: u64,
    spectrum: (u64, Value),
    safety: (u64, Value),
    status: (u64, Status),
    // The latest value of each signal that arrives on its own topic.
    torque: Option<f64>,
    wob: Option<f64>,
}

impl Live {
    pub fn new(history: f64) -> Self {
        Self {
            history,
            ..Self::default()
        }
    }

    pub fn on_string_torque(&mut self, torque: f64) {
        self.torque = Some(torque);
    }

    pub fn on_wob(&mut self, wob: f64) {
        self.wob = Some(wob);
    }

    /// A joint-state sample; a stamp that goes back (a restarted plant, a replay) starts the
    /// history anew.
    pub fn on_joint_state(&mut self, t: f64, omega_top: f64, omega_bit: f64, tob: f64) {
        if let Some(last) = self.samples.back() {
            if t < last.t {
                self.first_seq += self.samples.len() as u64;
                self.samples.clear();
            } else if t - last.t < SAMPLE_SPACING - 1e-9 {
                return;
            }
        }
        self.samples.push_back(Sample {
            t,
            omega_top,
            omega_bit,
            setpoint: self.status.1.setpoint,
            tob,
            torque: self.torque,
            wob: self.wob,
        });
        while self.samples.front().is_some_and(|s| t - s.t > self.history) {
            self.samples.pop_front();
            self.first_seq += 1;
        }
    }

    pub fn on_spectrum(&mut self, frame: Value) {
        self.spectrum = (self.spectrum.0 + 1, frame);
    }

    pub fn on_safety(&mut self, state: &str, reason: &str) {
        let frame = json!({"type": "safety", "state": state, "reason": reason});
        if frame != self.safety.1 {
            self.safety = (self.safety.0 + 1, frame);
        }
    }

    /// Changes the status; a change that changes nothing is not sent again.
    pub fn update_status(&mut self, f: impl FnOnce(&mut Status)) {
        let mut s = self.status.1.clone();
        f(&mut s);
        if s != self.status.1 {
            self.status = (self.status.0 + 1, s);
        }
    }

    pub fn status(&self) -> &Status {
        &self.status.1
    }

    pub fn latest(&self) -> Option<&Sample> {
        self.samples.back()
    }

    /// The frames a client at `cursor` has not had, and its new cursor. `resend_status` sends
    /// the status even if unchanged (a periodic refresh for a page that missed one).
    pub fn frames_since(&self, cursor: Cursor, resend_status: bool) -> (Vec<Value>, Cursor) {
        let mut out = Vec::new();
        let end = self.first_seq + self.samples.len() as u64;
        let from = cursor.next_sample.max(self.first_seq);
        if from < end {
            let new = self.samples.iter().skip((from - self.first_seq) as usize);
            let mut cols: [Vec<Value>; 7] = Default::default();
            for s in new {
                cols[0].push(json!(s.t));
                cols[1].push(json!(s.omega_top));
                cols[2].push(json!(s.omega_bit));
                cols[3].push(json!(s.setpoint));
                cols[4].push(json!(s.tob));
                cols[5].push(json!(s.torque));
                cols[6].push(json!(s.wob));
            }
            let [t, omega_top, omega_bit, setpoint, tob, torque, wob] = cols;
            out.push(json!({"type": "samples", "t": t, "omega_top": omega_top,
                "omega_bit": omega_bit, "setpoint": setpoint, "tob": tob, "torque": torque,
                "wob": wob}));
        }
        if self.spectrum.0 > cursor.spectrum {
            out.push(self.spectrum.1.clone());
        }
        if self.safety.0 > cursor.safety {
            out.push(self.safety.1.clone());
        }
        if self.status.0 > cursor.status || resend_status {
            let mut s = serde_json::to_value(&self.status.1).unwrap_or(Value::Null);
            s["type"] = json!("status");
            out.push(s);
        }
        let next = Cursor {
            next_sample: end,
            spectrum: self.spectrum.0,
            safety: self.safety.0,
            status: self.status.0,
        };
        (out, next)
    }
}

/// The controller's latched `drill/active_schedule` (YAML) as the panel's mode and schedule.
pub fn parse_active_schedule(yaml: &str) -> Result<(String, Schedule), String> {
    let v: serde_norway::Value = serde_norway::from_str(yaml).map_err(|e| e.to_string())?;
    let get = |k: &str| v.get("schedule").and_then(|s| s.get(k)).cloned();
    let floats = |k: &str| -> Vec<f64> {
        get(k)
            .and_then(|a| serde_norway::from_value::<Vec<f64>>(a).ok())
            .unwrap_or_default()
    };
    let controller = v
        .get("controller")
        .and_then(|c| c.as_str())
        .ok_or("active_schedule without 'controller'")?
        .to_string();
    let variable = get("variable")
        .and_then(|s| s.as_str().map(str::to_string))
        .unwrap_or_default();
    Ok((
        controller,
        Schedule {
            variable,
            breakpoints: floats("breakpoints"),
            kp: floats("kp"),
            ki: floats("ki"),
            kd: floats("kd"),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_decimated_to_the_spacing_and_kept_for_the_history() {
        let mut live = Live::new(60.0);
        for i in 0..100_000 {
            let t = i as f64 * 0.001; // 1 kHz for 100 s
            live.on_joint_state(t, 1.0, 2.0, 3.0);
        }
        let (frames, _) = live.frames_since(Cursor::default(), false);
        let t = frames[0]["t"].as_array().unwrap();
        // 60 s at 100 a second, give or take the sample at each end.
        assert!((5999..=6001).contains(&t.len()), "{}", t.len());
        let (t0, t1) = (t[0].as_f64().unwrap(), t[t.len() - 1].as_f64().unwrap());
        assert!((t1 - t0 - 60.0).abs() < 0.011, "{t0} {t1}");
        assert!((t[1].as_f64().unwrap() - t0 - 0.01).abs() < 1e-9);
    }

    #[test]
    fn each_client_gets_only_what_is_new_to_it() {
        let mut live = Live::new(60.0);
        live.on_wob(5.0);
        live.on_joint_state(0.0, 1.0, 1.0, 0.0);
        live.on_joint_state(0.01, 1.0, 1.0, 0.0);
        let (f, a) = live.frames_since(Cursor::default(), false);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0]["wob"][1], json!(5.0));
        assert_eq!(f[0]["setpoint"][0], Value::Null);
        live.on_joint_state(0.02, 1.0, 1.0, 0.0);
        live.on_safety("tripped", "string torque");
        let (f, a2) = live.frames_since(a, false);
        assert_eq!(f[0]["t"], json!([0.02]));
        assert_eq!(f[1]["state"], json!("tripped"));
        // Nothing new: nothing sent, unless the status is asked for again.
        assert!(live.frames_since(a2, false).0.is_empty());
        live.on_safety("tripped", "string torque");
        assert!(live.frames_since(a2, false).0.is_empty());
        assert_eq!(live.frames_since(a2, true).0[0]["type"], json!("status"));
        // A second client from the start still gets the lot.
        assert_eq!(
            live.frames_since(Cursor::default(), false).0[0]["t"]
                .as_array()
                .unwrap()
                .len(),
            3
        );
    }

    #[test]
    fn a_stamp_that_goes_back_starts_the_history_anew() {
        let mut live = Live::new(60.0);
        for i in 0..10 {
            live.on_joint_state(10.0 + i as f64 * 0.01, 1.0, 1.0, 0.0);
        }
        let (_, c) = live.frames_since(Cursor::default(), false);
        live.on_joint_state(0.0, 1.0, 1.0, 0.0);
        let (f, _) = live.frames_since(c, false);
        assert_eq!(f[0]["t"], json!([0.0]));
        assert_eq!(
            live.frames_since(Cursor::default(), false).0[0]["t"],
            json!([0.0])
        );
    }

    #[test]
    fn the_active_schedule_yaml_gives_the_mode_and_the_gains() {
        let yaml = "controller: gain_scheduled\nbit_speed_source: measured\nwob_regulation: off\nschedule:\n  variable: bit_speed\n  interpolation: linear\n  breakpoints: [5.236, 26.18]\n  kp: [3, 5]\n  ki: [0.01, 0.01]\n  kd: [0, 0]\n  derivative_filter: 20\n";
        let (mode, s) = parse_active_schedule(yaml).unwrap();
        assert_eq!(mode, "gain_scheduled");
        assert_eq!(s.variable, "bit_speed");
        assert_eq!(s.breakpoints, vec![5.236, 26.18]);
        assert_eq!(s.kp, vec![3.0, 5.0]);
        assert!(parse_active_schedule("schedule: {}").is_err());
    }
}
