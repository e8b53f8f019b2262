# Paper 002 section III-B, Fig. 6: shaft stiffness 2.1 (original) / 0.3 (soft) pu/el.rad / lumped
# mass, 300 ms three-phase short circuit without crowbar action. Mode frequency 1.44-4.55 Hz for
# 0.3-3 pu/el.rad (002 eq. 3).
scenario:
  ros__parameters:
    name: 002_shaft_stiffness
    description: "002 Fig. 6: K_s 2.1 / 0.3 pu/el.rad / lumped, 300 ms fault"
    turbine: dfig_1p5mw
    duration: 6.0
    models: [simplified_1]
    variants: ["stiff_2.1: drivetrain.K_s=2.1", "soft_0.3: drivetrain.K_s=0.3", "lumped: drivetrain.shaft=one_mass",
               "K_3.0: drivetrain.K_s=3.0"]   # K_3.0: upper end of the 002 eq. 3 range (1.44-4.55 Hz for 0.3-3)
    faults: ["balanced_dip at=1.0 residual=0.5 duration=0.3"]   # [chosen: 002 Fig. 6 fault does not fire the crowbar]
/**:
  ros__parameters:
    model: simplified_1
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0             # m/s [chosen: MPT region, 002 Fig. 6]
drivetrain:
  ros__parameters:
    K_s: 2.1                 # pu/el.rad [002 section III-B: original stiffness]
electrical_plant:
  ros__parameters:
    crowbar_enabled: false   # [002 section III-B: without triggering the crowbar]
