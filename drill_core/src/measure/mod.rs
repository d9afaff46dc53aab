//! What the rig's instruments make of the motion (thesis §4.1–4.3, `docs/lab-rig.md`): absolute
//! encoders of 2048 counts per revolution polled at fs, speed as the count difference over the
//! sampling period, LabVIEW's fifth-order FIR input filter on each speed, and the 5-point
//! moving average the thesis's torsion plots use. The rig's controller sees these values, and
//! the analysis compares the thesis's speeds with ours only after both went through the chain.

mod chain;
mod encoder;
mod fir;
mod moving_average;
mod sampler;

pub use chain::{Chain, ChainConfig, Measured};
pub use encoder::Encoder;
pub use fir::Fir;
pub use moving_average::MovingAverage;
pub use sampler::Sampler;
