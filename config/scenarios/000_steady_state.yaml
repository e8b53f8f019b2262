# Paper 000 section 4.2.1, Table 1: steady-state outputs of the models at the two wind speeds of the
# wind-step case (6 and 10 m/s), each started at its steady operating point and held at constant wind.
# (In the 20 s wind-step run the speed is still rising at 20 s: the rotor takes ~40 s to reach the
# 10 m/s point, so its end values are not steady.)
scenario:
  ros__parameters:
    name: 000_steady_state
    description: "000 Table 1: steady state at 6 and 10 m/s, full / simplified I / simplified II"
    turbine: dfig_1p5mw
    duration: 2.0            # s [chosen: starts at the steady point; long enough to average 1 s of switching ripple]
    models: [full, simplified_1, simplified_2]
    variants: ["6mps: wind_source.v_mean=6.0", "10mps: wind_source.v_mean=10.0"]
/**:
  ros__parameters:
    model: full
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0             # m/s [000 section 4.2.1: 6 and 10 m/s]
