//! The Python module `drill_core`: a thin shell over the Rust crate of the same name. Every run
//! is built by `drill_core::sim::request`, as `drill_sim run` builds it, so the same settings
//! give the same samples, bit for bit, from Python and from the command line.

use drill_core::control::{ControlStack, Sensors};
use drill_core::model::{idx, BrakeActuator, DrillString, HeldInputs, Inputs, State};
use drill_core::nodes::{Model, ModelError};
use drill_core::params::Value;
use drill_core::sim::map::{
    describe_config, evaluate_cell, map_csv_row, settle_at, DEFAULT_MUS, DEFAULT_TRANSIENT,
    MAP_CSV_HEADER, STICK_THRESHOLD,
};
use drill_core::sim::request::{parse_brake, summarize, ControllerChoice, RunError, RunRequest};
use drill_core::sim::rig_tune::{BrakeProfile, RigCase, RigOutcome};
use drill_core::sim::sweep::{
    BrakeMode, PreparedSweep, SweepConfig, SweepRequest, BRAKE_AT, BRAKE_FORCE,
    CSV_HEADER as SWEEP_CSV_HEADER, DURATION, RAMP_TIME, SAMPLE_RATE, SWEEP_CONTROLLER,
    TABLE_4_4_RPM, WINDOW_FROM,
};
use drill_core::sim::tune::{Refinement, Score};
use drill_core::sim::tune_request::{
    Controls, JobResult, PreparedTune, RigOptions, TuneJob, TuneRequest,
};
use drill_core::sim::{
    window_metrics, write_csv, Integrator, MapConfig, MapGrid, RunSpec, Sample, Settled, Settling,
    Start, Stepper, StickSlipRule, CSV_HEADER,
};
use drill_core::spectra::{amplitude_spectrum, stick_slip_severity, stick_time_fraction, Window};
use numpy::ndarray::{ArrayView1, ShapeBuilder};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyBool, PyDict, PyFloat, PyInt, PyList, PyString};
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::OnceLock;

const CSV_COLUMNS: usize = CSV_HEADER.len();

type Column<'py> = Bound<'py, PyArray1<f64>>;

create_exception!(
    drill_core,
    ParamsFileError,
    PyValueError,
    "A params file that cannot be read or holds a bad value; the message names the file and line."
);
create_exception!(
    drill_core,
    SimulationError,
    PyRuntimeError,
    "A run that could not finish (it diverged, or an adaptive integrator gave up)."
);

fn run_err(e: RunError) -> PyErr {
    match e {
        RunError::Usage(m) => PyValueError::new_err(m),
        RunError::ParamsFile(f) => ParamsFileError::new_err(f.to_string()),
        RunError::Sim(s) => SimulationError::new_err(s.to_string()),
    }
}

fn model_err(e: ModelError) -> PyErr {
    run_err(e.into())
}

/// One path or a list of paths (a `str` is a sequence too, so it is tried first).
fn paths(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<PathBuf>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    if obj.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(p) = obj.extract::<PathBuf>() {
        return Ok(vec![p]);
    }
    obj.extract::<Vec<PathBuf>>()
        .map_err(|_| PyValueError::new_err("params file: expected a path or a list of paths"))
}

/// `{"bit.radius": 0.2}` as the `NAME=VALUE` text of `-p`, so that the same parser and the
/// same errors apply. Floats print in Rust's shortest round-trip form: the value is exact.
fn overrides(obj: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(d) = obj else {
        return Ok(Vec::new());
    };
    let mut out = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let name: String = k
            .extract()
            .map_err(|_| PyValueError::new_err("params: names must be strings"))?;
        out.push(format!("{name}={}", value_text(&name, &v)?));
    }
    Ok(out)
}

fn value_text(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "params: '{name}' = {x} is not a finite number"
            )));
        }
        return Ok(format!("{x:?}"));
    }
    if v.is_instance_of::<PyString>() {
        return v.extract();
    }
    if let Ok(list) = v.cast::<PyList>() {
        let items: Vec<String> = list
            .iter()
            .map(|x| value_text(name, &x))
            .collect::<PyResult<_>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    if let Ok(x) = v.extract::<f64>() {
        return value_text(name, &PyFloat::new(v.py(), x).into_any());
    }
    Err(PyValueError::new_err(format!(
        "params: '{name}': expected a number, string, bool or list, got {}",
        v.get_type().name()?
    )))
}

fn finite(flag: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{flag}: '{v}' is not a finite number"
        )))
    }
}

fn positive(flag: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{flag}: '{v}' must be a finite number greater than zero"
        )))
    }
}

fn non_negative(flag: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{flag}: '{v}' must be a finite number, not negative"
        )))
    }
}

/// A brake command as `drill_sim run --brake` takes it: `"10:ramp:1:3"`.
fn brakes(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<(f64, drill_core::model::BrakeCommand)>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    let specs: Vec<String> = if let Ok(s) = obj.extract::<String>() {
        vec![s]
    } else {
        obj.extract().map_err(|_| {
            PyValueError::new_err("brake: expected 'TIME:MODE:FORCE[:RAMP]' or a list of them")
        })?
    };
    specs
        .iter()
        .map(|s| parse_brake(s).map_err(run_err))
        .collect()
}

/// A 1-D float64 array from NumPy or any sequence of numbers; empty or non-finite is refused.
fn series(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray1<f64>>() {
        a.as_array().to_vec()
    } else {
        obj.extract().map_err(|_| {
            PyValueError::new_err(format!("{what}: expected a 1-D array of numbers"))
        })?
    };
    if v.is_empty() {
        return Err(PyValueError::new_err(format!("{what}: the array is empty")));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: element {i} is {} (not finite)",
            v[i]
        )));
    }
    Ok(v)
}

/// The result of [`simulate`]: the recorded samples as `drill_sim run --csv` writes them. Frozen:
/// the samples never change after the run, which is what lets the column arrays be views of them.
#[pyclass(frozen, module = "drill_core")]
struct Run {
    samples: Vec<Sample>,
    spec: RunSpec,
    steady: Option<f64>,
    metrics_from: f64,
    /// The summary's two spectra cost more than a third of the run: made on first use.
    summary: OnceLock<String>,
}

/// Where each CSV column lives in a [`Sample`], in f64s from its start.
fn column_offsets() -> [usize; CSV_COLUMNS] {
    use std::mem::offset_of;
    let f = [
        offset_of!(Sample, t),
        offset_of!(Sample, omega_top),
        offset_of!(Sample, omega_bit),
        offset_of!(Sample, twist),
        offset_of!(Sample, tob),
        offset_of!(Sample, motor_torque),
        offset_of!(Sample, wob),
        offset_of!(Sample, string_torque),
        offset_of!(Sample, theta_top),
        offset_of!(Sample, theta_bit),
        offset_of!(Sample, current),
        offset_of!(Sample, voltage),
        offset_of!(Sample, brake_force),
        offset_of!(Sample, brake_torque),
        offset_of!(Sample, setpoint),
        offset_of!(Sample, wob_command),
        offset_of!(Sample, torque_command),
        offset_of!(Sample, omega_bit_est),
        offset_of!(Sample, tob_est),
        offset_of!(Sample, omega_top_measured),
        offset_of!(Sample, omega_bit_measured),
        offset_of!(Sample, twist_measured),
    ];
    f.map(|b| b / std::mem::size_of::<f64>())
}

fn metrics_dict<'py>(
    py: Python<'py>,
    m: &drill_core::sim::Metrics,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("window_from", m.from)?;
    d.set_item("window_to", m.to)?;
    d.set_item("severity", m.severity)?;
    d.set_item("stick_fraction", m.stick_fraction)?;
    d.set_item("dominant_frequency", m.dominant_frequency)?;
    d.set_item("dominant_amplitude", m.dominant_amplitude)?;
    d.set_item("omega_min", m.omega_min)?;
    d.set_item("omega_max", m.omega_max)?;
    d.set_item("omega_mean", m.omega_mean)?;
    d.set_item("max_motor_torque", m.max_motor_torque)?;
    d.set_item("max_string_torque", m.max_string_torque)?;
    Ok(d)
}

#[pymethods]
impl Run {
    /// The column's samples as a read-only float64 array: a strided view of the run's own
    /// buffer, not a copy (the array keeps the run alive).
    fn __getitem__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let i = CSV_HEADER.iter().position(|c| *c == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column '{name}'; the columns are {}",
                CSV_HEADER.join(", ")
            ))
        })?;
        let samples = &slf.get().samples;
        const STRIDE: usize = std::mem::size_of::<Sample>() / std::mem::size_of::<f64>();
        const _: () = assert!(STRIDE * std::mem::size_of::<f64>() == std::mem::size_of::<Sample>());
        // SAFETY: Sample holds only f64 fields, so the buffer is `len * STRIDE` properly
        // aligned f64s and column `i` is every STRIDE-th from its offset; the view stays within
        // the Vec. The Vec is never written or moved after the run (Run is frozen and owns it),
        // and the array holds a reference to the Run, so the memory outlives the array.
        let array = unsafe {
            let base = (samples.as_ptr() as *const f64).add(column_offsets()[i]);
            let view = ArrayView1::from_shape_ptr([samples.len()].strides([STRIDE]), base);
            PyArray1::borrow_from_array(&view, slf.clone().into_any())
        };
        array.call_method(
            "setflags",
            (),
            Some(&[("write", false)].into_py_dict(slf.py())?),
        )?;
        Ok(array)
    }

    fn __len__(&self) -> usize {
        self.samples.len()
    }

    fn __contains__(&self, name: &str) -> bool {
        CSV_HEADER.contains(&name)
    }

    fn __repr__(&self) -> String {
        format!(
            "<drill_core.Run: {} samples, t = 0..{} s>",
            self.samples.len(),
            self.samples.last().map_or(0.0, |s| s.t)
        )
    }

    /// The CSV's column names, in its order.
    #[getter]
    fn columns(&self) -> Vec<&'static str> {
        CSV_HEADER.to_vec()
    }

    /// The metrics `drill_sim run` prints, over its default window (or `metrics_from`).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.metrics_window(py, self.metrics_from, f64::INFINITY)
    }

    /// The summary lines `drill_sim run` prints on standard error, after its first lines.
    #[getter]
    fn summary(&self) -> &str {
        self.summary
            .get_or_init(|| summarize(self.steady, &self.spec, &self.samples, self.metrics_from))
    }

    /// The metrics over `from_ <= t <= to` (stick threshold 0.1 rad/s, as the maps use).
    #[pyo3(signature = (from_, to = f64::INFINITY))]
    fn metrics_window<'py>(
        &self,
        py: Python<'py>,
        from_: f64,
        to: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let from_ = finite("from_", from_)?;
        if to.is_nan() {
            return Err(PyValueError::new_err("to: NaN is not a time"));
        }
        let m = window_metrics(&self.samples, from_, to, STICK_THRESHOLD).ok_or_else(|| {
            PyValueError::new_err(format!(
                "metrics: window from {from_} s to {to} s holds fewer than 4 samples"
            ))
        })?;
        metrics_dict(py, &m)
    }

    /// Writes the samples as `drill_sim run --csv` does, byte for byte.
    fn to_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let samples = &self.samples;
        py.detach(|| {
            let f = File::create(&path).map_err(|e| format!("--csv {}: {e}", path.display()))?;
            write_csv(BufWriter::new(f), samples).map_err(|e| format!("writing CSV: {e}"))
        })
        .map_err(PyOSError::new_err)
    }
}

/// Runs one simulation from rest, as `drill_sim run` with the same options would.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, controller = None, setpoint = 6.0, mu = None, wob = None,
    load_at = None, duration = 60.0, dt = None, integrator = None, brake = None,
    record_every = 1, metrics_from = None, wob_regulation = None, observer = false, params = None
))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    params_file: Option<&Bound<'_, PyAny>>,
    controller: Option<String>,
    setpoint: f64,
    mu: Option<f64>,
    wob: Option<f64>,
    load_at: Option<f64>,
    duration: f64,
    dt: Option<f64>,
    integrator: Option<String>,
    brake: Option<&Bound<'_, PyAny>>,
    record_every: i64,
    metrics_from: Option<f64>,
    wob_regulation: Option<String>,
    observer: bool,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Run> {
    if record_every < 1 {
        return Err(PyValueError::new_err(format!(
            "--record-every: {record_every} must be at least 1"
        )));
    }
    let request = RunRequest {
        params: paths(params_file)?,
        overrides: overrides(params)?,
        controller: ControllerChoice {
            controller,
            wob_regulation,
            observer,
        },
        setpoint: finite("--setpoint", setpoint)?,
        mu: mu.map(|v| finite("--mu", v)).transpose()?,
        wob: wob.map(|v| finite("--wob", v)).transpose()?,
        load_at: load_at.map(|v| non_negative("--load-at", v)).transpose()?,
        duration: positive("--duration", duration)?,
        dt: dt.map(|v| positive("--dt", v)).transpose()?,
        integrator,
        brake: brakes(brake)?,
        record_every: record_every as usize,
    };
    let metrics_from = metrics_from
        .map(|v| non_negative("--metrics-from", v))
        .transpose()?;
    let mut prepared = request.prepare().map_err(run_err)?;
    // Only the run itself needs no Python: other threads run meanwhile.
    let run = py.detach(|| prepared.simulate()).map_err(run_err)?;
    let from = metrics_from.unwrap_or_else(|| prepared.default_metrics_from());
    Ok(Run {
        samples: run.samples,
        steady: prepared.steady_string_torque(from),
        spec: prepared.spec,
        metrics_from: from,
        summary: OnceLock::new(),
    })
}

fn load_model(
    params_file: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Model> {
    Model::load_files(&paths(params_file)?, &overrides(params)?, "--param").map_err(model_err)
}

/// The parameters with the controller flags set, as every simulating subcommand takes them.
fn controlled_model(
    params_file: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
    choice: ControllerChoice,
) -> PyResult<Model> {
    let mut model = load_model(params_file, params)?;
    choice.apply(&mut model).map_err(model_err)?;
    Ok(model)
}

/// The two-DOF string stepped by hand, for a controller of your own. It holds the state, the
/// last drive command and WOB; [`Plant::sensors`] gives what the batch runner hands its
/// controller each period (the true state: no measurement chain).
#[pyclass(module = "drill_core")]
struct Plant {
    plant: DrillString,
    integrator: Integrator,
    stepper: Stepper,
    brake: BrakeActuator,
    friction: f64,
    x: State,
    /// The last step's drive command and WOB.
    voltage: f64,
    wob: f64,
    /// Time is `t0 + n dt` while dt stays the same, as the batch runner counts it.
    t0: f64,
    n: u64,
    dt: f64,
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (params_file = None, /, *, mu = None, integrator = None, params = None))]
    fn new(
        params_file: Option<&Bound<'_, PyAny>>,
        mu: Option<f64>,
        integrator: Option<String>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut model = load_model(params_file, params)?;
        if let Some(mu) = mu {
            model
                .set(
                    "--mu",
                    "bit_rock.friction_coefficient",
                    Value::Double(finite("--mu", mu)?),
                )
                .map_err(model_err)?;
        }
        if let Some(i) = integrator {
            model
                .set("--integrator", "sim.integrator", Value::Str(i.into()))
                .map_err(model_err)?;
        }
        if model.string_params().model != drill_core::model::StringModel::TwoDof {
            return Err(PyValueError::new_err(
                "Plant: only the two-DOF string (string.model: two_dof) can be stepped from Python",
            ));
        }
        let p = model.plant_params();
        let integrator = Integrator::from_params(&p);
        Ok(Self {
            plant: DrillString::new(&p),
            stepper: integrator.stepper(),
            integrator,
            brake: BrakeActuator::new(p.brake_max_force),
            friction: p.bit_rock_friction_coefficient,
            x: State::zeros(),
            voltage: 0.0,
            wob: 0.0,
            t0: 0.0,
            n: 0,
            dt: p.sim_dt,
        })
    }

    /// Back to rest at t = 0.
    fn reset(&mut self) {
        self.x = State::zeros();
        self.stepper = self.integrator.stepper();
        self.voltage = 0.0;
        self.wob = 0.0;
        self.t0 = 0.0;
        self.n = 0;
    }

    /// Simulated time [s].
    #[getter]
    fn t(&self) -> f64 {
        self.t0 + self.n as f64 * self.dt
    }

    /// `sim.dt` of the parameters [s]: the period the batch runner uses.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The state: t, omega_top, omega_bit, twist, current, theta_top, theta_bit.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", self.t())?;
        d.set_item("omega_top", self.x[idx::OMEGA_TOP])?;
        d.set_item("omega_bit", self.x[idx::OMEGA_BIT])?;
        d.set_item("twist", self.x[idx::TWIST])?;
        d.set_item("current", self.x[idx::CURRENT])?;
        d.set_item("theta_top", self.x[idx::THETA_TOP])?;
        d.set_item("theta_bit", self.x[idx::THETA_TOP] + self.x[idx::TWIST])?;
        Ok(d)
    }

    /// What a controller reads now: t, omega_top, omega_bit, motor_current (at the last
    /// command) and torque_on_bit (rock and brake, at the last WOB), as the batch runner
    /// computes them.
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.t();
        let held = Inputs {
            drive_command: 0.0,
            weight_on_bit: self.wob,
            friction_coefficient: self.friction,
            brake: self.brake.profile(),
        };
        let o = self.plant.outputs(t, &self.x, &held);
        let d = PyDict::new(py);
        d.set_item("t", t)?;
        d.set_item("omega_top", self.x[idx::OMEGA_TOP])?;
        d.set_item("omega_bit", self.x[idx::OMEGA_BIT])?;
        d.set_item(
            "motor_current",
            self.plant.motor_current(&self.x, self.voltage),
        )?;
        d.set_item("torque_on_bit", o.torque_on_bit + o.brake_torque)?;
        Ok(d)
    }

    /// Holds `command` (the drive's voltage) and `wob` [N] for `dt` seconds and advances.
    #[pyo3(signature = (command, dt, wob = 0.0))]
    fn step(&mut self, py: Python<'_>, command: f64, dt: f64, wob: f64) -> PyResult<()> {
        let command = finite("command", command)?;
        let dt = positive("dt", dt)?;
        let wob = non_negative("wob", wob)?;
        if dt != self.dt {
            self.t0 = self.t();
            self.n = 0;
            self.dt = dt;
        }
        let t = self.t();
        let t_end = self.t0 + (self.n + 1) as f64 * dt;
        let inputs = Inputs {
            drive_command: command,
            weight_on_bit: wob,
            friction_coefficient: self.friction,
            brake: self.brake.profile(),
        };
        let (plant, stepper, x) = (&self.plant, &mut self.stepper, &self.x);
        let next = py
            .detach(|| stepper.advance(&HeldInputs { plant, inputs }, t, x, dt, t_end))
            .map_err(|e| SimulationError::new_err(e.to_string()))?;
        if !next.iter().all(|v| v.is_finite()) {
            return Err(SimulationError::new_err(format!(
                "the simulation diverged at t = {t} s"
            )));
        }
        self.x = next;
        self.voltage = command;
        self.wob = wob;
        self.n += 1;
        Ok(())
    }
}

/// The control loop of the parameters (observer, speed controller, drive, WOB regulation),
/// stepped by hand.
#[pyclass(module = "drill_core")]
struct Controller {
    /// A mutex only because a class Python may share between threads must be `Sync`; the
    /// `&mut self` of each method already excludes a second user.
    stack: std::sync::Mutex<ControlStack>,
}

impl Controller {
    fn stack(&self) -> std::sync::MutexGuard<'_, ControlStack> {
        // A panic cannot leave the stack half-stepped in a way a later step would notice more
        // than a fresh call does, so a poisoned lock is taken as it is.
        self.stack.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn sensor(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    let v = d
        .get_item(key)?
        .ok_or_else(|| PyKeyError::new_err(format!("sensors: missing '{key}'")))?
        .extract::<f64>()?;
    finite(&format!("sensors['{key}']"), v)
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (params_file = None, /, *, controller = None, wob_regulation = None,
                        observer = false, params = None))]
    fn new(
        params_file: Option<&Bound<'_, PyAny>>,
        controller: Option<String>,
        wob_regulation: Option<String>,
        observer: bool,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let choice = ControllerChoice {
            controller,
            wob_regulation,
            observer,
        };
        let (_, stack) = controlled_model(params_file, params, choice)?.build();
        Ok(Self {
            stack: std::sync::Mutex::new(stack),
        })
    }

    /// The speed controller's name, as `drill_sim run` prints it.
    #[getter]
    fn name(&self) -> &'static str {
        self.stack().controller_name()
    }

    fn reset(&mut self) {
        self.stack().reset();
    }

    /// One control period: `sensors` as `Plant.sensors()` gives them. Returns voltage,
    /// torque_command (NaN for a voltage command), weight_on_bit, brake_relief (how far WOB
    /// regulation eases a brake_command given in `sensors`), omega_bit_est and tob_est.
    #[pyo3(signature = (sensors, setpoint, wob_command, dt))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        sensors: &Bound<'py, PyDict>,
        setpoint: f64,
        wob_command: f64,
        dt: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = Sensors {
            t: sensor(sensors, "t")?,
            omega_top: sensor(sensors, "omega_top")?,
            omega_bit: sensor(sensors, "omega_bit")?,
            motor_current: sensor(sensors, "motor_current")?,
            torque_on_bit: sensor(sensors, "torque_on_bit")?,
            // Only the lab rig's brake has a command; without the key there is none.
            brake_command: match sensors.get_item("brake_command")? {
                Some(_) => sensor(sensors, "brake_command")?,
                None => 0.0,
            },
        };
        let a = self.stack().step(
            &s,
            finite("setpoint", setpoint)?,
            non_negative("wob_command", wob_command)?,
            positive("dt", dt)?,
        );
        let d = PyDict::new(py);
        d.set_item("voltage", a.voltage)?;
        d.set_item("torque_command", a.torque_command.unwrap_or(f64::NAN))?;
        d.set_item("weight_on_bit", a.weight_on_bit)?;
        d.set_item("brake_relief", a.brake_relief)?;
        d.set_item("omega_bit_est", a.estimate.omega_bit)?;
        d.set_item("tob_est", a.estimate.torque_on_bit)?;
        Ok(d)
    }
}

/// The single-sided amplitude spectrum the core computes (mean removed): (frequencies, amplitudes).
#[pyfunction]
#[pyo3(signature = (signal, sample_rate, window = "hann"))]
fn spectrum<'py>(
    py: Python<'py>,
    signal: &Bound<'py, PyAny>,
    sample_rate: f64,
    window: &str,
) -> PyResult<(Column<'py>, Column<'py>)> {
    let x = series("signal", signal)?;
    let fs = positive("sample_rate", sample_rate)?;
    let w = match window {
        "hann" => Window::Hann,
        "rectangular" => Window::Rectangular,
        _ => {
            return Err(PyValueError::new_err(format!(
                "window '{window}': expected hann or rectangular"
            )))
        }
    };
    let s = py.detach(|| amplitude_spectrum(&x, fs, w));
    Ok((
        PyArray1::from_vec(py, s.frequencies),
        PyArray1::from_vec(py, s.magnitudes),
    ))
}

/// Stick-slip severity (max − min) / (2 |mean|) of a bit-speed series.
#[pyfunction]
fn severity(omega: &Bound<'_, PyAny>) -> PyResult<f64> {
    Ok(stick_slip_severity(&series("omega", omega)?))
}

/// Share of the samples with |omega| below `threshold` [rad/s].
#[pyfunction]
#[pyo3(signature = (omega, threshold = STICK_THRESHOLD))]
fn stick_fraction(omega: &Bound<'_, PyAny>, threshold: f64) -> PyResult<f64> {
    Ok(stick_time_fraction(
        &series("omega", omega)?,
        non_negative("threshold", threshold)?,
    ))
}

/// What every map function shares: the loaded parameters with the controller flags, and the
/// cells' timing, each checked as `drill_sim map` checks its flags.
struct MapSetup {
    model: Model,
    p: drill_core::model::PlantParams,
    cp: drill_core::control::ControllerParams,
    cfg: MapConfig,
}

#[allow(clippy::too_many_arguments)]
fn map_setup(
    params_file: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
    choice: ControllerChoice,
    start: &str,
    transient: f64,
    window: f64,
    settle_horizon: f64,
) -> PyResult<MapSetup> {
    let model = controlled_model(params_file, params, choice)?;
    let start = match start {
        "loaded" => Start::Loaded,
        "rest" => Start::Rest,
        _ => {
            return Err(PyValueError::new_err(format!(
                "--start '{start}': expected loaded or rest"
            )))
        }
    };
    let cfg = MapConfig {
        start,
        settling: Settling {
            horizon: positive("--settle-horizon", settle_horizon)?,
            ..Settling::default()
        },
        transient: non_negative("--transient", transient)?,
        window: positive("--window", window)?,
        rule: StickSlipRule::default(),
    };
    Ok(MapSetup {
        p: model.plant_params(),
        cp: model.controller_params(),
        model,
        cfg,
    })
}

impl MapSetup {
    /// A μ, WOB and brake force the parameters accept (the errors name the map's flags).
    fn check(&self, mu: f64, wob: f64, brake_force: f64) -> PyResult<()> {
        let mu = non_negative("--mu", mu)?;
        let wob = non_negative("--wob", wob)?;
        self.model
            .clone()
            .set("--mu", "bit_rock.friction_coefficient", Value::Double(mu))
            .map_err(model_err)?;
        self.model
            .clone()
            .set("--wob", "bit_rock.weight_on_bit", Value::Double(wob))
            .map_err(model_err)?;
        let brake_force = non_negative("--brake-force", brake_force)?;
        if brake_force > self.p.brake_max_force {
            return Err(PyValueError::new_err(format!(
                "--brake-force {brake_force} N exceeds brake.max_force {} N",
                self.p.brake_max_force
            )));
        }
        Ok(())
    }
}

/// One cell of `drill_sim map`: its settling (or `settle`, `(settled, time)` from
/// [`map_settle`] of its setpoint), run and metrics, as a dict keyed by the map CSV's columns,
/// plus `row`, the cell's line of that CSV.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, setpoint, mu = None, wob = None, brake_force = 0.0,
    controller = None, start = "loaded", transient = DEFAULT_TRANSIENT, window = 40.0,
    settle_horizon = 60.0, wob_regulation = None, observer = false, params = None, settle = None
))]
#[allow(clippy::too_many_arguments)]
fn map_cell<'py>(
    py: Python<'py>,
    params_file: Option<&Bound<'py, PyAny>>,
    setpoint: f64,
    mu: Option<f64>,
    wob: Option<f64>,
    brake_force: f64,
    controller: Option<String>,
    start: &str,
    transient: f64,
    window: f64,
    settle_horizon: f64,
    wob_regulation: Option<String>,
    observer: bool,
    params: Option<&Bound<'py, PyDict>>,
    settle: Option<(bool, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let choice = ControllerChoice {
        controller,
        wob_regulation,
        observer,
    };
    let m = map_setup(
        params_file,
        params,
        choice,
        start,
        transient,
        window,
        settle_horizon,
    )?;
    let setpoint = positive("--setpoints", setpoint)?;
    let mu = mu.unwrap_or(m.p.bit_rock_friction_coefficient);
    let wob = wob.unwrap_or(m.p.bit_rock_weight_on_bit);
    m.check(mu, wob, brake_force)?;
    let settle = settle
        .map(|(settled, time)| {
            non_negative("settle time", time).map(|time| Settled { time, settled })
        })
        .transpose()?;
    let cell = py
        .detach(|| {
            let settle = match settle {
                Some(s) => s,
                None => settle_at(&m.p, &m.cp, setpoint, &m.cfg)?,
            };
            evaluate_cell(&m.p, &m.cp, setpoint, mu, wob, brake_force, settle, &m.cfg)
        })
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
    row_dict(py, MAP_CSV_HEADER, map_csv_row(&cell, m.cfg.start))
}

/// A CSV row as a dict keyed by its columns (`true`/`false` as bools, numbers as floats, other
/// text as it is), plus `row`, the line itself.
fn row_dict<'py>(py: Python<'py>, header: &[&str], row: String) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, text) in header.iter().zip(row.split(',')) {
        match (text, text.parse::<f64>()) {
            ("true" | "false", _) => d.set_item(*name, text == "true")?,
            (_, Ok(v)) => d.set_item(*name, v)?,
            (_, Err(_)) => d.set_item(*name, text)?,
        }
    }
    d.set_item("row", row)?;
    Ok(d)
}

/// The settling of the unloaded start-up at `setpoint` that every map cell at that setpoint
/// shares: `(settled, time)`, for [`map_cell`]'s `settle`.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, setpoint, controller = None, settle_horizon = 60.0,
    wob_regulation = None, observer = false, params = None
))]
#[allow(clippy::too_many_arguments)]
fn map_settle(
    py: Python<'_>,
    params_file: Option<&Bound<'_, PyAny>>,
    setpoint: f64,
    controller: Option<String>,
    settle_horizon: f64,
    wob_regulation: Option<String>,
    observer: bool,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<(bool, f64)> {
    let choice = ControllerChoice {
        controller,
        wob_regulation,
        observer,
    };
    let m = map_setup(
        params_file,
        params,
        choice,
        "loaded",
        0.0,
        1.0,
        settle_horizon,
    )?;
    let setpoint = positive("--setpoints", setpoint)?;
    let s = py
        .detach(|| settle_at(&m.p, &m.cp, setpoint, &m.cfg))
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
    Ok((s.settled, s.time))
}

/// A whole map as `drill_sim map` lays it out, without running it: the controller's name (for
/// the file name), the CSV's `# ` comment lines, and every cell in map order as
/// `(setpoint index, setpoint, mu, wob, brake_force)`. `mu` defaults to drill_sim map's
/// 0.09, 0.2, 0.3, 0.4 (the parameters' one μ with `brake_force`), `wob` to the parameters'.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, setpoints, mu = None, wob = None, brake_force = None,
    controller = None, start = "loaded", transient = DEFAULT_TRANSIENT, window = 40.0,
    settle_horizon = 60.0, wob_regulation = None, observer = false, params = None
))]
#[allow(clippy::too_many_arguments)]
fn map_plan<'py>(
    py: Python<'py>,
    params_file: Option<&Bound<'py, PyAny>>,
    setpoints: Vec<f64>,
    mu: Option<Vec<f64>>,
    wob: Option<Vec<f64>>,
    brake_force: Option<Vec<f64>>,
    controller: Option<String>,
    start: &str,
    transient: f64,
    window: f64,
    settle_horizon: f64,
    wob_regulation: Option<String>,
    observer: bool,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let files = paths(params_file)?;
    let choice = ControllerChoice {
        controller,
        wob_regulation,
        observer,
    };
    let m = map_setup(
        params_file,
        params,
        choice,
        start,
        transient,
        window,
        settle_horizon,
    )?;
    if setpoints.is_empty() {
        return Err(PyValueError::new_err("--setpoints: the list is empty"));
    }
    for &sp in &setpoints {
        positive("--setpoints", sp)?;
    }
    let mus = match (mu, &brake_force) {
        (Some(g), _) => g,
        (None, Some(_)) => vec![m.p.bit_rock_friction_coefficient],
        (None, None) => DEFAULT_MUS.to_vec(),
    };
    let wobs = wob.unwrap_or_else(|| vec![m.p.bit_rock_weight_on_bit]);
    for (what, list) in [("--mu", &mus), ("--wob", &wobs)] {
        if list.is_empty() {
            return Err(PyValueError::new_err(format!("{what}: the list is empty")));
        }
    }
    for &mu in &mus {
        m.check(mu, m.p.bit_rock_weight_on_bit, 0.0)?;
    }
    for &w in &wobs {
        m.check(m.p.bit_rock_friction_coefficient, w, 0.0)?;
    }
    for &f in brake_force.iter().flatten() {
        m.check(
            m.p.bit_rock_friction_coefficient,
            m.p.bit_rock_weight_on_bit,
            f,
        )?;
    }
    let grid = MapGrid {
        setpoints,
        mus,
        wobs,
        brake_forces: brake_force,
    };
    let cells = grid.cells();
    let mut comments = vec![format!(
        "drill_sim map: params {}, controller {}, {} cells",
        described(&files),
        m.cp.mode,
        cells.len()
    )];
    comments.extend(describe_config(&m.cfg));
    let d = PyDict::new(py);
    d.set_item("controller", m.cp.mode.to_string())?;
    d.set_item("comments", comments)?;
    d.set_item("cells", cells)?;
    Ok(d)
}

/// The params files as `drill_sim` names them in header comments.
fn described(files: &[PathBuf]) -> String {
    if files.is_empty() {
        "built-in defaults".to_string()
    } else {
        files
            .iter()
            .map(|p| p.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

/// `drill_sim sweep`'s options, checked as its flags are.
#[allow(clippy::too_many_arguments)]
fn sweep_setup(
    params_file: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
    controller: String,
    rpm: Vec<f64>,
    brake_force: f64,
    brake_at: f64,
    ramp_time: f64,
    duration: f64,
    window_from: f64,
    sample_rate: f64,
    dt: Option<f64>,
    integrator: Option<String>,
) -> PyResult<(PreparedSweep, SweepRequest)> {
    if rpm.is_empty() {
        return Err(PyValueError::new_err("--rpm: the list is empty"));
    }
    for &r in &rpm {
        positive("--rpm", r)?;
    }
    let request = SweepRequest {
        params: paths(params_file)?,
        overrides: overrides(params)?,
        controller,
        dt: dt.map(|v| positive("--dt", v)).transpose()?,
        integrator,
        config: SweepConfig {
            rpms: rpm,
            brake_force: positive("--brake-force", brake_force)?,
            brake_at: positive("--brake-at", brake_at)?,
            ramp_time: positive("--ramp-time", ramp_time)?,
            duration: positive("--duration", duration)?,
            window_from: positive("--window-from", window_from)?,
            sample_rate: positive("--sample-rate", sample_rate)?,
            rule: StickSlipRule::default(),
        },
    };
    Ok((request.prepare().map_err(run_err)?, request))
}

/// A whole `drill_sim sweep` laid out without running it: the CSV's `# ` comment lines and
/// every case in row order as `(rpm, brake)`, brake one of none, sudden, ramp.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, rpm = TABLE_4_4_RPM.to_vec(), controller = SWEEP_CONTROLLER.to_string(),
    brake_force = BRAKE_FORCE, brake_at = BRAKE_AT, ramp_time = RAMP_TIME, duration = DURATION,
    window_from = WINDOW_FROM, sample_rate = SAMPLE_RATE, dt = None, integrator = None, params = None
))]
#[allow(clippy::too_many_arguments)]
fn sweep_plan<'py>(
    py: Python<'py>,
    params_file: Option<&Bound<'py, PyAny>>,
    rpm: Vec<f64>,
    controller: String,
    brake_force: f64,
    brake_at: f64,
    ramp_time: f64,
    duration: f64,
    window_from: f64,
    sample_rate: f64,
    dt: Option<f64>,
    integrator: Option<String>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (sweep, request) = sweep_setup(
        params_file,
        params,
        controller,
        rpm,
        brake_force,
        brake_at,
        ramp_time,
        duration,
        window_from,
        sample_rate,
        dt,
        integrator,
    )?;
    let cases: Vec<(f64, &str)> = sweep
        .config
        .cases()
        .into_iter()
        .map(|(rpm, b)| (rpm, b.name()))
        .collect();
    let d = PyDict::new(py);
    d.set_item(
        "comments",
        sweep
            .comments(&described(&request.params), &request.controller)
            .to_vec(),
    )?;
    d.set_item("cases", cases)?;
    d.set_item("controller", &request.controller)?;
    Ok(d)
}

/// One case of `drill_sim sweep` with the same flags: a dict keyed by SWEEP_COLUMNS, and `row`,
/// the case's line of its CSV.
#[pyfunction]
#[pyo3(signature = (
    params_file = None, /, *, rpm, brake, controller = SWEEP_CONTROLLER.to_string(),
    brake_force = BRAKE_FORCE, brake_at = BRAKE_AT, ramp_time = RAMP_TIME, duration = DURATION,
    window_from = WINDOW_FROM, sample_rate = SAMPLE_RATE, dt = None, integrator = None, params = None
))]
#[allow(clippy::too_many_arguments)]
fn sweep_case<'py>(
    py: Python<'py>,
    params_file: Option<&Bound<'py, PyAny>>,
    rpm: f64,
    brake: &str,
    controller: String,
    brake_force: f64,
    brake_at: f64,
    ramp_time: f64,
    duration: f64,
    window_from: f64,
    sample_rate: f64,
    dt: Option<f64>,
    integrator: Option<String>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let brake: BrakeMode =
        brake
            .parse()
            .map_err(|e: drill_core::sim::sweep::UnknownBrakeMode| {
                PyValueError::new_err(e.to_string())
            })?;
    let (sweep, _) = sweep_setup(
        params_file,
        params,
        controller,
        vec![rpm],
        brake_force,
        brake_at,
        ramp_time,
        duration,
        window_from,
        sample_rate,
        dt,
        integrator,
    )?;
    let case = py
        .detach(|| sweep.run_case(rpm, brake))
        .map_err(|e| run_err(e.worded()))?;
    row_dict(
        py,
        &SWEEP_CSV_HEADER.split(',').collect::<Vec<_>>(),
        drill_core::sim::sweep::csv_row(&case, &sweep.config),
    )
}

/// `drill_sim tune` with the same flags, its simulations handed out in batches: see
/// [`Tune::run`] and [`Tune::job`].
#[pyclass(frozen, module = "drill_core")]
struct Tune {
    tune: PreparedTune,
}

/// Why a tune stopped: the evaluator raised, or a local simulation failed.
enum TuneFail {
    Py(PyErr),
    Sim(drill_core::sim::SimError),
}

impl From<drill_core::sim::SimError> for TuneFail {
    fn from(e: drill_core::sim::SimError) -> Self {
        TuneFail::Sim(e)
    }
}

fn controls_to_py<'py>(py: Python<'py>, c: &Controls) -> PyResult<Bound<'py, PyAny>> {
    let s = &c.schedule;
    let t = (
        c.mode.name(),
        s.variable.name(),
        s.interpolation.name(),
        s.breakpoints.clone(),
        s.kp.clone(),
        s.ki.clone(),
        s.kd.clone(),
        s.derivative_filter,
        s.top_drive_speed_limit,
    );
    Ok(t.into_pyobject(py)?.into_any())
}

fn enum_of<T>(what: &str, name: &str, parse: fn(&str) -> Option<T>) -> PyResult<T> {
    parse(name).ok_or_else(|| PyValueError::new_err(format!("{what} '{name}' is unknown")))
}

fn controls_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Controls> {
    type T = (
        String,
        String,
        String,
        Vec<f64>,
        Vec<f64>,
        Vec<f64>,
        Vec<f64>,
        f64,
        f64,
    );
    let (
        mode,
        variable,
        interpolation,
        breakpoints,
        kp,
        ki,
        kd,
        derivative_filter,
        top_drive_speed_limit,
    ): T = obj.extract()?;
    // Every field of the schedule is given, so no default stands in for one.
    let schedule = drill_core::control::ScheduleParams {
        variable: enum_of(
            "schedule.variable",
            &variable,
            drill_core::control::ScheduleVariable::from_name,
        )?,
        interpolation: enum_of(
            "schedule.interpolation",
            &interpolation,
            drill_core::control::Interpolation::from_name,
        )?,
        breakpoints,
        kp,
        ki,
        kd,
        derivative_filter,
        top_drive_speed_limit,
    };
    Ok(Controls {
        mode: enum_of(
            "controller",
            &mode,
            drill_core::control::ControllerMode::from_name,
        )?,
        schedule,
    })
}

fn case_to_py(c: &RigCase) -> (f64, f64, Option<f64>) {
    let ramp = match c.profile {
        BrakeProfile::Sudden => None,
        BrakeProfile::Ramped(t) => Some(t),
    };
    (c.setpoint, c.brake_force, ramp)
}

fn case_from_py((setpoint, brake_force, ramp): (f64, f64, Option<f64>)) -> RigCase {
    RigCase {
        setpoint,
        brake_force,
        profile: ramp.map_or(BrakeProfile::Sudden, BrakeProfile::Ramped),
    }
}

fn job_to_py<'py>(py: Python<'py>, job: &TuneJob) -> PyResult<Bound<'py, PyAny>> {
    let t = match job {
        TuneJob::Score(c) => ("score", controls_to_py(py, c)?)
            .into_pyobject(py)?
            .into_any(),
        TuneJob::Check(c, start) => ("check", controls_to_py(py, c)?, start.name())
            .into_pyobject(py)?
            .into_any(),
        TuneJob::Case(c, case) => ("case", controls_to_py(py, c)?, case_to_py(case))
            .into_pyobject(py)?
            .into_any(),
    };
    Ok(t)
}

fn job_from_py(obj: &Bound<'_, PyAny>) -> PyResult<TuneJob> {
    let kind: String = obj.get_item(0)?.extract()?;
    let controls = controls_from_py(&obj.get_item(1)?)?;
    match kind.as_str() {
        "score" => Ok(TuneJob::Score(controls)),
        "check" => {
            let start: String = obj.get_item(2)?.extract()?;
            let start = match start.as_str() {
                "loaded" => Start::Loaded,
                "rest" => Start::Rest,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "start '{start}': expected loaded or rest"
                    )))
                }
            };
            Ok(TuneJob::Check(controls, start))
        }
        "case" => Ok(TuneJob::Case(
            controls,
            case_from_py(obj.get_item(2)?.extract()?),
        )),
        _ => Err(PyValueError::new_err(format!(
            "tune job '{kind}': expected score, check or case"
        ))),
    }
}

type ScoreTuple = (usize, usize, usize, f64, f64, f64, f64);
type OutcomeTuple = ((f64, f64, Option<f64>), f64, f64, f64, Option<f64>);

fn result_to_py<'py>(py: Python<'py>, r: &JobResult) -> PyResult<Bound<'py, PyAny>> {
    Ok(match r {
        JobResult::Score(s) => {
            let t: ScoreTuple = (
                s.unsettled,
                s.stick_slip,
                s.stalls,
                s.severity,
                s.stall_time,
                s.settle,
                s.settle_mean,
            );
            ("score", t).into_pyobject(py)?.into_any()
        }
        JobResult::Line(l) => ("line", l.as_str()).into_pyobject(py)?.into_any(),
        JobResult::Outcome(o) => {
            let t: OutcomeTuple = (
                case_to_py(&o.case),
                o.severity_before,
                o.amplitude_after,
                o.dip,
                o.recovery,
            );
            ("outcome", t).into_pyobject(py)?.into_any()
        }
    })
}

fn result_from_py(obj: &Bound<'_, PyAny>) -> PyResult<JobResult> {
    let kind: String = obj.get_item(0)?.extract()?;
    let v = obj.get_item(1)?;
    match kind.as_str() {
        "score" => {
            let (unsettled, stick_slip, stalls, severity, stall_time, settle, settle_mean): ScoreTuple = v.extract()?;
            Ok(JobResult::Score(Score {
                unsettled,
                stick_slip,
                stalls,
                severity,
                stall_time,
                settle,
                settle_mean,
            }))
        }
        "line" => Ok(JobResult::Line(v.extract()?)),
        "outcome" => {
            let (case, severity_before, amplitude_after, dip, recovery): OutcomeTuple =
                v.extract()?;
            Ok(JobResult::Outcome(RigOutcome {
                case: case_from_py(case),
                severity_before,
                amplitude_after,
                dip,
                recovery,
            }))
        }
        _ => Err(PyValueError::new_err(format!(
            "tune result '{kind}': expected score, line or outcome"
        ))),
    }
}

#[pymethods]
impl Tune {
    /// Loads the parameters and checks the options as `drill_sim tune` does (ValueError names
    /// the flag). Nothing is simulated yet.
    #[new]
    #[pyo3(signature = (
        params_file = None, /, *, mu = None, setpoints = None, derivative_filter = None,
        no_verify = false, check_only = false, refine = 6, passes = 2, brake_forces = None,
        ramp_time = None, hold_out = None, brake_at = None, duration = None, kp = None, ki = None,
        params = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params_file: Option<&Bound<'_, PyAny>>,
        mu: Option<Vec<f64>>,
        setpoints: Option<Vec<f64>>,
        derivative_filter: Option<f64>,
        no_verify: bool,
        check_only: bool,
        refine: usize,
        passes: u32,
        brake_forces: Option<Vec<f64>>,
        ramp_time: Option<f64>,
        hold_out: Option<Vec<String>>,
        brake_at: Option<f64>,
        duration: Option<f64>,
        kp: Option<Vec<f64>>,
        ki: Option<Vec<f64>>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if no_verify && check_only {
            return Err(PyValueError::new_err(
                "--no-verify and --check-only exclude each other",
            ));
        }
        let d = RigOptions::default();
        let request = TuneRequest {
            params: paths(params_file)?,
            overrides: overrides(params)?,
            mu,
            setpoints,
            derivative_filter,
            no_verify,
            check_only,
            refinement: Refinement {
                candidates: refine,
                passes,
            },
            rig: RigOptions {
                brake_forces: brake_forces.unwrap_or(d.brake_forces),
                ramp_time: ramp_time.unwrap_or(d.ramp_time),
                hold_out,
                brake_at: brake_at.unwrap_or(d.brake_at),
                duration: duration.unwrap_or(d.duration),
                kp: kp.unwrap_or(d.kp),
                ki: ki.unwrap_or(d.ki),
            },
        };
        Ok(Self {
            tune: request.prepare().map_err(run_err)?,
        })
    }

    /// The whole tune in this thread: `out(text)` gets every line `drill_sim tune` prints, as
    /// it comes; `evaluate(jobs)` gets each step's independent jobs and returns their results
    /// in the same order, each as [`Tune::job`] gives it, from wherever it ran them. The
    /// decisions between the steps are made here, so the same results give the same schedule.
    fn run(&self, evaluate: &Bound<'_, PyAny>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let py = evaluate.py();
        let mut eval = |jobs: Vec<TuneJob>| -> Result<Vec<JobResult>, TuneFail> {
            let batch: Vec<Bound<'_, PyAny>> = jobs
                .iter()
                .map(|j| job_to_py(py, j))
                .collect::<PyResult<_>>()
                .map_err(TuneFail::Py)?;
            let results = evaluate.call1((batch,)).map_err(TuneFail::Py)?;
            let results: Vec<Bound<'_, PyAny>> = results.extract().map_err(TuneFail::Py)?;
            if results.len() != jobs.len() {
                return Err(TuneFail::Py(PyValueError::new_err(format!(
                    "evaluate: {} results for {} jobs",
                    results.len(),
                    jobs.len()
                ))));
            }
            jobs.iter()
                .zip(&results)
                .map(|(job, r)| {
                    let r = result_from_py(r).map_err(TuneFail::Py)?;
                    if job.fits(&r) {
                        Ok(r)
                    } else {
                        Err(TuneFail::Py(PyValueError::new_err(format!(
                            "evaluate: a {} job's result is {r:?}",
                            job.kind()
                        ))))
                    }
                })
                .collect()
        };
        let mut failed = None;
        let mut print = |text: &str| {
            if failed.is_none() {
                if let Err(e) = out.call1((text,)) {
                    failed = Some(e);
                }
            }
        };
        let done = self.tune.run(&mut eval, &mut print);
        if let Some(e) = failed {
            return Err(e);
        }
        done.map_err(|e| match e {
            TuneFail::Py(e) => e,
            TuneFail::Sim(e) => SimulationError::new_err(e.to_string()),
        })
    }

    /// The setpoints of the design and check conditions [rad/s].
    #[getter]
    fn setpoints(&self) -> Vec<f64> {
        match &self.tune {
            PreparedTune::Dc(t) => t.grid.setpoints.clone(),
            PreparedTune::Rig(t) => t.grid.setpoints.clone(),
        }
    }

    /// Runs one job of [`Tune::run`] on one thread (the GIL released) and returns its result.
    fn job<'py>(&self, py: Python<'py>, job: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let job = job_from_py(job)?;
        let tune = &self.tune;
        let r = py
            .detach(|| tune.run_job_alone(&job))
            .map_err(|e| match e {
                // The only refusal a tune's job meets before it simulates: a job of the other
                // drive's tune.
                drill_core::sim::SimError::Unsupported(m) => PyValueError::new_err(m),
                e => SimulationError::new_err(e.to_string()),
            })?;
        result_to_py(py, &r)
    }
}

#[pymodule]
#[pyo3(name = "drill_core")]
fn drill_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Run>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(severity, m)?)?;
    m.add_function(wrap_pyfunction!(stick_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(map_cell, m)?)?;
    m.add_function(wrap_pyfunction!(map_settle, m)?)?;
    m.add_function(wrap_pyfunction!(map_plan, m)?)?;
    m.add_class::<Tune>()?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_case, m)?)?;
    m.add("ParamsFileError", m.py().get_type::<ParamsFileError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("COLUMNS", CSV_HEADER.to_vec())?;
    m.add("MAP_COLUMNS", MAP_CSV_HEADER.to_vec())?;
    m.add(
        "SWEEP_COLUMNS",
        SWEEP_CSV_HEADER.split(',').collect::<Vec<_>>(),
    )?;
    Ok(())
}
