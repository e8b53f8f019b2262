# Paper 002 section IV-B-2, Fig. 15: RSC restart 200 ms after the initial transient, on voltage
# recovery, or 200 ms after the fault clearance; 350 ms balanced fault.
scenario:
  ros__parameters:
    name: 002_rsc_restart
    description: "002 Fig. 15: three RSC restart timings, 350 ms fault"
    turbine: dfig_1p5mw
    duration: 3.0
    models: [simplified_1]
    variants: ["after_transient: electrical_plant.restart_strategy=fixed_delay electrical_plant.restart_delay=0.2",
               "voltage_recovery: electrical_plant.restart_strategy=voltage_recovery",
               "after_clearance: electrical_plant.restart_strategy=delay_after_clearance electrical_plant.restart_delay=0.2"]
    faults: ["balanced_dip at=0.5 residual=0.1 duration=0.35"]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0
