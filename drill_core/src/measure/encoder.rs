//! An absolute rotary encoder: the angle as a whole number of counts.

use std::f64::consts::TAU;

/// An encoder of `counts_per_rev` counts per revolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    pub counts_per_rev: u32,
}

impl Encoder {
    /// The count the encoder shows at angle `theta` [rad]: the whole counts passed, kept
    /// unwrapped (the reader tracks whole turns, as a speed from count differences needs).
    pub fn count(&self, theta: f64) -> i64 {
        (theta / self.resolution()).floor() as i64
    }

    /// One count [rad].
    pub fn resolution(&self) -> f64 {
        TAU / f64::from(self.counts_per_rev)
    }

    /// The angle a count stands for [rad].
    pub fn angle(&self, count: i64) -> f64 {
        count as f64 * self.resolution()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_floors_of_the_angle_in_resolution_steps() {
        let e = Encoder {
            counts_per_rev: 2048,
        };
        let q = e.resolution();
        assert_eq!(e.count(0.0), 0);
        assert_eq!(e.count(0.999 * q), 0);
        assert_eq!(e.count(1.001 * q), 1);
        assert_eq!(e.count(-0.5 * q), -1);
        assert_eq!(e.count(TAU), 2048);
        // The shown angle is never more than one count behind the true one.
        for k in 0..1000 {
            let th = 0.0137 * f64::from(k);
            let err = th - e.angle(e.count(th));
            assert!((0.0..q + 1e-12).contains(&err), "{th}: {err}");
        }
    }
}
