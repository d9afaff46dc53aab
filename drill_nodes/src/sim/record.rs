use std::io::Write;

/// One recorded instant, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// [s]
    pub t: f64,
    /// Speed setpoint [rad/s].
    pub setpoint: f64,
    /// ω1 [rad/s]
    pub omega_top: f64,
    /// ω2 [rad/s]
    pub omega_bit: f64,
    /// θ1 [rad]
    pub theta_top: f64,
    /// θ2 [rad]
    pub theta_bit: f64,
    /// φ = θ2 − θ1 [rad]
    pub twist: f64,
    /// Torque on bit [N m].
    pub tob: f64,
    /// kt i [N m].
    pub motor_torque: f64,
    /// k φ [N m].
    pub string_torque: f64,
    /// Effective weight on bit [N].
    pub wob: f64,
    /// i [A].
    pub current: f64,
    /// va [V].
    pub voltage: f64,
    /// Brake normal force [N].
    pub brake_force: f64,
    /// Brake torque [N m].
    pub brake_torque: f64,
    /// WOB the operator commanded [N] (before WOB regulation).
    pub wob_command: f64,
    /// Controller torque command after the motor limit [N m]; NaN for voltage commands.
    pub torque_command: f64,
    /// Observer's bit speed [rad/s].
    pub omega_bit_est: f64,
    /// Observer's torque on bit [N m].
    pub tob_est: f64,
}

/// The CSV columns, in order; the first seven are the fixed interface of `drill_sim run`.
pub const CSV_HEADER: &[&str] = &[
    "t",
    "omega_top",
    "omega_bit",
    "twist",
    "tob",
    "motor_torque",
    "wob",
    "string_torque",
    "theta_top",
    "theta_bit",
    "current",
    "voltage",
    "brake_force",
    "brake_torque",
    "setpoint",
    "wob_command",
    "torque_command",
    "omega_bit_est",
    "tob_est",
];

impl Sample {
    fn row(&self) -> [f64; 19] {
        [
            self.t,
            self.omega_top,
            self.omega_bit,
            self.twist,
            self.tob,
            self.motor_torque,
            self.wob,
            self.string_torque,
            self.theta_top,
            self.theta_bit,
            self.current,
            self.voltage,
            self.brake_force,
            self.brake_torque,
            self.setpoint,
            self.wob_command,
            self.torque_command,
            self.omega_bit_est,
            self.tob_est,
        ]
    }
}

/// Writes samples as CSV with [`CSV_HEADER`].
pub fn write_csv<W: Write>(mut out: W, samples: &[Sample]) -> csv::Result<()> {
    out.write_all(CSV_HEADER.join(",").as_bytes())?;
    out.write_all(b"\n")?;
    // Numbers never need CSV quoting, so rows go straight to the writer. Formatting was most of
    // `drill_sim scenario all`'s time: ryu's shortest round-trip form is some 3x faster than
    // Display's, and as exact (integers keep Display's look, without a trailing ".0").
    let mut fmt = ryu::Buffer::new();
    let mut line = Vec::with_capacity(19 * 24);
    for s in samples {
        line.clear();
        for (k, v) in s.row().into_iter().enumerate() {
            if k > 0 {
                line.push(b',');
            }
            let text = fmt.format(v);
            line.extend_from_slice(text.strip_suffix(".0").unwrap_or(text).as_bytes());
        }
        line.push(b'\n');
        out.write_all(&line)?;
    }
    out.flush()?;
    Ok(())
}
