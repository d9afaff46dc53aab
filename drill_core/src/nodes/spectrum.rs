//! The `drill_spectrum` node's parameters: the sliding-window spectrum.

use crate::declare_params;
use crate::params::{ParamSet, Range};
use crate::spectra::Window;

pub const NODE_NAME: &str = "drill_spectrum";

declare_params! {
    /// The sliding-window spectrum.
    pub struct SpectrumParams {
        /// Samples per window (a power of two is fastest).
        window_length: i64 = "spectrum.window_length", default 4096, unit "-", range Range::Integer { min: 16, max: 1048576 };
        /// Window function: hann, or rectangular (the thesis's plain FFT).
        window: Window = "spectrum.window", default Window::Hann, unit "-", range Range::OneOf(Window::NAMES);
        /// Time between published spectra, on the message stamps.
        period: f64 = "spectrum.period", default 1.0, unit "s", range Range::Float { min: 0.001, max: 3600.0 };
    }
}

pub fn param_set() -> ParamSet {
    ParamSet::new(SpectrumParams::SPECS)
}

/// Parameters that cannot change while the node runs.
pub const READ_ONLY: &[&str] = &[];
