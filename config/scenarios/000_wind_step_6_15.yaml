# Paper 000 section 4.2.1, Fig. 6: wind step 6 -> 15 m/s at 10 s; the pitch controller acts.
scenario:
  ros__parameters:
    name: 000_wind_step_6_15
    description: "000 Fig. 6: wind step 6 -> 15 m/s at 10 s (pitch acts)"
    turbine: dfig_1p5mw
    duration: 45.0           # s [chosen: the pitch loop settles ~26 s after the step]
    models: [full, simplified_1, simplified_2]
/**:
  ros__parameters:
    model: full
wind_source:
  ros__parameters:
    profile: steps
    v_mean: 6.0              # m/s [000 section 4.2.1]
    step_times: [10.0]       # s [000 section 4.2.1]
    step_values: [15.0]      # m/s [000 section 4.2.1]
