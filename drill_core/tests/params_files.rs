//! The shipped params files against the declarations: every value in range, every name known,
//! and the values the thesis tables give.

use drill_core::control::{schedule_is_consistent, ControllerParams};
use drill_core::model::{DrillString, PlantParams};
use drill_core::params::{apply_file, read_entries};
use std::path::PathBuf;

fn load(file: &str) -> PlantParams {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../params")
        .join(file);
    let mut set = drill_core::nodes::plant::param_set(); // the whole drill_plant section
    apply_file(&mut set, &path, "drill_plant", "").unwrap();
    let mut ctrl = ControllerParams::param_set();
    apply_file(&mut ctrl, &path, "drill_controller", "").unwrap();
    schedule_is_consistent(&ctrl).unwrap();
    // Every declared parameter of both nodes is written out in the shipped files.
    let entries = read_entries(&path).unwrap();
    for spec in PlantParams::SPECS
        .iter()
        .chain(drill_core::model::StringParams::SPECS)
        .chain(drill_core::safety::Limits::SPECS)
        .chain(ControllerParams::specs())
    {
        assert!(
            entries.iter().any(|e| e.name == spec.name),
            "{file} does not state {}",
            spec.name
        );
    }
    // Both shipped two-DOF files run the thesis's string.
    assert_eq!(
        drill_core::model::StringParams::from_set(&set).model,
        drill_core::model::StringModel::TwoDof,
        "{file}"
    );
    PlantParams::from_set(&set)
}

#[test]
fn declarations_are_unique_and_defaults_valid() {
    let mut names: Vec<_> = PlantParams::SPECS.iter().map(|s| s.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), PlantParams::SPECS.len());
    for s in PlantParams::SPECS {
        s.check(&s.default).unwrap();
        assert!(
            !s.description.is_empty() && !s.unit.is_empty(),
            "{}",
            s.name
        );
    }
}

#[test]
fn field_file_is_table_3_1() {
    let p = load("field.yaml");
    assert_eq!(
        p,
        PlantParams::default(),
        "the code's defaults are the field set"
    );
    assert_eq!((p.top_drive_inertia, p.bit_inertia), (79.0, 89.0));
    assert_eq!((p.top_drive_damping_low, p.bit_damping_low), (425.0, 50.0));
    assert_eq!(p.string_stiffness, 473.0);
    assert_eq!(
        (p.motor_torque_constant, p.motor_back_emf_constant),
        (0.33, 0.33)
    );
    assert_eq!(p.bit_rock_weight_on_bit, 97347.0);
    assert_eq!(p.motor_max_torque, 12474.0);
    assert_eq!(p.bit_rock_velocity_threshold, 0.3);
    assert_eq!(p.bit_rock_friction_law.name(), "thesis_tob");
    let f = DrillString::new(&p).natural_frequency_hz();
    assert!((f - 0.535).abs() < 5e-4, "{f}");
}

#[test]
fn lab_file_is_table_4_5() {
    let p = load("lab_rig.yaml");
    assert_eq!((p.top_drive_inertia, p.bit_inertia), (0.004615, 0.00192148));
    assert_eq!(
        (p.top_drive_damping_low, p.top_drive_damping_high),
        (0.000543, 0.005427)
    );
    assert_eq!(
        (p.bit_damping_low, p.bit_damping_high),
        (0.000149, 0.001547)
    );
    assert!((p.damping_switch_speed - 70.0 * std::f64::consts::PI / 30.0).abs() < 1e-6);
    assert_eq!(p.string_stiffness, 26.32);
    assert_eq!(p.motor_torque_constant, 0.367);
    assert_eq!(p.brake_contact_points, 2);
    let f = DrillString::new(&p).natural_frequency_hz();
    assert!((f - 22.2).abs() < 0.05, "{f}");
}
