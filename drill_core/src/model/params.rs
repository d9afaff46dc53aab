//! The plant's parameters, each declared once. Defaults are the field set (thesis Table 3.1);
//! `params/field.yaml` and `params/lab_rig.yaml` state every value with its source.

use crate::declare_params;
use crate::model::drive::DriveKind;
use crate::model::friction::FrictionLawKind;
use crate::params::Range;

crate::param_enum! {
    /// The integrators `sim.integrator` names (`sim::Integrator` holds their tolerances).
    pub enum IntegratorKind {
        Rk4 = "rk4",
        Dopri5 = "dopri5",
        Rodas3 = "rodas3",
        Rodas4 = "rodas4",
    }
}

const POSITIVE: Range = Range::Float {
    min: 1e-12,
    max: 1e9,
};
const NON_NEGATIVE: Range = Range::Float { min: 0.0, max: 1e9 };
const FRACTION: Range = Range::Float { min: 0.0, max: 1.0 };

declare_params! {
    /// Physical parameters of the two-inertia drill string, its DC top drive and its contacts.
    pub struct PlantParams {
        /// Upper inertia J1 = Jm + Ju: motor, rotary table or top drive (eq. 3.1).
        top_drive_inertia: f64 = "top_drive.inertia", default 79.0, unit "kg m^2", range POSITIVE;
        /// Viscous damping C1 = Cm + Cu of the top drive below the switch speed.
        top_drive_damping_low: f64 = "top_drive.damping_low", default 425.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Viscous damping of the top drive at and above the switch speed.
        top_drive_damping_high: f64 = "top_drive.damping_high", default 425.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Lower inertia J2 = Js + Jl: string and bottom-hole assembly (eq. 3.2).
        bit_inertia: f64 = "bit.inertia", default 89.0, unit "kg m^2", range POSITIVE;
        /// Viscous damping C2 = Cs + Cl of the bit below the switch speed.
        bit_damping_low: f64 = "bit.damping_low", default 50.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Viscous damping of the bit at and above the switch speed.
        bit_damping_high: f64 = "bit.damping_high", default 50.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Speed magnitude at which both dampings switch from low to high (70 rpm on the rig).
        damping_switch_speed: f64 = "damping.switch_speed", default 0.0, unit "rad/s", range NON_NEGATIVE;
        /// Torsional stiffness k of the string.
        string_stiffness: f64 = "string.stiffness", default 473.0, unit "N m/rad", range POSITIVE;
        /// Motor torque constant kt (Tm = kt i).
        motor_torque_constant: f64 = "motor.torque_constant", default 0.33, unit "N m/A", range POSITIVE;
        /// Motor back-emf constant ke (Vb = ke ω1); equal to kt in SI for an ideal machine.
        motor_back_emf_constant: f64 = "motor.back_emf_constant", default 0.33, unit "V s/rad", range POSITIVE;
        /// Armature resistance R (not in the thesis; see the params files).
        motor_resistance: f64 = "motor.resistance", default 1.089e-5, unit "ohm", range POSITIVE;
        /// Armature inductance L (not in the thesis; see the params files).
        motor_inductance: f64 = "motor.inductance", default 1.089e-7, unit "H", range POSITIVE;
        /// Largest torque the motor may deliver; controllers saturate to it.
        motor_max_torque: f64 = "motor.max_torque", default 12474.0, unit "N m", range POSITIVE;
        /// The drive: dc_motor (the command is the armature voltage), speed_loop (the command is the setpoint voltage V_in of a drive with its own PI speed loop, as the rig's BL58 EB) or torque_source (the controller's torque command is the motor torque on top_drive.inertia; string.model distributed only).
        drive_kind: DriveKind = "drive.kind", default DriveKind::DcMotor, unit "-", range Range::OneOf(DriveKind::NAMES);
        /// speed_loop: speed reference per volt of V_in.
        drive_speed_per_volt: f64 = "drive.speed_per_volt", default 104.72, unit "rad/s/V", range POSITIVE;
        /// speed_loop: proportional gain of the drive's speed loop on the motor shaft.
        drive_speed_kp: f64 = "drive.speed_kp", default 0.004, unit "N m s/rad", range NON_NEGATIVE;
        /// speed_loop: integral gain of the drive's speed loop.
        drive_speed_ki: f64 = "drive.speed_ki", default 0.05, unit "N m/rad", range NON_NEGATIVE;
        /// speed_loop: the drive's current limit; the torque is clamped at min(motor.max_torque, motor.torque_constant x this).
        drive_max_current: f64 = "drive.max_current", default 3.1, unit "A", range POSITIVE;
        /// fs of the measurement chain in drill_sim runs: how often the encoders are polled and the controller runs; 0 = ideal sensors read every sim.dt. The ROS nodes do not apply the chain: their controller reads the joint states as published.
        sensors_sample_rate: f64 = "sensors.sample_rate", default 0.0, unit "Hz", range NON_NEGATIVE;
        /// Counts per revolution of each absolute encoder.
        sensors_counts_per_rev: i64 = "sensors.counts_per_rev", default 2048, unit "-", range Range::Integer { min: 1, max: 1 << 30 };
        /// Order of the FIR low-pass on each measured speed (0 = none).
        sensors_fir_order: i64 = "sensors.fir_order", default 5, unit "-", range Range::Integer { min: 0, max: 64 };
        /// The FIR's cutoff as a fraction of the sample rate.
        sensors_fir_cutoff_ratio: f64 = "sensors.fir_cutoff_ratio", default 0.1, unit "-", range Range::Float { min: 1e-3, max: 0.5 };
        /// Points of the moving average on the measured twist.
        sensors_twist_average: i64 = "sensors.twist_average", default 5, unit "-", range Range::Integer { min: 1, max: 1000 };
        /// Time from a poll to the drive acting on the controller's answer (serial link and processing).
        sensors_latency: f64 = "sensors.latency", default 0.0, unit "s", range Range::Float { min: 0.0, max: 1.0 };
        /// Bit radius Rb (Navarro-López & Cortés 2007 for this WOB).
        bit_radius: f64 = "bit.radius", default 0.155575, unit "m", range POSITIVE;
        /// Friction law of the bit-rock contact: thesis_tob, karnopp or coulomb_viscous.
        bit_rock_friction_law: FrictionLawKind = "bit_rock.friction_law", default FrictionLawKind::ThesisTob, unit "-", range Range::OneOf(FrictionLawKind::NAMES);
        /// Dry friction coefficient μ of bit on rock (0.09-0.4 in Table 3.1).
        bit_rock_friction_coefficient: f64 = "bit_rock.friction_coefficient", default 0.4, unit "-", range Range::Float { min: 0.0, max: 2.0 };
        /// Weight on bit once the load is applied.
        bit_rock_weight_on_bit: f64 = "bit_rock.weight_on_bit", default 97347.0, unit "N", range NON_NEGATIVE;
        /// Velocity threshold k̄ of the thesis's law: the speed of peak torque on bit.
        bit_rock_velocity_threshold: f64 = "bit_rock.velocity_threshold", default 0.3, unit "rad/s", range POSITIVE;
        /// Static over Coulomb friction for karnopp (μs/μc).
        bit_rock_static_ratio: f64 = "bit_rock.static_ratio", default 1.6, unit "-", range Range::Float { min: 1.0, max: 10.0 };
        /// Stribeck decay speed for karnopp.
        bit_rock_stribeck_velocity: f64 = "bit_rock.stribeck_velocity", default 1.111, unit "rad/s", range POSITIVE;
        /// Stick band half-width for karnopp and coulomb_viscous.
        bit_rock_stick_velocity: f64 = "bit_rock.stick_velocity", default 0.01, unit "rad/s", range POSITIVE;
        /// Viscous part of the contact for karnopp and coulomb_viscous.
        bit_rock_viscous: f64 = "bit_rock.viscous", default 0.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Friction law of the brake pads on the lower disc.
        brake_friction_law: FrictionLawKind = "brake.friction_law", default FrictionLawKind::Karnopp, unit "-", range Range::OneOf(FrictionLawKind::NAMES);
        /// Friction coefficient of the brake pads on the disc.
        brake_pad_friction: f64 = "brake.pad_friction", default 0.7, unit "-", range Range::Float { min: 0.0, max: 2.0 };
        /// Radius at which the pads act on the disc.
        brake_effective_radius: f64 = "brake.effective_radius", default 0.04, unit "m", range POSITIVE;
        /// Number of pad contact points on the disc (two on the rig, Fig. 4.6).
        brake_contact_points: i64 = "brake.contact_points", default 2, unit "-", range Range::Integer { min: 1, max: 8 };
        /// Largest normal force the brake actuator can apply.
        brake_max_force: f64 = "brake.max_force", default 100.0, unit "N", range NON_NEGATIVE;
        /// Static over Coulomb friction of the pads.
        brake_static_ratio: f64 = "brake.static_ratio", default 1.3, unit "-", range Range::Float { min: 1.0, max: 10.0 };
        /// Stribeck decay speed of the pads.
        brake_stribeck_velocity: f64 = "brake.stribeck_velocity", default 1.0, unit "rad/s", range POSITIVE;
        /// Stick band half-width of the pads.
        brake_stick_velocity: f64 = "brake.stick_velocity", default 0.01, unit "rad/s", range POSITIVE;
        /// Viscous part of the pad contact.
        brake_viscous: f64 = "brake.viscous", default 0.0, unit "N m s/rad", range NON_NEGATIVE;
        /// Runout of the braked disc's face: the pads' normal force varies once per revolution as F (1 + runout cos theta_bit), a fraction of F (thesis Table 4.6 option; 0 = a true face).
        brake_runout: f64 = "brake.runout", default 0.0, unit "-", range FRACTION;
        /// Amplitude of a once-per-revolution torque on the lower inertia, -T sin theta_bit: an imbalance on an axis off vertical (thesis Table 4.6 option; 0 = balanced).
        bit_imbalance_torque: f64 = "bit.imbalance_torque", default 0.0, unit "N m", range NON_NEGATIVE;
        /// Integrator: rk4 (fixed step, real time), dopri5 (adaptive, batch accuracy), rodas3 or rodas4 (adaptive Rosenbrock for the stiff stick and armature phases, continued across control periods while the inputs hold).
        sim_integrator: IntegratorKind = "sim.integrator", default IntegratorKind::Rk4, unit "-", range Range::OneOf(IntegratorKind::NAMES);
        /// Control and output period; also the RK4 step.
        sim_dt: f64 = "sim.dt", default 0.001, unit "s", range Range::Float { min: 1e-7, max: 1.0 };
        /// Relative tolerance of dopri5, rodas3 and rodas4.
        sim_rel_tol: f64 = "sim.rel_tol", default 1e-8, unit "-", range Range::Float { min: 1e-14, max: 1e-1 };
        /// Absolute tolerance of dopri5, rodas3 and rodas4.
        sim_abs_tol: f64 = "sim.abs_tol", default 1e-10, unit "-", range Range::Float { min: 1e-16, max: 1e-1 };
    }
}
