//! Which string model the plant runs, and the distributed string's inputs (node
//! `drill_plant`), each declared once. The defaults describe the source's Well B at MAIN.m's
//! settings (see `params/aarsnes_shor_well_b.yaml` for every value's source line), so that
//! switching `string.model` alone gives a runnable distributed string.
//!
//! Sections are given by area, polar moment and contact radius rather than diameters: an
//! averaged bottom-hole assembly (as the source lumps its collars) has no single pair of
//! diameters with its area, stiffness and contact radius; a plain tube of outer and inner
//! diameter D, d has A = π(D² − d²)/4, J = π(D⁴ − d⁴)/32 and contact radius D/2.

use super::distributed::{
    Discretisation, DistributedConfig, DistributedError, Section, SideForce, SlipLaw, Station,
    Survey, WallFriction,
};
use super::drive::DriveKind;
use super::friction::FrictionLawKind;
use super::params::PlantParams;
use crate::declare_params;
use crate::params::{DoubleArray, ParamSet, Range};

crate::param_enum! {
    /// What `string.model` names.
    pub enum StringModel {
        /// The thesis's two inertias and a spring.
        TwoDof = "two_dof",
        /// The torsional wave model with wall friction along the survey.
        Distributed = "distributed",
    }
}

crate::param_enum! {
    /// What `distributed.discretisation` names.
    pub enum DiscretisationKind {
        /// Godunov finite volumes on the Riemann invariants.
        FiniteVolume = "finite_volume",
        /// N lumped inertias and springs, N = distributed.cells.
        Lumped = "lumped",
    }
}

crate::param_enum! {
    /// What `distributed.bit` names: where the bit is.
    pub enum BitPlacement {
        /// A free end: no torque on the bit.
        OffBottom = "off_bottom",
        /// On the rock: the thesis's torque on bit (bit_rock.friction_law thesis_tob) at the
        /// run's weight on bit.
        OnBottom = "on_bottom",
    }
}

const NON_NEGATIVE: Range = Range::Float {
    min: 0.0,
    max: 1e12,
};

declare_params! {
    /// The string model and the distributed string's inputs, in SI units.
    pub struct StringParams {
        /// The string model: two_dof (the thesis's two inertias and a spring, every other plant parameter as documented) or distributed (the torsional wave model of the distributed.* parameters, driven by drive.kind torque_source on top_drive.inertia).
        model: StringModel = "string.model", default StringModel::TwoDof, unit "-", range Range::OneOf(StringModel::NAMES);
        /// distributed: measured length of each section, top drive to bit (one value per section, as every distributed.section_* array).
        section_length: DoubleArray = "distributed.section_length", default [2270.0, 230.0], unit "m", range NON_NEGATIVE;
        /// distributed: steel cross-section of each section, pi (D^2 - d^2)/4 for a tube; sets the weight and so the wall's normal force.
        section_area: DoubleArray = "distributed.section_area", default [0.004976159663905091, 0.02286618845760419], unit "m^2", range NON_NEGATIVE;
        /// distributed: polar moment of area J of each section, pi (D^4 - d^4)/32 for a tube; sets the stiffness G J and the inertia rho J per metre.
        section_polar_moment: DoubleArray = "distributed.section_polar_moment", default [2.2769446378550664e-05, 0.00014981927743832943], unit "m^4", range NON_NEGATIVE;
        /// distributed: shear modulus G of each section.
        section_shear_modulus: DoubleArray = "distributed.section_shear_modulus", default [61e9, 67e9], unit "Pa", range NON_NEGATIVE;
        /// distributed: steel density rho of each section.
        section_density: DoubleArray = "distributed.section_density", default [7850.0, 7850.0], unit "kg/m^3", range NON_NEGATIVE;
        /// distributed: radius at which the wall friction acts on each section (its outer radius D/2).
        section_contact_radius: DoubleArray = "distributed.section_contact_radius", default [0.0732645, 0.09712894106067624], unit "m", range NON_NEGATIVE;
        /// distributed: measured depth of each survey station, strictly increasing; 0 is the top of the string.
        survey_md: DoubleArray = "distributed.survey_md", default [0.0, 500.0, 1600.0, 4000.0], unit "m", range NON_NEGATIVE;
        /// distributed: inclination from vertical at each survey station (linear between stations, held beyond them).
        survey_inclination: DoubleArray = "distributed.survey_inclination", default [0.0, 0.0, 1.0471975511965976, 1.0471975511965976], unit "rad", range Range::Float { min: 0.0, max: std::f64::consts::PI };
        /// distributed: static wall-friction factor mu_s between string and borehole wall.
        wall_friction: f64 = "distributed.wall_friction", default 0.3, unit "-", range Range::Float { min: 0.0, max: 10.0 };
        /// distributed: kinetic over static wall friction, in (0, 1].
        wall_kinetic_ratio: f64 = "distributed.wall_kinetic_ratio", default 0.65, unit "-", range Range::Float { min: 0.0, max: 1.0 };
        /// distributed: speed below which the wall acts at its static level and a cell is tested for sticking; above it, the kinetic level.
        wall_speed_threshold: f64 = "distributed.wall_speed_threshold", default 1.5, unit "rad/s", range NON_NEGATIVE;
        /// distributed: drilling-fluid density for the buoyed weight (0: the dry weight).
        fluid_density: f64 = "distributed.fluid_density", default 0.0, unit "kg/m^3", range Range::Float { min: 0.0, max: 1e5 };
        /// distributed: viscous damping rate k_t along the string (torque per metre k_t rho J omega).
        damping_rate: f64 = "distributed.damping_rate", default 0.08333333333333334, unit "1/s", range Range::Float { min: 0.0, max: 1e6 };
        /// distributed: total number of cells, shared among the sections by wave travel time (1 to 10 000 000, at least one per section).
        cells: i64 = "distributed.cells", default 1000, unit "-", range Range::Integer { min: 0, max: 1_000_000_000 };
        /// distributed: Courant number of the scheme's sub-steps, in (0, 1]; each sim.dt is split into the fewest sub-steps within it.
        courant: f64 = "distributed.courant", default 0.99, unit "-", range Range::Float { min: 0.0, max: 1.0 };
        /// distributed: finite_volume (torsional waves on the Riemann invariants, Godunov fluxes) or lumped (distributed.cells inertias and springs, each element's inertia rho J dx at its lower end; one element is the two-inertia string).
        discretisation: DiscretisationKind = "distributed.discretisation", default DiscretisationKind::FiniteVolume, unit "-", range Range::OneOf(DiscretisationKind::NAMES);
        /// distributed: where the bit is: off_bottom (a free end) or on_bottom (the thesis's torque on bit, bit_rock.friction_law thesis_tob scaled by bit_rock.friction_coefficient x the weight on bit x bit.radius, from the run's load; the axial load does not change the wall's normal force).
        bit: BitPlacement = "distributed.bit", default BitPlacement::OffBottom, unit "-", range Range::OneOf(BitPlacement::NAMES);
    }
}

/// [m/s²] the acceleration of gravity the distributed string's weight uses.
pub const GRAVITY: f64 = 9.81;

impl StringParams {
    /// The distributed string these parameters describe, with the top drive's inertia
    /// `top_drive_inertia` [kg m²]; refused with the parameter's name and the core's reason.
    pub fn distributed_config(&self, top_drive_inertia: f64) -> Result<DistributedConfig, String> {
        let n = self.section_length.len();
        for (name, v) in [
            ("distributed.section_area", &self.section_area),
            (
                "distributed.section_polar_moment",
                &self.section_polar_moment,
            ),
            (
                "distributed.section_shear_modulus",
                &self.section_shear_modulus,
            ),
            ("distributed.section_density", &self.section_density),
            (
                "distributed.section_contact_radius",
                &self.section_contact_radius,
            ),
        ] {
            if v.len() != n {
                return Err(format!(
                    "{name} has {} values but distributed.section_length has {n}: every \
                     distributed.section_* array needs one value per section",
                    v.len()
                ));
            }
        }
        if self.survey_inclination.len() != self.survey_md.len() {
            return Err(format!(
                "distributed.survey_inclination has {} values but distributed.survey_md has {}: \
                 one inclination per survey station",
                self.survey_inclination.len(),
                self.survey_md.len()
            ));
        }
        let sections = (0..n)
            .map(|i| Section {
                length: self.section_length[i],
                area: self.section_area[i],
                polar_moment: self.section_polar_moment[i],
                shear_modulus: self.section_shear_modulus[i],
                density: self.section_density[i],
                contact_radius: self.section_contact_radius[i],
            })
            .collect();
        let stations = self
            .survey_md
            .iter()
            .zip(&self.survey_inclination)
            .map(|(&md, &inclination)| Station { md, inclination })
            .collect();
        let survey = Survey::new(stations).map_err(named)?;
        let config = DistributedConfig {
            sections,
            survey,
            wall_friction: WallFriction {
                static_coefficient: self.wall_friction,
                kinetic_ratio: self.wall_kinetic_ratio,
                slip_law: SlipLaw::Threshold {
                    speed: self.wall_speed_threshold,
                },
                // Every cell below the threshold is tested for sticking, as the source does.
                stick_band: self.wall_speed_threshold,
            },
            fluid_density: self.fluid_density,
            gravity: GRAVITY,
            side_force: SideForce::Gravity,
            damping_rate: self.damping_rate,
            top_drive_inertia,
            // Beyond usize (only on 32-bit targets) is beyond MAX_CELLS too.
            cells: usize::try_from(self.cells).unwrap_or(usize::MAX),
            courant: self.courant,
            discretisation: match self.discretisation {
                DiscretisationKind::FiniteVolume => Discretisation::FiniteVolume,
                DiscretisationKind::Lumped => Discretisation::Lumped,
            },
        };
        config.validate().map_err(named)?;
        Ok(config)
    }
}

/// The core's refusal, prefixed by the parameter it is about.
fn named(e: DistributedError) -> String {
    let param = match &e {
        DistributedError::NoSections => "distributed.section_length",
        DistributedError::Section { name, .. } => match *name {
            "length" => "distributed.section_length",
            "area" => "distributed.section_area",
            "polar_moment" => "distributed.section_polar_moment",
            "shear_modulus" => "distributed.section_shear_modulus",
            "density" => "distributed.section_density",
            _ => "distributed.section_contact_radius",
        },
        DistributedError::Survey { name, .. } if *name == "inclination" => {
            "distributed.survey_inclination"
        }
        DistributedError::Survey { .. } | DistributedError::SurveyNotIncreasing { .. } => {
            "distributed.survey_md"
        }
        DistributedError::Cells { .. } => "distributed.cells",
        DistributedError::Parameter { name, .. } => match *name {
            "courant" => "distributed.courant",
            "fluid_density" => "distributed.fluid_density",
            "damping_rate" => "distributed.damping_rate",
            "top_drive_inertia" => "top_drive.inertia",
            "wall_friction.static_coefficient" => "distributed.wall_friction",
            "wall_friction.kinetic_ratio" => "distributed.wall_kinetic_ratio",
            "wall_friction.slip_law.speed" | "wall_friction.stick_band" => {
                "distributed.wall_speed_threshold"
            }
            other => other,
        },
    };
    format!("{param}: {e}")
}

/// The plant's cross-check: the drive fits the string model, and a distributed string's
/// parameters describe one string. A two-DOF plant ignores the distributed.* values.
pub fn string_model_is_consistent(set: &ParamSet) -> Result<(), String> {
    let s = StringParams::from_set(set);
    let drive = PlantParams::from_set(set).drive_kind;
    match (s.model, drive) {
        (StringModel::TwoDof, DriveKind::TorqueSource) => Err(
            "drive.kind 'torque_source' needs string.model 'distributed': the two-DOF plant's \
             drives are dc_motor and speed_loop"
                .into(),
        ),
        (StringModel::Distributed, DriveKind::TorqueSource) => {
            let p = PlantParams::from_set(set);
            if s.bit == BitPlacement::OnBottom
                && p.bit_rock_friction_law != FrictionLawKind::ThesisTob
            {
                return Err(format!(
                    "distributed.bit 'on_bottom' needs bit_rock.friction_law 'thesis_tob' (got \
                     '{}'): the bit boundary solves a torque that is a function of bit speed \
                     alone, and the stick phase of the other laws needs the applied torque",
                    p.bit_rock_friction_law
                ));
            }
            s.distributed_config(p.top_drive_inertia).map(|_| ())
        }
        (StringModel::Distributed, other) => Err(format!(
            "string.model 'distributed' needs drive.kind 'torque_source' (got '{other}'): the \
             distributed top drive is a torque source acting on top_drive.inertia"
        )),
        (StringModel::TwoDof, _) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::distributed::aarsnes_shor_well_b;

    #[test]
    fn the_defaults_are_the_source_well_b() {
        let built = StringParams::default().distributed_config(2900.0).unwrap();
        let well = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
        for (a, b) in built.sections.iter().zip(&well.sections) {
            assert!(close(a.length, b.length) && close(a.area, b.area));
            assert!(close(a.polar_moment, b.polar_moment) && close(a.density, b.density));
            assert!(close(a.shear_modulus, b.shear_modulus));
            assert!(close(a.contact_radius, b.contact_radius), "{a:?} {b:?}");
        }
        assert_eq!(built.survey, well.survey);
        assert_eq!(built.wall_friction, well.wall_friction);
        assert!(close(built.damping_rate, well.damping_rate));
        assert_eq!(
            (built.cells, built.courant, built.top_drive_inertia),
            (1000, 0.99, 2900.0)
        );
    }

    #[test]
    fn bad_input_names_the_parameter() {
        let s = StringParams {
            section_area: vec![0.005],
            ..StringParams::default()
        };
        let e = s.distributed_config(1.0).unwrap_err();
        assert!(e.contains("distributed.section_area") && e.contains("one value per section"));
        let mut s = StringParams::default();
        s.section_area[1] = 0.0;
        let e = s.distributed_config(1.0).unwrap_err();
        assert!(
            e.starts_with("distributed.section_area: section 1") && e.contains("zero"),
            "{e}"
        );
        let mut s = StringParams::default();
        s.survey_md[2] = 400.0;
        let e = s.distributed_config(1.0).unwrap_err();
        assert!(
            e.starts_with("distributed.survey_md:") && e.contains("increasing"),
            "{e}"
        );
        for cells in [0, 20_000_000] {
            let s = StringParams {
                cells,
                ..StringParams::default()
            };
            let e = s.distributed_config(1.0).unwrap_err();
            assert!(e.starts_with("distributed.cells:"), "{e}");
        }
        let s = StringParams {
            courant: 0.0,
            ..StringParams::default()
        };
        assert!(s
            .distributed_config(1.0)
            .unwrap_err()
            .starts_with("distributed.courant:"));
    }
}
