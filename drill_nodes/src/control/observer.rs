//! A bit-speed observer: estimates bit speed, string torque and torque on bit from surface
//! signals alone (top-drive speed and motor current), so bit-speed feedback works without a
//! downhole sensor, as in a real well.
//!
//! Model: the plant's mechanical part with the torque on bit as an unknown, slowly varying
//! disturbance state, `z = [ω1, φ, ω2, Td]`:
//!
//! ```text
//! ω1' = (Tm + k φ − c1 ω1)/J1,  φ' = ω2 − ω1,  ω2' = (−k φ − c2 ω2 − Td)/J2,  Td' = 0
//! ```
//!
//! measured `y = ω1`. This pair is observable (ω1 reveals φ through the spring, φ' reveals ω2,
//! ω2' reveals Td), and the gain places the error poles by Ackermann's formula.

use crate::integrate::{rk4_step, OdeSystem};
use crate::model::DrillString;
use nalgebra::{Matrix4, RowVector4, Vector4};

/// What the observer believes about the bit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// [rad/s]
    pub omega_top: f64,
    /// [rad]
    pub twist: f64,
    /// [rad/s]
    pub omega_bit: f64,
    /// [N m]
    pub torque_on_bit: f64,
    /// k φ [N m]
    pub string_torque: f64,
}

#[derive(Debug, Clone)]
pub struct BitObserver {
    model: DrillString,
    gain: Vector4<f64>,
    z: Vector4<f64>,
}

struct ObserverOde<'a> {
    obs: &'a BitObserver,
    motor_torque: f64,
    omega_top_measured: f64,
}

impl OdeSystem<4> for ObserverOde<'_> {
    fn rhs(&self, _t: f64, z: &Vector4<f64>) -> Vector4<f64> {
        let m = &self.obs.model;
        let (w1, phi, w2, td) = (z[0], z[1], z[2], z[3]);
        let plant = Vector4::new(
            (self.motor_torque + m.k * phi - m.c_top.torque(w1)) / m.j_top,
            w2 - w1,
            (-m.k * phi - m.c_bit.torque(w2) - td) / m.j_bit,
            0.0,
        );
        plant + self.obs.gain * (self.omega_top_measured - w1)
    }
}

impl BitObserver {
    /// An observer for `model` with its four error poles at −s·ωn·{1, 1.25, 1.5, 1.75}, ωn the
    /// string's natural angular frequency and s = `pole_scale`.
    pub fn new(model: &DrillString, pole_scale: f64) -> Self {
        let wn = 2.0 * std::f64::consts::PI * model.natural_frequency_hz();
        let poles = [1.0, 1.25, 1.5, 1.75].map(|f| -pole_scale * wn * f);
        let gain = ackermann_gain(&linear_a(model), &poles);
        Self {
            model: model.clone(),
            gain,
            z: Vector4::zeros(),
        }
    }

    pub fn gain(&self) -> Vector4<f64> {
        self.gain
    }

    pub fn reset(&mut self) {
        self.z = Vector4::zeros();
    }

    pub fn estimate(&self) -> Estimate {
        Estimate {
            omega_top: self.z[0],
            twist: self.z[1],
            omega_bit: self.z[2],
            torque_on_bit: self.z[3],
            string_torque: self.model.k * self.z[1],
        }
    }

    /// Advances the estimate over one period with the measured motor torque and top speed.
    pub fn update(&mut self, motor_torque: f64, omega_top: f64, dt: f64) -> Estimate {
        let ode = ObserverOde {
            obs: self,
            motor_torque,
            omega_top_measured: omega_top,
        };
        let z = rk4_step(&ode, 0.0, &self.z, dt);
        // An estimate is never worth a NaN downstream; restart from the measurement.
        self.z = if z.iter().all(|v| v.is_finite()) {
            z
        } else {
            Vector4::new(omega_top, 0.0, omega_top, 0.0)
        };
        self.estimate()
    }
}

/// The linearised A of the observer model (damping at its upper level).
fn linear_a(m: &DrillString) -> Matrix4<f64> {
    let (c1, c2) = (m.c_top.high, m.c_bit.high);
    Matrix4::new(
        -c1 / m.j_top,
        m.k / m.j_top,
        0.0,
        0.0,
        -1.0,
        0.0,
        1.0,
        0.0,
        0.0,
        -m.k / m.j_bit,
        -c2 / m.j_bit,
        -1.0 / m.j_bit,
        0.0,
        0.0,
        0.0,
        0.0,
    )
}

/// Observer gain L placing the eigenvalues of A − L C at `poles`, for C = [1 0 0 0]:
/// L = p(A) O⁻¹ e4 with O the observability matrix (Ackermann).
fn ackermann_gain(a: &Matrix4<f64>, poles: &[f64; 4]) -> Vector4<f64> {
    let c = RowVector4::new(1.0, 0.0, 0.0, 0.0);
    let o = Matrix4::from_rows(&[c, c * a, c * a * a, c * a * a * a]);
    let mut p = Matrix4::<f64>::identity();
    for &s in poles {
        p *= a - Matrix4::<f64>::identity() * s;
    }
    let o_inv = o
        .try_inverse()
        .expect("the string model is observable from top-drive speed");
    p * o_inv * Vector4::new(0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PlantParams;

    #[test]
    fn gain_places_the_requested_poles() {
        let plant = DrillString::new(&PlantParams::default());
        let obs = BitObserver::new(&plant, 3.0);
        let a = linear_a(&plant);
        let c = RowVector4::new(1.0, 0.0, 0.0, 0.0);
        let closed = a - obs.gain() * c;
        let mut eig: Vec<f64> = closed
            .complex_eigenvalues()
            .iter()
            .map(|z| {
                assert!(z.im.abs() < 1e-6 * z.re.abs(), "complex pole {z}");
                z.re
            })
            .collect();
        eig.sort_by(|a, b| b.total_cmp(a));
        let wn = 2.0 * std::f64::consts::PI * plant.natural_frequency_hz();
        for (e, f) in eig.iter().zip([1.0, 1.25, 1.5, 1.75]) {
            assert!((e + 3.0 * wn * f).abs() < 1e-6 * wn, "{eig:?}");
        }
    }
}
