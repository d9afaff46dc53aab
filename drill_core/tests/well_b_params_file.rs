//! `params/aarsnes_shor_well_b.yaml` through the path `drill_sim run` takes (Model, RunSpec,
//! simulate_distributed): the file is the source's Well B, and the wired run is the stick-slip
//! the core gives for it directly (drill_core/tests/distributed.rs), period and stick phases.

use drill_core::model::distributed::{
    aarsnes_shor_well_b, BitBoundary, DistributedString, TopBoundary, TopDrivePi, WellBCase,
};
use drill_core::model::{DriveKind, StringModel};
use drill_core::nodes::Model;
use drill_core::sim::{simulate_distributed, RunSpec};
use std::path::PathBuf;

fn well_b_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../params/aarsnes_shor_well_b.yaml")
}

/// Times at which `trace` (t, v) crosses `level` upwards after `after`, interpolated.
fn up_crossings(trace: &[(f64, f64)], level: f64, after: f64) -> Vec<f64> {
    trace
        .windows(2)
        .filter(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .filter(|&t| t > after)
        .collect()
}

fn mean_period(onsets: &[f64]) -> f64 {
    (onsets[onsets.len() - 1] - onsets[0]) / (onsets.len() - 1) as f64
}

/// The core's own Well B run (the loop of drill_core/tests/distributed.rs): its slip onsets.
fn core_onsets() -> Vec<f64> {
    let case = WellBCase::MAIN;
    let mut s =
        DistributedString::new(aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap()).unwrap();
    let mut pi = TopDrivePi::aarsnes_shor();
    let mut trace = Vec::new();
    while s.time() < case.duration - 1e-9 {
        let tm = pi.torque(case.setpoint, s.top_drive_speed(), case.dt);
        s.step(
            TopBoundary::MotorTorque(tm),
            BitBoundary::OffBottom,
            case.dt,
        )
        .unwrap();
        trace.push((s.time(), s.bit_speed()));
    }
    up_crossings(&trace, case.setpoint, 10.0)
}

#[test]
fn the_file_is_the_source_well_b() {
    let model = Model::load_files(&[well_b_file()], &[], "--param").unwrap();
    let s = model.string_params();
    let p = model.plant_params();
    assert_eq!(s.model, StringModel::Distributed);
    assert_eq!(p.drive_kind, DriveKind::TorqueSource);
    assert_eq!((p.sim_dt, p.top_drive_inertia), (0.01, 2900.0));
    let built = s.distributed_config(p.top_drive_inertia).unwrap();
    let well = aarsnes_shor_well_b(2500.0, 0.3, 0.65, 1.5).unwrap();
    assert_eq!(built.sections.len(), well.sections.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    for (a, b) in built.sections.iter().zip(&well.sections) {
        for (x, y) in [
            (a.length, b.length),
            (a.area, b.area),
            (a.polar_moment, b.polar_moment),
            (a.shear_modulus, b.shear_modulus),
            (a.density, b.density),
            (a.contact_radius, b.contact_radius),
        ] {
            assert!(close(x, y), "{a:?} vs {b:?}");
        }
    }
    assert_eq!(built.survey, well.survey);
    assert_eq!(built.wall_friction, well.wall_friction);
    assert!(close(built.damping_rate, well.damping_rate));
    assert_eq!(
        (built.cells, built.courant, built.fluid_density),
        (well.cells, well.courant, well.fluid_density)
    );
    let c = model.controller_params();
    assert_eq!(
        (c.pid_motor.kp, c.pid_motor.ki, c.pid_motor.kd),
        (38e3, 100e3, 0.0)
    );
    assert_eq!(c.setpoint_time_constant, 1.0);
}

#[test]
fn the_wired_run_sticks_and_slips_at_the_core_period() {
    let model = Model::load_files(&[well_b_file()], &[], "--param").unwrap();
    let (plant, mut ctrl) = model.build_distributed().unwrap();
    assert_eq!(ctrl.controller_name(), "pid_motor");
    let spec = RunSpec::new(&model.plant_params(), 4.18879, 60.0);
    let run = simulate_distributed(&plant, &mut ctrl, &spec).unwrap();
    let s = &run.samples;
    assert_eq!(s.len(), 6001, "0..60 s at 10 ms inclusive");
    let trace: Vec<(f64, f64)> = s.iter().map(|x| (x.t, x.omega_bit)).collect();
    let onsets = up_crossings(&trace, spec.setpoint, 10.0);
    assert!(onsets.len() >= 4, "slip onsets after 10 s: {onsets:?}");
    // Each cycle has a stick phase: the bit at exactly 0.0 rad/s for a second or more.
    for w in onsets.windows(2) {
        let (mut run_start, mut longest) = (None, 0.0f64);
        for x in s.iter().filter(|x| x.t > w[0] && x.t < w[1]) {
            match (run_start, x.omega_bit == 0.0) {
                (None, true) => run_start = Some(x.t),
                (Some(t0), false) => {
                    longest = longest.max(x.t - t0);
                    run_start = None;
                }
                _ => {}
            }
        }
        assert!(
            longest >= 1.0,
            "between {} and {} s the bit stuck {longest} s",
            w[0],
            w[1]
        );
    }
    let period = mean_period(&onsets);
    let core = mean_period(&core_onsets());
    let peak_bit = s.iter().map(|x| x.omega_bit).fold(0.0, f64::max);
    let peak_torque = s.iter().map(|x| x.string_torque).fold(0.0, f64::max);
    println!(
        "Well B via the params file: {} slip onsets after 10 s, period {period:.4} s (core, \
         TopDrivePi: {core:.4} s, {:+.3} %); bit peaks at {peak_bit:.2} rad/s; surface torque \
         peaks at {:.2} kN m",
        onsets.len(),
        100.0 * (period - core) / core,
        peak_torque / 1e3
    );
    // The wiring (pid_motor with the setpoint filter for the source's PI) changes the period
    // by less than 0.5 % of what the core gives directly, and that is distributed.rs's 7.23 s.
    assert!((period - core).abs() < 0.005 * core, "{period} vs {core}");
    assert!((period - 7.23).abs() < 0.05, "{period}");
    assert!(peak_bit > 1.5 * spec.setpoint);
    // The columns mean what docs/distributed.md says.
    for x in s {
        assert_eq!(x.twist, x.theta_bit - x.theta_top);
        assert_eq!(x.tob, 0.0, "off bottom");
        assert_eq!(x.motor_torque, x.torque_command);
        assert!(x.current.is_nan() && x.voltage.is_nan());
    }
}

/// The industry's baselines where they belong: tuned from the pipe's impedance (the file's
/// `baseline.impedance`), ZTorque, which absorbs the torsional wave at the top, ends the stick
/// phases the stiff PI leaves, off bottom at MAIN.m's 40 rpm.
#[test]
fn ztorque_on_the_pipe_impedance_ends_the_stick_phases_the_stiff_pi_leaves() {
    let stuck_share = |mode: &str| {
        let model = Model::load_files(
            &[well_b_file()],
            &[format!("controller.mode={mode}")],
            "--param",
        )
        .unwrap();
        let (plant, mut ctrl) = model.build_distributed().unwrap();
        let spec = RunSpec::new(&model.plant_params(), 4.18879, 120.0);
        let run = simulate_distributed(&plant, &mut ctrl, &spec).unwrap();
        let late: Vec<_> = run.samples.iter().filter(|x| x.t >= 60.0).collect();
        late.iter().filter(|x| x.omega_bit.abs() < 0.1).count() as f64 / late.len() as f64
    };
    let (pi, z) = (stuck_share("pid_motor"), stuck_share("ztorque"));
    println!(
        "Well B from 60 s: bit stuck {:.1} % under MAIN.m's PI, {:.1} % under ztorque",
        100.0 * pi,
        100.0 * z
    );
    assert!(pi > 0.3, "MAIN.m's PI sticks and slips: {pi}");
    assert_eq!(z, 0.0, "ztorque leaves the bit stuck {z} of the time");
}

#[test]
fn what_the_distributed_string_cannot_take_is_refused() {
    let mut model = Model::load_files(&[well_b_file()], &[], "--param").unwrap();
    let (plant, mut ctrl) = model.build_distributed().unwrap();
    let mut spec = RunSpec::new(&model.plant_params(), 4.18879, 1.0);
    spec.load_at = Some(0.5);
    let e = simulate_distributed(&plant, &mut ctrl, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("off_bottom"), "{e}");
    // Bad distributed input is refused at load, naming the parameter.
    for (kv, name) in [
        (
            "distributed.section_area=[0.005]",
            "distributed.section_area",
        ),
        ("distributed.cells=0", "distributed.cells"),
        (
            "distributed.survey_md=[0.0, 500.0, 400.0, 4000.0]",
            "distributed.survey_md",
        ),
        ("drive.kind=dc_motor", "drive.kind"),
    ] {
        let e = model
            .set_overrides(&[kv.to_string()], "--param")
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{kv}: {e}");
    }
    // And the refused change left the model as it was.
    assert!(model.build_distributed().is_ok());
}

/// On bottom (`distributed.bit: on_bottom`), the bit torque the run records is the thesis's law
/// at the applied weight on bit and the recorded bit speed, wherever the bit turns; before the
/// load it is exactly 0.
#[test]
fn on_bottom_the_recorded_bit_torque_is_the_thesis_law_at_the_weight_on_bit() {
    let model = Model::load_files(
        &[well_b_file()],
        &["distributed.bit=on_bottom".to_string()],
        "--param",
    )
    .unwrap();
    let p = model.plant_params();
    let (plant, mut ctrl) = model.build_distributed().unwrap();
    let mut spec = RunSpec::new(&p, 4.18879, 40.0);
    spec.load_at = Some(20.0);
    spec.weight_on_bit = 50e3;
    let run = simulate_distributed(&plant, &mut ctrl, &spec).unwrap();
    let scale = p.bit_rock_friction_coefficient * 50e3 * p.bit_radius;
    let k = p.bit_rock_velocity_threshold;
    let law = |w: f64| scale * 2.0 * k * w / (w * w + k * k);
    let (mut turning, mut worst) = (0, 0.0f64);
    for x in &run.samples {
        if x.t < 20.0 - 1e-9 {
            assert_eq!((x.wob, x.tob), (0.0, 0.0), "t = {}", x.t);
            continue;
        }
        assert_eq!((x.wob, x.wob_command), (50e3, 50e3));
        if x.omega_bit != 0.0 {
            turning += 1;
            worst = worst.max((x.tob - law(x.omega_bit)).abs());
        }
    }
    let peak_tob = run.samples.iter().map(|x| x.tob).fold(0.0, f64::max);
    println!(
        "on bottom at 50 kN from 20 s: the bit turned in {turning} of 2001 loaded samples, \
         recorded bit torque within {worst:.2e} N m of the law (peak {scale:.0} N m), \
         highest recorded {peak_tob:.0} N m"
    );
    assert!(turning > 100);
    assert!(worst < 1e-6 * scale, "{worst}");
}

/// What the plant node runs: the live plant on the distributed string, stepped from outside by
/// the same control stack, follows `drill_sim run` sample for sample, and its profile is the
/// string's cells top to bottom.
#[test]
fn the_live_plant_runs_the_distributed_string_as_the_batch_run_does() {
    use drill_core::control::Sensors;
    use drill_core::model::BrakeCommand;
    use drill_core::sim::live::LivePlant;

    let model = Model::load_files(&[well_b_file()], &[], "--param").unwrap();
    let (plant, mut ctrl) = model.build_distributed().unwrap();
    let p = model.plant_params();
    let spec = RunSpec::new(&p, 4.18879, 20.0);
    let batch = simulate_distributed(&plant, &mut ctrl, &spec)
        .unwrap()
        .samples;

    let mut live = LivePlant::with_string(&p, &model.string_params()).unwrap();
    assert!(
        live.describe().contains("1000 cells"),
        "{}",
        live.describe()
    );
    assert_eq!(
        live.substeps(p.sim_dt).unwrap(),
        plant.substeps(p.sim_dt).ok()
    );
    let (_, mut ctrl) = model.build_distributed().unwrap();
    ctrl.reset();
    for s in &batch[..batch.len() - 1] {
        let snap = live.snapshot();
        assert_eq!(snap.t, s.t);
        // The same arithmetic in the same order: equal to the bit.
        // (string_torque in StringTorsion's sign, k φ: minus drill_sim's surface torque.)
        assert_eq!(
            (snap.omega_top, snap.omega_bit, -snap.outputs.string_torque),
            (s.omega_top, s.omega_bit, s.string_torque),
            "t {}",
            s.t
        );
        let sensors = Sensors {
            t: snap.t,
            omega_top: snap.omega_top,
            omega_bit: snap.omega_bit,
            motor_current: snap.current,
            torque_on_bit: snap.contact_torque(),
            brake_command: live.brake_command(),
        };
        let act = ctrl.step(&sensors, spec.setpoint, 0.0, p.sim_dt);
        live.drive_command = act.torque_command.unwrap();
        live.step(p.sim_dt).unwrap();
        assert_eq!(live.snapshot().outputs.motor_torque, live.drive_command);
    }
    let profile = live.profile().unwrap();
    assert_eq!(profile.measured_depth.len(), 1000);
    assert!(profile.measured_depth.windows(2).all(|w| w[0] < w[1]));
    assert!(profile.measured_depth[0] > 0.0 && profile.measured_depth[999] < 2500.0);
    assert_eq!(profile.angular_speed.len(), 1000);
    assert_eq!(profile.torque.len(), 1000);
    assert_eq!(profile.stuck.len(), 1000);
    // Where the string is held by the wall it does not turn.
    for (w, &held) in profile.angular_speed.iter().zip(profile.stuck) {
        assert!(!held || *w == 0.0);
    }
    // A brake the string does not have is refused, and nothing changes.
    let before = live.snapshot();
    let e = live.brake(BrakeCommand::Sudden { force: 1.0 }).unwrap_err();
    assert!(e.contains("no brake"), "{e}");
    assert_eq!(live.snapshot(), before);
    // The motor delivers at most its rating.
    live.drive_command = 1e9;
    live.step(p.sim_dt).unwrap();
    assert_eq!(live.snapshot().outputs.motor_torque, p.motor_max_torque);
}

#[test]
fn the_observer_estimates_the_bit_through_the_strings_two_inertia_equivalent() {
    // The loop's observer runs on the two-inertia string equivalent to the well (its
    // controller_view, which the controller node builds too). In smooth drilling (SoftTorque
    // at 8 rad/s, no stick-slip after the start-up) its bit-speed estimate tracks the bit.
    use drill_core::sim::controller_view;
    let model = Model::load_files(
        &[well_b_file()],
        &["controller.mode=soft_torque".to_string()],
        "--param",
    )
    .unwrap();
    let (plant, mut ctrl) = model.build_distributed().unwrap();
    let node_view = controller_view(&model.plant_params(), &model.string_params()).unwrap();
    assert_eq!(
        (node_view.k, node_view.j_bit, node_view.j_top),
        (
            plant.controller_view.k,
            plant.controller_view.j_bit,
            plant.controller_view.j_top
        )
    );
    let run = simulate_distributed(
        &plant,
        &mut ctrl,
        &RunSpec::new(&model.plant_params(), 8.0, 120.0),
    )
    .unwrap()
    .samples;
    let late: Vec<_> = run.iter().filter(|s| s.t >= 60.0).collect();
    let rms = (late
        .iter()
        .map(|s| (s.omega_bit_est - s.omega_bit).powi(2))
        .sum::<f64>()
        / late.len() as f64)
        .sqrt();
    let spread = late.iter().map(|s| s.omega_bit).fold(f64::MIN, f64::max)
        - late.iter().map(|s| s.omega_bit).fold(f64::MAX, f64::min);
    println!("observer on Well B, soft_torque at 8 rad/s, 60..120 s: RMS error {rms:.3} rad/s (bit spread {spread:.3} rad/s)");
    assert!(
        spread < 0.5,
        "the bit must turn smoothly here: spread {spread}"
    );
    assert!(rms < 0.5, "{rms} rad/s");
}
