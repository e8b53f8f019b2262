"""Drivetrain: one-mass / two-mass shaft (000 eqs. 2-3, 001 eqs. 1-2) driven by the rotor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dfig_msgs_py.ports import PORTS, Rates
from dfig_plant.core import ParameterError, SimulationDiverged
from dfig_plant.drivetrain import Drivetrain

RATES = Rates(200_000, 1_000_000, 10_000_000)
W, PITCH, TORQUE = PORTS["wind"].type, PORTS["pitch"].type, PORTS["torque"].type
W_B = 2 * math.pi * 50


def at_equilibrium(dt: Drivetrain, v: float, w: float, beta: float = 0.0) -> dict:
    m = dt.steady_mech(v, w, beta)
    te = dt.equilibrium_T_e(v, w, beta)
    op = {"mech": m, "wind": W(v), "pitch": PITCH(beta, beta), "torque": TORQUE(te, te * w)}
    dt.initialise(op)
    return {"wind": W(v), "pitch": PITCH(beta, beta), "torque": TORQUE(te, te * w)}


def run(dt: Drivetrain, inputs: dict, seconds: float, every: int = 1) -> list[tuple]:
    out = []
    n = int(round(seconds * 1e9 / dt.period_ns))
    for k in range(n):
        t = k * dt.period_ns
        if k % every == 0:
            out.append((t * 1e-9, dt.output("mech", t)))
        dt.step(t, inputs)
    out.append((n * dt.period_ns * 1e-9, dt.output("mech", n * dt.period_ns)))
    return out


def test_component_shape():
    dt = Drivetrain({}, RATES)
    assert (dt.role, dt.period_ns, dt.inputs, dt.outputs) == ("drivetrain", 1_000_000,
                                                              ("wind", "pitch", "torque"), ("mech",))


def test_mode_frequency_formula_gives_the_reference_check_values():
    # reference_data.md: 001 set -> 1.63 Hz; MathWorks set (converted to el. rad at 50 Hz) -> 1.73 Hz
    seed_001 = Drivetrain({"H_t": 4.54, "H_g": 0.5, "K_s": 0.3}, RATES)
    assert seed_001.torsional_frequency_hz() == pytest.approx(1.63, abs=0.01)
    assert Drivetrain({}, RATES).torsional_frequency_hz() == pytest.approx(1.73, abs=0.01)


@pytest.mark.parametrize("k_s", [0.3, 3.0])
def test_two_mass_mode_frequency_matches_formula(k_s):
    # 001 inertias; 002: 0.3 .. 3 pu/el.rad gives 1.44 .. 4.55 Hz (its own inertias)
    h_t, h_g = 4.54, 0.5
    dt = Drivetrain({"H_t": h_t, "H_g": h_g, "K_s": k_s, "D_s": 0.0, "friction": 0.0,
                     "torque_mode": "constant_torque", "T_m": 0.5}, RATES)
    at_equilibrium(dt, 10.0, 1.0)
    rows = run(dt, {"wind": W(10.0), "pitch": PITCH(0.0, 0.0), "torque": TORQUE(0.6, 0.6)}, 3.0)
    t = np.array([r[0] for r in rows])
    slip = np.array([r[1].w_t - r[1].w_g for r in rows])
    # interpolated upward zero crossings of w_t - w_g (it oscillates about 0 under constant acceleration)
    idx = np.nonzero((slip[:-1] < 0) & (slip[1:] >= 0))[0]
    tz = t[idx] - slip[idx] * (t[idx + 1] - t[idx]) / (slip[idx + 1] - slip[idx])
    f_meas = (len(tz) - 1) / (tz[-1] - tz[0])
    f_formula = math.sqrt(k_s * W_B * (h_t + h_g) / (2 * h_t * h_g)) / (2 * math.pi)
    assert len(tz) >= 4
    assert f_meas == pytest.approx(f_formula, rel=0.05)
    assert f_meas == pytest.approx(dt.torsional_frequency_hz(), rel=0.05)


def test_two_mass_mode_frequency_is_right_with_substeps_on_a_coarse_period():
    coarse = Rates(200_000, 20_000_000, 20_000_000)      # 20 ms mech period
    dt = Drivetrain({"H_t": 4.54, "H_g": 0.5, "K_s": 3.0, "D_s": 0.0, "friction": 0.0,
                     "torque_mode": "constant_torque", "T_m": 0.5}, coarse)
    assert dt.n_sub > 1
    at_equilibrium(dt, 10.0, 1.0)
    rows = run(dt, {"wind": W(10.0), "pitch": PITCH(0.0, 0.0), "torque": TORQUE(0.6, 0.6)}, 3.0)
    twist = np.array([r[1].twist for r in rows])
    # undamped: energy is conserved, so the twist swing neither grows nor decays (RK4 is accurate)
    first, last = np.ptp(twist[:40]), np.ptp(twist[-40:])
    assert last == pytest.approx(first, rel=0.02)


def test_torque_step_decelerates_the_generator_before_the_turbine():
    dt = Drivetrain({}, RATES)
    inputs = at_equilibrium(dt, 9.0, 1.0)
    inputs["torque"] = TORQUE(inputs["torque"].T_e + 0.2, 0.0)
    rows = run(dt, inputs, 0.05)
    m = rows[-1][1]
    assert m.w_g < 1.0 and m.w_g < m.w_t                  # braking torque acts on the generator mass
    assert m.T_shaft > dt.steady_mech(9.0, 1.0, 0.0).T_shaft   # w_t > w_g winds the shaft up


def test_one_mass_acceleration_equals_torque_imbalance_over_2h():
    h_t, h_g, fr = 4.32, 0.685, 0.01
    dt = Drivetrain({"shaft": "one_mass", "torque_mode": "constant_torque", "T_m": 0.8}, RATES)
    at_equilibrium(dt, 10.0, 1.0)
    rows = run(dt, {"wind": W(10.0), "pitch": PITCH(0.0, 0.0), "torque": TORQUE(0.5, 0.5)}, 0.1)
    accel = (rows[-1][1].w_g - rows[0][1].w_g) / 0.1
    # friction at ~1 pu: (0.8 - 0.5 - 0.01 w) / (2 H)
    assert accel == pytest.approx((0.8 - 0.5 - fr * 1.0015) / (2 * (h_t + h_g)), rel=0.01)
    assert rows[-1][1].w_t == rows[-1][1].w_g and rows[-1][1].twist == 0.0


@pytest.mark.parametrize("shaft", ["one_mass", "two_mass"])
def test_no_drift_at_equilibrium(shaft):
    dt = Drivetrain({"shaft": shaft}, RATES)
    w0 = dt.rotor.optimal_speed_pu(8.0)
    inputs = at_equilibrium(dt, 8.0, w0)
    assert dt.init_residual < 1e-12
    rows = run(dt, inputs, 1.0, every=100)
    assert max(abs(r[1].w_g - w0) for r in rows) < 1e-4
    assert max(abs(r[1].w_t - w0) for r in rows) < 1e-4


@pytest.mark.parametrize("shaft", ["one_mass", "two_mass"])
def test_steady_mech_balances_torques(shaft):
    dt = Drivetrain({"shaft": shaft, "friction": 0.02}, RATES)
    m = dt.steady_mech(11.0, 1.2, 1.0)
    t_aero = dt.rotor.torque_pu(11.0, 1.2, 1.0)
    assert m.T_aero == pytest.approx(t_aero, rel=1e-12)
    # the shaft delivers T_aero - friction w: exactly the T_e the operating-point solver balances
    assert m.T_shaft == pytest.approx(t_aero - 0.02 * 1.2, rel=1e-12)
    assert dt.equilibrium_T_e(11.0, 1.2, 1.0) == pytest.approx(m.T_shaft, rel=1e-12)
    assert m.twist == (pytest.approx(m.T_shaft / 0.444, rel=1e-12) if shaft == "two_mass" else 0.0)
    assert m.P_aero == pytest.approx(dt.rotor.power_pu(11.0, 1.2, 1.0), rel=1e-12)
    assert m.tsr == pytest.approx(dt.rotor.tip_speed_ratio(1.2, 11.0))
    # initialised there, the output is the op sample and nothing accelerates
    te = m.T_shaft
    dt.initialise({"mech": m, "wind": W(11.0), "pitch": PITCH(1.0, 1.0), "torque": TORQUE(te, te * 1.2)})
    assert dt.output("mech", 0) == m
    assert dt.init_residual < 1e-12


def test_constant_power_mode_gives_power_over_speed():
    dt = Drivetrain({"torque_mode": "constant_power", "P_m": 0.6}, RATES)
    assert dt.aero_torque(12.0, 1.2, 0.0) == pytest.approx(0.5)
    assert dt.aero_torque(3.0, 0.8, 20.0) == pytest.approx(0.75)     # independent of wind and pitch


@pytest.mark.parametrize("mode", ["constant_torque", "constant_power"])
def test_mech_from_op_makes_the_operating_point_an_equilibrium(mode):
    dt = Drivetrain({"torque_mode": mode, "mech_from_op": True}, RATES)
    m = Drivetrain({}, RATES).steady_mech(9.0, 1.1, 0.0)
    te = 0.43                                            # whatever the electrical solver found
    dt.initialise({"mech": m, "wind": W(9.0), "pitch": PITCH(0.0, 0.0), "torque": TORQUE(te, te * 1.1)})
    assert dt.aero_torque(9.0, 1.1, 0.0) == pytest.approx(te + 0.01 * 1.1, rel=1e-12)
    assert dt.init_residual < 1e-12


def test_aero_mode_follows_the_wind_input():
    dt = Drivetrain({}, RATES)
    inputs = at_equilibrium(dt, 8.0, 0.9)
    inputs["wind"] = W(12.0)
    rows = run(dt, inputs, 0.5)
    assert rows[-1][1].w_t > 0.9                           # gust accelerates the rotor
    assert rows[-1][1].T_aero == pytest.approx(dt.rotor.torque_pu(12.0, rows[-1][1].w_t, 0.0), rel=1e-12)


def test_runaway_raises_simulation_diverged_naming_the_state():
    dt = Drivetrain({"torque_mode": "constant_torque", "T_m": 5.0}, RATES)
    inputs = at_equilibrium(dt, 10.0, 1.0)
    inputs["torque"] = TORQUE(-5.0, 0.0)
    with pytest.raises(SimulationDiverged, match=r"drivetrain\.w_[gt] = .*\|w_[gt]\| <= 3 pu"):
        run(dt, inputs, 10.0)


def test_negative_inertia_is_refused_naming_the_value():
    with pytest.raises(ParameterError, match=r"drivetrain\.H_t = -4\.3"):
        Drivetrain({"H_t": -4.3}, RATES)


def test_unknown_shaft_model_is_refused():
    with pytest.raises(ParameterError, match=r"shaft = 'three_mass'"):
        Drivetrain({"shaft": "three_mass"}, RATES)


def test_zero_stiffness_is_refused():
    with pytest.raises(ParameterError, match=r"K_s = 0"):
        Drivetrain({"K_s": 0.0}, RATES)
