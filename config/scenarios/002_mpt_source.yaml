# Paper 002 section III-B, Fig. 7: MPT power reference from rotor speed / filtered wind speed /
# low-pass filtered speed (1 s), soft shaft 0.3 pu/el.rad, same fault as Fig. 6.
scenario:
  ros__parameters:
    name: 002_mpt_source
    description: "002 Fig. 7: P* from speed / filtered wind / filtered speed, soft shaft"
    turbine: dfig_1p5mw
    duration: 8.0
    models: [simplified_1]
    variants: ["speed: rsc_controller.mppt_source=speed", "filtered_wind: rsc_controller.mppt_source=filtered_wind",
               "filtered_speed: rsc_controller.mppt_source=filtered_speed"]
    faults: ["balanced_dip at=1.0 residual=0.5 duration=0.3"]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 9.0              # m/s [chosen: inside the MPT region B-C]
drivetrain:
  ros__parameters:
    K_s: 0.3                 # pu/el.rad [002 Fig. 7: soft shaft]
electrical_plant:
  ros__parameters:
    crowbar_enabled: false
