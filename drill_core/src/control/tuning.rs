//! The shipped tuning method for bit-speed PIDs (`drill_sim tune`).
//!
//! Stick-slip starts as an instability of steady drilling: about a bit speed ω the friction
//! law's slope dTf/dω is negative (velocity weakening) and acts as negative damping on the bit.
//! For each operating condition (μ, setpoint) we linearise the string with that slope and a
//! PID on bit speed closing the loop through the top drive, and measure the closed loop's
//! spectral abscissa (the largest real part of its poles): negative means the condition's
//! steady drilling is stable, and more negative means faster decay. Gains are chosen on a grid
//! to minimise the worst spectral abscissa over the conditions each schedule breakpoint serves
//! (the conditions whose steady torque on bit lies nearest that breakpoint). The result is
//! checked afterwards by nonlinear simulation, since a stable equilibrium can coexist with a
//! stick-slip limit cycle.

use super::pid::PidGains;
use crate::model::friction::FrictionLaw;
use crate::model::DrillString;
use nalgebra::SMatrix;

/// One operating point: friction coefficient and bit speed [rad/s] under weight on bit `wob` [N].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    pub mu: f64,
    pub omega: f64,
    pub wob: f64,
}

impl Condition {
    /// The torque on bit in steady drilling at this condition [N m].
    pub fn torque_on_bit(&self, plant: &DrillString) -> f64 {
        plant
            .bit_rock
            .torque(self.omega, self.mu * self.wob * plant.bit_radius, 0.0)
    }

    /// dTf/dω at this condition [N m s/rad] (central difference: works for any law).
    pub fn friction_slope(&self, plant: &DrillString) -> f64 {
        let h = 1e-5 * self.omega.abs().max(1e-3);
        let scale = self.mu * self.wob * plant.bit_radius;
        let f = |w: f64| plant.bit_rock.torque(w, scale, 0.0);
        (f(self.omega + h) - f(self.omega - h)) / (2.0 * h)
    }
}

/// The closed-loop matrix of string + bit-speed PID, states [ω1, φ, ω2, ∫e, derivative filter].
pub fn closed_loop(plant: &DrillString, c: &Condition, g: &PidGains) -> SMatrix<f64, 5, 5> {
    let (j1, j2, k) = (plant.j_top, plant.j_bit, plant.k);
    let c1 = plant.c_top.coefficient(c.omega);
    let ce = plant.c_bit.coefficient(c.omega) + c.friction_slope(plant);
    let n = g.n;
    // Tm = kp e + ki ∫e + kd N (e − N xf), xf' = −N xf + e, e = −ω2 (perturbation).
    SMatrix::<f64, 5, 5>::from_row_slice(&[
        -c1 / j1,
        k / j1,
        (-g.kp - g.kd * n) / j1,
        g.ki / j1,
        -g.kd * n * n / j1,
        -1.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        -k / j2,
        -ce / j2,
        0.0,
        0.0,
        0.0,
        0.0,
        -1.0,
        0.0,
        0.0,
        0.0,
        0.0,
        -1.0,
        0.0,
        -n,
    ])
}

/// Largest real part of the closed-loop poles [1/s].
pub fn spectral_abscissa(plant: &DrillString, c: &Condition, g: &PidGains) -> f64 {
    closed_loop(plant, c, g)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The candidate gains a search tries, on a grid scaled to the string: kp in units of the
/// impedance Z = sqrt(k J2), ki in Z·ωn, kd in Z/ωn (ωn the torsional natural frequency), so the
/// same grid serves the field string and the rig.
pub fn candidate_grid(plant: &DrillString, n: f64) -> Vec<PidGains> {
    let z = (plant.k * plant.j_bit).sqrt();
    let wn = 2.0 * std::f64::consts::PI * plant.natural_frequency_hz();
    let mut out = Vec::new();
    for kp in [0.0, 0.25, 0.5, 1.0, 2.0] {
        for ki in [0.05, 0.1, 0.25, 0.5, 1.0] {
            for kd in [0.25, 0.5, 1.0, 2.0, 3.0, 4.5, 6.5, 9.0] {
                out.push(PidGains {
                    kp: kp * z,
                    ki: ki * z * wn,
                    kd: kd * z / wn,
                    n,
                });
            }
        }
    }
    out
}

/// A condition counts as damped when its slowest pole decays at least this fast [1/s].
pub const MIN_DECAY_RATE: f64 = 0.05;

/// The gains of `candidates` that leave the fewest of `conditions` undamped and, among those,
/// minimise the worst spectral abscissa; with that abscissa. Counting first keeps one
/// hopeless condition from dragging the gains of all the others towards it.
pub fn best_gains(
    plant: &DrillString,
    conditions: &[Condition],
    candidates: &[PidGains],
) -> (PidGains, f64) {
    candidates
        .iter()
        .map(|g| {
            let abscissas: Vec<f64> = conditions
                .iter()
                .map(|c| spectral_abscissa(plant, c, g))
                .collect();
            let undamped = abscissas.iter().filter(|&&a| a > -MIN_DECAY_RATE).count();
            let worst = abscissas.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (*g, undamped, worst)
        })
        .min_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)))
        .map(|(g, _, worst)| (g, worst))
        .expect("at least one candidate")
}

/// The `k` candidates with the best [`best_gains`] score over `conditions`, best first.
pub fn ranked_gains(
    plant: &DrillString,
    conditions: &[Condition],
    candidates: &[PidGains],
    k: usize,
) -> Vec<PidGains> {
    let mut scored: Vec<(PidGains, usize, f64)> = candidates
        .iter()
        .map(|g| {
            let abscissas: Vec<f64> = conditions
                .iter()
                .map(|c| spectral_abscissa(plant, c, g))
                .collect();
            let undamped = abscissas.iter().filter(|&&a| a > -MIN_DECAY_RATE).count();
            (
                *g,
                undamped,
                abscissas.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .collect();
    scored.sort_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)));
    scored.into_iter().take(k).map(|s| s.0).collect()
}

/// Which breakpoint serves each condition: the one nearest its steady torque on bit.
pub fn bin_conditions(
    plant: &DrillString,
    breakpoints: &[f64],
    conditions: &[Condition],
) -> Vec<Vec<Condition>> {
    let mut bins: Vec<Vec<Condition>> = vec![Vec::new(); breakpoints.len()];
    for c in conditions {
        let tob = c.torque_on_bit(plant);
        let i = (0..breakpoints.len())
            .min_by(|&a, &b| {
                (breakpoints[a] - tob)
                    .abs()
                    .total_cmp(&(breakpoints[b] - tob).abs())
            })
            .unwrap_or(0);
        bins[i].push(*c);
    }
    bins
}

/// One gain set per breakpoint: each condition is served by the breakpoint nearest its steady
/// torque on bit; a breakpoint that serves none gets the unloaded condition's best (the
/// start-up set, at TOB = 0, is chosen for the unloaded string).
pub fn design_schedule(
    plant: &DrillString,
    breakpoints: &[f64],
    conditions: &[Condition],
    candidates: &[PidGains],
) -> Vec<(PidGains, f64, usize)> {
    let bins = bin_conditions(plant, breakpoints, conditions);
    let unloaded: Vec<Condition> = conditions
        .iter()
        .map(|c| Condition { mu: 0.0, ..*c })
        .collect();
    bins.iter()
        .map(|bin| {
            let served = if bin.is_empty() { &unloaded } else { bin };
            let (g, a) = best_gains(plant, served, candidates);
            (g, a, bin.len())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PlantParams;

    #[test]
    fn velocity_weakening_destabilises_and_bit_feedback_restores() {
        let plant = DrillString::new(&PlantParams::default());
        let c = Condition {
            mu: 0.4,
            omega: 6.0,
            wob: 97347.0,
        };
        // Negative slope beyond the bit's own damping: unstable bit without feedback.
        assert!(c.friction_slope(&plant) < -plant.c_bit.coefficient(6.0));
        // Without feedback nothing pulls the bit back to its setpoint.
        let none = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
            n: 20.0,
        };
        assert!(spectral_abscissa(&plant, &c, &none) > -1e-9);
        let (g, a) = best_gains(&plant, &[c], &candidate_grid(&plant, 100.0));
        assert!(a < -0.3, "best abscissa {a} with {g:?}");
    }

    #[test]
    fn slope_of_the_thesis_law_matches_its_derivative() {
        let plant = DrillString::new(&PlantParams::default());
        let c = Condition {
            mu: 0.4,
            omega: 3.0,
            wob: 97347.0,
        };
        let fb = 0.4 * 97347.0 * plant.bit_radius;
        let exact = fb * 2.0 * 0.3 * (0.09 - 9.0) / (9.0f64 + 0.09).powi(2);
        assert!((c.friction_slope(&plant) - exact).abs() < 1e-4 * exact.abs());
    }
}
