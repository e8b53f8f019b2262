# Paper 002 section IV-A and Fig. 17: steady points of the maximum-power-tracking (MPT) curve at
# constant wind: 6 m/s -> 1018 rpm (point B), 10.5 m/s -> 1782 rpm at 80 % of rated power (point C),
# 11.45 m/s -> rated power at the 1.2 pu speed limit (point D, 002 Fig. 4 right).
scenario:
  ros__parameters:
    name: 002_mpt_points
    description: "002 Fig. 17: MPT points B (6 m/s), C (10.5 m/s), D (11.45 m/s) at constant wind"
    turbine: dfig_1p5mw
    duration: 2.0            # s [chosen: the run starts at the steady point; 2 s shows it holds]
    models: [simplified_1]
    variants: ["B_6mps: wind_source.v_mean=6.0", "C_10.5mps: wind_source.v_mean=10.5",
               "D_11.45mps: wind_source.v_mean=11.45"]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.5             # m/s [002 section IV-A: point C]
