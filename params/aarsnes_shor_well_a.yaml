# Aarsnes & Shor's "Well A" off bottom, the source's parameters_WellA.m at the settings its MAIN.m
# runs: a distributed torsional string with wall friction along the survey, turned by a
# torque-source top drive under a stiff PI.
#
#   drill_sim run --params params/aarsnes_shor_well_a.yaml --setpoint 4.18879 --duration 60
#
# (--setpoint 4.18879 rad/s is MAIN.m line 36's 40 rpm, 40/60*2*pi.) Live in the ROS graph:
#   make up PARAMS=params/aarsnes_shor_well_a.yaml   and then   well_run
#
# Source: github.com/Open-Source-Drilling-Community/Aarsnes-and-Shor-Torsional-Model, commit
# 6700240; files and lines below are that commit's. Paper: Aarsnes & Shor, J. Petroleum Sci. Eng.
# 163 (2018) 712-721, page numbers of the preprint in the same repository.
#
# Names: the code's Well A is the paper's field well "Well B" (its Fig. 12a, p. 8; field data
# and fits at 1733 m and 2235 m, Figs. 15-16, p. 10), not the paper's synthetic "Well A" (Fig. 4,
# which is the code's parameters_Synthetic_Case.m). docs/distributed.md gives the geometry.
#
# The survey is not the source's: parameters_WellA.m line 69 loads datasets/wellProfile, which
# the repository does not hold. It is rebuilt from the labels of the paper's Fig. 12a (p. 8), a
# sketch not drawn to scale; see distributed.survey_md below.
#
# Where this departs from the source on physics (collar polar moment, collar wave speed,
# damping rate), it departs as params/aarsnes_shor_well_b.yaml does; docs/distributed.md gives
# the reasons.
drill_plant:
  ros__parameters:
    string.model: distributed
    # The source's top drive: motor torque on the top-drive inertia (MAIN.m line 107,
    # torsionalWaveStep.m lines 118-119).
    drive.kind: torque_source
    top_drive.inertia: 2900.0        # I_TD [kg m^2], parameters_WellA.m line 49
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
    # 2500 m MD (MAIN.m line 34); collar length 230 m (parameters_WellA.m line 57), pipe the rest
    # (line 58).
    distributed.section_length: [2270.0, 230.0]
    # Pipe: OD 0.146529 m, ID 0.123024 m (lines 40-41; their comments swap "inner" and "outer"),
    # A = pi (Ro^2 - Ri^2) and J = pi/2 (Ro^4 - Ri^4) (lines 42-43), the same pipe as Well B's.
    # Collars: the length-weighted means of the six BHA components' A and pi (OD^4 - ID^4)/32
    # over lines 30-32's lengths, OD and ID (lines 35-36; without line 36's extra factor pi,
    # which parameters_Synthetic_Case.m line 36, averaging the same six components, does not
    # have either; see docs/distributed.md).
    distributed.section_area: [0.004976159663905091, 0.015563412170959249]
    distributed.section_polar_moment: [2.2769446378550664e-05, 8.493711358981208e-05]
    distributed.section_shear_modulus: [61.0e9, 67.0e9]   # Gp, Gc [Pa], lines 45-46
    distributed.section_density: [7850.0, 7850.0]          # rho [kg/m^3], line 47
    # Pipe outer radius Pro (line 40); collars' length-weighted outer radius Cro (line 37).
    distributed.section_contact_radius: [0.0732645, 0.0835905693829732]
    # Survey, from the labels of the paper's Fig. 12a (p. 8; the code loads a file the
    # repository lacks, line 69): vertical to 300 m; DLS 3 deg/30 m to 40 deg, which ends the
    # build at 300 + 40 x 10 = 700 m; 40 deg held to 1250 m; DLS 3 deg/30 m to 45 deg, ending
    # at 1300 m; 45 deg held to 2700 m, where the sketch turns back towards vertical at DLS
    # 2 deg/30 m with no final inclination labelled. The last station is therefore 2700 m and
    # 45 deg is held beyond it: right for this file's 2500 m and the paper's 1733 m and 2235 m,
    # not for a string reaching deeper. Linear inclination between stations is a constant-DLS
    # arc in a vertical plane; the source also interpolates linearly (lines 70-73). Radians.
    distributed.survey_md: [0.0, 300.0, 700.0, 1250.0, 1300.0, 2700.0]
    distributed.survey_inclination: [0.0, 0.0, 0.6981317007977318, 0.6981317007977318, 0.7853981633974483, 0.7853981633974483]
    distributed.wall_friction: 0.3          # mu, MAIN.m line 31 (parameters_WellA.m line 75)
    distributed.wall_kinetic_ratio: 0.65    # fRat, MAIN.m line 32 (line 76)
    distributed.wall_speed_threshold: 1.5   # oThres [rad/s], MAIN.m line 33 (line 77; torsionalWaveStep.m lines 91-93)
    # Dry weight, no buoyancy: the normal force is g sin(inc) rho A (parameters_WellA.m lines
    # 79, 81-82).
    distributed.fluid_density: 0.0
    # k_t = 50 (line 51) is applied times the sub-step twice (torsionalWaveStep.m lines 81 and
    # 111), so the rate it realises is 2 k_t dt_sub. Well A's 1500 cells at 2500 m are 1.667 m
    # (lines 61-63), so the sub-step is 10 ms / 17 (torsionalWaveStep.m lines 30-36) and the
    # rate 2 x 50 x 0.01 s / 17 = 1/17 per second, taken here as a grid-independent rate (Well
    # B's 1000 cells give 10 ms / 12 and 1/12 per second by the same rule).
    distributed.damping_rate: 0.05882352941176471
    distributed.cells: 1500                 # Pt, parameters_WellA.m line 61
    distributed.courant: 0.99               # torsionalWaveStep.m lines 31 and 33: 0.99 of the CFL limit
    distributed.discretisation: finite_volume  # torsionalWaveStep.m: finite volumes on the Riemann invariants
    distributed.bit: off_bottom             # u.wb = 0, MAIN.m line 89: off bottom
drill_controller:
  ros__parameters:
    # MAIN.m lines 106-108: a PI from top-drive speed error to motor torque, kp 38e3 N m s/rad
    # and ki 100e3 N m/rad (the paper's eq. 9, p. 3-4). pid_motor states these gains as they
    # are; the law (P plus I on top-drive speed, no derivative) is the source's. Two
    # differences: our integrator adds this step's ki e dt before the output (the source's
    # after), and the output saturates at motor.max_torque (never reached here).
    controller.mode: pid_motor
    pid_motor.kp: 38000.0
    pid_motor.ki: 100000.0
    pid_motor.kd: 0.0
    pid_motor.derivative_filter: 20.0
    controller.bit_speed_source: measured
    # MAIN.m line 103 filters the setpoint first order, moving dt/1 s of the remaining error
    # each step: the start-up sets the twist the stuck stretches keep.
    limits.setpoint_rate: 0.0
    setpoint.filter_time_constant: 1.0
    # Off bottom there is no weight on bit to regulate.
    wob_regulation.mode: off
    # The baselines (stiff_pi, soft_torque, ztorque) are tuned from the pipe's characteristic
    # impedance zeta = J sqrt(G rho), not from the two-inertia sqrt(k J2) the default would
    # take: 2.2769446e-5 m^4 x sqrt(61e9 Pa x 7850 kg/m^3), the pipe section above (Well B's
    # pipe).
    baseline.impedance: 498.2556
