# Paper 002 section IV-A, Figs. 11-12 and 17: linear wind ramp from cut-in (4 m/s) to cut-out
# (25 m/s) covering the whole operating range, unity power factor.
scenario:
  ros__parameters:
    name: 002_wind_ramp
    description: "002 Figs. 11-12: wind ramp 4 -> 25 m/s over 200 s"
    turbine: dfig_1p5mw
    duration: 220.0
    models: [simplified_2]
/**:
  ros__parameters:
    model: simplified_2
wind_source:
  ros__parameters:
    profile: ramp
    v_start: 4.0             # m/s [002 section IV-A: point A at 4 m/s]
    v_end: 25.0              # m/s [chosen: usual cut-out]
    ramp_start: 10.0         # s
    ramp_end: 210.0          # s [chosen: slow enough for quasi-steady tracking]
pitch_controller:
  ros__parameters:
    beta_max: 35.0           # deg [chosen: 32 deg needed at 25 m/s with the MathWorks Cp]
