//! The lumped n-element string (`Discretisation::Lumped`) against closed-form answers: one
//! element is the thesis's two-inertia string, N elements ring at the chain's own eigenfrequency,
//! which tends to the continuous string's c/(4L) as N grows; and on Well B it sticks and slips
//! as the finite volumes do, though not on the same cycle.
//!
//! `cargo test --release -p drill_core --test lumped -- --nocapture` prints what each measured.

use drill_core::model::distributed::{
    aarsnes_shor_well_b, BitBoundary, Discretisation, DistributedConfig, DistributedString,
    Section, TopBoundary,
};
use drill_core::model::{DrillString, PlantParams};
use std::f64::consts::PI;

/// 5 1/2 in drill pipe of the source (parameters_WellB.m lines 40-47).
fn pipe(length: f64) -> Section {
    Section::tube(length, 0.146529, 0.123024, 61e9, 7850.0)
}

fn lumped(sections: Vec<Section>, elements: usize) -> DistributedConfig {
    let mut cfg = DistributedConfig::bare(sections, elements, 0.99);
    cfg.discretisation = Discretisation::Lumped;
    cfg
}

/// (t, twist θ_bit − θ_top) after each period `dt` under the top boundary `top`.
fn twist_trace(
    s: &mut DistributedString,
    duration: f64,
    dt: f64,
    top: TopBoundary,
) -> Vec<(f64, f64)> {
    (0..(duration / dt).round() as usize)
        .map(|_| {
            s.step(top, BitBoundary::OffBottom, dt).unwrap();
            (s.time(), s.bit_angle() - s.top_angle())
        })
        .collect()
}

/// Times at which the trace crosses `level` upwards, linearly interpolated.
fn up_crossings(trace: &[(f64, f64)], level: f64) -> Vec<f64> {
    trace
        .windows(2)
        .filter(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect()
}

fn measured_period(trace: &[(f64, f64)], level: f64) -> f64 {
    let up = up_crossings(trace, level);
    assert!(up.len() >= 4, "too few periods: {up:?}");
    (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64
}

#[test]
fn one_element_is_the_two_inertia_string() {
    // The whole pipe's stiffness G·J/L between the top drive and its inertia ρ·J·L at the bit:
    // the thesis's two-DOF string with those values, without damping or friction.
    let length = 1000.0;
    let p = pipe(length);
    let (k, m, inertia) = (
        p.shear_modulus * p.polar_moment / length,
        p.density * p.polar_moment * length,
        2900.0,
    );
    let mut cfg = lumped(vec![p], 1);
    cfg.top_drive_inertia = inertia;
    let mut s = DistributedString::new(cfg).unwrap();
    let mut two_dof = PlantParams::default();
    (
        two_dof.top_drive_inertia,
        two_dof.bit_inertia,
        two_dof.string_stiffness,
    ) = (inertia, m, k);
    let wn = 2.0 * PI * DrillString::new(&two_dof).natural_frequency_hz();
    // From rest under a constant motor torque T the spring carries
    // T·m/(I + m)·(1 − cos ωn t).
    let (t_motor, dt) = (1000.0, 0.001);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        s.step(
            TopBoundary::MotorTorque(t_motor),
            BitBoundary::OffBottom,
            dt,
        )
        .unwrap();
        let expected = t_motor * m / (inertia + m) * (1.0 - (wn * s.time()).cos());
        worst = worst.max((s.top_torque() - expected).abs());
    }
    let amplitude = t_motor * m / (inertia + m);
    println!(
        "one element: fn {:.5} Hz (two-DOF string's formula); spring torque within {:.3e} N m of \
         the closed form over 20 s ({:.4} % of its amplitude {amplitude:.2} N m)",
        wn / (2.0 * PI),
        worst,
        100.0 * worst / amplitude
    );
    assert!(worst < 0.002 * amplitude, "{worst} N m");
}

/// [rad/s] the lowest eigenfrequency of N equal elements (inertia m at each lower end, spring k
/// above it) under a fixed top, and the same mode as symplectic Euler at sub-step h sees it.
fn chain_fundamental(c: f64, length: f64, n: usize, h: f64) -> (f64, f64) {
    let w = 2.0 * c * n as f64 / length * (PI / (4 * n + 2) as f64).sin();
    (w, 2.0 / h * (w * h / 2.0).asin())
}

#[test]
fn n_elements_ring_at_the_chain_frequency_and_tend_to_four_l_over_c() {
    let length = 2500.0;
    let c = pipe(length).wave_speed();
    let continuous = 2.0 * PI * c / (4.0 * length);
    let mut errors = Vec::new();
    for n in [1, 5, 25, 125] {
        let mut s = DistributedString::new(lumped(vec![pipe(length)], n)).unwrap();
        let dt = 0.001;
        let (_, h) = s.substeps_for(dt).unwrap();
        // A speed step at the top: the twist swings about its mean at the fundamental. Mode j
        // enters it with 1/ω_j² and an odd symmetry, so the crossings of the mean keep the
        // fundamental's period.
        let trace = twist_trace(&mut s, 40.0, dt, TopBoundary::Speed(1.0));
        let mean = trace.iter().map(|p| p.1).sum::<f64>() / trace.len() as f64;
        let w = 2.0 * PI / measured_period(&trace, mean);
        let (chain, discrete) = chain_fundamental(c, length, n, h);
        let err = w / continuous - 1.0;
        println!(
            "{n:>4} elements: {w:.6} rad/s; chain {chain:.6} (sub-step {h:.2e} s: {discrete:.6}); \
             c/(4L) {continuous:.6} ({:+.3} %)",
            100.0 * err
        );
        assert!(
            (w / discrete - 1.0).abs() < 2e-3,
            "{n} elements: {w} against {discrete}"
        );
        errors.push(err.abs());
    }
    // First order in the element length, since each element's inertia sits at one end: 5x
    // the elements cut the error about 5x.
    assert!(errors.windows(2).all(|e| e[1] < e[0] / 3.5), "{errors:?}");
    assert!(errors[3] < 0.005, "{errors:?}");
}

#[test]
fn on_well_b_the_lumped_string_sticks_and_slips_as_the_finite_volumes_do() {
    let mut stuck_shares = Vec::new();
    for d in [Discretisation::FiniteVolume, Discretisation::Lumped] {
        let mut cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
        cfg.discretisation = d;
        let mut s = DistributedString::new(cfg).unwrap();
        let (kp, ki, dt, target) = (38e3, 100e3, 0.01, 40.0 / 60.0 * 2.0 * PI);
        let (mut integral, mut sp) = (0.0, 0.0);
        let mut trace = Vec::new();
        let mut crept = 0;
        for _ in 0..6000 {
            // MAIN.m's filtered setpoint and PI (lines 103-108).
            sp += dt * (target - sp);
            let e = sp - s.top_drive_speed();
            integral += ki * e * dt;
            s.step(
                TopBoundary::MotorTorque(kp * e + integral),
                BitBoundary::OffBottom,
                dt,
            )
            .unwrap();
            let (held, omega) = (s.held_cells(), s.omega_profile());
            crept += held
                .iter()
                .zip(omega)
                .filter(|(h, w)| **h && **w != 0.0)
                .count();
            trace.push((s.time(), s.bit_speed()));
        }
        assert_eq!(crept, 0, "{d:?}: held elements must be exactly at rest");
        let late: Vec<_> = trace.iter().copied().filter(|&(t, _)| t >= 10.0).collect();
        let stuck = late.iter().filter(|&&(_, w)| w == 0.0).count() as f64 / late.len() as f64;
        // Slip onsets after a stick phase of at least 1 s: the undamped chain rings during a
        // slip, so the bit's crossings of the setpoint would count its high modes too.
        let mut onsets = Vec::new();
        let mut stuck_since = None;
        for &(t, w) in &late {
            match (w == 0.0, stuck_since) {
                (true, None) => stuck_since = Some(t),
                (false, Some(t0)) => {
                    if t - t0 >= 1.0 {
                        onsets.push(t);
                    }
                    stuck_since = None;
                }
                _ => {}
            }
        }
        assert!(onsets.len() >= 4, "{d:?}: {onsets:?}");
        let gaps: Vec<f64> = onsets.windows(2).map(|w| w[1] - w[0]).collect();
        println!(
            "{d:?}: slip onsets after a stick phase of >= 1 s at {onsets:.2?} (gaps {gaps:.2?} s), \
             bit stuck {:.1} % of 10..60 s",
            100.0 * stuck
        );
        assert!(
            onsets.len() >= 5,
            "{d:?}: a stick phase in every cycle: {onsets:?}"
        );
        stuck_shares.push(stuck);
    }
    // The same string sticks for about the same share of the time. Its cycle is not the same:
    // nothing damps the chain's high modes (the finite volumes' upwind fluxes do), and their
    // ringing during each slip moves the next break-off.
    assert!(
        (stuck_shares[1] - stuck_shares[0]).abs() < 0.1,
        "{stuck_shares:?}"
    );
}
