# Paper 002 section III-C, Fig. 8: fifth- vs third-order machine, 350 ms three-phase short circuit,
# crowbar protection active.
scenario:
  ros__parameters:
    name: 002_machine_order
    description: "002 Fig. 8: 5th vs 3rd order machine, 350 ms fault"
    turbine: dfig_1p5mw
    duration: 4.0
    models: [simplified_1]
    variants: ["fifth_order: electrical_plant.machine_order=5", "third_order: electrical_plant.machine_order=3"]
    faults: ["balanced_dip at=1.0 residual=0.2 duration=0.35"]   # [002 section III-C: 350 ms]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0
