# Laboratory rig of thesis chapter 4: 1.5 m x 6 mm stainless-303 string between two discs, a
# 50 W BL58 EB brushless motor on top and a brake on the lower disc. Table 4.5 and section 4.
drill_plant:
  ros__parameters:
    top_drive.inertia: 0.004615      # J1 [kg m^2], Table 4.5
    bit.inertia: 0.00192148          # J2 [kg m^2], Table 4.5
    # Table 4.5 gives two damping levels, below and above 70 rpm.
    top_drive.damping_low: 0.000543  # C1 [N m s/rad] below 70 rpm
    top_drive.damping_high: 0.005427 # C1 [N m s/rad] above 70 rpm
    bit.damping_low: 0.000149        # C2 [N m s/rad] below 70 rpm
    bit.damping_high: 0.001547       # C2 [N m s/rad] above 70 rpm
    damping.switch_speed: 7.330383   # 70 rpm in rad/s
    # G J / L with G = 77.2 GPa, J = pi d^4/32 for d = 6 mm, L = 1.5 m gives 6.5 N m/rad; the
    # thesis's identified value is 26.32, which we keep (Table 4.5).
    string.stiffness: 26.32          # k [N m/rad], Table 4.5
    motor.torque_constant: 0.367     # kt [N m/A], Table 4.5
    motor.back_emf_constant: 0.367   # ke [V s/rad], Table 4.5
    # Not in the thesis: R from the datasheet's 24 V supply and 3.1 A current limit
    # (Appendix H): 24 / 3.1 = 7.7 ohm bounds the stall current by the limit.
    motor.resistance: 7.7            # R [ohm], chosen as above
    # L is not on the datasheet either; 2 mH is typical of 50 W, 24 V motors and gives
    # L/R = 0.26 ms, resolved by the 0.1 ms step below.
    motor.inductance: 0.002          # L [H], chosen as above
    motor.max_torque: 0.116          # [N m], BL58 EB datasheet (Appendix H)
    # The drive as modelled today: an armature-voltage DC motor. The BL58 EB has its own speed
    # loop (App. H, L2029 and L2089: V_in is its setpoint, about 1000 rpm/V); drive.kind
    # speed_loop models that, with the loop's gains still to be chosen.
    drive.kind: dc_motor
    drive.speed_per_volt: 104.72     # [rad/s/V] 1000 rpm/V, App. H (L2089)
    drive.speed_kp: 0.004
    drive.speed_ki: 0.05
    drive.max_current: 3.1           # [A] App. H current limitation (L2065)
    # The rig's instruments (docs/lab-rig.md): 2048-count encoders (L888, L2033) polled at
    # 30 Hz (L1652), speed as the count difference over Ts through LabVIEW's fifth-order FIR
    # (L1047, cutoff fs/10 in NI's PID toolkit), the 5-point average of the torsion plots
    # (L1395), about 2 ms of serial latency (L1231). sample_rate 0 keeps ideal sensors: the
    # controller gains below were designed for a loop that reads every sim.dt.
    sensors.sample_rate: 0.0         # [Hz] 30 on the rig as built
    sensors.counts_per_rev: 2048
    sensors.fir_order: 5
    sensors.fir_cutoff_ratio: 0.1
    sensors.twist_average: 5
    sensors.latency: 0.00186         # [s] L1231
    # The rig has no bit or WOB: its bit-rock contact is the brake on the lower disc.
    bit.radius: 0.0225               # [m] not used while WOB is zero; lower-disc hub radius
    bit_rock.friction_law: thesis_tob
    bit_rock.friction_coefficient: 0.0
    bit_rock.weight_on_bit: 0.0
    bit_rock.velocity_threshold: 0.3
    bit_rock.static_ratio: 1.6
    bit_rock.stribeck_velocity: 1.111
    bit_rock.stick_velocity: 0.01
    bit_rock.viscous: 0.0
    # Brake: rubber pads on an aluminium disc (section 4.1: "rubber-aluminium (R-Al) ... to get a
    # higher friction level"), pressed at two contact points (Fig. 4.6). Dry rubber on metal
    # has mu of about 0.6-0.9; we take 0.7.
    brake.friction_law: karnopp
    brake.pad_friction: 0.7
    brake.contact_points: 2
    # Not in the thesis. 40 mm puts the Coulomb torque of the experiments' 1 N brake load
    # (2 x 0.7 x 1 N x 0.04 m = 56 mN m) at half the motor's 116 mN m maximum, so the motor can
    # keep the string turning under that load, as it did in Figs. 4.30-4.35.
    brake.effective_radius: 0.04
    brake.max_force: 49.0            # [N] the linear actuator's 5 kg (section 4.1)
    # Rubber's static friction exceeds its kinetic friction by some 20-40 %; 1.3 is mid-range.
    brake.static_ratio: 1.3
    brake.stribeck_velocity: 1.0     # [rad/s]
    brake.stick_velocity: 0.01       # [rad/s]
    brake.viscous: 0.0
    # Table 4.6's once-per-revolution options (docs/thesis.md), off: a true, balanced disc.
    brake.runout: 0.0
    bit.imbalance_torque: 0.0        # [N m]
    # rk4 | dopri5 | rodas3 | rodas4. The controllers run every sim.dt, so rk4 must resolve
    # L/R here; `drill_sim sweep` in open loop (constant voltage, no control period) uses
    # rodas4 at its 1 kHz recording period instead (sweep --integrator/--dt).
    sim.integrator: rk4
    sim.dt: 0.0001                   # [s] 10 kHz: the 22 Hz torsional mode and L/R = 0.26 ms
    sim.rel_tol: 1.0e-8
    sim.abs_tol: 1.0e-10
    # The thesis's two-DOF string. The distributed.* values below are the declarations' (the
    # source's Well B at MAIN.m's settings, see params/aarsnes_shor_well_b.yaml) and take effect
    # only with string.model distributed (which needs drive.kind torque_source).
    string.model: two_dof
    distributed.section_length: [2270.0, 230.0]
    distributed.section_area: [0.004976159663905091, 0.02286618845760419]
    distributed.section_polar_moment: [2.2769446378550664e-05, 0.00014981927743832943]
    distributed.section_shear_modulus: [61.0e9, 67.0e9]
    distributed.section_density: [7850.0, 7850.0]
    distributed.section_contact_radius: [0.0732645, 0.09712894106067624]
    distributed.survey_md: [0.0, 500.0, 1600.0, 4000.0]
    distributed.survey_inclination: [0.0, 0.0, 1.0471975511965976, 1.0471975511965976]
    distributed.wall_friction: 0.3
    distributed.wall_kinetic_ratio: 0.65
    distributed.wall_speed_threshold: 1.5
    distributed.fluid_density: 0.0
    distributed.damping_rate: 0.08333333333333334
    distributed.cells: 1000
    distributed.courant: 0.99
    distributed.discretisation: finite_volume
    distributed.bit: off_bottom
    # Machine limits (not in the thesis). The string's shear yield: tau = Rp0.2/sqrt(3) (von
    # Mises) with the 190 MPa minimum proof stress of EN 10088-3 1.4305 (AISI 303) bar, times
    # pi d^3/16 for d = 6 mm: 110 MPa x 4.24e-8 m^3 = 4.6 N m, forty times what the motor can
    # give, so only the stick-slip dynamics could ever reach it.
    limits.max_string_torque: 4.6    # [N m]
    limits.max_top_drive_speed: 50.0 # [rad/s] 477 rpm, chosen above Table 4.4's 340 rpm
    limits.max_weight_on_bit: 0.0    # [N] the rig has no WOB; its contact is the brake
    limits.trip_action: brake        # the rig has a brake: cut the motor and clamp the disc
    watchdog.timeout: 0.2            # [s] 20 control periods at the 100 Hz control rate
    watchdog.ramp_time: 2.0          # [s] from the last command to 0 V

# Controllers (node drill_controller). NOT YET TUNED for the rig: the field gains scaled
# dimensionally (kp ~ Z, ki ~ Z wn, kd ~ Z/wn with Z = sqrt(k J2) and wn the torsional natural
# angular frequency; Z ratio 1.10e-3, wn ratio 41.4) and TOB breakpoints by the motor-torque
# ratio. With a 1 N brake at 100 rpm the top-drive loops saturate at the motor's 116 mN m and
# pid_bit still sticks and slips; rig tuning belongs to the controller issue.
drill_controller:
  ros__parameters:
    baseline.impedance: 0.0
    controller.bit_speed_source: measured
    controller.mode: gain_scheduled
    # 0 = no extra limit: the gain schedule ramps its start-up at startup.ramp_rate already.
    limits.setpoint_rate: 0.0
    setpoint.filter_time_constant: 0.0  # no setpoint filter
    drive.current_time_constant: 0.005
    observer.pole_scale: 3.0
    pid_bit.derivative_filter: 20.0
    pid_bit.kd: 0.0053
    pid_bit.ki: 13.6
    pid_bit.kp: 0.219
    pid_motor.derivative_filter: 20.0
    pid_motor.kd: 0.0
    pid_motor.ki: 45.4
    pid_motor.kp: 2.19
    # pid_pwm: the thesis's rig controller, Table 4.2's PWM gains read per rpm, here per rad/s;
    # it commands the speed-loop drive of lab_rig_as_built.yaml (not this file's DC motor).
    pid_pwm.derivative_filter: 20.0
    pid_pwm.kd: 0.000955
    pid_pwm.ki: 0.190986
    pid_pwm.kp: 0.095493
    pid_pwm.max_counts: 20.0
    pid_pwm.volts_per_count: 0.019608
    pid_pwm.whole_counts: false
    schedule.breakpoints: [0, 0.0037, 0.0093]
    schedule.derivative_filter: 20.0
    schedule.interpolation: linear
    schedule.kd: [0.0053, 0.0053, 0.0079]
    schedule.ki: [13.6, 13.6, 4.5]
    schedule.kp: [0.219, 0.219, 0.0]
    schedule.top_drive_speed_limit: 45.0 # [rad/s] chosen: 90 % of limits.max_top_drive_speed; above the PWM stage's reach, so it never binds on the rig
    schedule.variable: torque_on_bit
    soft_torque.frequency: 0.2
    soft_torque.inertia_compensation: 0.0
    soft_torque.kp_per_impedance: 4.0
    startup.ramp_rate: 20.0
    stiff_pi.ki_per_inertia: 5.0
    stiff_pi.kp_per_impedance: 50.0
    # Documented: the rig has no WOB, and there WOB regulation means easing the brake force
    # (L1043), which the brake's load cell lets the program see. Chosen: no easing (0 N/s), as
    # section 4.12 holds its 1 N for the whole run (L1359-1379). The linear actuator's own pace,
    # 1 N over 7-10 s (Table 3.5), is 0.1-0.14 N/s: -p wob_regulation.reduce_rate=0.143
    # -p wob_regulation.restore_rate=0.1 runs the rig with the easing (docs/lab-rig.md).
    wob_regulation.eases: brake
    wob_regulation.cutoff_frequency: 0.5
    wob_regulation.min_fraction: 0.2
    wob_regulation.mode: auto
    wob_regulation.reduce_rate: 0.0
    wob_regulation.release: 0.8
    wob_regulation.restore_rate: 0.0
    wob_regulation.threshold: 0.9
    ztorque.highpass: 20.0
    ztorque.impedance_factor: 0.25
    ztorque.speed_filter: 0.002
    ztorque.torque_filter: 0.005
