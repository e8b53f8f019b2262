# Paper 000 section 4.2.1, Fig. 6 and Table 1: wind step 6 -> 10 m/s at 10 s, 1.5 MW unit.
scenario:
  ros__parameters:
    name: 000_wind_step_6_10
    description: "000 Fig. 6 / Table 1: wind step 6 -> 10 m/s at 10 s"
    turbine: dfig_1p5mw
    duration: 20.0           # s [000 Table 2 cases: 20 s]
    models: [full, simplified_1, simplified_2]
/**:
  ros__parameters:
    model: full
wind_source:
  ros__parameters:
    profile: steps
    v_mean: 6.0              # m/s [000 section 4.2.1]
    step_times: [10.0]       # s [000 section 4.2.1]
    step_values: [10.0]      # m/s [000 section 4.2.1]
