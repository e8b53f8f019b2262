# Default quick-start scenario: the 000 wind step (6 -> 10 m/s) shortened to 6 s, step at 1 s,
# simplified model I (averaged converters, 5th-order machine) through the whole ROS graph.
scenario:
  ros__parameters:
    name: default
    description: "000 wind step 6 -> 10 m/s at 1 s, simplified model I, 6 s"
    turbine: dfig_1p5mw
    duration: 6.0            # s
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: steps
    v_mean: 6.0              # m/s, initial wind [000 section 4.2.1]
    step_times: [1.0]        # s [chosen: 000 steps at 10 s; shortened for the quick start]
    step_values: [10.0]      # m/s [000 section 4.2.1]
