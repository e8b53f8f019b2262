# Paper 002 section III-A, Fig. 5: constant wind speed vs constant wind power vs constant mechanical
# torque under a three-phase short circuit close to the DFIG (operating near rated, pitch active).
scenario:
  ros__parameters:
    name: 002_mechanical_input
    description: "002 Fig. 5: constant wind speed / wind power / mechanical torque, 3-phase fault"
    turbine: dfig_1p5mw
    duration: 6.0
    models: [simplified_1]
    variants: ["constant_wind: drivetrain.torque_mode=aero",
               "constant_power: drivetrain.torque_mode=constant_power drivetrain.mech_from_op=true scenario.initial.speed=1.2 scenario.initial.power=0.9",
               "constant_torque: drivetrain.torque_mode=constant_torque drivetrain.mech_from_op=true scenario.initial.speed=1.2 scenario.initial.power=0.9"]
    # initial.speed/power: start the frozen-input variants at the constant-wind point (1.2 pu, 0.9 pu = 1.5 MW);
    # without them the operating point is solved from the default P_m 0.9 / T_m 0.75 pu (63 kW lower)
    faults: ["balanced_dip at=1.0 residual=0.2 duration=0.3"]   # [chosen: 002 gives no depth/duration for Fig. 5; as Fig. 6]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 12.0             # m/s [002 section III-A: rated operation, pitch active to hold 1.2 pu]
electrical_plant:
  ros__parameters:
    crowbar_enabled: false   # [chosen: isolate the mechanical-input effect]
