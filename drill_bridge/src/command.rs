//! An operator's command as the panel sends it (JSON, with the user's raw text for each number),
//! checked before anything reaches the graph: a command that is refused here changes nothing,
//! and its reason is the one the user sees. Checks that belong to a node (the brake's force, a
//! controller mode that cannot drive this plant, a schedule's shape) are left to that node,
//! whose reason comes back instead.

use drill_core::safety::{check_setpoint, check_wob, Limits};
use serde_json::Value;

/// The brake service's modes (drill_msgs/srv/TriggerBrake).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeMode {
    Sudden = 0,
    Ramp = 1,
    Release = 2,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Top-drive speed setpoint [rad/s], within the plant's limits.
    Setpoint(f64),
    /// Weight-on-bit command [N], within the plant's limits.
    Wob(f64),
    /// `controller.mode` of the controller node.
    Mode(String),
    Brake {
        mode: BrakeMode,
        force: f64,
        ramp_time: f64,
    },
    ResetTrip,
    /// The gain schedule's arrays, set together.
    Schedule {
        breakpoints: Vec<f64>,
        kp: Vec<f64>,
        ki: Vec<f64>,
        kd: Vec<f64>,
    },
    /// Start (true) or stop a recording.
    Record(bool),
}

/// What a command came to: shown to the user as it is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reply {
    pub success: bool,
    pub message: String,
}

impl Reply {
    pub fn ok(message: impl Into<String>) -> Self {
        Self {
            success: true,
            message: message.into(),
        }
    }
    pub fn refused(message: impl Into<String>) -> Self {
        let message = message.into();
        let message = if message.starts_with("refused") {
            message
        } else {
            format!("refused: {message}")
        };
        Self {
            success: false,
            message,
        }
    }
}

/// A number the user typed (a JSON string) or a client sent (a JSON number).
fn number(v: Option<&Value>, what: &str, unit: &str) -> Result<f64, String> {
    match v {
        None | Some(Value::Null) => Err(format!("{what}: no value; give a number in {unit}")),
        Some(Value::Number(n)) => n
            .as_f64()
            .ok_or_else(|| format!("{what}: {n} is not a number")),
        Some(Value::String(s)) => {
            let s = s.trim();
            if s.is_empty() {
                return Err(format!("{what}: empty; give a number in {unit}"));
            }
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(format!("{what}: '{s}' is not a finite number of {unit}")),
            }
        }
        Some(other) => Err(format!("{what}: {other} is not a number")),
    }
}

fn numbers(v: Option<&Value>, what: &str) -> Result<Vec<f64>, String> {
    let Some(Value::Array(cells)) = v else {
        return Err(format!("{what}: expected a list of numbers"));
    };
    cells
        .iter()
        .enumerate()
        .map(|(i, c)| number(Some(c), &format!("{what}[{i}]"), "its unit"))
        .collect()
}

fn text<'a>(v: &'a Value, key: &str) -> Result<&'a str, String> {
    v.get(key)
        .and_then(Value::as_str)
        .ok_or_else(|| format!("'{key}' must be a string"))
}

/// Reads and checks one command; `Err` is the refusal's reason.
pub fn parse(body: &Value, limits: &Limits) -> Result<Command, String> {
    let op = text(body, "op")?;
    Ok(match op {
        "setpoint" => {
            let w = number(body.get("value"), "speed setpoint", "rad/s")?;
            Command::Setpoint(check_setpoint(w, limits)?)
        }
        "wob" => {
            let w = number(body.get("value"), "WOB command", "N")?;
            Command::Wob(check_wob(w, limits)?)
        }
        "mode" => Command::Mode(text(body, "value")?.to_string()),
        "brake" => {
            let mode = match text(body, "mode")? {
                "sudden" => BrakeMode::Sudden,
                "ramp" => BrakeMode::Ramp,
                "release" => BrakeMode::Release,
                m => return Err(format!("brake mode '{m}': one of sudden, ramp, release")),
            };
            let (force, ramp_time) = match mode {
                BrakeMode::Release => (0.0, 0.0),
                BrakeMode::Sudden => (number(body.get("force"), "brake force", "N")?, 0.0),
                BrakeMode::Ramp => (
                    number(body.get("force"), "brake force", "N")?,
                    number(body.get("ramp_time"), "brake ramp time", "s")?,
                ),
            };
            Command::Brake {
                mode,
                force,
                ramp_time,
            }
        }
        "reset_trip" => Command::ResetTrip,
        "schedule" => Command::Schedule {
            breakpoints: numbers(body.get("breakpoints"), "breakpoints")?,
            kp: numbers(body.get("kp"), "kp")?,
            ki: numbers(body.get("ki"), "ki")?,
            kd: numbers(body.get("kd"), "kd")?,
        },
        "record" => match text(body, "action")? {
            "start" => Command::Record(true),
            "stop" => Command::Record(false),
            a => return Err(format!("record action '{a}': start or stop")),
        },
        other => {
            return Err(format!(
                "unknown op '{other}': setpoint, wob, mode, brake, reset_trip, schedule or record"
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn limits() -> Limits {
        let mut l = Limits::default();
        l.max_top_drive_speed = 50.0;
        l.max_weight_on_bit = 1000.0;
        l
    }

    #[test]
    fn a_setpoint_is_taken_from_text_or_number_and_checked_by_the_core() {
        let l = limits();
        assert_eq!(
            parse(&json!({"op": "setpoint", "value": " 8.5 "}), &l),
            Ok(Command::Setpoint(8.5))
        );
        assert_eq!(
            parse(&json!({"op": "setpoint", "value": 8}), &l),
            Ok(Command::Setpoint(8.0))
        );
        for (raw, says) in [
            ("", "empty"),
            ("NaN", "not a finite number"),
            ("abc", "not a finite number"),
            ("-1", "negative"),
            ("1e6", "limits.max_top_drive_speed"),
        ] {
            let e = parse(&json!({"op": "setpoint", "value": raw}), &l).unwrap_err();
            assert!(e.contains(says), "{raw}: {e}");
        }
        assert!(parse(&json!({"op": "setpoint"}), &l)
            .unwrap_err()
            .contains("no value"));
    }

    #[test]
    fn wob_brake_schedule_and_record_are_read_with_their_reasons() {
        let l = limits();
        assert!(parse(&json!({"op": "wob", "value": "2000"}), &l)
            .unwrap_err()
            .contains("max_weight_on_bit"));
        assert_eq!(
            parse(
                &json!({"op": "brake", "mode": "ramp", "force": "1", "ramp_time": "5"}),
                &l
            ),
            Ok(Command::Brake {
                mode: BrakeMode::Ramp,
                force: 1.0,
                ramp_time: 5.0
            })
        );
        assert_eq!(
            parse(&json!({"op": "brake", "mode": "release"}), &l),
            Ok(Command::Brake {
                mode: BrakeMode::Release,
                force: 0.0,
                ramp_time: 0.0
            })
        );
        assert!(
            parse(&json!({"op": "brake", "mode": "ramp", "force": "1"}), &l)
                .unwrap_err()
                .contains("ramp time")
        );
        let e = parse(
            &json!({"op": "schedule", "breakpoints": ["0"], "kp": ["abc"], "ki": ["1"], "kd": ["0"]}),
            &l,
        )
        .unwrap_err();
        assert!(e.contains("kp[0]") && e.contains("'abc'"), "{e}");
        assert_eq!(
            parse(&json!({"op": "record", "action": "stop"}), &l),
            Ok(Command::Record(false))
        );
        assert!(parse(&json!({"op": "fly"}), &l)
            .unwrap_err()
            .contains("unknown op 'fly'"));
        assert!(parse(&json!({"value": 1}), &l)
            .unwrap_err()
            .contains("'op'"));
    }

    #[test]
    fn a_refusal_says_so_once() {
        assert_eq!(Reply::refused("x").message, "refused: x");
        assert_eq!(Reply::refused("refused: y").message, "refused: y");
    }
}
