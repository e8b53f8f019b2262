# Paper 002 section IV-B-1, Fig. 14: crowbar resistance 0 / 2 Rr / 20 Rr, 350 ms three-phase short
# circuit, RSC restarted 200 ms after the fault is cleared.
scenario:
  ros__parameters:
    name: 002_crowbar_resistance
    description: "002 Fig. 14: crowbar 0 / 2 Rr / 20 Rr, 350 ms fault"
    turbine: dfig_1p5mw
    duration: 3.0
    models: [simplified_1]
    variants: ["R_0: electrical_plant.crowbar_R_factor=0.0", "R_2Rr: electrical_plant.crowbar_R_factor=2.0",
               "R_20Rr: electrical_plant.crowbar_R_factor=20.0"]
    faults: ["balanced_dip at=0.5 residual=0.1 duration=0.35"]   # [002 section IV-B-1: 350 ms]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0
electrical_plant:
  ros__parameters:
    restart_strategy: delay_after_clearance   # [002 Fig. 14: 200 ms after clearance]
    restart_delay: 0.2
