# Paper 000 section 4.2.2, Fig. 7: symmetrical grid voltage drop to 20 % at 10 s for 625 ms.
scenario:
  ros__parameters:
    name: 000_dip_20pct
    description: "000 Fig. 7: balanced dip to 20 % at 10 s for 625 ms"
    turbine: dfig_1p5mw
    duration: 13.0           # s [chosen: 2.4 s after clearance]
    models: [full, simplified_1, simplified_2]
    faults: ["balanced_dip at=10.0 residual=0.2 duration=0.625"]   # [000 section 4.2.2]
/**:
  ros__parameters:
    model: full
wind_source:
  ros__parameters:
    profile: constant
    v_mean: 10.0             # m/s [chosen: 000 does not state it; the 10 m/s of its Table 1]
