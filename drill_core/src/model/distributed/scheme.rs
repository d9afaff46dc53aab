//! The finite-volume scheme: Godunov fluxes on the Riemann invariants, wall friction resolved
//! per cell, CFL-limited sub-steps inside each control period.
//!
//! Each cell holds its mean angular speed ω and torque τ. At every interface the exact
//! solution of the linear Riemann problem gives one torque and one speed: the downgoing
//! invariant α = ω + τ/ζ comes from the cell above, the upgoing β = ω − τ/ζ from the cell
//! below, and continuity of ω and τ across the interface fixes the rest,
//!
//! ```text
//!   τ* = (α_above − β_below) · ζ_a·ζ_b / (ζ_a + ζ_b),     ω* = α_above − τ*/ζ_a,
//! ```
//!
//! which is also the reflection/transmission at a pipe-to-collar impedance change (the
//! paper's eqs. 16–17). Cells then update in conservation form: angular momentum from the
//! interface torques, twist from the interface speeds. In a uniform section this is exactly
//! first-order upwind transport of α and β (the scheme of Aarsnes & Shor 2018, eqs. 23–24),
//! and at Courant number 1 the transport is exact.
//!
//! Cells held by static friction do not twist one another: a face between two held cells is
//! at rest for the twist update, so the torque stored in a stuck stretch stays exactly as it
//! is instead of diffusing through the scheme's interface speeds, which are not zero where the
//! stored torque varies along the stretch.

use super::{
    BitBoundary, Discretisation, DistributedConfig, DistributedError, SideForce, TopBoundary,
    WallFriction,
};

/// Energy terms [J] since construction, for balances: the stored energies now, the work and
/// the dissipation accumulated over all sub-steps. What is left of
/// `work_by_motor (or work_into_string) − work_at_bit − wall_friction − damping − Δstored`
/// is the scheme's own numerical dissipation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// Kinetic energy of the string's cells, Σ ½·m·ω².
    pub string_kinetic: f64,
    /// Strain energy of the string's cells, Σ ½·τ²·dx/(G·J).
    pub string_potential: f64,
    /// ½·I·ω² of the top drive (meaningful when driven by [`TopBoundary::MotorTorque`]).
    pub top_drive_kinetic: f64,
    /// Work the top boundary did on the string, Σ τ*·ω*·dt at the top interface.
    pub work_into_string: f64,
    /// Work the motor did on the top drive (under [`TopBoundary::MotorTorque`]).
    pub work_by_motor: f64,
    /// Work the string did on whatever holds the bit, Σ τ_bit·ω_bit·dt.
    pub work_at_bit: f64,
    /// Energy the wall friction took out.
    pub wall_friction: f64,
    /// Energy the viscous damping took out.
    pub damping: f64,
}

/// A distributed torsional drill string, built from a [`DistributedConfig`].
#[derive(Debug, Clone)]
pub struct DistributedString {
    config: DistributedConfig,
    /// Cells in each section, top to bottom.
    section_cells: Vec<usize>,
    /// [s] the largest sub-step the CFL condition allows, Courant × min(dx/c).
    dt_max: f64,
    // Per cell: state.
    omega: Vec<f64>,
    tau: Vec<f64>,
    // Per cell: constants.
    depth: Vec<f64>,
    inv_zeta: Vec<f64>,
    /// [kg m²] ρ·J·dx, and its inverse.
    inertia: Vec<f64>,
    inv_inertia: Vec<f64>,
    /// [N m/rad] G·J/dx.
    stiffness: Vec<f64>,
    /// [N m] the static wall-friction torque the cell can take.
    static_limit: Vec<f64>,
    // Per interior interface: ζ_a·ζ_b/(ζ_a + ζ_b).
    coupling: Vec<f64>,
    // Per interface, top first: torque and speed over the last sub-step (speeds as used for
    // the twist, so at rest between held cells). Only the top and bit entries are kept: the
    // sweep carries the interior faces in registers, and storing them cost 5 % of a sub-step.
    tau_face: Vec<f64>,
    omega_face: Vec<f64>,
    held: Vec<bool>,
    frictionless: bool,
    // Boundaries and bookkeeping.
    top_drive_speed: f64,
    top_angle: f64,
    bit_angle: f64,
    time: f64,
    ledger: EnergyLedger,
    substeps: u64,
}

impl DistributedString {
    /// Builds the string at rest with no stored torque; refuses an invalid configuration with
    /// the value and the reason.
    pub fn new(config: DistributedConfig) -> Result<Self, DistributedError> {
        config.validate()?;
        let section_cells = share_cells(&config);
        let n = config.cells;
        let mut depth = Vec::with_capacity(n);
        let mut inv_zeta = Vec::with_capacity(n);
        let mut inertia = Vec::with_capacity(n);
        let mut stiffness = Vec::with_capacity(n);
        let mut dt_max = f64::INFINITY;
        let mut top = 0.0;
        // Per cell, for the normal force: buoyed weight per metre, length, contact radius.
        let mut weight = Vec::with_capacity(n);
        let mut cell_dx = Vec::with_capacity(n);
        let mut radius = Vec::with_capacity(n);
        for (s, &k) in config.sections.iter().zip(&section_cells) {
            let dx = s.length / k as f64;
            dt_max = dt_max.min(config.courant * dx / s.wave_speed());
            let buoyed_weight = (s.density - config.fluid_density) * s.area * config.gravity;
            // A lumped element's inertia sits at its lower end, which is where the profile
            // reads it; the wall's normal force is still taken at the element's middle.
            let at = match config.discretisation {
                Discretisation::FiniteVolume => 0.5,
                Discretisation::Lumped => 1.0,
            };
            for j in 0..k {
                depth.push(top + (j as f64 + at) * dx);
                inv_zeta.push(1.0 / s.impedance());
                inertia.push(s.density * s.polar_moment * dx);
                stiffness.push(s.shear_modulus * s.polar_moment / dx);
                weight.push(buoyed_weight);
                cell_dx.push(dx);
                radius.push(s.contact_radius);
            }
            top += s.length;
        }
        let survey = &config.survey;
        let middle = |i: usize| match config.discretisation {
            Discretisation::FiniteVolume => depth[i],
            Discretisation::Lumped => depth[i] - 0.5 * cell_dx[i],
        };
        let normal: Vec<f64> = match config.side_force {
            // A string lighter than the fluid would float to the high side: the normal force
            // is the magnitude either way.
            SideForce::Gravity => (0..n)
                .map(|i| survey.side_force_per_length(middle(i), weight[i]).abs())
                .collect(),
            SideForce::SoftString { bit_axial_force } => {
                // Tension at each cell centre: the axial force at the bit plus the axial
                // component of the buoyed weight below, summed up from the bit.
                let mut normal = vec![0.0; n];
                let mut below = bit_axial_force;
                for i in (0..n).rev() {
                    let axial = weight[i] * survey.inclination_at(middle(i)).cos() * cell_dx[i];
                    let tension = below + 0.5 * axial;
                    normal[i] = survey.soft_string_normal_force(middle(i), weight[i], tension);
                    below += axial;
                }
                normal
            }
        };
        let static_limit: Vec<f64> = (0..n)
            .map(|i| config.wall_friction.static_coefficient * normal[i] * radius[i] * cell_dx[i])
            .collect();
        let coupling = (0..n.saturating_sub(1))
            .map(|i| {
                let (za, zb) = (1.0 / inv_zeta[i], 1.0 / inv_zeta[i + 1]);
                za * zb / (za + zb)
            })
            .collect();
        let frictionless = static_limit.iter().all(|&s| s == 0.0);
        if config.discretisation == Discretisation::Lumped {
            // Symplectic Euler is stable below 2/ω_max. Gershgorin's bound on the chain's
            // ω² is the largest 2·(k_above + k_below)/m over the inertias and the top drive;
            // on a uniform chain it is 4k/m, whose step 2/ω is the finite volumes' dx/c, but
            // where a light pipe element hangs on stiff collars it is higher.
            let mut w2: f64 = 2.0 * stiffness[0] / config.top_drive_inertia;
            for i in 0..n {
                let below = stiffness.get(i + 1).copied().unwrap_or(0.0);
                w2 = w2.max(2.0 * (stiffness[i] + below) / inertia[i]);
            }
            dt_max = config.courant * 2.0 / w2.sqrt();
        }
        let inv_inertia = inertia.iter().map(|m| 1.0 / m).collect();
        Ok(Self {
            config,
            section_cells,
            dt_max,
            omega: vec![0.0; n],
            tau: vec![0.0; n],
            depth,
            inv_zeta,
            inertia,
            inv_inertia,
            stiffness,
            static_limit,
            coupling,
            tau_face: vec![0.0; n + 1],
            omega_face: vec![0.0; n + 1],
            held: vec![false; n],
            frictionless,
            top_drive_speed: 0.0,
            top_angle: 0.0,
            bit_angle: 0.0,
            time: 0.0,
            ledger: EnergyLedger::default(),
            substeps: 0,
        })
    }

    /// Advances the string by one control period `dt_control` [s] with both boundaries held,
    /// in whole sub-steps no longer than the CFL limit allows.
    pub fn step(
        &mut self,
        top: TopBoundary,
        mut bit: BitBoundary<'_>,
        dt_control: f64,
    ) -> Result<(), DistributedError> {
        let (n, dt) = self.substeps_for(dt_control)?;
        let (name, value) = match top {
            TopBoundary::Speed(w) => ("top speed", w),
            TopBoundary::MotorTorque(t) => ("motor torque", t),
        };
        if !value.is_finite() {
            return Err(DistributedError::Parameter {
                name,
                value,
                reason: "a boundary value must be finite",
            });
        }
        match self.config.discretisation {
            Discretisation::FiniteVolume => {
                for _ in 0..n {
                    self.substep(top, &mut bit, dt);
                }
            }
            Discretisation::Lumped => {
                for _ in 0..n {
                    self.substep_lumped(top, &mut bit, dt);
                }
            }
        }
        Ok(())
    }

    /// How a control period `dt_control` is split: the number of sub-steps and their length,
    /// never above [`DistributedString::max_substep`].
    pub fn substeps_for(&self, dt_control: f64) -> Result<(usize, f64), DistributedError> {
        if !(dt_control.is_finite() && dt_control > 0.0) {
            return Err(DistributedError::Parameter {
                name: "dt_control",
                value: dt_control,
                reason: "a control period must be finite and positive",
            });
        }
        let mut n = (dt_control / self.dt_max).ceil().max(1.0) as usize;
        // The division can round above the limit; one more sub-step then keeps it.
        while dt_control / n as f64 > self.dt_max {
            n += 1;
        }
        Ok((n, dt_control / n as f64))
    }

    /// [s] the CFL limit on the sub-step, Courant × min over cells of dx/c.
    pub fn max_substep(&self) -> f64 {
        self.dt_max
    }

    fn substep(&mut self, top: TopBoundary, bit: &mut BitBoundary<'_>, dt: f64) {
        let n = self.omega.len();
        let (omega, tau, inv_zeta) = (&mut self.omega, &mut self.tau, &self.inv_zeta);

        // Top interface: only the upgoing invariant of the first cell reaches it.
        let z0 = 1.0 / inv_zeta[0];
        let beta0 = omega[0] - tau[0] * inv_zeta[0];
        let w_top = match top {
            TopBoundary::Speed(w) => {
                self.top_drive_speed = w;
                w
            }
            TopBoundary::MotorTorque(t_motor) => {
                // Implicit in the top drive's speed: the string's load on it, ζ0·(ω − β0), is
                // as stiff as the pipe's impedance, which an explicit step would not follow at
                // a small inertia.
                let inertia = self.config.top_drive_inertia;
                let w0 = self.top_drive_speed;
                let w1 = (inertia * w0 + dt * (t_motor + z0 * beta0)) / (inertia + dt * z0);
                self.ledger.work_by_motor += t_motor * 0.5 * (w0 + w1) * dt;
                self.top_drive_speed = w1;
                w1
            }
        };
        self.tau_face[0] = z0 * (w_top - beta0);
        self.omega_face[0] = w_top;

        // Bit interface, from the old state like every face: only the downgoing invariant of
        // the last cell reaches it.
        let alpha_n = omega[n - 1] + tau[n - 1] * inv_zeta[n - 1];
        let t_bit = match bit {
            BitBoundary::OffBottom => 0.0,
            BitBoundary::Law(law) => law.torque(alpha_n, 1.0 / inv_zeta[n - 1]),
        };
        self.tau_face[n] = t_bit;
        let w_bit = alpha_n - t_bit * inv_zeta[n - 1];
        // A law that holds the bit returns ζ·α, and dividing that by ζ need not give α back
        // exactly: a remainder within that rounding is a held bit, not a creeping one.
        self.omega_face[n] = if w_bit.abs() <= 4.0 * f64::EPSILON * alpha_n.abs() {
            0.0
        } else {
            w_bit
        };

        let cells = Cells {
            omega,
            tau,
            inv_zeta,
            inv_inertia: &self.inv_inertia,
            inertia: &self.inertia,
            stiffness: &self.stiffness,
            static_limit: &self.static_limit,
            coupling: &self.coupling,
            tau_face: &mut self.tau_face,
            omega_face: &mut self.omega_face,
            held: &mut self.held,
        };
        let (e_fric, e_damp) = if self.frictionless {
            cells.update::<false>(&self.config.wall_friction, self.config.damping_rate, dt)
        } else {
            cells.update::<true>(&self.config.wall_friction, self.config.damping_rate, dt)
        };

        self.close_substep(w_top, e_fric, e_damp, dt);
    }

    /// The bookkeeping both discretisations end a sub-step with, once the top and bit faces
    /// hold the step's torques and speeds: the energy ledger, the angles and the clock.
    #[inline]
    fn close_substep(&mut self, w_top: f64, e_fric: f64, e_damp: f64, dt: f64) {
        let n = self.omega.len();
        let (t_bit, w_bit) = (self.tau_face[n], self.omega_face[n]);
        self.ledger.work_into_string += self.tau_face[0] * w_top * dt;
        self.ledger.work_at_bit += t_bit * w_bit * dt;
        self.ledger.wall_friction += 0.5 * dt * e_fric;
        self.ledger.damping += 0.5 * dt * e_damp;
        self.top_angle += w_top * dt;
        self.bit_angle += w_bit * dt;
        self.time += dt;
        self.substeps += 1;
    }

    /// One sub-step of the lumped string, symplectic Euler: every inertia from the spring
    /// torques of the step's start (wall friction resolved per element as in the finite
    /// volumes, so a held element is exactly at rest), then every spring from the new speeds.
    /// `tau[i]` is the spring above element i, `omega[i]` the inertia at its lower end.
    fn substep_lumped(&mut self, top: TopBoundary, bit: &mut BitBoundary<'_>, dt: f64) {
        let n = self.omega.len();
        let w_top = match top {
            TopBoundary::Speed(w) => w,
            TopBoundary::MotorTorque(t_motor) => {
                let w0 = self.top_drive_speed;
                let w1 = w0 + dt * (t_motor - self.tau[0]) / self.config.top_drive_inertia;
                self.ledger.work_by_motor += t_motor * 0.5 * (w0 + w1) * dt;
                w1
            }
        };
        self.top_drive_speed = w_top;
        let inv_dt = 1.0 / dt;
        let damp = 1.0 / (1.0 + dt * self.config.damping_rate);
        let wf = self.config.wall_friction;
        let friction = !self.frictionless;
        let (mut e_fric, mut e_damp) = (0.0, 0.0);
        let mut t_bit = 0.0;
        let mut w_above = w_top;
        for i in 0..n {
            let below = if i + 1 < n { self.tau[i + 1] } else { 0.0 };
            let mut q = self.tau[i] - below;
            let (w0, m) = (self.omega[i], self.inertia[i]);
            if i + 1 == n {
                // The bit law on the last inertia, implicit in its speed: the "impedance" of
                // the relation w1 = w_free − T·dt/m is m/dt.
                if let BitBoundary::Law(law) = bit {
                    t_bit = law.torque(w0 + dt * q * self.inv_inertia[i], m * inv_dt);
                    q -= t_bit;
                }
            }
            let (f, held) = if friction && self.static_limit[i] > 0.0 {
                wf.resolve(w0, q, m * inv_dt, self.static_limit[i])
            } else {
                (0.0, false)
            };
            let w1 = if held {
                0.0
            } else {
                (w0 + dt * (q - f) * self.inv_inertia[i]) * damp
            };
            e_fric += f * (w0 + w1);
            e_damp += self.config.damping_rate * m * w1 * (w0 + w1);
            self.held[i] = held;
            self.omega[i] = w1;
            // Spring i, between the inertia above (or the top drive) and this one, from the
            // new speeds: between two held inertias it keeps its torque exactly.
            self.tau[i] += dt * self.stiffness[i] * (w_above - w1);
            w_above = w1;
        }
        self.tau_face[0] = self.tau[0];
        self.omega_face[0] = w_top;
        self.tau_face[n] = t_bit;
        self.omega_face[n] = self.omega[n - 1];
        self.close_substep(w_top, e_fric, e_damp, dt);
    }

    /// [s] simulated time since construction.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sub-steps taken since construction.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }

    pub fn config(&self) -> &DistributedConfig {
        &self.config
    }

    /// Cells per section, top to bottom.
    pub fn section_cells(&self) -> &[usize] {
        &self.section_cells
    }

    pub fn cell_count(&self) -> usize {
        self.omega.len()
    }

    /// [rad/s] the top drive's speed (the prescribed speed under [`TopBoundary::Speed`]).
    pub fn top_drive_speed(&self) -> f64 {
        self.top_drive_speed
    }

    /// [rad/s] the bit's speed over the last sub-step (0 before the first).
    pub fn bit_speed(&self) -> f64 {
        self.omega_face[self.omega.len()]
    }

    /// [N m] the torque the top drive transmits into the string (surface torque), over the
    /// last sub-step.
    pub fn top_torque(&self) -> f64 {
        self.tau_face[0]
    }

    /// [N m] the torque on the bit over the last sub-step (0 off bottom).
    pub fn bit_torque(&self) -> f64 {
        self.tau_face[self.omega.len()]
    }

    /// [rad] angle the top has turned since construction.
    pub fn top_angle(&self) -> f64 {
        self.top_angle
    }

    /// [rad] angle the bit has turned since construction.
    pub fn bit_angle(&self) -> f64 {
        self.bit_angle
    }

    /// [m] measured depth of each cell's centre, top to bottom.
    pub fn depths(&self) -> &[f64] {
        &self.depth
    }

    /// [rad/s] angular speed per cell, against [`DistributedString::depths`].
    pub fn omega_profile(&self) -> &[f64] {
        &self.omega
    }

    /// [N m] transmitted torque per cell, against [`DistributedString::depths`].
    pub fn torque_profile(&self) -> &[f64] {
        &self.tau
    }

    /// Whether each cell was held by static friction in the last sub-step.
    pub fn held_cells(&self) -> &[bool] {
        &self.held
    }

    /// [N m] static wall-friction torque each cell can take.
    pub fn static_limits(&self) -> &[f64] {
        &self.static_limit
    }

    /// The energy terms since construction.
    pub fn energy(&self) -> EnergyLedger {
        let mut e = self.ledger;
        e.string_kinetic = self
            .omega
            .iter()
            .zip(&self.inertia)
            .map(|(w, m)| 0.5 * m * w * w)
            .sum();
        e.string_potential = self
            .tau
            .iter()
            .zip(&self.stiffness)
            .map(|(t, k)| 0.5 * t * t / k)
            .sum();
        e.top_drive_kinetic =
            0.5 * self.config.top_drive_inertia * self.top_drive_speed * self.top_drive_speed;
        e
    }
}

/// The per-cell arrays of one sub-step, borrowed apart so that the update is one pass.
struct Cells<'a> {
    omega: &'a mut [f64],
    tau: &'a mut [f64],
    inv_zeta: &'a [f64],
    inv_inertia: &'a [f64],
    inertia: &'a [f64],
    stiffness: &'a [f64],
    static_limit: &'a [f64],
    coupling: &'a [f64],
    tau_face: &'a mut [f64],
    omega_face: &'a mut [f64],
    held: &'a mut [bool],
}

impl Cells<'_> {
    /// Interior faces, angular momentum with wall friction and implicit damping, and twist,
    /// in one sweep down the string; the top and bit faces are already set. Returns twice the
    /// energy the wall friction and the damping took out, per unit of sub-step.
    ///
    /// The sweep keeps every face on the old state: face i+1 is computed before cell i is
    /// updated, and cell i's twist is updated once face i+1 is final (after cell i+1 has been
    /// resolved, which decides whether that face rests).
    #[inline]
    fn update<const FRICTION: bool>(
        self,
        wf: &WallFriction,
        damping_rate: f64,
        dt: f64,
    ) -> (f64, f64) {
        let n = self.omega.len();
        // Equal lengths stated once, so that the sweep's indexing needs no bounds checks.
        assert!(
            n >= 1
                && self.tau.len() == n
                && self.inv_zeta.len() == n
                && self.inv_inertia.len() == n
                && self.inertia.len() == n
                && self.stiffness.len() == n
                && self.static_limit.len() == n
                && self.held.len() == n
                && self.coupling.len() + 1 == n
                && self.tau_face.len() == n + 1
                && self.omega_face.len() == n + 1
        );
        let inv_dt = 1.0 / dt;
        let damp = 1.0 / (1.0 + dt * damping_rate);
        let (mut e_fric, mut e_damp) = (0.0, 0.0);
        let mut prev_held = false;
        // Carried down the sweep: cell i's old state and the face above it, and the old torque
        // and upper face speed of cell i − 1, whose twist is updated once face i is final.
        let (mut w_i, mut t_i, mut iz_i) = (self.omega[0], self.tau[0], self.inv_zeta[0]);
        let (mut tf_i, mut wf_i) = (self.tau_face[0], self.omega_face[0]);
        let (mut t_prev, mut wf_prev) = (0.0, 0.0);
        for i in 0..n {
            let (tf_next, wf_next, w_next, t_next, iz_next);
            if i + 1 < n {
                w_next = self.omega[i + 1];
                t_next = self.tau[i + 1];
                iz_next = self.inv_zeta[i + 1];
                let a = w_i + t_i * iz_i;
                let b = w_next - t_next * iz_next;
                tf_next = self.coupling[i] * (a - b);
                wf_next = a - tf_next * iz_i;
            } else {
                (w_next, t_next, iz_next) = (0.0, 0.0, 0.0);
                (tf_next, wf_next) = (self.tau_face[n], self.omega_face[n]);
            }
            let q = tf_i - tf_next;
            let (f, held) = if FRICTION && self.static_limit[i] > 0.0 {
                wf.resolve(w_i, q, self.inertia[i] * inv_dt, self.static_limit[i])
            } else {
                (0.0, false)
            };
            let w1 = if held {
                0.0
            } else {
                (w_i + dt * (q - f) * self.inv_inertia[i]) * damp
            };
            if FRICTION {
                e_fric += f * (w_i + w1);
                self.held[i] = held;
            }
            e_damp += self.inertia[i] * w1 * (w_i + w1);
            self.omega[i] = w1;
            if i > 0 {
                // Between two held cells the face is at rest, so a stuck stretch keeps its
                // twist. A face beside a moving cell keeps its speed: that cell's motion
                // twists its held neighbour, as it physically does.
                if FRICTION && held && prev_held {
                    wf_i = 0.0;
                }
                self.tau[i - 1] = t_prev - dt * self.stiffness[i - 1] * (wf_i - wf_prev);
            }
            prev_held = held;
            (t_prev, wf_prev) = (t_i, wf_i);
            (w_i, t_i, iz_i) = (w_next, t_next, iz_next);
            (tf_i, wf_i) = (tf_next, wf_next);
        }
        // The bit is the end of the last cell; the top face stays with the top drive.
        if FRICTION && prev_held {
            wf_i = 0.0;
        }
        self.omega_face[n] = wf_i;
        self.tau[n - 1] = t_prev - dt * self.stiffness[n - 1] * (wf_i - wf_prev);
        (e_fric, damping_rate * e_damp)
    }
}

/// Shares the cells among sections in proportion to travel time L/c, each at least one, by
/// largest remainder so that the total is exact.
fn share_cells(config: &DistributedConfig) -> Vec<usize> {
    let total = config.cells;
    let times: Vec<f64> = config.sections.iter().map(|s| s.travel_time()).collect();
    let sum: f64 = times.iter().sum();
    let spare = total - times.len();
    let ideal: Vec<f64> = times.iter().map(|t| spare as f64 * t / sum).collect();
    let mut cells: Vec<usize> = ideal.iter().map(|x| 1 + x.floor() as usize).collect();
    let mut left = total - cells.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by(|&a, &b| {
        (ideal[b] - ideal[b].floor())
            .partial_cmp(&(ideal[a] - ideal[a].floor()))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for &k in order.iter().cycle() {
        if left == 0 {
            break;
        }
        cells[k] += 1;
        left -= 1;
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::super::{Section, SlipLaw, Survey};
    use super::*;

    fn pipe(length: f64) -> Section {
        Section::tube(length, 0.146529, 0.123024, 61e9, 7850.0)
    }

    #[test]
    fn cells_are_shared_by_travel_time_and_sum_exactly() {
        let collar = Section::tube(230.0, 0.2, 0.08, 67e9, 7850.0);
        let cfg = DistributedConfig::bare(vec![pipe(2270.0), collar], 1000, 0.9);
        let s = DistributedString::new(cfg).unwrap();
        let k = s.section_cells();
        assert_eq!(k.iter().sum::<usize>(), 1000);
        let (tp, tc) = (pipe(2270.0).travel_time(), collar.travel_time());
        let ideal_c = 998.0 * tc / (tp + tc) + 1.0;
        assert!((k[1] as f64 - ideal_c).abs() <= 1.0, "{k:?} vs {ideal_c}");
    }

    #[test]
    fn sub_steps_never_exceed_the_cfl_limit() {
        let s =
            DistributedString::new(DistributedConfig::bare(vec![pipe(1000.0)], 333, 0.97)).unwrap();
        for dt in [1e-5, 1e-3, 0.01, 0.0123, 1.0] {
            let (n, h) = s.substeps_for(dt).unwrap();
            assert!(h <= s.max_substep(), "{dt}: {h} > {}", s.max_substep());
            assert!((h * n as f64 - dt).abs() < 1e-12 * dt.max(1.0));
            if n > 1 {
                assert!(dt / (n - 1) as f64 > s.max_substep());
            }
        }
        assert!(s.substeps_for(0.0).is_err());
        let mut s = s;
        let e = s
            .step(
                TopBoundary::MotorTorque(f64::NAN),
                BitBoundary::OffBottom,
                0.01,
            )
            .unwrap_err();
        assert!(e.to_string().contains("motor torque = NaN"), "{e}");
        assert_eq!(s.time(), 0.0);
        assert!(s.substeps_for(f64::NAN).is_err());
    }

    #[test]
    fn at_courant_one_a_uniform_string_transports_exactly() {
        // A top step fills the N cells in N sub-steps; the bit face, whose value holds over
        // the sub-step it was computed in, sees it in sub-step N + 1 (from t = N·dt = L/c)
        // and doubles there, a free end.
        let n = 50;
        let mut s =
            DistributedString::new(DistributedConfig::bare(vec![pipe(500.0)], n, 1.0)).unwrap();
        let h = s.max_substep();
        for k in 0..n {
            s.step(TopBoundary::Speed(1.0), BitBoundary::OffBottom, h)
                .unwrap();
            assert_eq!(s.bit_speed(), 0.0, "sub-step {k}");
        }
        assert!((s.omega_profile()[n - 1] - 1.0).abs() < 1e-12);
        s.step(TopBoundary::Speed(1.0), BitBoundary::OffBottom, h)
            .unwrap();
        assert!((s.bit_speed() - 2.0).abs() < 1e-12, "{}", s.bit_speed());
    }

    #[test]
    fn a_motor_torque_goes_into_angular_momentum_exactly() {
        // No friction, no damping, free bit: everything the motor gives is in the top drive's
        // and the cells' angular momentum, I·ω_td + Σ m·ω = Σ τm·dt, whatever the inertia.
        let collar = Section::tube(200.0, 0.2, 0.08, 67e9, 7850.0);
        let mut cfg = DistributedConfig::bare(vec![pipe(1800.0), collar], 300, 0.9);
        cfg.top_drive_inertia = 5.0;
        let mut s = DistributedString::new(cfg).unwrap();
        let mut impulse = 0.0;
        for k in 0..2000 {
            let tm = 3000.0 * (k as f64 * 0.01).sin();
            s.step(TopBoundary::MotorTorque(tm), BitBoundary::OffBottom, 0.01)
                .unwrap();
            impulse += tm * 0.01;
        }
        let momentum = 5.0 * s.top_drive_speed()
            + s.omega
                .iter()
                .zip(&s.inertia)
                .map(|(w, m)| w * m)
                .sum::<f64>();
        assert!(
            (momentum - impulse).abs() < 1e-9 * impulse.abs().max(1.0),
            "{momentum} vs {impulse}"
        );
    }

    #[test]
    fn bad_configurations_are_refused_with_the_value() {
        let e = DistributedString::new(DistributedConfig::bare(vec![pipe(100.0)], 0, 0.9))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cells = 0"), "{e}");
        let e = DistributedString::new(DistributedConfig::bare(vec![pipe(100.0)], 20_000_000, 0.9))
            .unwrap_err()
            .to_string();
        assert!(e.contains("20000000") && e.contains("memory"), "{e}");
        let e = DistributedString::new(DistributedConfig::bare(vec![pipe(100.0)], 10, 1.5))
            .unwrap_err()
            .to_string();
        assert!(e.contains("courant = 1.5"), "{e}");
        let mut cfg = DistributedConfig::bare(vec![pipe(100.0)], 10, 0.9);
        cfg.wall_friction = WallFriction {
            static_coefficient: -0.1,
            kinetic_ratio: 0.5,
            slip_law: SlipLaw::Coulomb,
            stick_band: 0.0,
        };
        let e = DistributedString::new(cfg).unwrap_err().to_string();
        assert!(e.contains("static_coefficient = -0.1"), "{e}");
        assert!(DistributedString::new(DistributedConfig::bare(vec![], 10, 0.9)).is_err());
        let mut cfg = DistributedConfig::bare(vec![pipe(100.0)], 10, 0.9);
        cfg.survey = Survey::constant(1.0).unwrap();
        cfg.top_drive_inertia = 0.0;
        assert!(DistributedString::new(cfg)
            .unwrap_err()
            .to_string()
            .contains("top_drive_inertia"));
    }
}
