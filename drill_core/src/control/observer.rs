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
//!
//! The observer is linear in each damping regime (the rig's dampings switch at 70 rpm), with
//! its inputs held over a period, so it advances by the exact zero-order-hold transition of the
//! regime it starts the period in: one 4×4 product instead of an RK4 step, which on the batch
//! programme's millions of periods was a third of the work.

use crate::model::DrillString;
use nalgebra::{Matrix4, Matrix4x2, RowVector4, SMatrix, Vector2, Vector4};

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
    /// The transitions of the four damping regimes (top low/high × bit low/high) for the period
    /// they were computed for.
    transitions: [Option<Transition>; 4],
}

/// z(t + dt) = phi z(t) + gamma [Tm, ω1 measured] with both inputs held over dt.
#[derive(Debug, Clone, Copy)]
struct Transition {
    dt: f64,
    phi: Matrix4<f64>,
    gamma: Matrix4x2<f64>,
}

/// The observer's error dynamics A − L C and its input matrix [e1/J1, L] with the dampings
/// `c1`, `c2`.
fn observer_system(
    m: &DrillString,
    gain: &Vector4<f64>,
    c1: f64,
    c2: f64,
) -> (Matrix4<f64>, Matrix4x2<f64>) {
    let mut a = linear_a_with(m, c1, c2);
    for r in 0..4 {
        a[(r, 0)] -= gain[r];
    }
    let mut b = Matrix4x2::zeros();
    b[(0, 0)] = 1.0 / m.j_top;
    for r in 0..4 {
        b[(r, 1)] = gain[r];
    }
    (a, b)
}

/// The zero-order-hold discretisation: exp of the augmented [[A, B], [0, 0]] dt holds
/// e^{A dt} and ∫ e^{A s} ds B in its top rows (Van Loan 1978).
fn zero_order_hold(
    a: &Matrix4<f64>,
    b: &Matrix4x2<f64>,
    dt: f64,
) -> (Matrix4<f64>, Matrix4x2<f64>) {
    let mut aug = SMatrix::<f64, 6, 6>::zeros();
    aug.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * dt));
    aug.fixed_view_mut::<4, 2>(0, 4).copy_from(&(b * dt));
    let e = aug.exp();
    (
        e.fixed_view::<4, 4>(0, 0).into_owned(),
        e.fixed_view::<4, 2>(0, 4).into_owned(),
    )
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
            transitions: [None; 4],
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
        let m = &self.model;
        let top_high = self.z[0].abs() >= m.c_top.switch_speed;
        let bit_high = self.z[2].abs() >= m.c_bit.switch_speed;
        let regime = usize::from(top_high) * 2 + usize::from(bit_high);
        if self.transitions[regime].is_none_or(|tr| tr.dt != dt) {
            let c1 = if top_high { m.c_top.high } else { m.c_top.low };
            let c2 = if bit_high { m.c_bit.high } else { m.c_bit.low };
            let (a, b) = observer_system(m, &self.gain, c1, c2);
            let (phi, gamma) = zero_order_hold(&a, &b, dt);
            self.transitions[regime] = Some(Transition { dt, phi, gamma });
        }
        // Borrowed: a copy of the transition (24 numbers) every period cost more than its use.
        let tr = self.transitions[regime].as_ref().expect("set above");
        let z = tr.phi * self.z + tr.gamma * Vector2::new(motor_torque, omega_top);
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
    linear_a_with(m, m.c_top.high, m.c_bit.high)
}

fn linear_a_with(m: &DrillString, c1: f64, c2: f64) -> Matrix4<f64> {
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

    /// The observer's equations as they read, integrated by fine RK4 over one held period,
    /// from a state in each damping regime of the lab rig: the exact transition must agree.
    #[test]
    fn exact_transition_matches_the_observer_equations_in_every_damping_regime() {
        use crate::integrate::rk4_step;
        let rig = crate::params::ParamSet::new(PlantParams::SPECS);
        let mut p = PlantParams::from_set(&rig);
        p.damping_switch_speed = 7.33;
        p.top_drive_damping_low = 40.0;
        p.bit_damping_low = 5.0;
        let plant = DrillString::new(&p);
        let (tm, w1m, dt) = (900.0, 6.5, 1e-3);
        for z0 in [
            Vector4::new(6.0, -0.2, 5.0, 300.0),
            Vector4::new(8.0, -0.3, 9.0, 100.0),
            Vector4::new(-9.0, 0.1, 2.0, 0.0),
            Vector4::new(7.5, 0.0, -8.0, -50.0),
        ] {
            let mut obs = BitObserver::new(&plant, 3.0);
            obs.z = z0;
            let est = obs.update(tm, w1m, dt);
            // The regime is the one at the start; the reference holds it over the period too.
            let (c1, c2) = (
                plant.c_top.coefficient(z0[0]),
                plant.c_bit.coefficient(z0[2]),
            );
            let (m, l) = (&plant, obs.gain());
            let f = |_t: f64, z: &Vector4<f64>| {
                Vector4::new(
                    (tm + m.k * z[1] - c1 * z[0]) / m.j_top,
                    z[2] - z[0],
                    (-m.k * z[1] - c2 * z[2] - z[3]) / m.j_bit,
                    0.0,
                ) + l * (w1m - z[0])
            };
            let mut z = z0;
            let n = 1000;
            for i in 0..n {
                z = rk4_step(&f, i as f64 * dt / n as f64, &z, dt / n as f64);
            }
            let got = Vector4::new(est.omega_top, est.twist, est.omega_bit, est.torque_on_bit);
            assert!(
                (got - z).norm() < 1e-9 * (1.0 + z.norm()),
                "from {z0:?}: {got:?} vs {z:?}"
            );
        }
    }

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
