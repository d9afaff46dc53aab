//! The Table 3.2 scenarios and the stick-slip maps on the field string, from real simulations:
//! the controller issue's acceptance numbers, asserted.

use drill_core::control::ControllerParams;
use drill_core::model::PlantParams;
use drill_core::nodes::Model;
use drill_core::sim::scenarios::LoadKind;
use drill_core::sim::{
    compute_map, run_scenario, Cell, MapConfig, MapGrid, ScenarioConfig, Settling, Start,
    StickSlipRule, SCENARIOS,
};
use std::path::Path;

fn field() -> (PlantParams, ControllerParams) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/field.yaml");
    let model = Model::load(Some(&path), &[], "-p").unwrap();
    (model.plant_params(), model.controller_params())
}

#[test]
fn the_five_scenarios_run_and_only_the_open_loop_load_sticks_and_slips() {
    let (p, cp) = field();
    let cfg = ScenarioConfig::new(LoadKind::for_plant(&p, 1.0));
    for sc in SCENARIOS.iter() {
        let run = run_scenario(sc, &p, &cp, &cfg).unwrap();
        let m = &run.metrics;
        match sc.name {
            "open_loop_load_2s" => {
                assert!(run.stick_slip, "{}: {m:?}", sc.name);
                // Fig. 3.13: about 0.2 Hz, the bit above 4x the setpoint.
                assert!((0.1..0.35).contains(&m.dominant_frequency), "{m:?}");
                assert!(m.omega_max > 4.0 * cfg.setpoint, "{m:?}");
            }
            _ => {
                assert!(!run.stick_slip, "{}: {m:?}", sc.name);
                assert!(run.settle.settled, "{}: start-up did not settle", sc.name);
            }
        }
        if sc.name.starts_with("closed_loop") {
            // Within 2 % of the setpoint over the whole window, the thesis's claim.
            assert!(
                m.omega_min >= 0.98 * cfg.setpoint && m.omega_max <= 1.02 * cfg.setpoint,
                "{}: {m:?}",
                sc.name
            );
            let peak = run
                .samples
                .iter()
                .map(|s| s.motor_torque.abs())
                .fold(0.0, f64::max);
            assert!(peak <= 12474.0, "{}: motor torque {peak} N m", sc.name);
        }
        // The two-step scenario really steps twice: half the WOB, then all of it.
        if sc.name == "closed_loop_load_2s_20s" {
            let wob_at = |t: f64| run.samples.iter().find(|s| s.t >= t).unwrap().wob_command;
            let (t1, t2) = (run.events[0].0, run.events[1].0);
            assert_eq!(wob_at(t1 + 1.0), 0.5 * p.bit_rock_weight_on_bit);
            assert_eq!(wob_at(t2 + 1.0), p.bit_rock_weight_on_bit);
        }
    }
}

fn map(
    p: &PlantParams,
    cp: &ControllerParams,
    mode: &str,
    start: Start,
    threads: usize,
) -> Vec<Cell> {
    let cp = ControllerParams {
        mode: mode.parse().expect("a declared name"),
        ..cp.clone()
    };
    let grid = MapGrid {
        setpoints: (3..=15).map(f64::from).collect(),
        mus: vec![0.09, 0.2, 0.3, 0.4],
        wobs: vec![p.bit_rock_weight_on_bit],
        brake_forces: None,
    };
    let cfg = MapConfig {
        start,
        settling: Settling::default(),
        transient: drill_core::sim::map::DEFAULT_TRANSIENT,
        window: 40.0,
        rule: StickSlipRule::default(),
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| compute_map(p, &cp, &grid, &cfg))
        .unwrap()
}

/// Issue §2: over mu in {0.09, 0.2, 0.3, 0.4} x setpoints 3..15 rad/s, gain_scheduled removes
/// stick-slip in at least 90 % of the cells where stiff_pi suffers it, for both starts, and
/// adds none of its own.
#[test]
fn gain_scheduled_cures_the_stiff_pi_stick_slip_over_the_grid() {
    let (p, cp) = field();
    for start in [Start::Loaded, Start::Rest] {
        let stiff = map(&p, &cp, "stiff_pi", start, 2);
        let ours = map(&p, &cp, "gain_scheduled", start, 2);
        let sick: Vec<usize> = (0..stiff.len()).filter(|&i| stiff[i].stick_slip).collect();
        assert!(
            sick.len() >= 10,
            "{start:?}: stiff_pi sticks and slips in only {} cells",
            sick.len()
        );
        let cured = sick.iter().filter(|&&i| !ours[i].stick_slip).count();
        assert!(
            cured * 10 >= sick.len() * 9,
            "{start:?}: cured {cured} of {}",
            sick.len()
        );
        let new: Vec<(f64, f64)> = (0..ours.len())
            .filter(|&i| ours[i].stick_slip && !stiff[i].stick_slip)
            .map(|i| (ours[i].setpoint, ours[i].mu))
            .collect();
        assert!(new.is_empty(), "{start:?}: new stick-slip at {new:?}");
    }
}

#[test]
fn a_map_is_the_same_on_one_thread_and_on_two() {
    let (p, cp) = field();
    let one = map(&p, &cp, "stiff_pi", Start::Loaded, 1);
    let two = map(&p, &cp, "stiff_pi", Start::Loaded, 2);
    assert_eq!(one, two);
}
