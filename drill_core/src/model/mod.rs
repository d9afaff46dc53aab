//! The physics: plant, friction laws, damping, brake and their parameters, and the
//! distributed (wave-equation) string. No DDS here.

pub mod brake;
pub mod damping;
pub mod distributed;
pub mod drive;
pub mod friction;
pub mod params;
pub mod plant;
pub mod string_params;

pub use brake::{BrakeActuator, BrakeCommand, BrakeError, ForceProfile};
pub use drive::{DriveKind, DriveModel, SpeedLoopDrive};
pub use friction::FrictionLawKind;
pub use params::{IntegratorKind, PlantParams};
pub use plant::{idx, DrillString, HeldInputs, Inputs, Jacobian, Outputs, State, N_STATES};
pub use string_params::{string_model_is_consistent, BitPlacement, StringModel, StringParams};
