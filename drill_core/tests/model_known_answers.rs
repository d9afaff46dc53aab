//! The model against answers known without it: linear natural frequency, steady-state twist,
//! energy balance, and RK4's and RODAS4's orders of convergence on the plant itself; the
//! plant's analytic Jacobian against differences of its right-hand side.

use drill_core::integrate::{rk4_step, Dopri5, OdeSystem, Rosenbrock, RODAS3, RODAS4};
use drill_core::model::{
    idx, DrillString, ForceProfile, FrictionLawKind, HeldInputs, Inputs, PlantParams, State,
};
use drill_core::nodes::Model;
use nalgebra::SVector;
use std::path::Path;

fn params(file: &str) -> PlantParams {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../params")
        .join(file);
    Model::load(Some(&path), &[], "-p").unwrap().plant_params()
}

fn unloaded(va: f64) -> Inputs {
    Inputs {
        drive_command: va,
        weight_on_bit: 0.0,
        friction_coefficient: 0.0,
        brake: ForceProfile::ZERO,
    }
}

/// Frequency of the free torsional vibration, from the interpolated zero crossings of the
/// twist after an initial wind-up, with damping removed and the motor open-circuited.
fn free_vibration_frequency(mut p: PlantParams) -> f64 {
    p.top_drive_damping_low = 0.0;
    p.top_drive_damping_high = 0.0;
    p.bit_damping_low = 0.0;
    p.bit_damping_high = 0.0;
    // A vanishing torque constant decouples the motor: it adds neither torque nor damping.
    p.motor_torque_constant = 1e-12;
    let plant = DrillString::new(&p);
    let f_expected = plant.natural_frequency_hz();
    let sys = HeldInputs {
        plant: &plant,
        inputs: unloaded(0.0),
    };
    let mut x = State::zeros();
    x[idx::TWIST] = 0.1;
    let h = 1.0 / (f_expected * 2000.0);
    let mut crossings = Vec::new();
    let mut t = 0.0;
    while crossings.len() < 21 {
        assert!(
            t < 100.0 / f_expected && x[idx::TWIST].is_finite(),
            "no oscillation: {x}"
        );
        let next = rk4_step(&sys, t, &x, h);
        if x[idx::TWIST] > 0.0 && next[idx::TWIST] <= 0.0 {
            let frac = x[idx::TWIST] / (x[idx::TWIST] - next[idx::TWIST]);
            crossings.push(t + frac * h);
        }
        x = next;
        t += h;
    }
    // 20 full periods between the first and the last downward crossing.
    20.0 / (crossings[20] - crossings[0])
}

/// The same with RODAS4, continued across output instants (its answers between its own steps
/// are interpolated), on the rig, whose armature circuit is the stiff part.
fn free_vibration_frequency_rodas4(mut p: PlantParams) -> f64 {
    p.top_drive_damping_low = 0.0;
    p.top_drive_damping_high = 0.0;
    p.bit_damping_low = 0.0;
    p.bit_damping_high = 0.0;
    p.motor_torque_constant = 1e-12;
    let plant = DrillString::new(&p);
    let f_expected = plant.natural_frequency_hz();
    let sys = HeldInputs {
        plant: &plant,
        inputs: unloaded(0.0),
    };
    let mut r = Rosenbrock::new(&RODAS4, 1e-10, 1e-12);
    let mut x = State::zeros();
    x[idx::TWIST] = 0.1;
    let h = 1.0 / (f_expected * 2000.0);
    let mut crossings = Vec::new();
    let mut n = 0;
    while crossings.len() < 21 {
        assert!(n < 200_000, "no oscillation: {x}");
        let (t, t1) = (n as f64 * h, (n + 1) as f64 * h);
        let next = r.advance(&sys, t, &x, t1, n > 0).unwrap();
        if x[idx::TWIST] > 0.0 && next[idx::TWIST] <= 0.0 {
            let frac = x[idx::TWIST] / (x[idx::TWIST] - next[idx::TWIST]);
            crossings.push(t + frac * h);
        }
        x = next;
        n += 1;
    }
    // Continuing, it took steps of its own, far fewer than the output instants.
    assert!(
        r.stats.accepted * 2 < n as u64,
        "{:?} for {n} outputs",
        r.stats
    );
    20.0 / (crossings[20] - crossings[0])
}

#[test]
fn rodas4_free_vibration_is_at_the_linear_natural_frequency() {
    let f = free_vibration_frequency_rodas4(params("lab_rig.yaml"));
    assert!((f - 22.17).abs() < 0.01, "lab: {f} Hz");
    let f = free_vibration_frequency_rodas4(params("field.yaml"));
    assert!((f - 0.5351).abs() < 1e-4, "field: {f} Hz");
}

#[test]
fn field_free_vibration_is_at_the_linear_natural_frequency() {
    let f = free_vibration_frequency(params("field.yaml"));
    assert!((f - 0.5351).abs() < 1e-4, "field: {f} Hz");
}

#[test]
fn lab_free_vibration_is_at_the_linear_natural_frequency() {
    let f = free_vibration_frequency(params("lab_rig.yaml"));
    assert!((f - 22.17).abs() < 0.01, "lab: {f} Hz");
}

/// Open loop with a small friction coefficient settles (no stick-slip); the twist must then
/// carry exactly the bit's damping and friction: φ = −(c2 ω + Tf(ω)) / k.
#[test]
fn steady_state_twist_balances_bit_damping_and_friction() {
    let p = params("field.yaml");
    let plant = DrillString::new(&p);
    let inputs = Inputs {
        drive_command: plant.steady_voltage_unloaded(6.0),
        weight_on_bit: p.bit_rock_weight_on_bit,
        friction_coefficient: 0.09,
        brake: ForceProfile::ZERO,
    };
    let sys = HeldInputs {
        plant: &plant,
        inputs,
    };
    // Loaded from rest, the bit would fall into the stick-slip limit cycle that coexists with
    // the steady state; start instead from unloaded steady rotation at 6 rad/s.
    let mut x0 = State::zeros();
    x0[idx::OMEGA_TOP] = 6.0;
    x0[idx::OMEGA_BIT] = 6.0;
    x0[idx::TWIST] = -p.bit_damping_low * 6.0 / p.string_stiffness;
    x0[idx::CURRENT] =
        (p.top_drive_damping_low + p.bit_damping_low) * 6.0 / p.motor_torque_constant;
    let mut d = Dopri5::new(1e-11, 1e-11);
    let x = d.integrate(&sys, 0.0, &x0, 300.0).unwrap();
    let mut r = Rosenbrock::new(&RODAS4, 1e-11, 1e-11);
    let xr = r.integrate(&sys, 0.0, &x0, 300.0).unwrap();
    assert!(
        (xr[idx::TWIST] - x[idx::TWIST]).abs() < 1e-9 * x[idx::TWIST].abs(),
        "rodas4 {xr} vs dopri5 {x}"
    );
    let w = x[idx::OMEGA_BIT];
    assert!((x[idx::OMEGA_TOP] - w).abs() < 1e-9, "not settled: {x}");
    let tf = plant.steady_string_torque(w, p.bit_rock_weight_on_bit, 0.09);
    let expected = -tf / p.string_stiffness;
    let rel = (x[idx::TWIST] - expected).abs() / expected.abs();
    assert!(
        rel < 1e-8,
        "twist {} vs {expected} (rel {rel})",
        x[idx::TWIST]
    );
    // And the load slowed the open-loop string below its unloaded 6 rad/s.
    assert!(w < 6.0 && w > 5.0, "w = {w}");
}

/// The plant augmented with two energy integrals: work put in and work dissipated.
struct Ledger<'a>(HeldInputs<'a>);

impl OdeSystem<7> for Ledger<'_> {
    fn rhs(&self, t: f64, y: &SVector<f64, 7>) -> SVector<f64, 7> {
        let x: State = y.fixed_rows::<5>(0).into();
        let dx = self.0.rhs(t, &x);
        let (p_in, p_out) = self.0.plant.power_balance(t, &x, &self.0.inputs);
        let mut dy = SVector::<f64, 7>::zeros();
        dy.fixed_rows_mut::<5>(0).copy_from(&dx);
        dy[5] = p_in;
        dy[6] = p_out;
        dy
    }
}

fn energy_residual(
    file: &str,
    tweak: impl Fn(&mut PlantParams),
    inputs: impl Fn(&DrillString) -> Inputs,
    duration: f64,
) -> f64 {
    let mut p = params(file);
    tweak(&mut p);
    let plant = DrillString::new(&p);
    let sys = Ledger(HeldInputs {
        plant: &plant,
        inputs: inputs(&plant),
    });
    let mut d = Dopri5::new(1e-12, 1e-12);
    let y = d
        .integrate(&sys, 0.0, &SVector::<f64, 7>::zeros(), duration)
        .unwrap();
    let x: State = y.fixed_rows::<5>(0).into();
    // Stored energy counted from the start (the imbalance's potential is not zero there).
    let stored = plant.stored_energy(&x) - plant.stored_energy(&State::zeros());
    (y[5] - y[6] - stored).abs() / y[5]
}

#[test]
fn energy_balances_through_stick_slip_on_the_field_string() {
    // Loaded from rest with mu = 0.4: violent stick-slip with backward turns.
    let rel = energy_residual(
        "field.yaml",
        |_| {},
        |pl| Inputs {
            drive_command: pl.steady_voltage_unloaded(6.0),
            weight_on_bit: 97347.0,
            friction_coefficient: 0.4,
            brake: ForceProfile::ZERO,
        },
        40.0,
    );
    assert!(rel < 1e-6, "relative energy residual {rel}");
}

/// The lab rig open loop at 100 rpm with the brake ramping from 0 to 1.5 N over 1-3 s.
fn brake_ramp_at_100_rpm(pl: &DrillString) -> Inputs {
    Inputs {
        drive_command: pl.steady_voltage_unloaded(10.472),
        weight_on_bit: 0.0,
        friction_coefficient: 0.0,
        brake: ForceProfile {
            t0: 1.0,
            t1: 3.0,
            from: 0.0,
            to: 1.5,
            relief: 0.0,
        },
    }
}

#[test]
fn energy_balances_with_the_brake_ramping_on_the_lab_rig() {
    // The adaptive integrator needs a smooth right-hand side to reach 1e-6; the Karnopp stick
    // band is a discontinuity, so the brake uses the smooth velocity-weakening law here (its
    // stick phase is tested in contact_laws.rs).
    let rel = energy_residual(
        "lab_rig.yaml",
        |p| p.brake_friction_law = FrictionLawKind::ThesisTob,
        brake_ramp_at_100_rpm,
        6.0,
    );
    assert!(rel < 1e-6, "relative energy residual {rel}");
}

/// Table 4.6's options: the pads' force follows the runout once per revolution, the imbalance
/// is a conservative torque, and the energy still balances with both on and the brake ramping.
#[test]
fn runout_and_imbalance_act_once_per_revolution_and_keep_the_energy_balance() {
    let mut p = params("lab_rig.yaml");
    p.brake_friction_law = FrictionLawKind::ThesisTob;
    p.brake_runout = 0.3;
    p.bit_imbalance_torque = 0.005;
    let plant = DrillString::new(&p);
    let u = Inputs {
        brake: ForceProfile {
            from: 1.0,
            to: 1.0,
            ..ForceProfile::ZERO
        },
        ..unloaded(0.0)
    };
    // Bit turning at 10 rad/s with no twist, at bit angle 0 and pi.
    let at = |theta: f64| {
        let mut x = State::zeros();
        x[idx::OMEGA_BIT] = 10.0;
        x[idx::THETA_TOP] = theta;
        x
    };
    let (b0, bpi) = (
        plant.outputs(0.0, &at(0.0), &u).brake_torque,
        plant
            .outputs(0.0, &at(std::f64::consts::PI), &u)
            .brake_torque,
    );
    assert!((b0 / bpi - 1.3 / 0.7).abs() < 1e-9, "{b0} / {bpi}");
    // At a quarter turn the force is nominal and the imbalance pulls back by its whole T.
    let q = at(std::f64::consts::FRAC_PI_2);
    let free = DrillString::new(&params("lab_rig.yaml"));
    let d = plant.derivatives(0.0, &q, &unloaded(0.0))[idx::OMEGA_BIT];
    let d_free = free.derivatives(0.0, &q, &unloaded(0.0))[idx::OMEGA_BIT];
    assert!(
        ((d_free - d) * p.bit_inertia - 0.005).abs() < 1e-12,
        "{d} vs {d_free}"
    );
    let rel = energy_residual(
        "lab_rig.yaml",
        |p| {
            p.brake_friction_law = FrictionLawKind::ThesisTob;
            p.brake_runout = 0.3;
            p.bit_imbalance_torque = 0.005;
        },
        brake_ramp_at_100_rpm,
        6.0,
    );
    assert!(rel < 1e-6, "relative energy residual {rel}");
}

/// RK4 on the plant (a smooth start-up, no contact) converges at fourth order.
#[test]
fn rk4_converges_at_fourth_order_on_the_plant() {
    let p = params("field.yaml");
    let plant = DrillString::new(&p);
    let sys = HeldInputs {
        plant: &plant,
        inputs: unloaded(plant.steady_voltage_unloaded(6.0)),
    };
    let t_end = 2.0;
    let reference = Dopri5::new(1e-13, 1e-13)
        .integrate(&sys, 0.0, &State::zeros(), t_end)
        .unwrap();
    let error = |n: usize| {
        let h = t_end / n as f64;
        let mut x = State::zeros();
        for i in 0..n {
            x = rk4_step(&sys, i as f64 * h, &x, h);
        }
        // Scale each state by its size in the reference so the current (kA) does not dominate.
        (0..4)
            .map(|k| ((x[k] - reference[k]) / reference[k].abs().max(1e-3)).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (e1, e2) = (error(200), error(400));
    let order = (e1 / e2).log2();
    assert!(
        (order - 4.0).abs() < 0.2,
        "observed order {order} ({e1:e}, {e2:e})"
    );
}

/// RODAS4 and RODAS3 on the plant (the field string's start-up, smooth) converge at their
/// orders, 4 and 3, with fixed steps.
#[test]
fn rosenbrock_methods_converge_at_their_order_on_the_plant() {
    let p = params("field.yaml");
    let plant = DrillString::new(&p);
    let sys = HeldInputs {
        plant: &plant,
        inputs: unloaded(plant.steady_voltage_unloaded(6.0)),
    };
    let t_end = 2.0;
    let reference = Dopri5::new(1e-13, 1e-13)
        .integrate(&sys, 0.0, &State::zeros(), t_end)
        .unwrap();
    for (tab, expected) in [(&RODAS4, 4.0), (&RODAS3, 3.0)] {
        let error = |n: usize| {
            let h = t_end / n as f64;
            let mut r = Rosenbrock::new(tab, 1e30, 1e30);
            r.h_max = h;
            r.set_step(h);
            let x = r.integrate(&sys, 0.0, &State::zeros(), t_end).unwrap();
            assert_eq!(r.stats.accepted, n as u64);
            (0..4)
                .map(|k| ((x[k] - reference[k]) / reference[k].abs().max(1e-3)).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (e1, e2) = (error(100), error(200));
        let order = (e1 / e2).log2();
        assert!(
            (order - expected).abs() < 0.3,
            "{}: observed order {order} ({e1:e}, {e2:e})",
            tab.name
        );
    }
}

/// The plants and states the Jacobian tests linearise at: both parameter sets with both stick
/// laws, the brake ramping, and the bit stuck, slipping, turning backwards and overspeeding.
const JACOBIAN_STATES: [(f64, f64, f64, f64); 4] = [
    (6.0, -0.4, 0.2, 800.0),
    (5.0, -0.4, 0.0, 600.0),
    (3.0, -1.5, -2.5, 1500.0),
    (9.0, 0.3, 12.0, 20.0),
];

fn jacobian_cases() -> Vec<(&'static str, &'static str, DrillString, Inputs)> {
    [
        ("field.yaml", "thesis_tob"),
        ("field.yaml", "karnopp"),
        ("lab_rig.yaml", "karnopp"),
        ("lab_rig.yaml", "thesis_tob"),
    ]
    .into_iter()
    .map(|(file, law)| {
        let mut p = params(file);
        let kind: FrictionLawKind = law.parse().expect("a law name");
        p.bit_rock_friction_law = kind;
        p.brake_friction_law = kind;
        let plant = DrillString::new(&p);
        let u = Inputs {
            drive_command: plant.steady_voltage_unloaded(6.0),
            weight_on_bit: 5e4,
            friction_coefficient: 0.3,
            brake: ForceProfile {
                t0: 0.0,
                t1: 2.0,
                from: 0.0,
                to: 2.0,
                relief: 0.0,
            },
        };
        (file, law, plant, u)
    })
    .collect()
}

/// The Rosenbrock steps invert `I - d J` in a fixed order that reads only the Jacobian's
/// structural non-zeros (`shifted_inverse` in model/plant.rs): every other entry must be 0 on
/// both sets, stuck and slipping, with the brake ramping. (The release-profile test run does not
/// execute that function's debug assertion, so the structure is held here.)
#[test]
fn the_jacobian_is_zero_outside_the_pattern_the_stiff_solve_reads() {
    use idx::{CURRENT as I, OMEGA_BIT as W2, OMEGA_TOP as W1, THETA_TOP as TH, TWIST as PHI};
    for (file, law, plant, u) in jacobian_cases() {
        for (w1, phi, w2, i) in JACOBIAN_STATES {
            let x = State::from([w1, phi, w2, i, 0.7]);
            let (_, jac, _) = plant.derivatives_jacobian(1.0, &x, &u);
            for r in 0..5 {
                for c in 0..5 {
                    let read = matches!(
                        (r, c),
                        (W1, W1 | PHI | I)
                            | (PHI, W1 | W2)
                            | (W2, PHI | W2)
                            | (I, W1 | I)
                            | (TH, W1)
                    );
                    assert!(
                        read || jac[(r, c)] == 0.0,
                        "{file} {law} at {x:?}: J[{r},{c}] = {}",
                        jac[(r, c)]
                    );
                }
            }
        }
    }
}

/// The Jacobian and ∂f/∂t the Rosenbrock steps use are the derivatives of the right-hand side:
/// central differences on both sets, stuck and slipping, with the brake ramping.
#[test]
fn analytic_jacobian_matches_differences_of_the_right_hand_side() {
    for (file, law, plant, u) in jacobian_cases() {
        for (w1, phi, w2, i) in JACOBIAN_STATES {
            let x = State::from([w1, phi, w2, i, 0.7]);
            let t = 1.0;
            let (f, jac, f_t) = plant.derivatives_jacobian(t, &x, &u);
            assert_eq!(f, plant.derivatives(t, &x, &u), "{file} {law}");
            for c in 0..5 {
                let d = 1e-6 * (1.0 + x[c].abs());
                let (mut up, mut dn) = (x, x);
                up[c] += d;
                dn[c] -= d;
                let col =
                    (plant.derivatives(t, &up, &u) - plant.derivatives(t, &dn, &u)) / (2.0 * d);
                for r in 0..5 {
                    let tol = 1e-5 * (1.0 + jac[(r, c)].abs());
                    assert!(
                        (jac[(r, c)] - col[r]).abs() < tol,
                        "{file} {law} at {x:?}: J[{r},{c}] = {} vs {}",
                        jac[(r, c)],
                        col[r]
                    );
                }
            }
            let d = 1e-6;
            let ft =
                (plant.derivatives(t + d, &x, &u) - plant.derivatives(t - d, &x, &u)) / (2.0 * d);
            assert!(
                (f_t - ft).norm() < 1e-5 * (1.0 + ft.norm()),
                "{file} {law}: {f_t} vs {ft}"
            );
        }
    }
}

#[test]
fn the_plants_shifted_inverse_inverts_d_minus_j_or_declines() {
    use drill_core::integrate::StiffSystem;
    use nalgebra::SMatrix;
    let mut given = 0;
    for (file, law, plant, u) in jacobian_cases() {
        let sys = HeldInputs {
            plant: &plant,
            inputs: u,
        };
        for (w1, phi, w2, i) in JACOBIAN_STATES {
            let x = State::from([w1, phi, w2, i, 0.7]);
            let (_, jac, _) = sys.linearize(1.0, &x);
            // 1/(hγ) for steps from 1 µs to 10 s, and the one d at which the bit's row
            // cancels exactly, where the shortcut must decline.
            let mut ds: Vec<f64> = (-1..=6).map(|e| 4.0 * 10f64.powi(e)).collect();
            ds.push(jac[(idx::OMEGA_BIT, idx::OMEGA_BIT)]);
            for d in ds {
                let g = SMatrix::<f64, 5, 5>::identity() * d - jac;
                let Some(inv) = sys.shifted_inverse(&jac, d) else {
                    continue;
                };
                given += 1;
                // Rounding bounds the residual by about eps·|G|·|G⁻¹| (entries of G reach
                // k/J1, 1e5 and more), whichever way the inverse was formed.
                let scale = g.abs().max() * inv.abs().max();
                let residual = (g * inv - SMatrix::<f64, 5, 5>::identity()).abs().max() / scale;
                assert!(
                    residual < 1e-14,
                    "{file} {law} at {x:?}, d {d}: |G G⁻¹ − I| / (|G| |G⁻¹|) = {residual:e}"
                );
                let dense = g.try_inverse().expect("G is regular here");
                let gap = (inv - dense).abs().max() / dense.abs().max();
                assert!(
                    gap < 1e-10,
                    "{file} {law}, d {d}: {gap:e} from the dense inverse"
                );
            }
            let d = jac[(idx::OMEGA_BIT, idx::OMEGA_BIT)];
            assert!(
                d == 0.0 || sys.shifted_inverse(&jac, d).is_none(),
                "{file} {law}: the shortcut divided by an exact cancellation"
            );
        }
    }
    // Declining is the exception: 4 cases x 4 states x 8 steps.
    assert!(given >= 120, "the shortcut answered only {given} of 128");
}
