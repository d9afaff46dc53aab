//! Published wells as configurations.
//!
//! Source: the Matlab model of Aarsnes & Shor, github.com/Open-Source-Drilling-Community/
//! Aarsnes-and-Shor-Torsional-Model (commit 6700240), cited below by file and line, and its
//! paper (Aarsnes & Shor, J. Petroleum Sci. Eng. 163 (2018) 712–721; preprint in the same
//! repository). The code's well names are not the paper's: by geometry the code's "Well B"
//! (vertical to 500 m, building to a 60° tangent) is the paper's field Well C (its Fig. 12b),
//! and the code's "Well A" the paper's Well B (Fig. 12a); docs/distributed.md maps them.

use super::{
    Discretisation, DistributedConfig, DistributedError, Section, SideForce, SlipLaw, Station,
    Survey, WallFriction,
};

/// The case MAIN.m runs, alongside the string: setpoint and output step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WellBCase {
    /// [rad/s] top-drive speed setpoint, 40 rpm (MAIN.m line 36).
    pub setpoint: f64,
    /// [s] control and output period, 10 ms (MAIN.m line 60).
    pub dt: f64,
    /// [s] run length, 60 s (MAIN.m line 62).
    pub duration: f64,
}

impl WellBCase {
    pub const MAIN: Self = Self {
        setpoint: 40.0 / 60.0 * 2.0 * std::f64::consts::PI,
        dt: 0.01,
        duration: 60.0,
    };
}

/// The source's Well B (parameters_WellB.m) at measured depth `md` [m] with static friction
/// factor `mu`, kinetic/static ratio `f_rat` and speed threshold `o_thres` [rad/s]: MAIN.m
/// runs it at 2500 m, 0.3, 0.65 and 1.5 (lines 31–35). 1000 cells (line 61).
///
/// Where this departs from the code, on physics:
/// - the collars' polar moment is the length-weighted mean of π(OD⁴ − ID⁴)/32; line 36 has an
///   extra factor π, which would make the collars π times stiffer and heavier in rotation;
/// - the collars' wave speed is √(G_c/ρ) with their own modulus; the code uses the pipe's
///   c_t = √(G_p/ρ) (line 54) for both sections, while taking G_c = 67 GPa for their stiffness;
/// - damping: the paper's eq. 3 puts k_t·ρ·J·ω per metre, but the code applies k_t = 50
///   (line 51) multiplied by the sub-step twice (torsionalWaveStep.m lines 81 and 111), so
///   the rate it realises is 2·k_t·Δt. At its own sub-step, Δt = 0.01 s / 12, that is
///   1/12 s⁻¹, which is taken here as a grid-independent rate; k_t = 50 s⁻¹ read as the paper
///   writes it would damp the string within 20 ms.
pub fn aarsnes_shor_well_b(
    md: f64,
    mu: f64,
    f_rat: f64,
    o_thres: f64,
) -> Result<DistributedConfig, DistributedError> {
    use std::f64::consts::PI;
    // parameters_WellB.m lines 45-47: moduli and density.
    let (g_pipe, g_collar, rho) = (61e9, 67e9, 7850.0);
    // Lines 30-32: the bottom-hole assembly's components, lengths, OD and ID [m].
    let lengths: [f64; 4] = [48.700, 114.800, 56.700, 38.880];
    let od: [f64; 4] = [0.150473, 0.187322, 0.209550, 0.247280];
    let id: [f64; 4] = [0.096207, 0.098912, 0.071438, 0.123391];
    let total: f64 = lengths.iter().sum();
    let mean = |f: &dyn Fn(usize) -> f64| (0..4).map(|i| lengths[i] * f(i)).sum::<f64>() / total;
    // Lines 35-37: length-weighted area, polar moment (without line 36's extra π) and radius.
    let area_c = mean(&|i| PI * ((od[i] / 2.0).powi(2) - (id[i] / 2.0).powi(2)));
    let j_c = mean(&|i| PI * (od[i].powi(4) - id[i].powi(4)) / 32.0);
    let r_c = mean(&|i| od[i] / 2.0);
    // Line 57: the collar section is 230 m (the components listed sum to 259 m; the averaged
    // properties are applied over 230 m as the code does).
    let l_c = 230.0;
    if !(md.is_finite() && md > l_c) {
        return Err(DistributedError::Parameter {
            name: "md",
            value: md,
            reason: "must exceed the 230 m collar section",
        });
    }
    // Lines 40-41: drill pipe OD 0.146529 m and ID 0.123024 m (the comments there swap
    // "inner" and "outer"; the values are OD and ID of 5 1/2 in pipe).
    let pipe = Section::tube(md - l_c, 0.146529, 0.123024, g_pipe, rho);
    let collar = Section {
        length: l_c,
        area: area_c,
        polar_moment: j_c,
        shear_modulus: g_collar,
        density: rho,
        contact_radius: r_c,
    };
    // Lines 69 and 71: vertical to 500 m, building to 60° at 1600 m, held to 4000 m.
    let deg = |md: f64, inc: f64| Station {
        md,
        inclination: inc * PI / 180.0,
    };
    let survey = Survey::new(vec![
        deg(0.0, 0.0),
        deg(500.0, 0.0),
        deg(1600.0, 60.0),
        deg(4000.0, 60.0),
    ])?;
    Ok(DistributedConfig {
        sections: vec![pipe, collar],
        survey,
        wall_friction: WallFriction {
            static_coefficient: mu,
            kinetic_ratio: f_rat,
            // torsionalWaveStep.m lines 91-93: static level and stick test below the
            // threshold, kinetic level above.
            slip_law: SlipLaw::Threshold { speed: o_thres },
            stick_band: o_thres,
        },
        // Line 82: the dry weight ρ·g·A, no buoyancy.
        fluid_density: 0.0,
        // Line 80.
        gravity: 9.81,
        // Line 82: gravity alone, no tension × curvature term.
        side_force: SideForce::Gravity,
        damping_rate: 2.0 * 50.0 * (0.01 / 12.0),
        // Line 49: measured top-drive inertia.
        top_drive_inertia: 2900.0,
        // Line 61.
        cells: 1000,
        // torsionalWaveStep.m line 31 takes 0.99 of the CFL limit.
        courant: 0.99,
        // torsionalWaveStep.m: finite volumes on the Riemann invariants.
        discretisation: Discretisation::FiniteVolume,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn well_b_at_main_settings() {
        let c = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
        assert_eq!(c.length(), 2500.0);
        assert_eq!(c.sections[0].length, 2270.0);
        // Pipe: J = π/32 (OD⁴ − ID⁴) = 2.277e-5 m⁴, ζ ≈ 498 N m s.
        assert!((c.sections[0].polar_moment - 2.2770e-5).abs() < 1e-8);
        assert!((c.sections[0].impedance() - 498.2).abs() < 1.0);
        assert!((c.sections[0].wave_speed() - 2787.6).abs() < 0.5);
        // The collars are several times the pipe's impedance.
        let ratio = c.sections[1].impedance() / c.sections[0].impedance();
        assert!(ratio > 3.0 && ratio < 8.0, "{ratio}");
        assert!(aarsnes_shor_well_b(100.0, 0.3, 0.65, 1.5).is_err());
    }
}
