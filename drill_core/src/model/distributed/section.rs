//! One uniform stretch of the string (drill pipe, a collar assembly): geometry and material.

use super::DistributedError;

/// A uniform section of the string, listed top to bottom in the configuration.
///
/// Geometry is stored as area and polar moment rather than diameters so that an averaged
/// bottom-hole assembly (several tubulars lumped into one section, as the source does) is a
/// section like any other; [`Section::tube`] builds one from diameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// [m] measured length along the hole.
    pub length: f64,
    /// [m²] steel cross-section (sets the weight, hence the side force).
    pub area: f64,
    /// [m⁴] polar moment of area J (sets stiffness G·J and inertia ρ·J per metre).
    pub polar_moment: f64,
    /// [Pa] shear modulus G.
    pub shear_modulus: f64,
    /// [kg/m³] steel density ρ.
    pub density: f64,
    /// [m] radius at which the wall friction acts (the body's outer radius).
    pub contact_radius: f64,
}

impl Section {
    /// A plain tube of outer and inner diameter `od`, `id` [m].
    pub fn tube(length: f64, od: f64, id: f64, shear_modulus: f64, density: f64) -> Self {
        let (ro, ri) = (od / 2.0, id / 2.0);
        Self {
            length,
            area: std::f64::consts::PI * (ro * ro - ri * ri),
            polar_moment: std::f64::consts::FRAC_PI_2 * (ro.powi(4) - ri.powi(4)),
            shear_modulus,
            density,
            contact_radius: ro,
        }
    }

    /// [m/s] torsional wave speed c = √(G/ρ).
    pub fn wave_speed(&self) -> f64 {
        (self.shear_modulus / self.density).sqrt()
    }

    /// [N m s/rad] characteristic impedance ζ = J·√(G·ρ): the torque a travelling wave carries
    /// per unit of angular speed. Its jump at an interface sets what is reflected there.
    pub fn impedance(&self) -> f64 {
        self.polar_moment * (self.shear_modulus * self.density).sqrt()
    }

    /// [s] time a wave takes to cross the section, L/c.
    pub fn travel_time(&self) -> f64 {
        self.length / self.wave_speed()
    }

    /// Refuses values no physical section has; `index` names the section in the error.
    pub(super) fn validate(&self, index: usize) -> Result<(), DistributedError> {
        let checks: [(&'static str, f64, bool); 6] = [
            ("length", self.length, self.length > 0.0),
            ("area", self.area, self.area > 0.0),
            ("polar_moment", self.polar_moment, self.polar_moment > 0.0),
            (
                "shear_modulus",
                self.shear_modulus,
                self.shear_modulus > 0.0,
            ),
            ("density", self.density, self.density > 0.0),
            (
                "contact_radius",
                self.contact_radius,
                self.contact_radius >= 0.0,
            ),
        ];
        for (name, value, ok) in checks {
            if !value.is_finite() {
                return Err(DistributedError::Section {
                    index,
                    name,
                    value,
                    reason: "must be finite",
                });
            }
            if !ok {
                return Err(DistributedError::Section {
                    index,
                    name,
                    value,
                    reason: if value == 0.0 && name != "contact_radius" {
                        "must not be zero"
                    } else {
                        "must not be negative"
                    },
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tube_geometry_and_wave_properties() {
        let s = Section::tube(100.0, 0.2, 0.1, 80e9, 8000.0);
        let pi = std::f64::consts::PI;
        assert!((s.area - pi / 4.0 * (0.04 - 0.01)).abs() < 1e-15);
        assert!((s.polar_moment - pi / 32.0 * (0.2f64.powi(4) - 0.1f64.powi(4))).abs() < 1e-18);
        assert!((s.wave_speed() - (1e7f64).sqrt()).abs() < 1e-9);
        assert!((s.impedance() - s.polar_moment * (80e9f64 * 8000.0).sqrt()).abs() < 1e-9);
        assert!((s.travel_time() - 100.0 / s.wave_speed()).abs() < 1e-15);
    }

    #[test]
    fn zero_area_and_negative_modulus_are_named() {
        let mut s = Section::tube(100.0, 0.2, 0.2, 80e9, 8000.0);
        let e = s.validate(1).unwrap_err().to_string();
        assert!(
            e.contains("section 1") && e.contains("area") && e.contains("zero"),
            "{e}"
        );
        s = Section::tube(100.0, 0.2, 0.1, -1.0, 8000.0);
        let e = s.validate(0).unwrap_err().to_string();
        assert!(e.contains("shear_modulus") && e.contains("negative"), "{e}");
        s = Section::tube(-5.0, 0.2, 0.1, 80e9, 8000.0);
        assert!(s.validate(0).unwrap_err().to_string().contains("length"));
    }
}
