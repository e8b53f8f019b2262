# Paper 002 section III-D, Fig. 10: DC-link 10 mF / 2 mF / stiff, 100 ms three-phase short circuit.
scenario:
  ros__parameters:
    name: 002_dc_link
    description: "002 Fig. 10: C = 10 mF / 2 mF / stiff DC voltage, 100 ms fault"
    turbine: dfig_1p5mw
    duration: 3.0
    models: [simplified_1]
    variants: ["C_10mF: electrical_plant.C_dc=0.01", "C_2mF: electrical_plant.C_dc=0.002",
               "stiff: electrical_plant.dc_link=stiff"]
    faults: ["balanced_dip at=1.0 residual=0.5 duration=0.1"]   # [002 section III-D: 100 ms; depth chosen: with 10 mF just below the RSC-blocking limit, as in 002 Fig. 10]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 11.0
