# Paper 001 section IV, Figs. 7-9: symmetrical dip of 80 % at t = 0.05 s, restored at 0.15 s,
# at 1.2 pu speed, constant mechanical torque, pitch inactive, RSC rides through (no crowbar);
# two-mass (Table I) and one-mass drivetrains.
scenario:
  ros__parameters:
    name: 001_dip_80pct_w12
    description: "001: 80 % dip 0.05-0.15 s at 1.2 pu speed, constant torque"
    turbine: dfig_3mw
    duration: 4.0            # s [chosen: 001 section IV-A: the two-mass speed oscillates until t = 3.5 s]
    initial.speed: 1.2     # pu [001 section IV: 1.2 pu super- / 0.87 pu sub-synchronous]
    models: [simplified_1]
    variants: ["two_mass: drivetrain.shaft=two_mass", "one_mass: drivetrain.shaft=one_mass",
               "two_mass_Ds0: drivetrain.shaft=two_mass drivetrain.D_s=0.0"]   # Ds0: 001 Table I gives no shaft damping
    faults: ["balanced_dip at=0.05 residual=0.2 duration=0.1"]   # [001 section IV]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 11.0             # m/s [unused: constant mechanical torque]
drivetrain:
  ros__parameters:
    shaft: two_mass
    torque_mode: constant_torque   # [001 section IV: input mechanical torque kept constant]
    mech_from_op: true             # T_m = the pre-fault electrical torque + friction
electrical_plant:
  ros__parameters:
    crowbar_enabled: false   # [001 section IV: the RSC is assumed to ride through]
    R_line: 0.0              # pu [chosen: 001 Fig. 6 shows a stiff grid at the dip point]
    X_line: 0.0
pitch_controller:
  ros__parameters:
    enabled: false           # [001 section IV: pitch control not in action]
