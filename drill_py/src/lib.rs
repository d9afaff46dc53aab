use pyo3::prelude::*;
#[pymodule]
fn drill_core(_m: &Bound<'_, PyModule>) -> PyResult<()> { Ok(()) }
