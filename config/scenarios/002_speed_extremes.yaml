# Paper 002 section IV-B, Fig. 13: minimum (0.68 pu) vs maximum (1.2 pu) speed under a 500 ms
# balanced dip with the crowbar active.
scenario:
  ros__parameters:
    name: 002_speed_extremes
    description: "002 Fig. 13: 0.68 pu vs 1.2 pu speed, 500 ms dip, crowbar active"
    turbine: dfig_1p5mw
    duration: 3.0
    models: [simplified_1]
    variants: ["w_min: wind_source.v_mean=6.0", "w_max: wind_source.v_mean=12.0"]
    faults: ["balanced_dip at=0.5 residual=0.1 duration=0.5"]   # [002 Fig. 13: 500 ms]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 6.0
electrical_plant:
  ros__parameters:
    restart_strategy: delay_after_clearance   # [002 section IV-B: crowbar removed 500 ms after the fault clearance]
    restart_delay: 0.5                        # s [002 section IV-B]
