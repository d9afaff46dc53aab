# Aarsnes & Shor's "Well B" off bottom, as the source's MAIN.m runs it: a distributed torsional
# string with wall friction along the survey, turned by a torque-source top drive under a stiff PI.
#
#   drill_sim run --params params/aarsnes_shor_well_b.yaml --setpoint 4.18879 --duration 60
#
# (--setpoint 4.18879 rad/s is MAIN.m line 36's 40 rpm, 40/60*2*pi.) Live in the ROS graph:
#   make up PARAMS=params/aarsnes_shor_well_b.yaml   and then   well_run
#
# Source: github.com/Open-Source-Drilling-Community/Aarsnes-and-Shor-Torsional-Model, commit
# 6700240; files and lines below are that commit's. Paper: Aarsnes & Shor, J. Petroleum Sci. Eng.
# 163 (2018) 712-721. drill_core::model::distributed::aarsnes_shor_well_b builds the same string
# in code, and where it departs from the source on physics (collar polar moment, collar wave
# speed, damping rate) this file departs the same way; docs/distributed.md gives the reasons.
drill_plant:
  ros__parameters:
    string.model: distributed
    # The source's top drive: motor torque on the top-drive inertia (MAIN.m line 107,
    # torsionalWaveStep.m lines 118-119).
    drive.kind: torque_source
    top_drive.inertia: 2900.0        # I_TD [kg m^2], parameters_WellB.m line 49
    # The source's PI has no torque limit (MAIN.m line 107); 1 MN m is some 50x the torques of
    # the run and never binds.
    motor.max_torque: 1.0e6
    # Only to report the motor torque to the control stack as a current (i = T/kt); the torque
    # source has no armature.
    motor.torque_constant: 0.33
    sim.dt: 0.01                     # p.dt [s], MAIN.m line 60: control and output step
    # The controller reads the string's true top-drive speed each step, as MAIN.m line 106 does.
    sensors.sample_rate: 0.0
    # Two sections, top to bottom: drill pipe (MD - 230 m) and the averaged collars (230 m).
    # 2500 m MD (MAIN.m line 34); collar length 230 m (parameters_WellB.m line 57), pipe the rest
    # (line 58).
    distributed.section_length: [2270.0, 230.0]
    # Pipe: OD 0.146529 m, ID 0.123024 m (lines 40-41; their comments swap "inner" and "outer"),
    # A = pi (Ro^2 - Ri^2) and J = pi/2 (Ro^4 - Ri^4) (lines 42-43). Collars: the length-weighted
    # means of the four BHA components' A and pi (OD^4 - ID^4)/32 over lines 30-32's lengths, OD
    # and ID (lines 35-36; without line 36's extra factor pi, see docs/distributed.md).
    distributed.section_area: [0.004976159663905091, 0.02286618845760419]
    distributed.section_polar_moment: [2.2769446378550664e-05, 0.00014981927743832943]
    distributed.section_shear_modulus: [61.0e9, 67.0e9]   # Gp, Gc [Pa], lines 45-46
    distributed.section_density: [7850.0, 7850.0]          # rho [kg/m^3], line 47
    # Pipe outer radius Pro (line 40); collars' length-weighted outer radius Cro (line 37).
    distributed.section_contact_radius: [0.0732645, 0.09712894106067624]
    # Survey: vertical to 500 m, building to 60 deg at 1600 m, held to 4000 m (lines 69, 71),
    # inclination in rad (60 deg = pi/3).
    distributed.survey_md: [0.0, 500.0, 1600.0, 4000.0]
    distributed.survey_inclination: [0.0, 0.0, 1.0471975511965976, 1.0471975511965976]
    distributed.wall_friction: 0.3          # mu, MAIN.m line 31
    distributed.wall_kinetic_ratio: 0.65    # fRat, MAIN.m line 32
    distributed.wall_speed_threshold: 1.5   # oThres [rad/s], MAIN.m line 33 (torsionalWaveStep.m lines 91-93)
    # Dry weight, no buoyancy: the normal force is g sin(inc) rho A (parameters_WellB.m line 82).
    distributed.fluid_density: 0.0
    # k_t = 50 (line 51) is applied times the sub-step twice (torsionalWaveStep.m lines 81 and
    # 111): the rate it realises is 2 * 50 * (0.01 s / 12 sub-steps) = 1/12 per second, taken here
    # as a grid-independent rate.
    distributed.damping_rate: 0.08333333333333334
    distributed.cells: 1000                 # Pt, parameters_WellB.m line 61
    distributed.courant: 0.99               # torsionalWaveStep.m lines 31 and 33: 0.99 of the CFL limit
    distributed.discretisation: finite_volume  # torsionalWaveStep.m: finite volumes on the Riemann invariants
    distributed.bit: off_bottom             # u.wb = 0, MAIN.m line 89: off bottom
drill_controller:
  ros__parameters:
    # MAIN.m lines 106-108: a PI from top-drive speed error to motor torque, kp 38e3 N m s/rad
    # and ki 100e3 N m/rad. pid_motor states these gains as they are, where stiff_pi would scale
    # them by an impedance and an inertia; the law (P plus I on top-drive speed, no derivative)
    # is the source's. Two differences: our integrator adds this step's ki e dt before the
    # output (the source's after: 1000 e more torque, 2.6 % of the proportional term), and the
    # output saturates at motor.max_torque (never reached here).
    controller.mode: pid_motor
    pid_motor.kp: 38000.0
    pid_motor.ki: 100000.0
    pid_motor.kd: 0.0
    pid_motor.derivative_filter: 20.0
    controller.bit_speed_source: measured
    # MAIN.m line 103 filters the setpoint first order, moving dt/1 s of the remaining error
    # each step. The start-up it gives matters: the stuck stretches of string keep the twist the
    # start-up left, and with the setpoint ramped at 4.19 rad/s^2 instead the run settles on
    # another cycle (6.17 s instead of 7.23 s).
    limits.setpoint_rate: 0.0
    setpoint.filter_time_constant: 1.0
    # Off bottom there is no weight on bit to regulate.
    wob_regulation.mode: off
    # The baselines (stiff_pi, soft_torque, ztorque) are tuned from the pipe's characteristic
    # impedance zeta = J sqrt(G rho) (Aarsnes, di Meglio & Shor, IFAC-PapersOnLine 51(8), 2018;
    # NORCE Simulator4nDOF), not from the two-inertia sqrt(k J2) the default would take:
    # 2.2769446e-5 m^4 x sqrt(61e9 Pa x 7850 kg/m^3), the pipe section above.
    baseline.impedance: 498.2556
