"""The validation report's key numbers stay where docs/validation.md puts them, and every model runs
through the ROS graph.

Regression tests rerun short variants of the paper cases in-process with the report's own analysis
code (scripts/run_validation.py). The committed values are the report's, and each tolerance is what a
real change would exceed: 000 Table 1 agreement within the issue-2 bounds, 001 peak speeds within
0.005 pu and the shaft damping, the shaft-mode frequency within 2 % (002 eq. 3), MPT points within
5 rpm, the crowbar / restart / machine-order behaviour of 002 Figs. 8, 13, 14. The graph test starts
scripts/run_scenario.py for each model with a short --duration and checks that its bag holds the same
samples as the in-process run.
"""

from __future__ import annotations

import importlib.util
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("run_validation", ROOT / "scripts" / "run_validation.py")
V = importlib.util.module_from_spec(_spec)
sys.modules["run_validation"] = V
_spec.loader.exec_module(V)

# --- committed values (docs/validation.md) ----------------------------------------------------
STEADY = {"6mps": (0.67867, 0.21052), "10mps": (1.1150, 0.99208)}    # 000 Table 1: speed pu, P MW (sim I)
PEAK_SPEED = {("001_dip_40pct_w12", "two_mass"): 1.2036, ("001_dip_40pct_w12", "one_mass"): 1.2004,
              ("001_dip_80pct_w12", "two_mass"): 1.2276}             # 001 Figs. 7, 9 (001: 1.219, 1.203, 1.24)
SHAFT_HZ = {"soft_0.3": 1.421, "K_3.0": 4.511}                       # 002 eq. 3 range 1.44-4.55 Hz
SHAFT_PAPER_HZ = {"soft_0.3": 1.44, "K_3.0": 4.55}
MPT_RPM = {"B_6mps": 1018.0, "C_10.5mps": 1756.4}                    # 002: 1018 / 1782 rpm
MPT_PAPER_RPM = {"B_6mps": 1018.0, "C_10.5mps": 1782.0}
ZETA_SUB = {"two_mass": 0.11, "two_mass_Ds0": 0.032}                 # 001 Fig. 8, 0.87 pu, shaft damping


def case(name: str, variant: str | None = None, model: str | None = None, duration: float | None = None,
         extra: tuple[str, ...] = ()):
    return V.simulate(V.find_job(name, model, variant), duration=duration, extra=extra)


# --- 000 Table 1 -------------------------------------------------------------------------------

@pytest.mark.parametrize("wind", ["6mps", "10mps"])
def test_table1_models_agree_within_issue_2_bounds_and_keep_the_reported_point(wind):
    """Full, simplified I and II started at the steady point: speed within 0.0014 pu, grid current within
    0.7 % and power within 0.8 % of rated of each other (issue 2; 000 Table 1), at the reported values."""
    vals = {}
    for model in ("full", "simplified_1", "simplified_2"):
        r = case("000_steady_state", wind, model, duration=0.3)
        c = V.Ctx("000_steady_state", [r])
        vals[model] = [V.mean(*c.sig(r, k), 0.1, None) for k in ("speed", "i_grid_kA", "P")]
        i_rated = r.bases.I / math.sqrt(2.0) / 1e3
    for a in vals:
        for b in vals:
            assert abs(vals[a][0] - vals[b][0]) <= 0.0014, vals
            assert abs(vals[a][1] - vals[b][1]) <= 0.007 * i_rated, vals
            assert abs(vals[a][2] - vals[b][2]) <= 0.008 * 1.5, vals
    # the report: sim I and sim II agree to < 1e-6 (one steady-state solution); 1e-4 catches a real change
    assert abs(vals["simplified_1"][0] - vals["simplified_2"][0]) < 1e-4
    assert abs(vals["simplified_1"][2] - vals["simplified_2"][2]) < 1e-4
    w, p = STEADY[wind]
    assert vals["simplified_1"][0] == pytest.approx(w, abs=1e-3)
    assert vals["simplified_1"][2] == pytest.approx(p, rel=0.005)


# --- 001: one- vs two-mass -----------------------------------------------------------------------

def test_001_peak_speeds_match_the_report_and_the_papers_ordering():
    """Peak generator speed after the dip within 0.005 pu of the report; two-mass above one-mass and the
    80 % dip above the 40 % dip (001 section III: 1.219 > 1.203 pu, 1.24 pu)."""
    got = {}
    for name, variant in PEAK_SPEED:
        r = case(name, variant, duration=0.45)
        got[(name, variant)] = V.vmax(*V.Ctx(name, [r]).sig(r, "speed"))[0]
    for k, v in PEAK_SPEED.items():
        assert got[k] == pytest.approx(v, abs=0.005), (k, got[k])
    assert got[("001_dip_40pct_w12", "two_mass")] > got[("001_dip_40pct_w12", "one_mass")]
    assert got[("001_dip_80pct_w12", "two_mass")] > got[("001_dip_40pct_w12", "two_mass")] + 0.01


@pytest.fixture(scope="module")
def sub_synchronous():
    return {v: case("001_dip_40pct_w087", v, duration=3.5) for v in ZETA_SUB}


def test_001_shaft_mode_damping_without_shaft_damping_is_light_enough_for_001s_long_oscillation(sub_synchronous):
    """0.87 pu, 40 % dip: the torsional mode's damping ratio is the report's (within 25 %) and drops by
    more than half with D_s = 0 (001 Table I gives none), which makes it last ~9 s as in 001 Fig. 8."""
    for v, r in sub_synchronous.items():
        c = V.Ctx("001", [r])
        tl, f, zeta, _ = V._shaft_osc(c, r, 0.15)
        assert f == pytest.approx(1.63, rel=0.02)   # reference_data.md: 1.63 Hz for the 001 shaft
        assert zeta == pytest.approx(ZETA_SUB[v], rel=0.25), (v, zeta)
    z = {v: V._shaft_osc(V.Ctx("001", [r]), r, 0.15)[2] for v, r in sub_synchronous.items()}
    assert z["two_mass_Ds0"] < 0.5 * z["two_mass"]


# --- 002: shaft mode, MPT ------------------------------------------------------------------------

@pytest.mark.parametrize("variant", ["soft_0.3", "K_3.0"])
def test_shaft_mode_frequency_matches_the_report_002_eq_3_and_002s_range(variant):
    """The torsional-torque oscillation after the fault: within 2 % of the report, of 002 eq. 3 with our
    inertias, and of 002's 1.44 / 4.55 Hz for 0.3 / 3 pu/el.rad."""
    r = case("002_shaft_stiffness", variant, duration=4.0)
    c = V.Ctx("002_shaft_stiffness", [r])
    t, T = c.sig(r, "T_shaft")
    f, _ = V.band_amplitude(t, T, 0.5, 10.0, 1.3, None)
    assert f == pytest.approx(SHAFT_HZ[variant], rel=0.02)
    assert f == pytest.approx(V._shaft_formula(c, r), rel=0.02)
    assert f == pytest.approx(SHAFT_PAPER_HZ[variant], rel=0.02)


@pytest.mark.parametrize("variant", ["B_6mps", "C_10.5mps"])
def test_mpt_points_hold_the_reported_speed(variant):
    """Constant wind at 6 / 10.5 m/s: speed within 5 rpm of the report, within 2.5 % of 002's 1018 / 1782 rpm
    (002 reports its own model within 2.5 % of the manufacturer's table)."""
    r = case("002_mpt_points", variant, duration=0.5)
    rpm = V.mean(*V.Ctx("x", [r]).sig(r, "speed_rpm"), 0.2, None)
    assert rpm == pytest.approx(MPT_RPM[variant], abs=5.0)
    assert rpm == pytest.approx(MPT_PAPER_RPM[variant], rel=0.025)


# --- 002: crowbar, restart, machine order -----------------------------------------------------------

def test_crowbar_of_20_rr_restarts_once_after_clearance_and_a_shorted_rotor_never_restarts():
    """002 Fig. 14: with 20 Rr the RSC restarts 200 ms after the clearance (1.05 s) and the voltage recovers;
    with a shorted rotor the PCC voltage stays below the 0.9 pu restart level and the RSC stays blocked."""
    r20 = case("002_crowbar_resistance", "R_20Rr", duration=1.3)
    r0 = case("002_crowbar_resistance", "R_0", duration=1.3)
    iv20, iv0 = V.Ctx("x", [r20]).intervals(r20, "rsc_blocked"), V.Ctx("x", [r0]).intervals(r0, "rsc_blocked")
    assert len(iv20) == 1 and iv20[0][1] == pytest.approx(1.051, abs=0.005)
    assert len(iv0) == 1 and iv0[0][1] is None
    tv, v = V.Ctx("x", [r0]).avg(r0, "v_grid")
    assert V.mean(tv, v, 1.0, 1.25) < 0.9 < V.mean(*V.Ctx("x", [r20]).avg(r20, "v_grid"), 1.15, 1.25)


def test_crowbar_loaded_machine_at_minimum_speed_absorbs_about_1_mw_as_002_reports():
    """002 Fig. 13: at 0.68 pu (32 % slip), between the clearance (1.0 s) and the restart (1.5 s) the DFIG is an
    induction motor absorbing ~1 MW (report: -1.04 MW)."""
    r = case("002_speed_extremes", "w_min", duration=1.45)
    p = V.mean(*V.Ctx("x", [r]).avg(r, "P"), 1.05, 1.45)
    assert p == pytest.approx(-1.04, abs=0.1)


def test_fifth_order_machine_shows_the_50_hz_stator_flux_swing_and_a_positive_first_torque_swing():
    """002 Fig. 8: stator flux transients (50 Hz in the synchronous frame) in P with the fifth-order model only;
    its first torque swing is positive (braking), the third order's is not (report: +0.21 / -0.42 pu)."""
    got = {}
    for variant in ("fifth_order", "third_order"):
        r = case("002_machine_order", variant, duration=1.36)
        c = V.Ctx("x", [r])
        tP, P = c.sig(r, "P_pu")
        tT, T = c.sig(r, "T_e")
        got[variant] = (V.band_amplitude(tP, P, 40.0, 60.0, 1.02, 1.35)[1],
                        V.mean(tT, T, 1.0, 1.01) - V.mean(tT, T, 0.9, 1.0))
    assert got["fifth_order"][0] > 10 * got["third_order"][0]
    assert got["fifth_order"][1] == pytest.approx(0.213, abs=0.05)
    assert got["third_order"][1] < 0


# --- the script ----------------------------------------------------------------------------------

def test_run_validation_writes_a_report_with_paper_values_and_a_summary(tmp_path):
    """--in-process --only one case: the report has the case's table (paper value next to ours) and the
    run list, and summary.json holds the measured values."""
    rep = tmp_path / "v.md"
    rc = V.main(["--in-process", "--only", "002_mpt_points", "--out", str(tmp_path), "--report", str(rep),
                 "--figures", str(tmp_path / "fig")])
    assert rc == 0
    text = rep.read_text()
    assert "## 002_mpt_points" in text and "| point B, 6 m/s: speed [rpm] | 1018 |" in text
    assert "002_mpt_points__simplified_1__C_10.5mps" in text
    import json

    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["cases"]["002_mpt_points"]["rows"]["C_rpm"]["value"] == pytest.approx(MPT_RPM["C_10.5mps"], abs=5.0)


def test_run_validation_refuses_an_unknown_case(capsys):
    assert V.main(["--only", "no_such_case", "--in-process"]) == 2
    assert "no case matches" in capsys.readouterr().err


def test_every_scenario_of_the_suite_has_an_analysis_and_case_text():
    jobs, _ = V.discover()
    names = {j.case for j in jobs}
    assert names and names <= set(V.ANALYSES) and names <= set(V.CASES)


# --- through the ROS graph -------------------------------------------------------------------------

@pytest.mark.ros
def test_every_model_runs_through_the_ros_graph_and_its_bag_equals_the_in_process_run(tmp_path):
    """run_scenario.py --bag for full, simplified_1 and simplified_2 (001 40 % dip, 0.25 s, in parallel, each
    in a ROS domain reserved like tests/conftest.py's): exit 0, every port recorded at its rate, the dip
    recorded, and the samples bit-identical to the in-process runner (the same lockstep schedule)."""
    from dfig_plant.analysis.runs import read_bag

    scen = ROOT / "config" / "scenarios" / "001_dip_40pct_w12.yaml"
    models = ("full", "simplified_1", "simplified_2")
    claims = [V.claim_domain() for _ in models]     # the suite's lock files: no other test shares a domain
    procs = {}
    try:
        for m, (domain, _) in zip(models, claims):
            cmd = [sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(scen), "--model", m,
                   "--duration", "0.25", "--bag", str(tmp_path / m), "--domain-id", str(domain), "--quiet"]
            procs[m] = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        outs = {m: p.communicate(timeout=300) for m, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                p.wait(timeout=30)
        for _, lock in claims:
            lock.close()
    for m, p in procs.items():
        assert p.returncode == 0, (m, outs[m][1][-2000:])
    for m in models:
        bag = read_bag(tmp_path / m, progress=False).run()
        ref = V.simulate(V.Job(scen.stem, scen, m, "", ()), duration=0.25).run
        assert set(bag.series) >= set(ref.series) >= {"meas", "mech", "grid", "rsc_cmd", "wind", "pitch", "torque"}
        for port, s in ref.series.items():
            b = bag.series[port]
            assert np.array_equal(b.t_ns, s.t_ns), (m, port)
            assert np.array_equal(b.values, s.values), (m, port)
        meas = bag.series["meas"]
        period = 5_000_000 if m == "simplified_2" else 200_000
        assert len(meas) == 250_000_000 // period + 1
        fa = bag.series["grid"].field("fault_active")
        on = bag.series["grid"].t[fa > 0.5]
        assert on[0] == pytest.approx(0.05, abs=period * 1e-9) and on[-1] == pytest.approx(0.15, abs=period * 1e-9)
