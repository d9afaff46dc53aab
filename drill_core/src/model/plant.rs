//! The two-inertia torsional drill string driven by a DC motor (thesis §3.2, model.md §1).
//!
//! State (eq. 3.9, plus the top-drive angle): `x = [ω1, φ, ω2, i, θ1]` with φ = θ2 − θ1. With
//! the rig's speed-loop drive (`drive.kind: speed_loop`, [`super::drive`]) the fourth state is
//! that drive's integral term [N m] and kt i is the loop's clamped output.
//!
//! ```text
//! J1 ω1' = kt i + k φ − c1(ω1) ω1
//! φ'     = ω2 − ω1
//! J2 ω2' = −k φ − c2(ω2) ω2 − Tf(ω2) − Tb(ω2)
//! L i'   = va − R i − ke ω1
//! θ1'    = ω1
//! ```
//!
//! Sign choice: with φ = θ2 − θ1 a top drive that leads the bit gives φ < 0, and the spring must
//! then pull the top back (−) and the bit forward (+): +kφ on J1, −kφ on J2. That is the A-matrix
//! of eq. 3.14; eqs. 3.3/3.10/3.12 print the opposite signs, and eq. 3.5 doubles R and L, both
//! slips of the text. The last row of eq. 3.14 carries −c2/J2 where −ke/L belongs; we follow the
//! circuit equation. θ1 does not feed back into the dynamics; it is carried so that joint
//! positions can be reported.

use super::brake::ForceProfile;
use super::damping::TwoLevelDamping;
use super::drive::{DriveKind, DriveModel, SpeedLoopDrive};
use super::friction::{
    CoulombViscous, FrictionLaw, FrictionLawKind, Karnopp, NamedLaw, Partials, ThesisTob,
};
use super::params::PlantParams;
use crate::integrate::{OdeSystem, StiffSystem};
use nalgebra::{SMatrix, SVector};

pub const N_STATES: usize = 5;
pub type State = SVector<f64, N_STATES>;
/// ∂f/∂x of the state equations.
pub type Jacobian = SMatrix<f64, N_STATES, N_STATES>;

/// Indices into [`State`].
pub mod idx {
    pub const OMEGA_TOP: usize = 0;
    pub const TWIST: usize = 1;
    pub const OMEGA_BIT: usize = 2;
    pub const CURRENT: usize = 3;
    pub const THETA_TOP: usize = 4;
}

/// Inputs held by the plant between control updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// The drive command [V]: the armature voltage va of the DC motor, or the speed-loop
    /// drive's setpoint voltage V_in.
    pub drive_command: f64,
    /// [N] effective weight on bit (0 while off bottom).
    pub weight_on_bit: f64,
    /// μ [-], which changes with the rock.
    pub friction_coefficient: f64,
    /// Brake normal force over time.
    pub brake: ForceProfile,
}

/// Everything the plant can report at one instant besides its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// The motor's torque [N m]: kt i, or the speed loop's output.
    pub motor_torque: f64,
    /// Torque on bit from the rock [N m].
    pub torque_on_bit: f64,
    /// Torque from the brake pads [N m].
    pub brake_torque: f64,
    /// Brake normal force [N].
    pub brake_force: f64,
    /// k φ [N m].
    pub string_torque: f64,
}

/// The drill-string model: parameters plus the chosen friction laws.
#[derive(Debug, Clone)]
pub struct DrillString {
    pub j_top: f64,
    pub j_bit: f64,
    pub c_top: TwoLevelDamping,
    pub c_bit: TwoLevelDamping,
    pub k: f64,
    pub kt: f64,
    pub ke: f64,
    pub r: f64,
    pub l: f64,
    pub max_torque: f64,
    /// What turns the drive command into motor torque.
    pub drive: DriveModel,
    pub bit_radius: f64,
    pub bit_rock: NamedLaw,
    pub brake: NamedLaw,
    /// Brake torque per newton of normal force [N m/N]: contact points × pad μ × radius.
    pub brake_torque_per_newton: f64,
    /// Face runout ε of the braked disc: the pads press with F (1 + ε cos θ2).
    pub brake_runout: f64,
    /// Amplitude of the once-per-revolution torque −T sin θ2 on the lower inertia [N m].
    pub imbalance_torque: f64,
    /// 1/J1, 1/J2, 1/L: the right-hand side multiplies rather than divides, which shortens
    /// its chain of dependent operations (a division takes several times a multiply's latency).
    inv: Reciprocals,
}

#[derive(Debug, Clone, Copy)]
struct Reciprocals {
    j_top: f64,
    j_bit: f64,
    l: f64,
}

fn friction_law(kind: FrictionLawKind, karnopp: Karnopp, threshold: f64) -> NamedLaw {
    match kind {
        FrictionLawKind::ThesisTob => NamedLaw::ThesisTob(ThesisTob {
            velocity_threshold: threshold,
        }),
        FrictionLawKind::Karnopp => NamedLaw::Karnopp(karnopp),
        FrictionLawKind::CoulombViscous => NamedLaw::CoulombViscous(CoulombViscous {
            stick_velocity: karnopp.stick_velocity,
            viscous: karnopp.viscous,
        }),
    }
}

impl DrillString {
    pub fn new(p: &PlantParams) -> Self {
        let bit_karnopp = Karnopp {
            static_ratio: p.bit_rock_static_ratio,
            stribeck_velocity: p.bit_rock_stribeck_velocity,
            stick_velocity: p.bit_rock_stick_velocity,
            viscous: p.bit_rock_viscous,
        };
        let brake_karnopp = Karnopp {
            static_ratio: p.brake_static_ratio,
            stribeck_velocity: p.brake_stribeck_velocity,
            stick_velocity: p.brake_stick_velocity,
            viscous: p.brake_viscous,
        };
        Self {
            j_top: p.top_drive_inertia,
            j_bit: p.bit_inertia,
            c_top: TwoLevelDamping {
                low: p.top_drive_damping_low,
                high: p.top_drive_damping_high,
                switch_speed: p.damping_switch_speed,
            },
            c_bit: TwoLevelDamping {
                low: p.bit_damping_low,
                high: p.bit_damping_high,
                switch_speed: p.damping_switch_speed,
            },
            k: p.string_stiffness,
            kt: p.motor_torque_constant,
            ke: p.motor_back_emf_constant,
            r: p.motor_resistance,
            l: p.motor_inductance,
            max_torque: p.motor_max_torque,
            drive: match p.drive_kind {
                DriveKind::DcMotor => DriveModel::DcMotor,
                // The two-DOF plant has no torque source (string_model_is_consistent refuses the
                // pair). A distributed plant builds this string only as its controllers' view
                // (torque limit, kt, inertias), where the DC drive's current loop turns each
                // torque command into a voltage that nothing applies.
                DriveKind::TorqueSource => DriveModel::DcMotor,
                DriveKind::SpeedLoop => DriveModel::SpeedLoop(SpeedLoopDrive {
                    speed_per_volt: p.drive_speed_per_volt,
                    kp: p.drive_speed_kp,
                    ki: p.drive_speed_ki,
                    max_torque: p
                        .motor_max_torque
                        .min(p.motor_torque_constant * p.drive_max_current),
                }),
            },
            bit_radius: p.bit_radius,
            bit_rock: friction_law(
                p.bit_rock_friction_law,
                bit_karnopp,
                p.bit_rock_velocity_threshold,
            ),
            brake: friction_law(
                p.brake_friction_law,
                brake_karnopp,
                p.bit_rock_velocity_threshold,
            ),
            brake_torque_per_newton: p.brake_contact_points as f64
                * p.brake_pad_friction
                * p.brake_effective_radius,
            brake_runout: p.brake_runout,
            imbalance_torque: p.bit_imbalance_torque,
            inv: Reciprocals {
                j_top: 1.0 / p.top_drive_inertia,
                j_bit: 1.0 / p.bit_inertia,
                l: 1.0 / p.motor_inductance,
            },
        }
    }

    /// The linear natural frequency of the free string [Hz]: √(k(J1+J2)/(J1 J2)) / 2π.
    pub fn natural_frequency_hz(&self) -> f64 {
        (self.k * (self.j_top + self.j_bit) / (self.j_top * self.j_bit)).sqrt()
            / (2.0 * std::f64::consts::PI)
    }

    /// The armature voltage that holds the unloaded string at `omega` [rad/s] in steady state:
    /// i = (c1 + c2) ω / kt, va = R i + ke ω.
    /// For the speed-loop drive it is the V_in whose reference is `omega`.
    pub fn steady_voltage_unloaded(&self, omega: f64) -> f64 {
        if let DriveModel::SpeedLoop(d) = &self.drive {
            return d.command_for(omega);
        }
        let damping = self.c_top.coefficient(omega) + self.c_bit.coefficient(omega);
        self.r * damping * omega / self.kt + self.ke * omega
    }

    /// The string torque k|φ| that steady drilling at `omega` needs: c2 ω + Tf(ω).
    pub fn steady_string_torque(&self, omega: f64, weight_on_bit: f64, mu: f64) -> f64 {
        let scale = mu * weight_on_bit * self.bit_radius;
        self.c_bit.torque(omega) + self.bit_rock.torque(omega, scale, 0.0)
    }

    /// Whether anything in the plant depends on the bit's angle (runout, imbalance): the
    /// Rosenbrock integrators' Jacobian leaves the angle out, so such a plant needs rk4 or dopri5.
    pub fn reads_the_bit_angle(&self) -> bool {
        self.brake_runout != 0.0 || self.imbalance_torque != 0.0
    }

    /// The once-per-revolution torque on the lower inertia at bit angle `theta_bit` [N m].
    #[inline]
    fn imbalance(&self, theta_bit: f64) -> f64 {
        if self.imbalance_torque == 0.0 {
            0.0
        } else {
            -self.imbalance_torque * theta_bit.sin()
        }
    }

    /// The pads' normal force at bit angle `theta_bit` for the brake's force `force` [N].
    #[inline]
    fn pad_force(&self, force: f64, theta_bit: f64) -> f64 {
        if self.brake_runout == 0.0 {
            force
        } else {
            force * (1.0 + self.brake_runout * theta_bit.cos())
        }
    }

    /// Both contact torques at bit speed `omega` and angle `theta_bit`, given the string torque
    /// on the bit.
    #[inline]
    fn contact_torques(
        &self,
        t: f64,
        omega: f64,
        twist: f64,
        theta_bit: f64,
        u: &Inputs,
    ) -> (f64, f64, f64) {
        // The torque the string (and an imbalance) applies to the bit; laws with a stick phase
        // hold against it.
        let applied = -self.k * twist - self.c_bit.torque(omega) + self.imbalance(theta_bit);
        let tob_scale = u.friction_coefficient * u.weight_on_bit * self.bit_radius;
        // An unloaded contact whose law has no drag exerts nothing (the field set's brake at
        // every evaluation, the rig's bit-rock law at every one): no call to the law.
        let tob = if tob_scale == 0.0 && self.bit_rock.is_free_unloaded() {
            0.0
        } else {
            self.bit_rock.torque(omega, tob_scale, applied)
        };
        let force = self.pad_force(u.brake.force_at(t), theta_bit);
        let tb = if force == 0.0 && self.brake.is_free_unloaded() {
            0.0
        } else {
            self.brake
                .torque(omega, force * self.brake_torque_per_newton, applied - tob)
        };
        (tob, tb, force)
    }

    /// Right-hand side of the state equations.
    #[inline]
    pub fn derivatives(&self, t: f64, x: &State, u: &Inputs) -> State {
        let (w1, phi, w2, i) = (
            x[idx::OMEGA_TOP],
            x[idx::TWIST],
            x[idx::OMEGA_BIT],
            x[idx::CURRENT],
        );
        let theta_bit = x[idx::THETA_TOP] + phi;
        let (tob, tb, _) = self.contact_torques(t, w2, phi, theta_bit, u);
        let (tm, drive_rate) = self.drive_torque_and_rate(w1, i, u.drive_command);
        State::from([
            (tm + self.k * phi - self.c_top.torque(w1)) * self.inv.j_top,
            w2 - w1,
            (-self.k * phi - self.c_bit.torque(w2) + self.imbalance(theta_bit) - tob - tb)
                * self.inv.j_bit,
            drive_rate,
            w1,
        ])
    }

    /// Motor torque and the drive state's rate at top-drive speed `w1`, drive state `state`
    /// (armature current, or the speed loop's integral term) and drive command `command`.
    #[inline]
    fn drive_torque_and_rate(&self, w1: f64, state: f64, command: f64) -> (f64, f64) {
        match &self.drive {
            DriveModel::DcMotor => (
                self.kt * state,
                (command - self.r * state - self.ke * w1) * self.inv.l,
            ),
            DriveModel::SpeedLoop(d) => (
                d.torque(command, w1, state).0,
                d.integral_rate(command, w1, state),
            ),
        }
    }

    /// The motor torque [N m] in state `x` under drive command `command`.
    pub fn motor_torque(&self, x: &State, command: f64) -> f64 {
        self.drive_torque_and_rate(x[idx::OMEGA_TOP], x[idx::CURRENT], command)
            .0
    }

    /// The motor current [A]: the armature current, or the speed-loop drive's torque over kt.
    pub fn motor_current(&self, x: &State, command: f64) -> f64 {
        match self.drive {
            DriveModel::DcMotor => x[idx::CURRENT],
            DriveModel::SpeedLoop(_) => self.motor_torque(x, command) / self.kt,
        }
    }

    /// The right-hand side, its Jacobian ∂f/∂x and its explicit time derivative ∂f/∂t (from a
    /// ramping brake) at one point, for the Rosenbrock integrator. The dampings' and the
    /// contacts' switches enter as the slope of the branch taken at `x`.
    #[inline]
    pub fn derivatives_jacobian(&self, t: f64, x: &State, u: &Inputs) -> (State, Jacobian, State) {
        let (w1, phi, w2, i) = (
            x[idx::OMEGA_TOP],
            x[idx::TWIST],
            x[idx::OMEGA_BIT],
            x[idx::CURRENT],
        );
        let (c1, c2) = (self.c_top.coefficient(w1), self.c_bit.coefficient(w2));
        // The angle terms enter the value, not the partials (`reads_the_bit_angle`).
        let theta_bit = x[idx::THETA_TOP] + phi;
        let applied = -self.k * phi - c2 * w2 + self.imbalance(theta_bit);
        let tob_scale = u.friction_coefficient * u.weight_on_bit * self.bit_radius;
        // As in `contact_torques`; a brake's d_scale also matters while its force ramps.
        let rock = if tob_scale == 0.0 && self.bit_rock.is_free_unloaded() {
            Partials::default()
        } else {
            self.bit_rock.partials(w2, tob_scale, applied)
        };
        let (brake_force, brake_rate) = (u.brake.force_at(t), u.brake.rate_at(t));
        let pads = if brake_force == 0.0 && brake_rate == 0.0 && self.brake.is_free_unloaded() {
            Partials::default()
        } else {
            let brake_scale = self.pad_force(brake_force, theta_bit) * self.brake_torque_per_newton;
            self.brake.partials(w2, brake_scale, applied - rock.torque)
        };
        // Chain rule through the applied torque, -k φ - c2 ω2, which the stick phases hold.
        let rock_w2 = rock.d_omega - rock.d_applied * c2;
        let rock_phi = -rock.d_applied * self.k;
        let pads_w2 = pads.d_omega + pads.d_applied * (-c2 - rock_w2);
        let pads_phi = pads.d_applied * (-self.k - rock_phi);
        let (tm, drive_rate) = self.drive_torque_and_rate(w1, i, u.drive_command);
        let f = State::from([
            (tm + self.k * phi - c1 * w1) * self.inv.j_top,
            w2 - w1,
            (applied - rock.torque - pads.torque) * self.inv.j_bit,
            drive_rate,
            w1,
        ]);
        // ∂Tm/∂ω1, ∂Tm/∂state, ∂rate/∂ω1, ∂rate/∂state of the drive.
        let (tm_w1, tm_s, rate_w1, rate_s) = match &self.drive {
            DriveModel::DcMotor => (0.0, self.kt, -self.ke / self.l, -self.r / self.l),
            DriveModel::SpeedLoop(d) => {
                let (dw, ds) = d.torque_partials(u.drive_command, w1, i);
                let integrating = d.integral_rate(u.drive_command, w1, i) != 0.0;
                (dw, ds, if integrating { -d.ki } else { 0.0 }, 0.0)
            }
        };
        let mut jac = Jacobian::zeros();
        jac[(0, 0)] = (tm_w1 - c1) / self.j_top;
        jac[(0, 1)] = self.k / self.j_top;
        jac[(0, 3)] = tm_s / self.j_top;
        jac[(1, 0)] = -1.0;
        jac[(1, 2)] = 1.0;
        jac[(2, 1)] = (-self.k - rock_phi - pads_phi) / self.j_bit;
        jac[(2, 2)] = (-c2 - rock_w2 - pads_w2) / self.j_bit;
        jac[(3, 0)] = rate_w1;
        jac[(3, 3)] = rate_s;
        jac[(4, 0)] = 1.0;
        let mut f_t = State::zeros();
        f_t[idx::OMEGA_BIT] =
            -pads.d_scale * brake_rate * self.brake_torque_per_newton / self.j_bit;
        (f, jac, f_t)
    }

    pub fn outputs(&self, t: f64, x: &State, u: &Inputs) -> Outputs {
        let theta_bit = x[idx::THETA_TOP] + x[idx::TWIST];
        let (tob, tb, force) =
            self.contact_torques(t, x[idx::OMEGA_BIT], x[idx::TWIST], theta_bit, u);
        Outputs {
            motor_torque: self.motor_torque(x, u.drive_command),
            torque_on_bit: tob,
            brake_torque: tb,
            brake_force: force,
            string_torque: self.k * x[idx::TWIST],
        }
    }

    /// Power flows [W] at one instant: (electrical input va·i, total dissipation in the
    /// armature resistance, the viscous dampers and both contacts). With ke = kt their
    /// difference is the rate of change of [`Self::stored_energy`].
    pub fn power_balance(&self, t: f64, x: &State, u: &Inputs) -> (f64, f64) {
        let (w1, w2, i) = (x[idx::OMEGA_TOP], x[idx::OMEGA_BIT], x[idx::CURRENT]);
        let theta_bit = x[idx::THETA_TOP] + x[idx::TWIST];
        let (tob, tb, _) = self.contact_torques(t, w2, x[idx::TWIST], theta_bit, u);
        // The speed-loop drive is a torque source: its input is the shaft power it delivers.
        let (input, copper) = match self.drive {
            DriveModel::DcMotor => (u.drive_command * i, self.r * i * i),
            DriveModel::SpeedLoop(_) => (self.motor_torque(x, u.drive_command) * w1, 0.0),
        };
        let dissipated =
            copper + self.c_top.torque(w1) * w1 + self.c_bit.torque(w2) * w2 + (tob + tb) * w2;
        (input, dissipated)
    }

    /// Stored energy [J]: kinetic, elastic, the imbalance's potential −T cos θ2 and, for the DC
    /// motor, magnetic.
    pub fn stored_energy(&self, x: &State) -> f64 {
        let magnetic = match self.drive {
            DriveModel::DcMotor => 0.5 * self.l * x[idx::CURRENT].powi(2),
            DriveModel::SpeedLoop(_) => 0.0,
        };
        0.5 * self.j_top * x[idx::OMEGA_TOP].powi(2)
            + 0.5 * self.j_bit * x[idx::OMEGA_BIT].powi(2)
            + 0.5 * self.k * x[idx::TWIST].powi(2)
            - self.imbalance_torque * (x[idx::THETA_TOP] + x[idx::TWIST]).cos()
            + magnetic
    }
}

/// The plant with its inputs held, as an ODE for the integrators.
pub struct HeldInputs<'a> {
    pub plant: &'a DrillString,
    pub inputs: Inputs,
}

impl OdeSystem<N_STATES> for HeldInputs<'_> {
    #[inline]
    fn rhs(&self, t: f64, x: &State) -> State {
        self.plant.derivatives(t, x, &self.inputs)
    }
}

impl StiffSystem<N_STATES> for HeldInputs<'_> {
    #[inline]
    fn linearize(&self, t: f64, x: &State) -> (State, Jacobian, State) {
        self.plant.derivatives_jacobian(t, x, &self.inputs)
    }

    #[inline]
    fn shifted_inverse(&self, jac: &Jacobian, d: f64) -> Option<Jacobian> {
        shifted_inverse(jac, d)
    }
}

/// `(d·I − J)⁻¹` for the plant's Jacobian by elimination along its sparsity, which
/// `derivatives_jacobian` fixes: ω1' reads ω1, φ, i; φ' reads ω1, ω2; ω2' reads φ, ω2; i' reads
/// ω1, i; θ1' reads ω1; nothing reads θ1. Eliminating i and ω2 (one entry each beside the
/// diagonal), then φ, leaves one equation in ω1, so the inverse is five divisions and about 40
/// operations without branches, where a dense LU with pivoting spends about 200 and branches on
/// every pivot. `None` when a pivot of this fixed order comes out small against the terms that
/// made it (cancellation to within 1e-3): the integrator then pivots with its own LU.
#[inline]
fn shifted_inverse(jac: &Jacobian, d: f64) -> Option<Jacobian> {
    use idx::{CURRENT as I, OMEGA_BIT as W2, OMEGA_TOP as W1, THETA_TOP as TH, TWIST as PHI};
    let a = |r: usize, c: usize| jac[(r, c)];
    debug_assert!(
        (0..N_STATES).all(|r| (0..N_STATES).all(|c| {
            let read = matches!(
                (r, c),
                (W1, W1 | PHI | I) | (PHI, W1 | W2) | (W2, PHI | W2) | (I, W1 | I) | (TH, W1)
            );
            read || a(r, c) == 0.0
        })),
        "the Jacobian left the sparsity this elimination assumes: {jac}"
    );
    // NaN counts as tiny: a non-finite Jacobian goes to the LU, which reports it.
    let tiny = |pivot: f64, scale: f64| pivot.is_nan() || pivot.abs() <= 1e-3 * scale;
    let g2 = d - a(W2, W2);
    let g3 = d - a(I, I);
    if tiny(g2, d.abs() + a(W2, W2).abs()) || tiny(g3, d.abs() + a(I, I).abs()) || d == 0.0 {
        return None;
    }
    let (p2, p3) = (1.0 / g2, 1.0 / g3);
    let coupling = a(PHI, W2) * a(W2, PHI) * p2;
    let s = d - coupling;
    if tiny(s, d.abs() + coupling.abs()) {
        return None;
    }
    let q = 1.0 / s;
    let (via_phi, via_i) = (a(W1, PHI) * a(PHI, W1) * q, a(W1, I) * a(I, W1) * p3);
    let g0 = d - a(W1, W1);
    let pivot = g0 - via_phi - via_i;
    if tiny(pivot, g0.abs() + via_phi.abs() + via_i.abs()) {
        return None;
    }
    let m = 1.0 / pivot;
    let mut inv = Jacobian::zeros();
    // Row ω1: k_ω1 = m (r_ω1 + a01 q (r_φ + a12 p2 r_ω2) + a03 p3 r_i).
    inv[(W1, W1)] = m;
    inv[(W1, PHI)] = m * a(W1, PHI) * q;
    inv[(W1, W2)] = inv[(W1, PHI)] * a(PHI, W2) * p2;
    inv[(W1, I)] = m * a(W1, I) * p3;
    let back_d = 1.0 / d;
    for c in [W1, PHI, W2, I, TH] {
        let unit = |r: usize| if r == c { 1.0 } else { 0.0 };
        let k0 = inv[(W1, c)];
        // k_φ = q (r_φ + a12 p2 r_ω2 + a10 k_ω1), then k_ω2, k_i and k_θ1 from what they read.
        let k1 = q * (unit(PHI) + a(PHI, W2) * p2 * unit(W2) + a(PHI, W1) * k0);
        inv[(PHI, c)] = k1;
        inv[(W2, c)] = p2 * (unit(W2) + a(W2, PHI) * k1);
        inv[(I, c)] = p3 * (unit(I) + a(I, W1) * k0);
        inv[(TH, c)] = back_d * (unit(TH) + a(TH, W1) * k0);
    }
    Some(inv)
}
