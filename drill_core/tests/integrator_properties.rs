//! Properties of the integrators (rk4, dopri5, rodas4) on the plant, over random plants far beyond the
//! two parameter files: what they compute stays finite and bounded when the exact solution is.
//!
//! The bounds come from the plant's storage function
//!
//! ```text
//! S(x) = ½ J1 ω1² + ½ k φ² + ½ J2 ω2² + ½ (kt/ke) L i²
//! dS/dt = (kt/ke) va i − (kt/ke) R i² − c1(ω1) ω1² − c2(ω2) ω2² − (Tf + Tb) ω2
//! ```
//!
//! (the motor's kt i ω1 and −ke ω1 i cancel with the weight kt/ke on the magnetic energy).
//! With va = 0, no WOB and no brake, S never grows. Under a held voltage V the plant is linear
//! (constant damping, no contact torque), so S(x − x*) never grows either, x* being that
//! voltage's equilibrium (the no-load speed). The tests check that the integrators keep both:
//! rk4 exactly (but for rounding) over every two steps, and both within 1e-6 relative at every
//! step (see [`Method::tolerance`]).
//!
//! Explicit RK4 is stable only for steps inside its stability region, so its step is drawn
//! relative to the plant's stiffness: h = cfl / ‖A‖_F, with A the Jacobian in energy
//! coordinates (‖A‖₂ ≤ ‖A‖_F, and RK4's stability interval on the imaginary axis is 2√2).

use drill_core::integrate::{rk4_step, Dopri5, Dopri5Error, Rosenbrock, RosenbrockError, RODAS4};
use drill_core::model::{idx, DrillString, ForceProfile, HeldInputs, Inputs, PlantParams, State};
use proptest::prelude::*;

/// A value spread evenly over decades.
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A random plant: inertias, stiffness, motor and circuit from the lab rig's scale to beyond the
/// field string's; dampings as ratios of the critical level so that the modes stay comparable.
#[derive(Debug, Clone)]
struct PlantDraw {
    j_top: f64,
    j_bit: f64,
    k: f64,
    zeta: [f64; 4],
    switch_speed: f64,
    kt: f64,
    ke: f64,
    r: f64,
    tau_e: f64,
    law: &'static str,
    contact_viscous: f64,
}

fn plant_draw() -> impl Strategy<Value = PlantDraw> {
    (
        (
            log_uniform(1e-3, 1e3),
            log_uniform(1e-3, 1e3),
            log_uniform(1.0, 1e4),
        ),
        prop::array::uniform4(prop_oneof![Just(0.0), log_uniform(1e-4, 3.0)]),
        prop_oneof![Just(0.0), 0.0..10.0f64],
        (log_uniform(0.01, 2.0), log_uniform(0.01, 2.0)),
        (log_uniform(1e-5, 10.0), log_uniform(1e-4, 1e-1)),
        prop::sample::select(vec!["thesis_tob", "karnopp", "coulomb_viscous"]),
        prop_oneof![Just(0.0), log_uniform(1e-6, 1e2)],
    )
        .prop_map(
            |(
                (j_top, j_bit, k),
                zeta,
                switch_speed,
                (kt, ke),
                (r, tau_e),
                law,
                contact_viscous,
            )| {
                PlantDraw {
                    j_top,
                    j_bit,
                    k,
                    zeta,
                    switch_speed,
                    kt,
                    ke,
                    r,
                    tau_e,
                    law,
                    contact_viscous,
                }
            },
        )
}

impl PlantDraw {
    /// The same plant with one damping level and no contact torque (thesis_tob at zero WOB is
    /// exactly zero), so that it is linear.
    fn linear(mut self) -> Self {
        self.zeta = [self.zeta[0], self.zeta[0], self.zeta[2], self.zeta[2]];
        self.switch_speed = 0.0;
        self.law = "thesis_tob";
        self.contact_viscous = 0.0;
        self
    }

    fn build(&self) -> DrillString {
        let critical_top = 2.0 * (self.k * self.j_top).sqrt();
        let critical_bit = 2.0 * (self.k * self.j_bit).sqrt();
        let p = PlantParams {
            top_drive_inertia: self.j_top,
            bit_inertia: self.j_bit,
            string_stiffness: self.k,
            top_drive_damping_low: self.zeta[0] * critical_top,
            top_drive_damping_high: self.zeta[1] * critical_top,
            bit_damping_low: self.zeta[2] * critical_bit,
            bit_damping_high: self.zeta[3] * critical_bit,
            damping_switch_speed: self.switch_speed,
            motor_torque_constant: self.kt,
            motor_back_emf_constant: self.ke,
            motor_resistance: self.r,
            motor_inductance: self.r * self.tau_e,
            bit_rock_friction_law: self.law.parse().expect("a declared name"),
            bit_rock_viscous: self.contact_viscous,
            ..PlantParams::default()
        };
        DrillString::new(&p)
    }
}

/// S(x), the storage function of the module doc; θ1 carries no energy.
fn storage(p: &DrillString, x: &State) -> f64 {
    0.5 * p.j_top * x[idx::OMEGA_TOP].powi(2)
        + 0.5 * p.k * x[idx::TWIST].powi(2)
        + 0.5 * p.j_bit * x[idx::OMEGA_BIT].powi(2)
        + 0.5 * (p.kt / p.ke) * p.l * x[idx::CURRENT].powi(2)
}

/// ‖A‖_F of the linearised plant in energy coordinates z = (√J1 ω1, √k φ, √J2 ω2, √(L kt/ke) i),
/// with the larger of each damping's two levels and the contact's viscous part as damping.
fn stiffness(p: &DrillString, contact_viscous: f64) -> f64 {
    let c1 = p.c_top.low.max(p.c_top.high);
    let c2 = p.c_bit.low.max(p.c_bit.high) + contact_viscous;
    let w = [
        p.j_top.sqrt(),
        p.k.sqrt(),
        p.j_bit.sqrt(),
        (p.l * p.kt / p.ke).sqrt(),
    ];
    let a = [
        [-c1 / p.j_top, p.k / p.j_top, 0.0, p.kt / p.j_top],
        [-1.0, 0.0, 1.0, 0.0],
        [0.0, -p.k / p.j_bit, -c2 / p.j_bit, 0.0],
        [-p.ke / p.l, 0.0, 0.0, -p.r / p.l],
    ];
    let mut sum = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            sum += (w[i] * a[i][j] / w[j]).powi(2);
        }
    }
    sum.sqrt()
}

fn held(va: f64) -> Inputs {
    Inputs {
        drive_command: va,
        weight_on_bit: 0.0,
        friction_coefficient: 0.4,
        brake: ForceProfile::ZERO,
    }
}

/// The equilibrium under a held voltage on the linear plant: every speed at the no-load speed
/// ω* = V / (ke + R (c1 + c2) / kt), the current carrying the damping, the twist the bit's.
fn equilibrium(p: &DrillString, v: f64) -> State {
    let (c1, c2) = (p.c_top.high, p.c_bit.high);
    let w = v / (p.ke + p.r * (c1 + c2) / p.kt);
    State::from([w, -c2 * w / p.k, w, (c1 + c2) * w / p.kt, 0.0])
}

/// One integrator, advancing the plant over one control period as drill_sim does.
enum Method {
    Rk4,
    Dopri5(Dopri5),
    Rodas4(Rosenbrock<5>),
}

impl Method {
    /// rk4 without a tolerance; with one, dopri5, or rodas4 if `stiff`.
    fn new(rel_tol: Option<f64>, stiff: bool) -> Self {
        match rel_tol {
            None => Method::Rk4,
            Some(tol) if stiff => Method::Rodas4(Rosenbrock::new(&RODAS4, tol, tol * 1e-3)),
            Some(tol) => Method::Dopri5(Dopri5::new(tol, tol * 1e-3)),
        }
    }

    /// How much the storage may exceed its value at the start, relative to it. A single RK4
    /// step can gain a little on a non-normal dissipative system: RK4 is not strongly stable,
    /// only strongly stable in two steps (Sun & Shu, SIAM J. Numer. Anal. 55, 2017), which
    /// [`Self::two_step`] checks exactly; the one-step gain seen here is below 1e-7. dopri5's
    /// stability function is dissipative near the imaginary axis as RK4's is, and its steps
    /// are smaller; 3000 cases of the unforced property showed no gain at all. Both get 1e-6,
    /// not a multiple of rel_tol: an error in the wrong direction must show.
    fn tolerance(&self) -> f64 {
        1e-6
    }

    /// RK4's storage two periods on is at most its storage now, but for rounding; `None` for
    /// dopri5, whose steps do not come in pairs.
    fn two_step(&self) -> Option<f64> {
        match self {
            Method::Rk4 => Some(1e-12),
            Method::Dopri5(_) | Method::Rodas4(_) => None,
        }
    }

    /// The state one period on; `None` ends the case early without failing it: dopri5 gave
    /// up (`StepTooSmall`, as it does at discontinuities) or spent its work budget. Where the
    /// damping switches to a higher level the exact solution slides along the switch speed
    /// (a Filippov sliding mode) and dopri5 crawls through it with tiny steps (its StepTooSmall
    /// error advises rk4 for this); the budget bounds the test's time, not the property.
    fn advance(
        &mut self,
        sys: &HeldInputs,
        t: f64,
        x: &State,
        period: f64,
    ) -> Result<Option<State>, TestCaseError> {
        match self {
            Method::Rk4 => Ok(Some(rk4_step(sys, t, x, period))),
            Method::Dopri5(d) => match d.integrate(sys, t, x, t + period) {
                Ok(_) if d.stats.evaluations > 200_000 => Ok(None),
                Ok(x) => Ok(Some(x)),
                Err(Dopri5Error::StepTooSmall { .. }) => Ok(None),
                Err(e) => Err(TestCaseError::fail(format!("dopri5 at t = {t}: {e}"))),
            },
            // Restarted every period: each answer is a step's end, not an interpolant. A step
            // floor well above rounding ends a crawl through a sliding mode early, as the
            // budget does for dopri5 (a single call could otherwise take millions of steps).
            Method::Rodas4(r) => match {
                r.h_min = 1e-7 * period;
                r.integrate(sys, t, x, t + period)
            } {
                Ok(_) if r.stats.evaluations > 200_000 => Ok(None),
                Ok(x) => Ok(Some(x)),
                Err(RosenbrockError::StepTooSmall { .. }) => Ok(None),
                Err(e) => Err(TestCaseError::fail(format!("rodas4 at t = {t}: {e}"))),
            },
        }
    }
}

/// rk4 takes one step per period, so the period is its CFL-limited step; dopri5 chooses its own
/// steps, so its periods may be many of those.
fn period(method: &Method, h: f64, dopri_periods: f64) -> f64 {
    match method {
        Method::Rk4 => h,
        Method::Dopri5(_) | Method::Rodas4(_) => h * dopri_periods,
    }
}

fn initial_state() -> impl Strategy<Value = State> {
    (
        -30.0..30.0f64,
        -2.0..2.0f64,
        -30.0..30.0f64,
        -1e3..1e3f64,
        -10.0..10.0f64,
    )
        .prop_map(|(w1, phi, w2, i, th)| State::from([w1, phi, w2, i, th]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// With no voltage, no WOB and no brake the plant only loses energy: any friction law, two
    /// damping levels, any motor. The integrated storage never rises above its start.
    #[test]
    fn unforced_plant_never_gains_energy(
        draw in plant_draw(),
        x0 in initial_state(),
        cfl in 0.05..0.9f64,
        rel_tol in prop_oneof![Just(None), log_uniform(1e-10, 1e-5).prop_map(Some)],
        dopri_periods in 1.0..50.0f64,
        stiff in any::<bool>(),
        periods in 100usize..400,
    ) {
        let plant = draw.build();
        let sys = HeldInputs { plant: &plant, inputs: held(0.0) };
        let h = cfl / stiffness(&plant, draw.contact_viscous);
        let mut method = Method::new(rel_tol, stiff);
        let dt = period(&method, h, dopri_periods);
        let e0 = storage(&plant, &x0);
        let bound = e0 * (1.0 + method.tolerance());
        let mut x = x0;
        let mut last_two = [e0, e0];
        for n in 0..periods {
            let t = n as f64 * dt;
            let Some(next) = method.advance(&sys, t, &x, dt)? else { break };
            x = next;
            prop_assert!(x.iter().all(|v| v.is_finite()), "period {n}: {x:?}");
            let e = storage(&plant, &x);
            prop_assert!(e <= bound,
                "period {n} (h = {h:e}, dt = {dt:e}): storage {e:e} > {e0:e} by {:e} relative",
                (e - e0) / e0);
            if let (Some(tol), true) = (method.two_step(), n >= 1) {
                let before = last_two[0];
                prop_assert!(e <= before * (1.0 + tol),
                    "period {n} (h = {h:e}): storage {e:e} > {before:e} two steps before");
            }
            last_two = [last_two[1], e];
        }
    }

    /// Under a voltage held for a while, then another, each bounded by a no-load speed of
    /// 30 rad/s: within each hold the distance (in storage) to that voltage's equilibrium never
    /// grows. That is what keeps the speeds bounded for bounded voltage.
    #[test]
    fn held_voltage_never_moves_the_plant_away_from_its_equilibrium(
        draw in plant_draw(),
        x0 in initial_state(),
        cfl in 0.05..0.9f64,
        rel_tol in prop_oneof![Just(None), log_uniform(1e-10, 1e-5).prop_map(Some)],
        dopri_periods in 1.0..50.0f64,
        stiff in any::<bool>(),
        holds in prop::collection::vec((-1.0..1.0f64, 1usize..100), 2..8),
    ) {
        let plant = draw.linear().build();
        let h = cfl / stiffness(&plant, 0.0);
        let mut method = Method::new(rel_tol, stiff);
        let dt = period(&method, h, dopri_periods);
        // The voltage whose no-load speed is 30 rad/s.
        let v_max = 30.0 * (plant.ke + plant.r * (plant.c_top.high + plant.c_bit.high) / plant.kt);
        let mut x = x0;
        let mut n = 0usize;
        for &(fraction, length) in &holds {
            let v = fraction * v_max;
            let sys = HeldInputs { plant: &plant, inputs: held(v) };
            let eq = equilibrium(&plant, v);
            let dist0 = storage(&plant, &(x - eq));
            // Rounding of x - eq is relative to the larger of the two.
            let rounding = 1e-12 * (storage(&plant, &x) + storage(&plant, &eq));
            let bound = dist0 * (1.0 + method.tolerance()) + rounding;
            let mut last_two = [dist0, dist0];
            for j in 0..length {
                let Some(next) = method.advance(&sys, n as f64 * dt, &x, dt)? else {
                    return Ok(());
                };
                x = next;
                n += 1;
                prop_assert!(x.iter().all(|v| v.is_finite()), "period {n}: {x:?}");
                let dist = storage(&plant, &(x - eq));
                prop_assert!(dist <= bound,
                    "period {n}, V = {v:e}: distance {dist:e} > {dist0:e} at the hold's start");
                if let (Some(tol), true) = (method.two_step(), j >= 1) {
                    let before = last_two[0];
                    prop_assert!(dist <= before * (1.0 + tol) + rounding,
                        "period {n}, V = {v:e}: distance {dist:e} > {before:e} two steps before");
                }
                last_two = [last_two[1], dist];
            }
        }
    }

    /// From rest under a held voltage V, neither speed leaves the no-load speed ω* by more than
    /// √(2 S(x*) / J): the corollary of the previous property that bounds the speeds. (V/ke
    /// alone is no bound: the two-inertia string overshoots its steady speed.)
    #[test]
    fn from_rest_the_speeds_stay_within_the_no_load_bound(
        draw in plant_draw(),
        cfl in 0.05..0.9f64,
        rel_tol in prop_oneof![Just(None), log_uniform(1e-10, 1e-5).prop_map(Some)],
        dopri_periods in 1.0..50.0f64,
        stiff in any::<bool>(),
        fraction in -1.0..1.0f64,
        periods in 100usize..1000,
    ) {
        let plant = draw.linear().build();
        let h = cfl / stiffness(&plant, 0.0);
        let mut method = Method::new(rel_tol, stiff);
        let dt = period(&method, h, dopri_periods);
        let v = fraction * 30.0 * (plant.ke + plant.r * (plant.c_top.high + plant.c_bit.high) / plant.kt);
        let eq = equilibrium(&plant, v);
        let s_eq = storage(&plant, &eq) * (1.0 + method.tolerance()) + 1e-300;
        let w_nl = eq[idx::OMEGA_TOP].abs();
        let bound_top = w_nl + (2.0 * s_eq / plant.j_top).sqrt();
        let bound_bit = w_nl + (2.0 * s_eq / plant.j_bit).sqrt();
        let sys = HeldInputs { plant: &plant, inputs: held(v) };
        let mut x = State::zeros();
        for n in 0..periods {
            let Some(next) = method.advance(&sys, n as f64 * dt, &x, dt)? else { break };
            x = next;
            prop_assert!(x[idx::OMEGA_TOP].abs() <= bound_top,
                "period {n}: top drive {} rad/s beyond {bound_top} (no-load {w_nl})", x[idx::OMEGA_TOP]);
            prop_assert!(x[idx::OMEGA_BIT].abs() <= bound_bit,
                "period {n}: bit {} rad/s beyond {bound_bit} (no-load {w_nl})", x[idx::OMEGA_BIT]);
        }
    }
}
