//! Speed-dependent viscous damping.

/// Two-level viscous damping, as measured on the lab rig (Table 4.5: one coefficient below
/// 70 rpm and another above). A field set uses equal levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLevelDamping {
    /// [N m s/rad] below the switch speed.
    pub low: f64,
    /// [N m s/rad] at and above the switch speed.
    pub high: f64,
    /// [rad/s] magnitude of speed at which the coefficient switches.
    pub switch_speed: f64,
}

impl TwoLevelDamping {
    pub fn constant(c: f64) -> Self {
        Self {
            low: c,
            high: c,
            switch_speed: 0.0,
        }
    }

    /// The damping coefficient at speed `omega` [N m s/rad].
    #[inline]
    pub fn coefficient(&self, omega: f64) -> f64 {
        if omega.abs() < self.switch_speed {
            self.low
        } else {
            self.high
        }
    }

    /// The damping torque at speed `omega` [N m].
    #[inline]
    pub fn torque(&self, omega: f64) -> f64 {
        self.coefficient(omega) * omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_at_the_stated_speed_in_both_directions() {
        let d = TwoLevelDamping {
            low: 1.0,
            high: 10.0,
            switch_speed: 7.0,
        };
        assert_eq!(d.coefficient(6.9), 1.0);
        assert_eq!(d.coefficient(7.0), 10.0);
        assert_eq!(d.coefficient(-8.0), 10.0);
        assert_eq!(d.torque(-8.0), -80.0);
    }
}
