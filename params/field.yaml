# Field drill string: thesis Table 3.1 (after Challamel 2000), SI units (REP-103).
# Load with: drill_sim run --params params/field.yaml   or   --ros-args --params-file params/field.yaml
#
# Table 3.1 prints C in "Ns/m" and J in "kg m^2/rad"; for a torsional model they are N m s/rad and
# kg m^2, which is how they are used here.
drill_plant:
  ros__parameters:
    top_drive.inertia: 79.0          # J1 [kg m^2], Table 3.1
    top_drive.damping_low: 425.0     # C1 [N m s/rad], Table 3.1
    top_drive.damping_high: 425.0    # the field set has one damping level
    bit.inertia: 89.0                # J2 [kg m^2], Table 3.1
    bit.damping_low: 50.0            # C2 [N m s/rad], Table 3.1
    bit.damping_high: 50.0
    damping.switch_speed: 0.0        # no switch in the field set
    string.stiffness: 473.0          # k [N m/rad], Table 3.1
    motor.torque_constant: 0.33      # kt [N m/A], Table 3.1
    motor.back_emf_constant: 0.33    # ke [V s/rad], Table 3.1
    # R and L are not in the thesis. We keep its equations as printed, with Tm = kt i acting on
    # the rotary table directly (no gear ratio, eq. 3.3), and choose R for the drive's stiffness:
    # kt*ke/R = 0.1089/1.089e-5 = 10 000 N m s/rad, so a 1 kN m load change moves the top drive
    # by 0.1 rad/s (1 rpm) in open loop -- the "tiny variations" of motor speed the thesis
    # reports under stick-slip (Fig. 3.13). With kt = 0.33 N m/A this means armature currents of
    # kA and volts of a few V: the thesis's small-motor constants on a field-size string.
    motor.resistance: 1.089e-5       # R [ohm], chosen as above
    # L gives an electrical time constant L/R = 10 ms, typical of large DC drives and well
    # above the 1 ms control period.
    motor.inductance: 1.089e-7       # L [H], chosen as above
    motor.max_torque: 12474.0        # [N m], Table 3.1
    # The field's DC top drive: the command is the armature voltage. The speed_loop values
    # below are those of the declarations and take effect only with drive.kind speed_loop.
    drive.kind: dc_motor
    drive.speed_per_volt: 104.72
    drive.speed_kp: 0.004
    drive.speed_ki: 0.05
    drive.max_current: 3.1
    # Ideal sensors: the controller reads the true state every sim.dt.
    sensors.sample_rate: 0.0
    sensors.counts_per_rev: 2048
    sensors.fir_order: 5
    sensors.fir_cutoff_ratio: 0.1
    sensors.twist_average: 5
    sensors.latency: 0.0
    bit.radius: 0.155575             # Rb [m], Navarro-Lopez & Cortes (2007) for this WOB
    bit_rock.friction_law: thesis_tob   # eqs. 3.6-3.7
    bit_rock.friction_coefficient: 0.4  # mu [-], top of the 0.09-0.4 range of Table 3.1
    bit_rock.weight_on_bit: 97347.0  # WOB [N], Table 3.1
    bit_rock.velocity_threshold: 0.3 # k-bar [rad/s], Table 3.1
    # Used only when bit_rock.friction_law is karnopp: Navarro-Lopez & Cortes (2007) give
    # mu_s/mu_c = 0.8/0.5 and an exponential decay exp(-0.9 |w|), i.e. 1/0.9 rad/s.
    bit_rock.static_ratio: 1.6
    bit_rock.stribeck_velocity: 1.111
    bit_rock.stick_velocity: 0.01    # [rad/s] stick band, small beside the 6 rad/s setpoint
    bit_rock.viscous: 0.0
    # A field string has no brake; these only matter if a brake is commanded in simulation.
    brake.friction_law: karnopp
    brake.pad_friction: 0.7
    brake.effective_radius: 0.04
    brake.contact_points: 2
    brake.max_force: 100.0
    brake.static_ratio: 1.3
    brake.stribeck_velocity: 1.0
    brake.stick_velocity: 0.01
    brake.viscous: 0.0
    # Table 4.6's once-per-revolution options (docs/thesis.md), off: a true, balanced disc.
    brake.runout: 0.0
    bit.imbalance_torque: 0.0        # [N m]
    sim.integrator: rk4
    sim.dt: 0.001                    # [s] 1 kHz; the fastest plant pole is ~1/(7 ms)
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
    # Machine limits (not in the thesis; set them to your rig's). The string torque limit is
    # chosen at twice the top drive's 12 474 N m, so only the string's own dynamics could reach
    # it; Fig. 3.13's open-loop stick-slip peaks at 6.5 kN m and runs untripped. A real
    # string's make-up torque belongs here.
    limits.max_string_torque: 25000.0   # [N m]
    limits.max_top_drive_speed: 25.0    # [rad/s] 240 rpm, chosen: a top drive's usual top speed
    limits.max_weight_on_bit: 300000.0  # [N] about three times Table 3.1's 97 kN
    limits.trip_action: cut_drive       # a field rig has no brake on the bit
    watchdog.timeout: 0.2               # [s] 20 control periods at the 100 Hz control rate
    watchdog.ramp_time: 5.0             # [s] from the last command to 0 V

# Controllers (node drill_controller). The gain schedule is the output of
#   drill_sim tune --params params/field.yaml --setpoints 3,4,5,6,7,8,9,10,11,12,13,14,15 --refine 8
#     -p 'schedule.breakpoints=[0,100,400,1000]' -p 'schedule.kp=[0,0,0,0]'
#     -p 'schedule.ki=[0,0,0,0]' -p 'schedule.kd=[0,0,0,0]'
# (4 min on 2 cores; the method is in docs/controllers.md, "How the gains were found"). Breakpoint 0 N m is
# the start-up set (no condition's steady TOB is near it: only the unloaded start-up and a stuck
# bit use it), the others the load sets. The refinement drops kp to 0: on this string the
# derivative of the bit-speed error (a torque against the bit's acceleration) damps, and kp only
# adds a lightly damped mode. Its check over mu {0.09, 0.2, 0.3, 0.4} x 3..15 rad/s: of the cells
# where stiff_pi sticks and slips, this cures 17/17 with the load after settling and 42/43 with
# the load from rest (left: 3 rad/s, mu 0.4, the hard corner); the bit still stalls for up to
# 2.8 s when the load arrives at 3-5 rad/s and mu >= 0.2, then recovers.
# pid_bit (one gain set everywhere) is the same tune with a single breakpoint:
#   ... --refine 8 --passes 1 -p 'schedule.breakpoints=[0]' -p 'schedule.kp=[0]' -p 'schedule.ki=[0]' -p 'schedule.kd=[0]'
# (its check runs with WOB regulation on, as gain_scheduled; pid_bit itself runs without it).
# That check cures 16/17 (loaded) and 42/43 (from rest), with stalls of up to 7.6 s at the load.
# The baselines use NORCE Simulator4nDOF's formulas with Z = sqrt(k J2) (baseline.impedance 0).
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
    pid_bit.kd: 396.7001
    pid_bit.ki: 68.9767
    pid_bit.kp: 0.0
    pid_motor.derivative_filter: 20.0
    pid_motor.kd: 0.0
    pid_motor.ki: 1000.0
    pid_motor.kp: 2000.0
    # pid_pwm is the lab rig's controller (PWM counts to a speed-loop drive); it cannot command
    # this set's DC drive and is stated at its defaults, Table 4.2's PWM gains per rad/s.
    pid_pwm.derivative_filter: 20.0
    pid_pwm.kd: 0.000955
    pid_pwm.ki: 0.190986
    pid_pwm.kp: 0.095493
    pid_pwm.max_counts: 20.0
    pid_pwm.volts_per_count: 0.019608
    pid_pwm.whole_counts: false
    schedule.breakpoints: [0, 100, 400, 1000]
    schedule.derivative_filter: 20.0
    schedule.interpolation: linear
    schedule.kd: [396.7001, 396.7001, 396.7001, 274.6385]
    schedule.ki: [344.8834, 344.8834, 68.9767, 34.4883]
    schedule.kp: [0.0, 0.0, 0.0, 0.0]
    schedule.top_drive_speed_limit: 22.5  # [rad/s] chosen: 90 % of limits.max_top_drive_speed, so that the schedule backs a breakaway off before the plant trips
    schedule.variable: torque_on_bit
    soft_torque.frequency: 0.2
    soft_torque.inertia_compensation: 0.0
    soft_torque.kp_per_impedance: 4.0
    startup.ramp_rate: 0.5
    stiff_pi.ki_per_inertia: 5.0
    stiff_pi.kp_per_impedance: 50.0
    wob_regulation.eases: weight_on_bit
    wob_regulation.cutoff_frequency: 0.5
    wob_regulation.min_fraction: 0.2
    wob_regulation.mode: auto
    wob_regulation.reduce_rate: 20000.0
    wob_regulation.release: 0.8
    wob_regulation.restore_rate: 5000.0
    wob_regulation.threshold: 0.9
    ztorque.highpass: 20.0
    ztorque.impedance_factor: 0.25
    ztorque.speed_filter: 0.002
    ztorque.torque_filter: 0.005
