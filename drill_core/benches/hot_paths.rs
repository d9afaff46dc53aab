//! Criterion benchmarks of the core's hot paths: one plant RK4 step (field string and the braked
//! lab rig), one control-loop step, a 65 536-point FFT, one stick-slip map cell and one control
//! period of the distributed string.
//!
//! `cargo bench --bench hot_paths`; `make bench` runs them and tabulates the estimates
//! (target/criterion/<group>/<name>/new/estimates.json) with the other benchmark figures.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use drill_core::control::Sensors;
use drill_core::integrate::rk4_step;
use drill_core::model::distributed::{
    aarsnes_shor_well_b, BitBoundary, DistributedString, TopBoundary, TopDrivePi, WellBCase,
};
use drill_core::model::{ForceProfile, HeldInputs, Inputs, State};
use drill_core::nodes::Model;
use drill_core::sim::{compute_map, MapConfig, MapGrid, Settling, Start, StickSlipRule};
use drill_core::spectra::{amplitude_spectrum, Window};
use rustfft::{num_complex::Complex, FftPlanner};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn model(file: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../params")
        .join(file);
    Model::load(Some(&path), &[], "--param").expect("the repository's params files load")
}

fn plant_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_rk4_step");
    // Field string, thesis_tob contact loaded (mu 0.4), mid stick-slip cycle.
    let (field, _) = model("field.yaml").build();
    let sys = HeldInputs {
        plant: &field,
        inputs: Inputs {
            drive_command: field.steady_voltage_unloaded(6.0),
            weight_on_bit: 97347.0,
            friction_coefficient: 0.4,
            brake: ForceProfile::ZERO,
        },
    };
    let x = State::from([6.0, -1.9, 2.0, 8000.0, 100.0]);
    g.bench_function("field", |b| {
        b.iter(|| rk4_step(&sys, black_box(50.0), black_box(&x), 0.001))
    });
    // Lab rig, the Karnopp brake at 1 N, slipping.
    let (rig, _) = model("lab_rig.yaml").build();
    let sys = HeldInputs {
        plant: &rig,
        inputs: Inputs {
            drive_command: rig.steady_voltage_unloaded(10.472),
            weight_on_bit: 0.0,
            friction_coefficient: 0.0,
            brake: ForceProfile {
                t0: 0.0,
                t1: 0.0,
                from: 1.0,
                to: 1.0,
                relief: 0.0,
            },
        },
    };
    let x = State::from([8.2, -0.002, 8.18, 0.35, 100.0]);
    g.bench_function("lab_rig_braked", |b| {
        b.iter(|| rk4_step(&sys, black_box(50.0), black_box(&x), 0.0001))
    });
    g.finish();
}

fn control_step(c: &mut Criterion) {
    let (_, mut stack) = model("field.yaml").build();
    let mut sensors = Sensors {
        t: 0.0,
        omega_top: 6.0,
        omega_bit: 5.5,
        motor_current: 8000.0,
        torque_on_bit: 900.0,
        brake_command: 0.0,
    };
    // Observer, gain-scheduled PID, drive and WOB regulation: what a node runs each period.
    let mut g = c.benchmark_group("control_step");
    g.bench_function("gain_scheduled_field", |b| {
        b.iter(|| {
            sensors.t += 0.001;
            stack.step(black_box(&sensors), 6.0, 97347.0, 0.001)
        })
    });
    g.finish();
}

fn fft(c: &mut Criterion) {
    const N: usize = 65536;
    let mut g = c.benchmark_group("fft_65536");
    let fft = FftPlanner::<f64>::new().plan_fft_forward(N);
    let signal: Vec<f64> = (0..N)
        .map(|i| (i as f64 * 0.01).sin() + 0.3 * (i as f64 * 0.37).cos())
        .collect();
    let mut buf: Vec<Complex<f64>> = signal.iter().map(|&x| Complex::new(x, 0.0)).collect();
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    g.bench_function("rustfft_planned", |b| {
        b.iter(|| fft.process_with_scratch(black_box(&mut buf), &mut scratch))
    });
    // What the crate's spectra do per call: plan, window, transform, magnitudes.
    g.bench_function("amplitude_spectrum", |b| {
        b.iter(|| amplitude_spectrum(black_box(&signal), 1000.0, Window::Hann))
    });
    g.finish();
}

fn map_cell(c: &mut Criterion) {
    let m = model("field.yaml");
    let (p, cp) = (m.plant_params(), m.controller_params());
    // One cell as `drill_sim map` computes it: the unloaded settling run, then the loaded run.
    let grid = MapGrid {
        setpoints: vec![6.0],
        mus: vec![0.4],
        wobs: vec![p.bit_rock_weight_on_bit],
        brake_forces: None,
    };
    let cfg = MapConfig {
        start: Start::Loaded,
        settling: Settling::default(),
        transient: drill_core::sim::map::DEFAULT_TRANSIENT,
        window: 40.0,
        rule: StickSlipRule::default(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("map_cell");
    g.sample_size(10);
    g.bench_function("field_gain_scheduled_6rad_mu0.4", |b| {
        b.iter(|| pool.install(|| compute_map(&p, &cp, black_box(&grid), &cfg).unwrap()))
    });
    g.finish();
}

fn distributed_period(c: &mut Criterion) {
    // One 10 ms control period (all its CFL sub-steps) of the distributed string off bottom,
    // top drive on MAIN.m's PI, after 15 s so that it is in stick-slip. The throughput is in
    // cell-steps, so criterion's time per element is the cost of one cell for one sub-step.
    let mut g = c.benchmark_group("distributed_period");
    for (name, md, cells) in [
        ("well_b_1000_cells", 2500.0, 1000),
        ("3000m_10m_cells", 3000.0, 300),
    ] {
        let mut cfg = aarsnes_shor_well_b(md, 0.3, 0.65, 1.5).unwrap();
        cfg.cells = cells;
        let mut s = DistributedString::new(cfg).unwrap();
        let case = WellBCase::MAIN;
        let mut pi = TopDrivePi::aarsnes_shor();
        let mut period = |s: &mut DistributedString| {
            let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
            s.step(
                TopBoundary::MotorTorque(tm),
                BitBoundary::OffBottom,
                case.dt,
            )
            .unwrap();
        };
        while s.time() < 15.0 {
            period(&mut s);
        }
        let (substeps, _) = s.substeps_for(case.dt).unwrap();
        g.throughput(Throughput::Elements((substeps * cells) as u64));
        g.bench_function(name, |b| b.iter(|| period(black_box(&mut s))));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = plant_step, control_step, fft, map_cell, distributed_period
}
criterion_main!(benches);
