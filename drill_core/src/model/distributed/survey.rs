//! The well's survey (measured depth, inclination) and the soft-string side force it implies.

use super::DistributedError;

/// One survey station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// [m] measured depth along the hole.
    pub md: f64,
    /// [rad] inclination from vertical, 0 (vertical) to π.
    pub inclination: f64,
}

/// A survey: stations in strictly increasing measured depth, inclination linear between them
/// and held at the end values outside them.
///
/// Azimuth is not carried: the soft-string side force below uses the gravity term only, so
/// it needs the inclination alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    stations: Vec<Station>,
}

impl Survey {
    /// A survey from stations; refused unless non-empty, finite, with inclination in [0, π]
    /// and measured depth strictly increasing.
    pub fn new(stations: Vec<Station>) -> Result<Self, DistributedError> {
        if stations.is_empty() {
            return Err(DistributedError::Survey {
                index: 0,
                name: "stations",
                value: 0.0,
                reason: "a survey needs at least one station",
            });
        }
        for (i, s) in stations.iter().enumerate() {
            if !s.md.is_finite() {
                return Err(DistributedError::Survey {
                    index: i,
                    name: "md",
                    value: s.md,
                    reason: "must be finite",
                });
            }
            if !(s.inclination.is_finite() && (0.0..=std::f64::consts::PI).contains(&s.inclination))
            {
                return Err(DistributedError::Survey {
                    index: i,
                    name: "inclination",
                    value: s.inclination,
                    reason: "must lie in [0, π] rad",
                });
            }
            if i > 0 && s.md <= stations[i - 1].md {
                return Err(DistributedError::SurveyNotIncreasing {
                    index: i,
                    md: s.md,
                    previous: stations[i - 1].md,
                });
            }
        }
        Ok(Self { stations })
    }

    /// A vertical well.
    pub fn vertical() -> Self {
        Self {
            stations: vec![Station {
                md: 0.0,
                inclination: 0.0,
            }],
        }
    }

    /// A well at one constant inclination [rad] (a horizontal test string uses π/2).
    pub fn constant(inclination: f64) -> Result<Self, DistributedError> {
        Self::new(vec![Station {
            md: 0.0,
            inclination,
        }])
    }

    pub fn stations(&self) -> &[Station] {
        &self.stations
    }

    /// [rad] inclination at measured depth `md`.
    pub fn inclination_at(&self, md: f64) -> f64 {
        let s = &self.stations;
        let first = s[0];
        let last = s[s.len() - 1];
        if md <= first.md {
            return first.inclination;
        }
        if md >= last.md {
            return last.inclination;
        }
        // The first station deeper than md; the survey is short, a binary search is plenty.
        let k = s.partition_point(|st| st.md <= md);
        let (a, b) = (s[k - 1], s[k]);
        a.inclination + (b.inclination - a.inclination) * (md - a.md) / (b.md - a.md)
    }

    /// [rad/m] rate of change of inclination with measured depth at `md` (positive while
    /// building angle, negative while dropping, zero outside the survey).
    pub fn build_rate_at(&self, md: f64) -> f64 {
        let s = &self.stations;
        if md <= s[0].md || md >= s[s.len() - 1].md {
            return 0.0;
        }
        let k = s.partition_point(|st| st.md <= md);
        let (a, b) = (s[k - 1], s[k]);
        (b.inclination - a.inclination) / (b.md - a.md)
    }

    /// [N/m] normal force per metre from gravity alone: the buoyed weight `buoyed_weight` [N/m]
    /// across the hole, w·sin(inclination) (the source's parameters_WellB.m line 82).
    pub fn side_force_per_length(&self, md: f64, buoyed_weight: f64) -> f64 {
        buoyed_weight * self.inclination_at(md).sin()
    }

    /// [N/m] soft-string normal force per metre in the vertical plane, with the string under
    /// axial tension `tension` [N]: |w·sin θ − T·dθ/ds|. Where the hole builds angle its
    /// centre of curvature is on the high side, so tension pulls the string up against the
    /// weight; where it drops, both push to the low side. Azimuth changes are not modelled.
    pub fn soft_string_normal_force(&self, md: f64, buoyed_weight: f64, tension: f64) -> f64 {
        (buoyed_weight * self.inclination_at(md).sin() - tension * self.build_rate_at(md)).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(md: f64, deg: f64) -> Station {
        Station {
            md,
            inclination: deg.to_radians(),
        }
    }

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let s = Survey::new(vec![st(500.0, 0.0), st(1600.0, 60.0)]).unwrap();
        assert_eq!(s.inclination_at(0.0), 0.0);
        assert!((s.inclination_at(1050.0) - 30f64.to_radians()).abs() < 1e-12);
        assert!((s.inclination_at(3000.0) - 60f64.to_radians()).abs() < 1e-12);
        let w = 100.0;
        assert!((s.side_force_per_length(3000.0, w) - w * 60f64.to_radians().sin()).abs() < 1e-12);
        let rate = 60f64.to_radians() / 1100.0;
        assert!((s.build_rate_at(1000.0) - rate).abs() < 1e-15);
        assert_eq!(s.build_rate_at(3000.0), 0.0);
        // In the build, tension lifts the string off the low side.
        let n = s.soft_string_normal_force(1050.0, w, 1e5);
        assert!((n - (w * 0.5 - 1e5 * rate).abs()).abs() < 1e-9, "{n}");
    }

    #[test]
    fn refuses_a_survey_not_increasing_in_depth() {
        let e = Survey::new(vec![st(0.0, 0.0), st(800.0, 10.0), st(800.0, 20.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("station 2") && e.contains("800"), "{e}");
        let e = Survey::new(vec![st(0.0, 0.0), st(900.0, 10.0), st(700.0, 20.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("increasing"), "{e}");
        assert!(Survey::new(vec![]).is_err());
        assert!(Survey::new(vec![st(0.0, 200.0)]).is_err());
    }
}
