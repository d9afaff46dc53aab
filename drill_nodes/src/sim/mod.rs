//! Batch simulation: a digital controller in closed loop with the plant, recorded at every
//! control period. No DDS here.

mod record;
mod run;

pub use record::{write_csv, Sample, CSV_HEADER};
pub use run::{simulate, Integrator, Run, RunSpec, SimError};
