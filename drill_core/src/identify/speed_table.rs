//! The drive's static speed against its setpoint voltage, thesis Table 4.4 (L1202–1208).
//!
//! With a speed-loop drive the steady speed is the loop's reference, k_v V_in, wherever the
//! torque the damping asks for, c ω, is within the drive's clamp; where it is not, the speed
//! stops at T_max / c whatever V_in asks. So the rows below the clamp identify the speed gain
//! k_v (least squares through the origin: no V_in, no speed), and a row above it identifies
//! the total damping c = T_max / ω. Which rows are which is a choice stated by the caller, not
//! found by fitting.

/// One row of a static speed table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPoint {
    /// Setpoint voltage V_in [V].
    pub v_in: f64,
    /// Steady speed [rad/s].
    pub speed: f64,
}

/// Table 4.4 as printed: V_in and the speed column in rad/s (its rpm column is the same speeds).
pub const TABLE_4_4: [SpeedPoint; 6] = [
    SpeedPoint {
        v_in: 0.052,
        speed: 4.922,
    },
    SpeedPoint {
        v_in: 0.124,
        speed: 10.472,
    },
    SpeedPoint {
        v_in: 0.172,
        speed: 17.802,
    },
    SpeedPoint {
        v_in: 0.280,
        speed: 22.620,
    },
    SpeedPoint {
        v_in: 0.356,
        speed: 27.227,
    },
    SpeedPoint {
        v_in: 0.600,
        speed: 35.605,
    },
];

/// What a speed table identifies.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTableFit {
    /// k_v [rad/s per V].
    pub speed_per_volt: f64,
    /// c1 + c2 [N m s/rad], from the torque-limited row.
    pub total_damping: f64,
    /// Each row's speed as the fit gives it, min(k_v V_in, T_max / c) [rad/s], in table order.
    pub predicted: Vec<f64>,
}

/// Fits k_v to `below_clamp` rows and c to the `at_clamp` row of `table`, for a drive whose
/// torque is clamped at `max_torque` [N m].
pub fn fit_speed_table(
    table: &[SpeedPoint],
    below_clamp: &[usize],
    at_clamp: usize,
    max_torque: f64,
) -> SpeedTableFit {
    let (vw, vv) = below_clamp
        .iter()
        .map(|&i| table[i])
        .fold((0.0, 0.0), |(vw, vv), p| {
            (vw + p.v_in * p.speed, vv + p.v_in * p.v_in)
        });
    let speed_per_volt = vw / vv;
    let total_damping = max_torque / table[at_clamp].speed;
    let ceiling = max_torque / total_damping;
    SpeedTableFit {
        speed_per_volt,
        total_damping,
        predicted: table
            .iter()
            .map(|p| (speed_per_volt * p.v_in).min(ceiling))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows made by a known drive come back exactly: k_v from the unclamped rows, c from the
    /// clamped one, and every row predicted.
    #[test]
    fn a_table_made_by_a_known_drive_returns_that_drive() {
        let (kv, c, tmax) = (97.0, 3.0e-3, 0.116);
        let table: Vec<SpeedPoint> = [0.05, 0.1, 0.2, 0.6]
            .iter()
            .map(|&v| SpeedPoint {
                v_in: v,
                speed: (kv * v).min(tmax / c),
            })
            .collect();
        let fit = fit_speed_table(&table, &[0, 1, 2], 3, tmax);
        assert!((fit.speed_per_volt - kv).abs() < 1e-12);
        assert!((fit.total_damping - c).abs() < 1e-15);
        for (p, w) in table.iter().zip(&fit.predicted) {
            assert!((p.speed - w).abs() < 1e-12);
        }
    }

    /// Table 4.4's rows 1–3 give about 925 rpm/V (eq. 4.3's slope at 0 V is 1003.6), and its
    /// 340 rpm row at 116 mN m gives c1 + c2 = 3.26e-3 N m s/rad.
    #[test]
    fn table_4_4_identifies_the_speed_gain_and_the_damping() {
        let fit = fit_speed_table(&TABLE_4_4, &[0, 1, 2], 5, 0.116);
        let rpm_per_volt = fit.speed_per_volt * 60.0 / std::f64::consts::TAU;
        assert!((rpm_per_volt - 924.9).abs() < 0.5, "{rpm_per_volt} rpm/V");
        assert!(
            (fit.total_damping - 3.258e-3).abs() < 1e-6,
            "{}",
            fit.total_damping
        );
    }
}
