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
    /// Top speed as the measurement chain last reported it [rad/s] (the true speed where the
    /// run has no chain).
    pub omega_top_measured: f64,
    /// Bit speed as the chain last reported it [rad/s].
    pub omega_bit_measured: f64,
    /// Twist as the chain last reported it [rad].
    pub twist_measured: f64,
}

pub const CSV_COLUMNS: usize = 22;

/// The CSV columns, in order; the first seven are the fixed interface of `drill_sim run`.
pub const CSV_HEADER: &[&str; CSV_COLUMNS] = &[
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
    "omega_top_measured",
    "omega_bit_measured",
    "twist_measured",
];

impl Sample {
    /// Every field's bits, in CSV order: for comparing runs exactly, NaN included.
    pub fn bits(&self) -> [u64; CSV_COLUMNS] {
        self.row().map(f64::to_bits)
    }

    fn row(&self) -> [f64; CSV_COLUMNS] {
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
            self.omega_top_measured,
            self.omega_bit_measured,
            self.twist_measured,
        ]
    }
}

/// Room for `n` samples, with its memory already mapped.
///
/// A run fills a fresh allocation in one pass, and the kernel would map it one page fault at a
/// time. Measured on the benchmark's 100 s stiff run (10 001 samples, 1.5 MB): recording cost
/// 0.61 ms of 2.57 ms faulting page by page, and 0.41 ms with the buffer mapped by one
/// `madvise(MADV_POPULATE_WRITE)` (Linux 5.14 on), which spares the trap per page but not the
/// zeroing. Where the call is missing or fails, the pages fault in on first write as before:
/// the advice changes when the cost is paid, never the contents.
pub fn sample_buffer(n: usize) -> Vec<Sample> {
    let mut v = Vec::with_capacity(n);
    #[cfg(target_os = "linux")]
    populate(v.spare_capacity_mut());
    v
}

#[cfg(target_os = "linux")]
fn populate<T>(spare: &mut [std::mem::MaybeUninit<T>]) {
    const PAGE: usize = 4096;
    let start = spare.as_mut_ptr() as usize;
    let end = start + std::mem::size_of_val(spare);
    // madvise wants a page-aligned start; the partial first page faults in as usual.
    let aligned = start.div_ceil(PAGE) * PAGE;
    if end > aligned {
        // SAFETY: the range lies inside `spare`, memory this process owns and has not yet
        // initialised; MADV_POPULATE_WRITE only maps it (zero-filled where new) and reads or
        // writes no byte of it on our behalf.
        unsafe {
            libc::madvise(
                aligned as *mut libc::c_void,
                end - aligned,
                libc::MADV_POPULATE_WRITE,
            );
        }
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
    let mut line = Vec::with_capacity(CSV_COLUMNS * 24);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The mapped buffer is an ordinary empty Vec with room for n samples: filling it to n
    /// never reallocates, and what is pushed reads back.
    #[test]
    fn the_sample_buffer_holds_n_samples_without_reallocating() {
        for n in [0, 1, 27, 10_001] {
            let mut v = sample_buffer(n);
            assert!(v.is_empty() && v.capacity() >= n);
            let start = v.as_ptr();
            for k in 0..n {
                v.push(Sample {
                    t: k as f64,
                    omega_bit: -(k as f64),
                    ..Sample::default()
                });
            }
            assert_eq!(v.as_ptr(), start, "n = {n}: reallocated");
            assert!(v
                .iter()
                .enumerate()
                .all(|(k, s)| s.t == k as f64 && s.omega_bit == -(k as f64)));
        }
    }
}
