"""Drivetrain: aerodynamic rotor + shaft (one-mass or two-mass), generator-side per unit.

Two-mass shaft (001 eq. 1; 000 eq. 2 in per unit)::

    2 H_t dw_t/dt = T_aero - friction w_t - K_s th - D_s (w_t - w_g)
    2 H_g dw_g/dt = K_s th + D_s (w_t - w_g) - T_e
    dth/dt        = w_b (w_t - w_g)

with the twist ``th`` in electrical radians (``w_b = 2 pi f_nominal``) and ``K_s`` in pu torque per
electrical radian. Torsional mode (reference_data.md; 002 eq. 3)::

    f_n = (1 / 2 pi) sqrt(K_s w_b (1/(2 H_t) + 1/(2 H_g)))

One-mass (lumped) shaft (000 eq. 3, 001 eq. 2)::

    2 (H_t + H_g) dw/dt = T_aero - friction w - T_e,   w_t = w_g = w, th = 0

Friction: 001 eq. 1 has self-damping on both masses (D_w w_w, D_g w_g). Both are lumped here into
one ``friction`` term on the turbine mass (the speeds are equal in steady state, so the steady
torques are unchanged; the torsional mode is damped by D_s >> friction anyway). The steady shaft
torque then equals the electrical torque: ``T_shaft = K_s th = T_aero - friction w = T_e``, which
is what the operating-point solver balances (:mod:`dfig_plant.initial`). In the one-mass model the
port's ``T_shaft`` is that same torque delivered to the generator, ``T_aero - friction w``.

``torque_mode``: ``aero`` (T_aero from the wind and pitch ports through
:class:`~dfig_plant.aerodynamics.AeroRotor`), ``constant_torque`` (T_aero = ``T_m``: 001's cases) or
``constant_power`` (T_aero = ``P_m / w_t``: 002 section III-A "constant wind power"). With
``mech_from_op`` the constant torque / power is set at ``initialise`` so that the operating point is
an equilibrium: ``T_m = op['torque'].T_e + friction w`` (``op['mech'].T_aero`` if op has no torque
sample), ``P_m = T_m w_t``, and the two-mass twist is set to ``T_e / K_s``.

Integration: classic RK4 over the mech period with the inputs (wind, pitch, T_e) held, in
``n`` equal sub-steps chosen so that ``omega_max h <= 0.05`` (``omega_max`` = torsional mode plus the
damping rate): the RK4 phase error per sub-step is then ~1e-8, for K_s up to 3 pu/el.rad and beyond.

Default shaft data: the MathWorks 1.5 MW set (reference_data.md: H_t 4.32 s, H_g 0.685 s, 1.11 pu/rad
at w0 = 125.66 rad/s, D_s 1.5 pu, generator friction 0.01 pu). Only ``K_s w0`` enters the per-unit
dynamics, so their 1.11 pu per (mechanical) rad at w0 = 125.66 rad/s becomes
``K_s = 1.11 * 125.66 / (2 pi 50) = 0.444`` pu/el.rad here: the same 1.73 Hz mode.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from dfig_msgs_py.ports import PORTS, Rates

from .aerodynamics import PARAMS as AERO_ALL_PARAMS
from .aerodynamics import AeroRotor
from .core import Param, SimulationDiverged, merge_decls, require, validate

SHAFTS = ("one_mass", "two_mass")
TORQUE_MODES = ("aero", "constant_torque", "constant_power")

DRIVETRAIN_PARAMS: tuple[Param, ...] = (
    Param("shaft", "two_mass", "-", "shaft model", choices=SHAFTS, source="000 eqs. 2-3; 001 eqs. 1-2"),
    Param("H_t", 4.32, "s", "turbine (hub + blades) inertia constant", low=0.0, high=50.0, low_open=True,
          source="MathWorks DFIG example (001 Table I: 4.54 s for its 3 MW unit)"),
    Param("H_g", 0.685, "s", "generator rotor inertia constant", low=0.0, high=20.0, low_open=True,
          source="MathWorks DFIG example (001 Table I: 0.5 s)"),
    Param("K_s", 0.444, "pu/el.rad", "shaft stiffness (pu torque per electrical radian of twist)", low=0.0,
          high=100.0, low_open=True,
          source="MathWorks 1.11 pu/rad at w0 125.66 rad/s -> 1.11*125.66/314.16 (same 1.73 Hz mode); "
                 "001 Table I 0.3; 002 2.1 / 0.3"),
    Param("D_s", 1.5, "pu", "shaft mutual damping (pu torque per pu speed difference)", low=0.0, high=100.0,
          source="MathWorks DFIG example: 1.5 pu"),
    Param("friction", 0.01, "pu", "friction / self-damping of both masses (001 eq. 1 D_w + D_g), pu torque per "
          "pu speed, lumped on the turbine mass", low=0.0, high=1.0,
          source="MathWorks DFIG example: generator friction factor 0.01 pu"),
    Param("torque_mode", "aero", "-", "source of the driving torque", choices=TORQUE_MODES,
          source="002 section III-A: constant wind speed / power / torque"),
    Param("T_m", 0.75, "pu", "mechanical torque for torque_mode = constant_torque", low=-5.0, high=5.0,
          source="chosen: rated power 0.9 pu at 1.2 pu speed"),
    Param("P_m", 0.9, "pu", "mechanical power for torque_mode = constant_power", low=-5.0, high=5.0,
          source="chosen: P_rated / S_rated = 0.9 pu"),
    Param("mech_from_op", False, "-", "set T_m / P_m at initialise so that the operating point is an equilibrium",
          source="002 section III-A: torque / power frozen at the pre-disturbance value"),
    Param("w_diverged", 3.0, "pu", "|speed| above which the simulation is declared diverged", low=1.0, high=10.0,
          source="chosen: far beyond any overspeed trip (~1.3 pu)"),
)

PARAMS: tuple[Param, ...] = merge_decls(AERO_ALL_PARAMS, DRIVETRAIN_PARAMS)

#: RK4 sub-step criterion omega_max * h
_OMEGA_H = 0.05


class Drivetrain:
    """Component 'drivetrain': ``Drivetrain(params, rates)``; inputs wind, pitch, torque; output mech."""

    role = "drivetrain"
    inputs: tuple[str, ...] = ("wind", "pitch", "torque")
    outputs: tuple[str, ...] = ("mech",)

    def __init__(self, params: Mapping[str, Any] | None, rates: Rates) -> None:
        p = validate(PARAMS, params, self.role, allow_unknown=True)
        self.params = p
        self.rotor = AeroRotor(p, where=self.role)
        self.period_ns = int(rates.mech_ns)
        require(self.period_ns > 0, f"drivetrain: mech period = {self.period_ns} ns; allowed: > 0")
        self.two_mass = p.shaft == "two_mass"
        self.w_b = self.rotor.bases.w
        self.mode = p.torque_mode
        self.mech_from_op = p.mech_from_op
        self.T_m, self.P_m = p.T_m, p.P_m
        h = self.period_ns * 1e-9
        inv_h = 1.0 / (2.0 * p.H_t) + 1.0 / (2.0 * p.H_g)
        omega = (math.sqrt(p.K_s * self.w_b * inv_h) + p.D_s * inv_h) if self.two_mass else 0.0
        omega += p.friction / (2.0 * min(p.H_t, p.H_g))
        self.n_sub = max(1, math.ceil(omega * h / _OMEGA_H))
        self.h = h / self.n_sub
        self._mech_type = PORTS["mech"].type
        # state (set by initialise; a resting machine at 1 pu until then)
        self.w_t = self.w_g = 1.0
        self.th = 0.0
        self.v = 0.0          # wind and pitch held from the last step (Moore output uses them)
        self.beta = 0.0
        self.T_e = 0.0
        self.init_residual = 0.0

    # --- physics --------------------------------------------------------------------------------
    def torsional_frequency_hz(self) -> float:
        """Undamped torsional mode f_n of the two-mass shaft (002 eq. 3), 0 for one mass."""
        p = self.params
        if not self.two_mass:
            return 0.0
        return math.sqrt(p.K_s * self.w_b * (1.0 / (2.0 * p.H_t) + 1.0 / (2.0 * p.H_g))) / (2.0 * math.pi)

    def _drive(self, w_t: float, v: float, beta: float) -> float:
        """Driving torque on the turbine mass [pu] for the selected torque_mode."""
        if self.mode == "aero":
            return self.rotor.torque_pu(v, w_t, beta)
        if self.mode == "constant_torque":
            return self.T_m
        return self.P_m / (w_t if w_t > 1e-3 else 1e-3)

    def aero_torque(self, v: float, w_g: float, beta: float) -> float:
        """Driving torque [pu] at wind ``v`` [m/s], speed ``w_g`` [pu] (= w_t in steady state), pitch [deg]."""
        return self._drive(w_g, v, beta)

    def equilibrium_T_e(self, v: float, w_g: float, beta: float) -> float:
        """Electrical torque [pu] that holds speed ``w_g``: T_aero - friction w_g (= steady T_shaft)."""
        return self._drive(w_g, v, beta) - self.params.friction * w_g

    def steady_mech(self, v: float, w_g: float, beta: float) -> tuple:
        """The mech port sample at equilibrium for the operating-point solver: w_t = w_g,
        T_shaft = T_aero - friction w_g (= the T_e that holds the speed), twist = T_shaft / K_s
        (0 for one mass)."""
        p = self.params
        T = self._drive(w_g, v, beta)
        T_shaft = T - p.friction * w_g
        twist = T_shaft / p.K_s if self.two_mass else 0.0
        return self._sample(w_g, w_g, twist, T, T_shaft, v, beta)

    def _sample(self, w_g: float, w_t: float, th: float, T: float, T_shaft: float, v: float, beta: float) -> tuple:
        rotor = self.rotor
        tsr = rotor.tip_speed_ratio(w_t, v)
        if self.mode == "aero":
            cp = rotor.cp(tsr, beta)
            P = rotor.power_pu(v, w_t, beta)
        else:
            P = T * w_t
            cp = P / (rotor.k_p * v ** 3) if v > 0.1 else 0.0
        return self._mech_type(w_g, w_t, T, T_shaft, th, cp, tsr, P)

    # --- component protocol ---------------------------------------------------------------------
    def initialise(self, op: Mapping[str, tuple]) -> None:
        """State from op['mech'] (w_g, w_t, twist); wind and pitch held from op['wind'], op['pitch'].

        Records the acceleration residual (with op['torque'].T_e) in ``init_residual`` [pu/s].
        """
        if "mech" not in op:
            raise KeyError("drivetrain.initialise: the operating point has no 'mech' sample")
        m = op["mech"]
        self.w_g = float(m.w_g)
        if self.two_mass:
            self.w_t, self.th = float(m.w_t), float(m.twist)
        else:
            self.w_t, self.th = float(m.w_g), 0.0
        if self.mode == "aero" and ("wind" not in op or "pitch" not in op):
            raise KeyError("drivetrain.initialise: torque_mode 'aero' needs 'wind' and 'pitch' in the operating point")
        self.v = float(op["wind"].v_wind) if "wind" in op else 0.0
        self.beta = float(op["pitch"].beta) if "pitch" in op else 0.0
        if self.mech_from_op and self.mode != "aero":
            self.T_m = (float(op["torque"].T_e) + self.params.friction * self.w_g if "torque" in op
                        else float(m.T_aero))
            self.P_m = self.T_m * self.w_t
            if self.two_mass and "torque" in op:      # and the shaft wound to carry exactly T_e
                self.th = float(op["torque"].T_e) / self.params.K_s
        self.T_e = float(op["torque"].T_e) if "torque" in op else self.equilibrium_T_e(self.v, self.w_g, self.beta)
        d = self._deriv(self.w_t, self.w_g, self.th, self.v, self.beta, self.T_e)
        self.init_residual = max(abs(d[0]), abs(d[1]))

    def output(self, port: str, t_ns: int) -> tuple:
        if port != "mech":
            raise KeyError(f"drivetrain has no output port {port!r}; it has: mech")
        T = self._drive(self.w_t, self.v, self.beta)
        T_shaft = self.params.K_s * self.th if self.two_mass else T - self.params.friction * self.w_g
        return self._sample(self.w_g, self.w_t, self.th, T, T_shaft, self.v, self.beta)

    def _deriv(self, w_t: float, w_g: float, th: float, v: float, beta: float, T_e: float) -> tuple:
        p = self.params
        T_a = self._drive(w_t, v, beta)
        if self.two_mass:
            T_sh = p.K_s * th + p.D_s * (w_t - w_g)
            return ((T_a - p.friction * w_t - T_sh) / (2.0 * p.H_t),
                    (T_sh - T_e) / (2.0 * p.H_g),
                    self.w_b * (w_t - w_g))
        a = (T_a - p.friction * w_g - T_e) / (2.0 * (p.H_t + p.H_g))
        return a, a, 0.0

    def step(self, t_ns: int, inputs: Mapping[str, tuple]) -> None:
        """Advance one mech period with wind, pitch and T_e held (RK4, ``n_sub`` sub-steps)."""
        v = float(inputs["wind"].v_wind) if "wind" in inputs else self.v
        beta = float(inputs["pitch"].beta) if "pitch" in inputs else self.beta
        T_e = float(inputs["torque"].T_e)
        self.v, self.beta, self.T_e = v, beta, T_e
        h = self.h
        w_t, w_g, th = self.w_t, self.w_g, self.th
        f = self._deriv
        for _ in range(self.n_sub):
            k1 = f(w_t, w_g, th, v, beta, T_e)
            k2 = f(w_t + 0.5 * h * k1[0], w_g + 0.5 * h * k1[1], th + 0.5 * h * k1[2], v, beta, T_e)
            k3 = f(w_t + 0.5 * h * k2[0], w_g + 0.5 * h * k2[1], th + 0.5 * h * k2[2], v, beta, T_e)
            k4 = f(w_t + h * k3[0], w_g + h * k3[1], th + h * k3[2], v, beta, T_e)
            w_t += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            w_g += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            th += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        if not self.two_mass:
            w_t = w_g
        lim = self.params.w_diverged
        t_s = (t_ns + self.period_ns) * 1e-9
        for name, val in (("w_g", w_g), ("w_t", w_t)):
            if not (abs(val) <= lim):          # also catches NaN
                raise SimulationDiverged(f"drivetrain.{name}", val, t_s, f"|{name}| <= {lim:g} pu")
        if not math.isfinite(th):
            raise SimulationDiverged("drivetrain.twist", th, t_s)
        self.w_t, self.w_g, self.th = w_t, w_g, th

    def diagnostics(self) -> dict[str, str]:
        return {
            "shaft": self.params.shaft,
            "torque_mode": self.mode,
            "rk4_substeps": str(self.n_sub),
            "torsional_mode_Hz": f"{self.torsional_frequency_hz():.3f}",
            "init_residual_pu_per_s": f"{self.init_residual:.3g}",
        }
