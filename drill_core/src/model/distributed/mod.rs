//! A distributed torsional model of the drill string: the torsional wave equation per section,
//! solved by a first-order Godunov (upwind) finite-volume scheme on its Riemann invariants,
//! with Coulomb wall friction along the hole from the survey.
//!
//! With ω the angular speed and τ the torque the string above a point transmits to the string
//! below it (Aarsnes & Shor 2018, eqs. 1–3; the sign of τ is that of the torque a driller
//! reads at surface),
//!
//! ```text
//!   ∂τ/∂t + G·J ∂ω/∂x = 0
//!   ρ·J ∂ω/∂t + ∂τ/∂x = −k_t·ρ·J·ω − F(ω, x)
//! ```
//!
//! where F is the wall-friction torque per metre and k_t a viscous damping rate. The
//! invariants ω ± τ/ζ, ζ = J·√(G·ρ), travel down and up at c = √(G/ρ). See
//! `docs/distributed.md` for the scheme, its boundaries and what the tests measured.
//!
//! [`DistributedString`] is the pure core: `crate::model::StringParams` builds its
//! configuration from the plant's parameters and `crate::sim::simulate_distributed` drives it
//! under the suite's control stack (`drill_sim run` with `string.model: distributed`).

mod boundary;
mod scheme;
mod section;
mod survey;
mod wall_friction;
mod wells;

pub use boundary::{BitBoundary, BitLaw, CoulombBit, SpeedLaw, TopBoundary, TopDrivePi};
pub use scheme::{DistributedString, EnergyLedger};
pub use section::Section;
pub use survey::{Station, Survey};
pub use wall_friction::{SlipLaw, WallFriction};
pub use wells::{aarsnes_shor_well_b, WellBCase};

use thiserror::Error;

/// The most cells a string may have: ten arrays of 8-byte values per cell put 10 million
/// cells at about 1 GB of state, more than a run on the machines this suite targets can hold
/// beside its recordings.
pub const MAX_CELLS: usize = 10_000_000;

/// Why a distributed string was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DistributedError {
    #[error("the string has no sections")]
    NoSections,
    #[error("section {index}: {name} = {value}: {reason}")]
    Section {
        index: usize,
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("survey station {index}: {name} = {value}: {reason}")]
    Survey {
        index: usize,
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(
        "survey station {index}: measured depth {md} m is not deeper than the station before \
         ({previous} m): a survey must be strictly increasing in measured depth"
    )]
    SurveyNotIncreasing {
        index: usize,
        md: f64,
        previous: f64,
    },
    #[error("cells = {cells}: {reason}")]
    Cells { cells: usize, reason: String },
    #[error("{name} = {value}: {reason}")]
    Parameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// The model of the normal force between string and wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SideForce {
    /// Buoyed weight × sin(inclination) only, as the source has it.
    Gravity,
    /// Soft string in the vertical plane: gravity and tension × build rate, the tension being
    /// the buoyed weight of the string below plus `bit_axial_force` [N] at the bit (0 off
    /// bottom, −WOB on bottom).
    SoftString { bit_axial_force: f64 },
}

/// Everything a [`DistributedString`] is built from, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedConfig {
    /// Sections from the top drive down to the bit.
    pub sections: Vec<Section>,
    /// The well's survey; measured depth 0 is the top of the string.
    pub survey: Survey,
    pub wall_friction: WallFriction,
    /// [kg/m³] drilling fluid density, for the buoyed weight (0: the string's dry weight).
    pub fluid_density: f64,
    /// [m/s²] acceleration of gravity.
    pub gravity: f64,
    /// How the wall's normal force is found from the survey.
    pub side_force: SideForce,
    /// [1/s] k_t: viscous damping along the string, as a rate (torque per metre k_t·ρ·J·ω).
    pub damping_rate: f64,
    /// [kg m²] the top drive's inertia, used when the top is driven by a motor torque.
    pub top_drive_inertia: f64,
    /// Total number of cells, shared among sections in proportion to their wave travel time,
    /// so that every cell's dx/c is as close as rounding allows and the whole string runs
    /// near its Courant number.
    pub cells: usize,
    /// Courant number of the sub-step, in (0, 1]; 1 transports the invariants exactly in a
    /// uniform section, less adds numerical dissipation.
    pub courant: f64,
    /// How the cells are coupled: finite volumes on the invariants, or lumped inertias and
    /// springs.
    pub discretisation: Discretisation,
}

/// The two ways [`DistributedString`] discretises the string along its length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// Godunov finite volumes on the Riemann invariants: waves travel at c, and at Courant 1
    /// a uniform section transports them exactly.
    #[default]
    FiniteVolume,
    /// N inertias and springs (ExxonMobil's and the lumped models'): each element's inertia
    /// ρJ·dx at its lower end, a spring G·J/dx above it, the top drive above the first;
    /// symplectic Euler sub-steps. One element is the two-inertia string: the top drive, the
    /// whole string's stiffness G·J/L and its inertia ρJ·L at the bit.
    Lumped,
}

impl DistributedConfig {
    /// A frictionless, undamped string of the given sections in a vertical hole, cells and
    /// Courant number as given, 1 kg m² top drive: the base the tests and fixtures start from.
    pub fn bare(sections: Vec<Section>, cells: usize, courant: f64) -> Self {
        Self {
            sections,
            survey: Survey::vertical(),
            wall_friction: WallFriction::NONE,
            fluid_density: 0.0,
            gravity: 9.81,
            side_force: SideForce::Gravity,
            damping_rate: 0.0,
            top_drive_inertia: 1.0,
            cells,
            courant,
            discretisation: Discretisation::FiniteVolume,
        }
    }

    /// [m] measured length of the string.
    pub fn length(&self) -> f64 {
        self.sections.iter().map(|s| s.length).sum()
    }

    /// The two-inertia string closest to this one, as (stiffness [N m/rad], bit inertia
    /// [kg m²]): the sections' torsional compliances in series, and Rayleigh's equivalent
    /// inertia at the bit, ∫ρJ·u² dx with u(x) the twist under a torque at the bit, 0 at the
    /// top and 1 at the bit (one third of a uniform string's inertia; a stiff BHA counts
    /// whole). With the top held it rings at the string's fundamental, to within Rayleigh's
    /// error, which is from above (Well B: 0.1959 Hz against the frequency equation's 0.1930 Hz), so the controllers
    /// and the observer that need a two-inertia model get this string's.
    pub fn two_dof_equivalent(&self) -> (f64, f64) {
        let compliance: f64 = self
            .sections
            .iter()
            .map(|s| s.length / (s.shear_modulus * s.polar_moment))
            .sum();
        let (mut above, mut inertia) = (0.0, 0.0);
        for s in &self.sections {
            let ua = above / compliance;
            above += s.length / (s.shear_modulus * s.polar_moment);
            let ub = above / compliance;
            // u is linear along a section: ∫u² dx = L (ua² + ua ub + ub²)/3.
            inertia += s.density * s.polar_moment * s.length * (ua * ua + ua * ub + ub * ub) / 3.0;
        }
        (1.0 / compliance, inertia)
    }

    pub(crate) fn validate(&self) -> Result<(), DistributedError> {
        if self.sections.is_empty() {
            return Err(DistributedError::NoSections);
        }
        for (i, s) in self.sections.iter().enumerate() {
            s.validate(i)?;
        }
        if self.cells == 0 {
            return Err(DistributedError::Cells {
                cells: 0,
                reason: "a string needs at least one cell".into(),
            });
        }
        if self.cells > MAX_CELLS {
            return Err(DistributedError::Cells {
                cells: self.cells,
                reason: format!(
                    "more than {MAX_CELLS}: the state would not fit in memory (and each \
                     sub-step would shrink with the cell size)"
                ),
            });
        }
        if self.cells < self.sections.len() {
            return Err(DistributedError::Cells {
                cells: self.cells,
                reason: format!(
                    "fewer than the {} sections: each section needs a cell",
                    self.sections.len()
                ),
            });
        }
        let param = |name, value, reason| {
            Err(DistributedError::Parameter {
                name,
                value,
                reason,
            })
        };
        if !(self.courant > 0.0 && self.courant <= 1.0) {
            return param(
                "courant",
                self.courant,
                "must lie in (0, 1]: above 1 the explicit scheme is unstable",
            );
        }
        if !(self.fluid_density.is_finite() && self.fluid_density >= 0.0) {
            return param(
                "fluid_density",
                self.fluid_density,
                "must be finite and not negative",
            );
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return param("gravity", self.gravity, "must be finite and not negative");
        }
        if let SideForce::SoftString { bit_axial_force } = self.side_force {
            if !bit_axial_force.is_finite() {
                return param(
                    "side_force.bit_axial_force",
                    bit_axial_force,
                    "must be finite",
                );
            }
        }
        if !(self.damping_rate.is_finite() && self.damping_rate >= 0.0) {
            return param(
                "damping_rate",
                self.damping_rate,
                "must be finite and not negative",
            );
        }
        if !(self.top_drive_inertia.is_finite() && self.top_drive_inertia > 0.0) {
            return param(
                "top_drive_inertia",
                self.top_drive_inertia,
                "must be finite and positive",
            );
        }
        self.wall_friction.validate()
    }
}
