//! Machine protection, shared by the simulated plant and, later, the rig's driver: the machine's
//! limits (declared once, in the plant's parameters, and read by the controller too), the checks
//! every command passes before it is used, and the [`Supervisor`] that trips the drive when the
//! physics exceeds a limit and ramps it down when the controller falls silent.
//!
//! Pure core: no DDS; the nodes publish what it decides.

pub mod limits;
pub mod supervisor;

pub use limits::{check_setpoint, check_wob, Limits, SlewLimiter, TripAction};
pub use supervisor::{Decision, Protection, Supervisor};
