# The laboratory rig as it was built (docs/lab-rig.md), stated as what differs from
# params/lab_rig.yaml. Apply both, this file second (a later file overrides an earlier one):
#   drill_sim run --params params/lab_rig.yaml --params params/lab_rig_as_built.yaml ...
#   drill_plant --ros-args --params-file params/lab_rig.yaml --params-file params/lab_rig_as_built.yaml
# Each value is documented (the thesis line), identified (from which data) or chosen (why, and
# the range it may take, fixed before any comparison with section 4.12). The checks that use it
# are drill_core/tests/lab_rig.rs.
drill_plant:
  ros__parameters:
    # Documented: the BL58 EB has its own speed loop and V_in is its setpoint (App. H, L2029,
    # L2089); 116 mN m and 3.1 A (L2065-2066) are in lab_rig.yaml.
    drive.kind: speed_loop
    # Identified: Table 4.4 rows 1-3 (L1203-1205), least squares through the origin,
    # 924.9 rpm/V (identify::fit_speed_table).
    drive.speed_per_volt: 96.85      # [rad/s/V]
    # Chosen by rule, calibrated in its range: the drive's PI is tuned for its bare rotor,
    # critically damped at wd: kp = 2 Jr wd, ki = Jr wd^2 with Jr = 1.29e-5 kg m^2 (App. H prints
    # 129e-4, L2070, which a 550 g motor cannot have). Range stated first: wd 30-300 rad/s (5-50 Hz
    # speed loops). The 50 rpm stall (below) happens only at the slow end: from 55 rad/s up the
    # loop catches the 1 N brake before the bit stops, at every pad value in range. So wd = 30.
    drive.speed_kp: 0.000774         # [N m s/rad]
    drive.speed_ki: 0.01161          # [N m/rad]
    # Documented: G J / L of the 6 mm x 1.5 m stainless 303 string, G = 77.2 GPa (App. G,
    # L2035). Table 4.5's 26.32 (L1300, derived nowhere) is the variant: -p string.stiffness=26.32.
    string.stiffness: 6.55           # [N m/rad]
    # Identified: the drag c1 + c2 = 3.258e-3 N m s/rad that holds row 6 (340 rpm) at the
    # motor's 116 mN m (L1208), split 0.778 : 0.222 as Table 4.5's high-speed values (L1300).
    # One level: Table 4.5's two levels would need 0.25 N m at 340 rpm, twice the motor's.
    top_drive.damping_low: 0.002535  # c1 [N m s/rad]
    top_drive.damping_high: 0.002535
    bit.damping_low: 0.000723        # c2 [N m s/rad]
    bit.damping_high: 0.000723
    # Chosen: the pads' kinetic torque at the experiments' 1 N is 2 x 0.6 x 0.05 m = 60 mN m:
    # rubber on dry aluminium (mu 0.5-0.7) at 40-65 mm inside the lower disc's 76 mm rim
    # (6 in, L2031). Range 40-64 mN m: the upper end is what still lets the motor turn the
    # rig at 150 rpm under 1 N (116 - 3.258e-3 x 15.7 rad/s), as it did (section 4.12, L1369-1379).
    brake.pad_friction: 0.6
    brake.effective_radius: 0.05     # [m]
    # Calibrated on the 50 rpm stall (L1359-1362): a stopped bit stays stopped only if the static
    # pad torque exceeds the motor's 116 mN m, and at wd = 30 it stops and stays stopped from
    # 130 mN m of static torque: 2.17 x the kinetic 60. Range 130-160 mN m (160 = 2.5 x the
    # kinetic range's top, rubber's static-to-kinetic ratio rarely exceeding that). "The
    # frictional resistance ... was higher at lower velocities" (L1362): the Stribeck drop, over
    # 1 rad/s (chosen; range 0.3-3 rad/s).
    brake.static_ratio: 2.17
    brake.stribeck_velocity: 1.0     # [rad/s]
    # Documented: LabVIEW polled the encoders at 30 Hz (L1652); the chain's other values are in
    # lab_rig.yaml.
    sensors.sample_rate: 30.0        # [Hz]

drill_controller:
  ros__parameters:
    # Our controller on the rig (--controller gain_scheduled): on a speed-loop drive the
    # schedule's PID corrects the motor-speed reference the drive is sent, on top of the
    # setpoint (docs/controllers.md), scheduled on bit speed as the thesis's was (L1041).
    # Identified by simulation on the rig's own grid, with section 4.12's 100 and 150 rpm at
    # 1 N held out as its test:
    #   drill_sim tune --params params/lab_rig.yaml --params params/lab_rig_as_built.yaml
    # (50-250 rpm x brake 0.5, 0.75, 1 N x sudden and ramped over 5 s; kp and ki from its
    # default candidate lists; kd 0: at 30 Hz behind the FIR a derivative is noise).
    # Gains in rad/s of motor-speed reference per rad/s of bit-speed error (kp) and per rad of
    # its integral (ki, 1/s).
    schedule.variable: bit_speed
    schedule.interpolation: linear
    schedule.breakpoints: [5.2360, 7.8540, 10.4720, 13.0900, 15.7080, 20.9440, 26.1799]
    schedule.kp: [3.0, 2.0, 2.0, 2.0, 0.6, 3.0, 5.0]
    schedule.ki: [0.01, 0.01, 0.03, 0.03, 0.03, 0.01, 0.01]
    schedule.kd: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
