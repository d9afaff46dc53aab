//! Validation of the distributed string against closed-form answers, its own energy balance
//! and grid refinement, and the off-bottom stick-slip of the source's Well B.
//!
//! Each test prints what it measured (`cargo test --release -p drill_core --test distributed
//! -- --nocapture`); docs/distributed.md quotes those figures.

use drill_core::model::distributed::{
    aarsnes_shor_well_b, BitBoundary, CoulombBit, DistributedConfig, DistributedString, Section,
    SideForce, SlipLaw, SpeedLaw, Station, Survey, TopBoundary, TopDrivePi, WallFriction,
    WellBCase,
};
use std::f64::consts::PI;

/// 5 1/2 in drill pipe of the source (parameters_WellB.m lines 40-47).
fn pipe(length: f64) -> Section {
    Section::tube(length, 0.146529, 0.123024, 61e9, 7850.0)
}

fn build(cfg: DistributedConfig) -> DistributedString {
    DistributedString::new(cfg).expect("a valid configuration")
}

/// Runs `s` for `duration` at the top boundary `top(t)`, off bottom, in periods `dt`, and
/// returns (t, bit speed) after each period; the bit speed holds over the period's last
/// sub-step, so it is stamped with that sub-step's start.
fn run_bit_speed(
    s: &mut DistributedString,
    duration: f64,
    dt: f64,
    top: impl Fn(f64) -> TopBoundary,
) -> Vec<(f64, f64)> {
    let (_, h) = s.substeps_for(dt).unwrap();
    let steps = (duration / dt).round() as usize;
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = s.time();
        s.step(top(t), BitBoundary::OffBottom, dt).unwrap();
        out.push((s.time() - h, s.bit_speed()));
    }
    out
}

/// Times at which `v` crosses `level` upwards, linearly interpolated.
fn up_crossings(trace: &[(f64, f64)], level: f64) -> Vec<f64> {
    trace
        .windows(2)
        .filter(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect()
}

#[test]
fn first_arrival_of_a_top_step_is_at_l_over_c() {
    let length = 2000.0;
    let p = pipe(length);
    let c = (61e9f64 / 7850.0).sqrt();
    assert!((p.wave_speed() - c).abs() < 1e-9);
    // Courant 0.8 so that the front is smeared by the scheme, as it is in use; its half-height
    // point still travels at c.
    let mut s = build(DistributedConfig::bare(vec![p], 400, 0.8));
    let h = s.max_substep();
    let trace = run_bit_speed(&mut s, 1.2 * length / c, h, |_| TopBoundary::Speed(1.0));
    // A free end doubles the arriving speed: the bit goes 0 -> 2 rad/s; half height is 1.
    let arrival = up_crossings(&trace, 1.0)[0];
    let expected = length / c;
    let err = (arrival - expected) / expected;
    println!(
        "first arrival: {arrival:.5} s, L/c = {expected:.5} s ({:+.3} %), c = {c:.1} m/s",
        100.0 * err
    );
    assert!(err.abs() < 0.002, "{arrival} vs {expected}");
    // Nothing arrives early: before 0.9 L/c the bit has not moved by 1 % of the step.
    assert!(trace
        .iter()
        .filter(|(t, _)| *t < 0.9 * expected)
        .all(|(_, w)| w.abs() < 0.02));
}

#[test]
fn fixed_free_period_is_four_l_over_c() {
    let length = 1000.0;
    let mut s = build(DistributedConfig::bare(vec![pipe(length)], 200, 0.9));
    let trace = run_bit_speed(&mut s, 30.0, 0.001, |_| TopBoundary::Speed(1.0));
    // The bit swings between 0 and 2 rad/s about the top's 1 rad/s.
    let ups = up_crossings(&trace, 1.0);
    assert!(ups.len() >= 15, "{} crossings", ups.len());
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let expected = 4.0 * length / pipe(length).wave_speed();
    let err = (period - expected) / expected;
    println!(
        "fixed-free period: {period:.5} s over {} cycles, 4L/c = {expected:.5} s ({:+.3} %)",
        ups.len() - 1,
        100.0 * err
    );
    assert!(err.abs() < 0.002, "{period} vs {expected}");
}

/// Peak of the Hann-windowed spectrum of `x` (sampled at `dt`) between `f0` and `f1` Hz.
fn spectral_peak(x: &[f64], dt: f64, f0: f64, f1: f64, df: f64) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|k| {
            let hann = 0.5 - 0.5 * (2.0 * PI * k as f64 / (n - 1) as f64).cos();
            hann * (x[k] - mean)
        })
        .collect();
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in w.iter().enumerate() {
            let ph = 2.0 * PI * f * k as f64 * dt;
            re += v * ph.cos();
            im += v * ph.sin();
        }
        re * re + im * im
    };
    let mut best = (f0, 0.0);
    let mut f = f0;
    while f <= f1 {
        let p = power(f);
        if p > best.1 {
            best = (f, p);
        }
        f += df;
    }
    // Parabolic refinement around the best grid point.
    let (pm, p0, pp) = (power(best.0 - df), best.1, power(best.0 + df));
    best.0 + 0.5 * df * (pm - pp) / (pm - 2.0 * p0 + pp)
}

/// [Hz] the lowest natural frequency of pipe `p` over collars `c`, top fixed, bit free.
///
/// The mode is sin(k_p x) in the pipe and cos(k_c (L − x)) in the collars; continuity of angle
/// and torque at the joint gives ζp·cos(Ω Tp)·cos(Ω Tc) − ζc·sin(Ω Tp)·sin(Ω Tc) = 0 with T
/// the travel times, solved here by bisection below Ω Tp = π/2.
fn fixed_free_fundamental(p: &Section, c: &Section) -> f64 {
    let (tp, tc) = (p.travel_time(), c.travel_time());
    let (zp, zc) = (p.impedance(), c.impedance());
    let g = |w: f64| zp * (w * tp).cos() * (w * tc).cos() - zc * (w * tp).sin() * (w * tc).sin();
    let (mut lo, mut hi) = (1e-9, PI / (2.0 * tp));
    assert!(g(lo) > 0.0 && g(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi) / (2.0 * PI)
}

#[test]
fn pipe_and_collar_fundamental_matches_the_frequency_equation() {
    // Well B's string without friction or damping: pipe on top, collars below.
    let mut cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    cfg.wall_friction = WallFriction::NONE;
    cfg.damping_rate = 0.0;
    let (p, c) = (cfg.sections[0], cfg.sections[1]);
    let (tp, tc) = (p.travel_time(), c.travel_time());
    let (zp, zc) = (p.impedance(), c.impedance());
    let f_root = fixed_free_fundamental(&p, &c);
    let mut s = build(cfg);
    let dt = 0.005;
    let trace = run_bit_speed(&mut s, 120.0, dt, |_| TopBoundary::Speed(1.0));
    let x: Vec<f64> = trace.iter().map(|p| p.1).collect();
    let f_sim = spectral_peak(&x, dt, 0.05, 1.0, 1e-3);
    let err = (f_sim - f_root) / f_root;
    let f_uniform = 1.0 / (4.0 * (tp + tc));
    println!(
        "pipe+collar fundamental: {f_sim:.5} Hz, frequency equation {f_root:.5} Hz ({:+.3} %); \
         a uniform string of the same travel time would give {f_uniform:.5} Hz; ζc/ζp = {:.3}",
        100.0 * err,
        zc / zp
    );
    assert!(err.abs() < 0.005, "{f_sim} vs {f_root}");
    // The collars' inertia is what lowers it; the test would not tell them apart otherwise.
    assert!(f_root < 0.9 * f_uniform);
}

#[test]
fn the_two_inertia_equivalent_rings_at_the_strings_fundamental() {
    // What the controllers and the observer are built on for a distributed string: with the
    // top held, √(k/J_bit) of the equivalent against the pipe-and-collar frequency equation.
    let cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    let (k, j_bit) = cfg.two_dof_equivalent();
    let f_equivalent = (k / j_bit).sqrt() / (2.0 * PI);
    let f_root = fixed_free_fundamental(&cfg.sections[0], &cfg.sections[1]);
    let (p, c) = (cfg.sections[0], cfg.sections[1]);
    let k_series = 1.0
        / (p.length / (p.shear_modulus * p.polar_moment)
            + c.length / (c.shear_modulus * c.polar_moment));
    println!(
        "two-inertia equivalent of Well B: k {k:.2} N m/rad, J_bit {j_bit:.1} kg m^2, {f_equivalent:.5} Hz \
         with the top held, against {f_root:.5} Hz ({:+.2} %)",
        100.0 * (f_equivalent / f_root - 1.0)
    );
    assert!((k - k_series).abs() < 1e-9 * k);
    // Rayleigh's quotient bounds the fundamental from above; with a stiff BHA it is close.
    let err = f_equivalent / f_root - 1.0;
    assert!(err > 0.0 && err < 0.02, "{f_equivalent} vs {f_root}");
    // A uniform string: one third of its inertia at the bit, Rayleigh's classic result.
    let uniform = DistributedConfig::bare(vec![pipe(1000.0)], 10, 0.9);
    let (_, j) = uniform.two_dof_equivalent();
    let whole = pipe(1000.0).density * pipe(1000.0).polar_moment * 1000.0;
    assert!((j / whole - 1.0 / 3.0).abs() < 1e-12, "{j} vs {whole}/3");
}

/// [Hz] the lowest natural frequency of any stack of sections, top fixed, bit free, by
/// transfer matrices: across a uniform section of length l, with k = Ω/c and ζ its impedance,
/// the angle and transmitted torque amplitudes go to θ·cos kl − T·sin kl/(ζΩ) and
/// ζΩ·θ·sin kl + T·cos kl. From (θ, T) = (0, 1) at the top, the root is where T vanishes at the
/// bit, found by scanning up from zero and bisecting the first sign change.
fn fixed_free_fundamental_of(sections: &[Section]) -> f64 {
    let torque_at_bit = |w: f64| {
        let (mut th, mut t) = (0.0, 1.0);
        for s in sections {
            let (kl, zw) = (w * s.travel_time(), s.impedance() * w);
            (th, t) = (
                th * kl.cos() - t * kl.sin() / zw,
                zw * th * kl.sin() + t * kl.cos(),
            );
        }
        t
    };
    let (mut lo, mut w) = (1e-6, 1e-6);
    while torque_at_bit(w) > 0.0 {
        lo = w;
        w += 1e-3;
    }
    let mut hi = w;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if torque_at_bit(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi) / (2.0 * PI)
}

#[test]
fn a_bha_of_four_components_rings_at_its_transfer_matrix_frequency() {
    // Well B's bottom-hole assembly as its four listed components (parameters_WellB.m lines
    // 30-32, 259 m) under 2241 m of pipe: four impedance changes, up and down.
    let (g_c, rho) = (67e9, 7850.0);
    let bha = [
        (48.700, 0.150473, 0.096207),
        (114.800, 0.187322, 0.098912),
        (56.700, 0.209550, 0.071438),
        (38.880, 0.247280, 0.123391),
    ];
    let mut sections = vec![pipe(2500.0 - bha.iter().map(|b| b.0).sum::<f64>())];
    sections.extend(
        bha.iter()
            .map(|&(l, od, id)| Section::tube(l, od, id, g_c, rho)),
    );
    // The two-section equation and the transfer matrices agree where both apply.
    let two = [sections[0], Section::tube(230.0, 0.2, 0.09, g_c, rho)];
    assert!(
        (fixed_free_fundamental_of(&two) - fixed_free_fundamental(&two[0], &two[1])).abs() < 1e-9
    );
    let f_root = fixed_free_fundamental_of(&sections);
    let mut s = build(DistributedConfig::bare(sections.clone(), 1000, 0.99));
    let dt = 0.005;
    let trace = run_bit_speed(&mut s, 120.0, dt, |_| TopBoundary::Speed(1.0));
    let x: Vec<f64> = trace.iter().map(|p| p.1).collect();
    let f_sim = spectral_peak(&x, dt, 0.05, 1.0, 1e-3);
    let err = (f_sim - f_root) / f_root;
    println!(
        "pipe + 4-component BHA: {f_sim:.5} Hz, transfer matrices {f_root:.5} Hz ({:+.3} %); cells per section {:?}",
        100.0 * err,
        s.section_cells()
    );
    assert!(err.abs() < 0.005, "{f_sim} vs {f_root}");
}

/// A horizontal pipe with Coulomb wall friction at one level (static = kinetic).
fn horizontal_with_friction(length: f64, cells: usize, mu: f64) -> DistributedConfig {
    let mut cfg = DistributedConfig::bare(vec![pipe(length)], cells, 0.9);
    cfg.survey = Survey::constant(PI / 2.0).unwrap();
    cfg.wall_friction = WallFriction {
        static_coefficient: mu,
        kinetic_ratio: 1.0,
        slip_law: SlipLaw::Coulomb,
        stick_band: 0.0,
    };
    cfg
}

#[test]
fn static_twist_under_uniform_friction_is_quadratic() {
    // Uniform friction f per metre on a horizontal pipe, free bit. Turning steadily at ω0, the
    // string's twist is static: τ(x) = f'·(L − x) with f' = f + k_t·ρ·J·ω0, and the twist
    // between x and the bit, ∫ τ/GJ, is f'·(L − x)²/(2GJ), quadratic; f'·L²/(2GJ) in all.
    // The same profile at the static level is what the top must wind in before the bit first
    // moves (the paper's eqs. 26-29), which a slow start-up measures too.
    let length = 1000.0;
    let mut cfg = horizontal_with_friction(length, 200, 0.3);
    // Damping only so the start-up's waves die out (Coulomb friction at one level does not
    // damp them); its share of the gradient at ω0 is 0.05 %.
    cfg.damping_rate = 0.5;
    let p = cfg.sections[0];
    let gj = p.shear_modulus * p.polar_moment;
    let mut s = build(cfg);
    let dx = length / 200.0;
    let w0 = 0.05;
    let f = s.static_limits()[0] / dx;
    let f_steady = f + 0.5 * p.density * p.polar_moment * w0;
    // A 2 s ramp keeps the start from launching a wave larger than the friction it meets.
    let top = |t: f64| TopBoundary::Speed(w0 * (t / 2.0).min(1.0));
    let static_angle = f * length * length / (2.0 * gj);
    let mut breakaway = None;
    while s.time() < 100.0 {
        s.step(top(s.time()), BitBoundary::OffBottom, 0.001)
            .unwrap();
        if breakaway.is_none() && s.bit_speed() > 0.0 {
            breakaway = Some(s.top_angle());
        }
    }
    let breakaway = breakaway.expect("the bit never moved");
    let twist = s.top_angle() - s.bit_angle();
    let steady_angle = f_steady * length * length / (2.0 * gj);
    let tau = s.torque_profile();
    let depth = s.depths();
    let scale = f_steady * length;
    let torque_err = tau
        .iter()
        .zip(depth)
        .map(|(t, x)| (t - f_steady * (length - x)).abs() / scale)
        .fold(0.0, f64::max);
    // Twist from the bit up, ∫ τ/GJ by cells, against the quadratic at every cell centre.
    let mut acc = 0.0;
    let mut twist_err: f64 = 0.0;
    for i in (0..tau.len()).rev() {
        acc += 0.5 * tau[i] / gj * dx;
        let exact = f_steady * (length - depth[i]).powi(2) / (2.0 * gj);
        twist_err = twist_err.max((acc - exact).abs() / steady_angle);
        acc += 0.5 * tau[i] / gj * dx;
    }
    let err = |a: f64, b: f64| 100.0 * (a - b) / b;
    println!(
        "static twist, turning at {w0} rad/s: top-to-bit twist {twist:.4} rad vs f'L²/2GJ = {steady_angle:.4} rad ({:+.3} %); torque profile within {:.3} % of f'(L−x); twist profile within {:.3} % of f'(L−x)²/2GJ; start-up: bit first moved with the top turned {breakaway:.4} rad vs fL²/2GJ = {static_angle:.4} rad ({:+.2} %)",
        err(twist, steady_angle),
        100.0 * torque_err,
        100.0 * twist_err,
        err(breakaway, static_angle)
    );
    assert!((twist - steady_angle).abs() / steady_angle < 0.005);
    assert!(torque_err < 0.005, "{torque_err}");
    assert!(twist_err < 0.005, "{twist_err}");
    // The start-up's waves can free the bit a little before the full static profile is
    // wound in (the paper's remark in §4.2), never after.
    assert!(breakaway < 1.005 * static_angle && breakaway > 0.85 * static_angle);
}

#[test]
fn soft_string_normal_force_in_a_constant_build() {
    // A string hanging in a hole that builds at a constant rate κ from vertical at the top:
    // θ = κs, tension T(s) = T_b + (w/κ)(sin κL − sin κs), so the normal force per metre
    // |w sin θ − T κ| is |2w sin κs − w sin κL − κ T_b|, for T_b = 0 (off bottom) and
    // T_b = −50 kN (on bottom, the compression pressing the string to the low side).
    let length = 1000.0;
    let kappa = (60f64).to_radians() / length;
    for bit_axial_force in [0.0, -50e3] {
        let mut cfg = DistributedConfig::bare(vec![pipe(length)], 400, 0.9);
        cfg.survey = Survey::new(vec![
            Station {
                md: 0.0,
                inclination: 0.0,
            },
            Station {
                md: length,
                inclination: kappa * length,
            },
        ])
        .unwrap();
        cfg.fluid_density = 1200.0;
        cfg.side_force = SideForce::SoftString { bit_axial_force };
        cfg.wall_friction = WallFriction {
            static_coefficient: 0.3,
            kinetic_ratio: 0.65,
            slip_law: SlipLaw::Coulomb,
            stick_band: 0.0,
        };
        let p = cfg.sections[0];
        let w = (7850.0 - 1200.0) * p.area * 9.81;
        let s = build(cfg);
        let dx = length / 400.0;
        let worst = s
            .static_limits()
            .iter()
            .zip(s.depths())
            .map(|(lim, &x)| {
                let n = lim / (0.3 * p.contact_radius * dx);
                let exact = (2.0 * w * (kappa * x).sin()
                    - w * (kappa * length).sin()
                    - kappa * bit_axial_force)
                    .abs();
                (n - exact).abs() / w
            })
            .fold(0.0, f64::max);
        println!(
            "soft string, build {:.2}°/30 m, bit axial force {bit_axial_force} N: normal force within {worst:.1e} w of the closed form",
            kappa.to_degrees() * 30.0
        );
        assert!(worst < 1e-5, "{worst}");
    }
    // What the curvature term would do to Well B (whose fixture, like the source, uses gravity
    // alone): the static break-off torque, Σ of the cells' static limits.
    let mut cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    let gravity: f64 = build(cfg.clone()).static_limits().iter().sum();
    cfg.side_force = SideForce::SoftString {
        bit_axial_force: 0.0,
    };
    let soft: f64 = build(cfg).static_limits().iter().sum();
    println!(
        "Well B break-off torque ∫F_c: gravity alone {:.2} kN m, soft string off bottom {:.2} kN m",
        gravity / 1e3,
        soft / 1e3
    );
    assert!(soft != gravity);
}

#[test]
fn sticking_cells_do_not_creep() {
    // Twist the top of a horizontal pipe by half a radian and stop: the torque reaches only
    // the upper part; the rest never moves, and once everything has stuck the stored torque
    // stays exactly as it is.
    let length = 1000.0;
    let mut cfg = horizontal_with_friction(length, 200, 0.3);
    cfg.wall_friction.kinetic_ratio = 0.65;
    let mut s = build(cfg);
    let top = |t: f64| TopBoundary::Speed(if t < 1.0 { 0.5 } else { 0.0 });
    // Stored twist 0.5 rad at the static limit reaches sqrt(2·GJ·0.5/f) ≈ 400 m.
    let deep = s.depths().iter().position(|&x| x > 700.0).unwrap();
    while s.time() < 15.0 {
        s.step(top(s.time()), BitBoundary::OffBottom, 0.001)
            .unwrap();
        assert!(
            s.omega_profile()[deep..].iter().all(|&w| w == 0.0),
            "a deep cell moved at t = {}",
            s.time()
        );
    }
    assert!(s.omega_profile().iter().all(|&w| w == 0.0), "not settled");
    assert!(s.held_cells().iter().all(|&h| h));
    let stored = s.torque_profile().to_vec();
    let reach = stored.iter().rposition(|&t| t != 0.0).unwrap();
    let top_torque = stored[0];
    while s.time() < 45.0 {
        s.step(top(s.time()), BitBoundary::OffBottom, 0.01).unwrap();
        assert!(s.omega_profile().iter().all(|&w| w == 0.0));
    }
    assert_eq!(s.torque_profile(), &stored[..]);
    println!(
        "no creep: after 30 s held, all {} cells at exactly 0 rad/s and the stored torque \
         ({top_torque:.0} N m at the top, reaching {:.0} m) unchanged to the bit",
        stored.len(),
        s.depths()[reach]
    );
    assert!(top_torque > 0.0);
}

#[test]
fn energy_balance_closes_and_numerical_dissipation_is_measured() {
    // (a) No friction, no damping: whatever the stored energy misses of the work done is the
    // scheme's own dissipation. It must be positive (the scheme never creates energy) and
    // small; at Courant 1 in a uniform string it is nil.
    for (courant, sections, bound) in [
        (1.0, vec![pipe(1000.0)], 1e-9),
        (0.9, vec![pipe(1000.0)], 0.01),
        (
            0.99,
            aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5)
                .unwrap()
                .sections,
            0.01,
        ),
    ] {
        let mut s = build(DistributedConfig::bare(sections, 500, courant));
        let pattern = |t: f64| TopBoundary::Speed(1.0 - (0.7 * t).cos());
        // At Courant 1 one sub-step per call, so that the sub-step is the CFL limit itself
        // (a 10 ms period split into whole sub-steps would fall just under it).
        let period = if courant == 1.0 {
            s.max_substep()
        } else {
            0.01
        };
        let mut t = 0.0;
        while t < 20.0 {
            s.step(pattern(t), BitBoundary::OffBottom, period).unwrap();
            t = s.time();
        }
        let e = s.energy();
        let stored = e.string_kinetic + e.string_potential;
        let numerical = e.work_into_string - e.work_at_bit - stored;
        let frac = numerical / e.work_into_string;
        println!(
            "energy, no friction/damping, Courant {courant}, {} sections: work in {:.1} J, stored {:.1} J, \
             numerical dissipation {:.3e} of the work",
            s.section_cells().len(),
            e.work_into_string,
            stored,
            frac
        );
        assert!(
            numerical > -1e-9 * e.work_into_string,
            "energy created: {numerical}"
        );
        assert!(frac < bound, "{frac}");
    }

    // (b) Well B at MAIN.m's settings, with wall friction, damping and the PI-driven top
    // drive: motor work = Δstored + friction + damping + numerical dissipation.
    let case = WellBCase::MAIN;
    let mut s = build(aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap());
    let mut pi = TopDrivePi::aarsnes_shor();
    while s.time() < 30.0 {
        let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
        s.step(
            TopBoundary::MotorTorque(tm),
            BitBoundary::OffBottom,
            case.dt,
        )
        .unwrap();
    }
    let e = s.energy();
    let stored = e.string_kinetic + e.string_potential + e.top_drive_kinetic;
    let residual = e.work_by_motor - stored - e.wall_friction - e.damping - e.work_at_bit;
    let frac = residual / e.work_by_motor;
    println!(
        "energy, Well B 30 s: motor {:.3e} J = stored {:.3e} + wall friction {:.3e} + damping {:.3e} \
         + residual {:.3e} ({:.3} % of the motor's work)",
        e.work_by_motor, stored, e.wall_friction, e.damping, residual, 100.0 * frac
    );
    assert!(frac.abs() < 0.03, "{frac}");
}

/// Well B at MAIN.m's settings with `cells`, run for `duration`: (t, bit speed, top torque)
/// each 10 ms.
fn well_b_run(cells: usize, duration: f64) -> Vec<(f64, f64, f64)> {
    let case = WellBCase::MAIN;
    let mut cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    cfg.cells = cells;
    let mut s = build(cfg);
    let mut pi = TopDrivePi::aarsnes_shor();
    let mut out = Vec::new();
    while s.time() < duration - 1e-9 {
        let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
        s.step(
            TopBoundary::MotorTorque(tm),
            BitBoundary::OffBottom,
            case.dt,
        )
        .unwrap();
        out.push((s.time(), s.bit_speed(), s.top_torque()));
    }
    out
}

/// Stick phases: (start, end) of each run of exactly zero bit speed.
fn stick_phases(trace: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let mut phases = Vec::new();
    let mut start = None;
    for &(t, w, _) in trace {
        match (start, w == 0.0) {
            (None, true) => start = Some(t),
            (Some(t0), false) => {
                phases.push((t0, t));
                start = None;
            }
            _ => {}
        }
    }
    phases
}

/// The paper's estimate of the stick-slip period (its eqs. 31-35, 40): the build-up time, the
/// twist the top must wind in to go from the low to the high torque profile, 2·(1 − f_rat)·
/// ∫ τ̄/GJ, over the top-drive speed, plus the string's fundamental period.
fn paper_period_estimate(cfg: &DistributedConfig, f_rat: f64, omega_td: f64) -> (f64, f64) {
    let s = build(cfg.clone());
    // τ̄ at each cell from the static limits below it; dx/GJ per cell from its section.
    let limits = s.static_limits();
    let mut compliance = Vec::new();
    for (sec, &k) in cfg.sections.iter().zip(s.section_cells()) {
        let dx = sec.length / k as f64;
        compliance.extend(std::iter::repeat_n(
            dx / (sec.shear_modulus * sec.polar_moment),
            k,
        ));
    }
    let mut below = 0.0;
    let mut twist = 0.0;
    for i in (0..limits.len()).rev() {
        let tau_bar = below + 0.5 * limits[i];
        twist += tau_bar * compliance[i];
        below += limits[i];
    }
    let t_bu = 2.0 * (1.0 - f_rat) * twist / omega_td;
    (t_bu, below)
}

/// Onsets of the slip phases after the start-up (10 s): the bit's speed crossing the
/// setpoint upwards. (A breakaway is not a clean marker: the bit first creeps out below the
/// 1.5 rad/s threshold and is caught again for tens of ms, several times, before it slips.)
fn slip_onsets(trace: &[(f64, f64, f64)]) -> Vec<f64> {
    let pairs: Vec<(f64, f64)> = trace.iter().map(|p| (p.0, p.1)).collect();
    up_crossings(&pairs, WellBCase::MAIN.setpoint)
        .into_iter()
        .filter(|&t| t > 10.0)
        .collect()
}

fn mean_period(onsets: &[f64]) -> f64 {
    (onsets[onsets.len() - 1] - onsets[0]) / (onsets.len() - 1) as f64
}

#[test]
fn well_b_off_bottom_sticks_and_slips() {
    let trace = well_b_run(1000, WellBCase::MAIN.duration);
    let onsets = slip_onsets(&trace);
    assert!(onsets.len() >= 4, "slip onsets after 10 s: {onsets:?}");
    let periods: Vec<f64> = onsets.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = mean_period(&onsets);
    // Every cycle has a stick phase: the bit at exactly zero speed for a second or more.
    let sticks: Vec<(f64, f64)> = stick_phases(&trace)
        .into_iter()
        .filter(|p| p.1 - p.0 >= 1.0)
        .collect();
    for w in onsets.windows(2) {
        assert!(
            sticks.iter().any(|p| p.0 > w[0] && p.1 < w[1]),
            "no stick phase between {} and {} s",
            w[0],
            w[1]
        );
    }
    // Surface torque over the cycles: its peak before each slip (break-off) and its minimum.
    let window = |t0: f64, t1: f64| trace.iter().filter(move |p| p.0 > t0 && p.0 <= t1);
    let break_off: Vec<f64> = onsets
        .iter()
        .map(|&t| window(t - 3.0, t).map(|p| p.2).fold(0.0, f64::max))
        .collect();
    let low = window(onsets[0], onsets[onsets.len() - 1])
        .map(|p| p.2)
        .fold(f64::INFINITY, f64::min);
    let peak_bit = trace.iter().map(|p| p.1).fold(0.0, f64::max);
    let round = |v: &[f64], k: f64| v.iter().map(|x| (x * k).round() / k).collect::<Vec<_>>();
    println!(
        "Well B off bottom, 40 rpm: slip onsets at {:?} s, period {mean:.3} s (each {:?}); \
         {} stick phases of 1 s or more; bit peaks at {peak_bit:.2} rad/s; surface torque before each slip {:?} kN m, \
         lowest {:.2} kN m",
        round(&onsets, 100.0),
        round(&periods, 100.0),
        sticks.len(),
        round(&break_off.iter().map(|t| t / 1e3).collect::<Vec<_>>(), 10.0),
        low / 1e3
    );
    // The paper's estimates, for comparison only (nothing is fitted to them): break-off
    // torque ∫F_c (eq. 27), the lowest torque ∫F_c·(1 − 2(1 − f_rat)) (eq. 30), the period
    // t_bu + t_fp (eq. 40).
    let cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    let (t_bu, tau_break) = paper_period_estimate(&cfg, 0.65, WellBCase::MAIN.setpoint);
    let t_fp = 1.0 / fixed_free_fundamental(&cfg.sections[0], &cfg.sections[1]);
    println!(
        "paper's estimates: period = build-up {t_bu:.2} s + fundamental period {t_fp:.2} s = {:.2} s; \
         break-off torque ∫F_c = {:.2} kN m; lowest torque {:.2} kN m",
        t_bu + t_fp,
        tau_break / 1e3,
        tau_break * (1.0 - 2.0 * (1.0 - 0.65)) / 1e3
    );
    // Stick-slip: the bit stops for seconds, then overshoots the setpoint, again and again,
    // at a steady period.
    assert!(peak_bit > 1.5 * WellBCase::MAIN.setpoint);
    let spread = periods.iter().fold(0.0f64, |m, p| m.max((p - mean).abs()));
    assert!(spread < 0.1 * mean, "periods {periods:?}");
}

#[test]
fn grid_convergence_from_n_to_2n() {
    // Well B's start-up: time of the first breakaway of the bit and the surface torque it
    // takes, at 500, 1000 and 2000 cells.
    let summary = |cells: usize| {
        let trace = well_b_run(cells, 25.0);
        let first_break = stick_phases(&trace)[0].1;
        let peak = trace
            .iter()
            .filter(|p| p.0 <= first_break)
            .map(|p| p.2)
            .fold(0.0, f64::max);
        (first_break, peak)
    };
    let r: Vec<(usize, (f64, f64))> = [500, 1000, 2000].iter().map(|&n| (n, summary(n))).collect();
    for w in r.windows(2) {
        let ((n1, (t1, p1)), (n2, (t2, p2))) = (w[0], w[1]);
        let dt = (t2 - t1).abs() / t2;
        let dp = (p2 - p1).abs() / p2;
        println!(
            "convergence {n1} -> {n2} cells: first breakaway {t1:.3} -> {t2:.3} s ({:.3} %), \
             break-off surface torque {:.2} -> {:.2} kN m ({:.3} %)",
            100.0 * dt,
            p1 / 1e3,
            p2 / 1e3,
            100.0 * dp
        );
        if n1 >= 1000 {
            assert!(dt < 0.01, "{n1}->{n2}: breakaway {dt}");
            assert!(dp < 0.01, "{n1}->{n2}: torque {dp}");
        }
    }
    // The stick-slip period over a minute at MAIN.m's settings.
    let periods: Vec<(usize, f64)> = [500, 1000, 2000]
        .iter()
        .map(|&n| (n, mean_period(&slip_onsets(&well_b_run(n, 60.0)))))
        .collect();
    for w in periods.windows(2) {
        let ((n1, p1), (n2, p2)) = (w[0], w[1]);
        let d = (p2 - p1).abs() / p2;
        println!(
            "convergence {n1} -> {n2} cells: stick-slip period {p1:.3} -> {p2:.3} s ({:.3} %)",
            100.0 * d
        );
        if n1 >= 1000 {
            assert!(d < 0.01, "{n1}->{n2}: period {d}");
        }
    }
    // Frictionless step response of the same string: bit speed over 10 s, RMS difference.
    let bit_trace = |cells: usize| {
        let mut cfg = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
        cfg.wall_friction = WallFriction::NONE;
        cfg.cells = cells;
        let mut s = build(cfg);
        run_bit_speed(&mut s, 10.0, 0.01, |t| {
            TopBoundary::Speed((t / 0.5).min(1.0))
        })
    };
    let (a, b) = (bit_trace(1000), bit_trace(2000));
    let rms = (a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.1 - y.1).powi(2))
        .sum::<f64>()
        / a.len() as f64)
        .sqrt();
    println!("convergence 1000 -> 2000 cells, frictionless bit speed: RMS difference {rms:.4} rad/s (step 1 rad/s)");
    assert!(rms < 0.05, "{rms}");
}

#[test]
fn an_on_bottom_bit_law_given_as_a_closure_is_met_at_every_period() {
    // The thesis's velocity-weakening torque on bit (eqs. 3.6-3.7) as a closure of bit speed,
    // 4 kN m peak at 1 rad/s: far steeper near rest (8 kN m s/rad) than the collars' impedance,
    // which an explicit evaluation at the bit would not survive.
    let (peak, k) = (4000.0, 1.0);
    let tob = |w: f64| peak * 2.0 * k * w / (w * w + k * k);
    let mut law = SpeedLaw(tob);
    let mut s = build(aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap());
    let mut pi = TopDrivePi::aarsnes_shor();
    let case = WellBCase::MAIN;
    let mut worst: f64 = 0.0;
    let mut peak_bit: f64 = 0.0;
    let (mut periods, mut held) = (0, 0);
    while s.time() < 40.0 {
        let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
        s.step(
            TopBoundary::MotorTorque(tm),
            BitBoundary::Law(&mut law),
            case.dt,
        )
        .unwrap();
        assert!(s.bit_speed().is_finite() && s.bit_torque().is_finite());
        periods += 1;
        // When wall friction holds the last cell the bit reads at rest while the law's torque,
        // from the face relation before the hold, acted on that cell; the law is checked where
        // the bit turns.
        if *s.held_cells().last().unwrap() {
            held += 1;
            continue;
        }
        worst = worst.max((s.bit_torque() - tob(s.bit_speed())).abs());
        peak_bit = peak_bit.max(s.bit_speed());
    }
    let e = s.energy();
    println!(
        "on-bottom closure law: bit torque within {worst:.2e} N m of T(ω_bit) over 40 s \
         ({held} of {periods} periods ended with the last cell held); bit peaked at {peak_bit:.2} rad/s; \
         the rock took {:.3e} J",
        e.work_at_bit
    );
    assert!(held < periods / 2);
    assert!(worst < 1e-6 * peak, "{worst}");
    assert!(e.work_at_bit > 0.0);
}

#[test]
fn a_coulomb_bit_holds_until_the_string_brings_its_static_torque() {
    let length = 1000.0;
    let mut s = build(DistributedConfig::bare(vec![pipe(length)], 200, 0.9));
    let mut bit = CoulombBit {
        static_torque: 2500.0,
        kinetic_torque: 2000.0,
    };
    let p = pipe(length);
    let mut first_move = None;
    while s.time() < 20.0 {
        s.step(TopBoundary::Speed(1.0), BitBoundary::Law(&mut bit), 0.001)
            .unwrap();
        if s.bit_speed() != 0.0 {
            first_move = Some((s.time(), s.bit_torque()));
            break;
        }
        assert!(s.bit_torque().abs() <= 2500.0 + 1e-9);
    }
    let (t, _) = first_move.expect("the bit broke free");
    // Held, the bit is a fixed end: each arrival (L/c, 3L/c, ...) of the wave reflected
    // between the speed-driven top and the bit adds 2ζ·ω ≈ 1000 N m there, so the 2500 N m
    // static torque is passed half-way up the third front, at 5L/c.
    let zeta = p.impedance();
    let expected = 5.0 * p.travel_time();
    println!(
        "Coulomb bit: broke free at {t:.4} s, 5L/c = {expected:.4} s ({:+.2} %; 2ζ·ω = {:.0} N m per arrival, static 2500 N m)",
        100.0 * (t - expected) / expected,
        2.0 * zeta
    );
    assert!((t - expected).abs() / expected < 0.01, "{t} vs {expected}");
}

#[test]
#[ignore = "timing, not a check: run with --ignored --nocapture in release"]
fn speed_report() {
    // Whole runs as drill_sim would make them: the PI at the 10 ms control period, all CFL
    // sub-steps, and a recording of bit speed and surface torque each period.
    // Well B at 300, 1000 and 3000 cells shows how the cost grows: per cell-step it should
    // stay flat, while the sub-steps per period grow with the cell count.
    for (name, md, cells, sim) in [
        ("3000 m at 10 m cells", 3000.0, 300, 300.0),
        ("Well B, 300 cells", 2500.0, 300, 300.0),
        ("Well B, 1000 cells", 2500.0, 1000, 300.0),
        ("Well B, 3000 cells", 2500.0, 3000, 60.0),
    ] {
        let mut cfg = aarsnes_shor_well_b(md, 0.3, 0.65, 1.5).unwrap();
        cfg.cells = cells;
        let mut s = build(cfg);
        let mut pi = TopDrivePi::aarsnes_shor();
        let case = WellBCase::MAIN;
        let mut rec = Vec::with_capacity((sim / case.dt) as usize + 1);
        let t0 = std::time::Instant::now();
        while s.time() < sim - 1e-9 {
            let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
            s.step(
                TopBoundary::MotorTorque(tm),
                BitBoundary::OffBottom,
                case.dt,
            )
            .unwrap();
            rec.push((s.bit_speed(), s.top_torque()));
        }
        let wall = t0.elapsed().as_secs_f64();
        let cell_steps = s.substeps() as f64 * s.cell_count() as f64;
        println!(
            "{name}: {sim} s simulated in {wall:.3} s = {:.0}x real time; {:.2} ns per cell-step ({} sub-steps of {} cells)",
            sim / wall,
            1e9 * wall / cell_steps,
            s.substeps(),
            s.cell_count()
        );
        assert_eq!(rec.len(), (sim / case.dt).round() as usize);
    }
}
