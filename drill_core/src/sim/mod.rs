//! Batch simulation: a digital controller in closed loop with the plant, recorded at every
//! control period. No DDS here.

mod distributed_run;
mod error;
pub mod live;
pub mod map;
pub mod metrics;
mod record;
pub mod request;
pub mod rig_tune;
mod run;
pub mod scenarios;
pub mod settling;
mod stepper;
pub mod sweep;
pub mod tune;
pub mod tune_request;
pub mod well_map;

pub use distributed_run::{controller_view, simulate_distributed, DistributedPlant};
pub use map::{
    compute_map, window_metrics, Cell, MapConfig, MapGrid, Metrics, Start, StickSlipRule,
};
pub use metrics::{brake_response, measured_oscillation, BrakeResponse, MeasuredOscillation};
pub use record::{sample_buffer, write_csv, Sample, CSV_HEADER};
pub use run::{simulate, Measurement, Run, RunSpec, SimError};
pub use scenarios::{
    run_scenario, Scenario, ScenarioConfig, ScenarioRun, Settled, Settling, SCENARIOS,
};
pub use stepper::{Integrator, Stepper};
