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
    sim.integrator: rk4
    sim.dt: 0.0001                   # [s] 10 kHz: the 22 Hz torsional mode and L/R = 0.26 ms
    sim.rel_tol: 1.0e-8
    sim.abs_tol: 1.0e-10
