"""Discrete PI regulator with output limits and anti-windup, and a first-order low-pass filter.

PI (backward-Euler integrator, sample period ``Ts``)::

    u_k = sat(kp e_k + x_k),    x_{k+1} = x_k + ki Ts e_k + (u_k - (kp e_k + x_k)) * aw

with back-calculation anti-windup (``aw = 1`` clamps the integrator so that ``kp e + x`` stays at
the limit: the integrator never winds up beyond what the saturated output needs). ``reset(u)``
sets the integrator so that the output equals ``u`` at zero error: used for bumpless start from a
steady operating point and after a converter restart.
"""

from __future__ import annotations

import math


class PI:
    """PI with saturation ``[lo, hi]`` and integrator clamping (anti-windup)."""

    __slots__ = ("kp", "_ki", "_Ts", "_kiTs", "lo", "hi", "x", "saturated")

    def __init__(self, kp: float, ki: float, Ts: float, lo: float = -math.inf, hi: float = math.inf) -> None:
        if lo > hi:
            raise ValueError(f"PI limits: lo = {lo} > hi = {hi}")
        self.kp, self.lo, self.hi = float(kp), float(lo), float(hi)
        self._ki, self._Ts = float(ki), float(Ts)
        self._kiTs = self._ki * self._Ts
        self.x = 0.0
        self.saturated = False

    # ki and Ts enter only as their product (evaluated as ki * Ts * e before): kept in step
    @property
    def ki(self) -> float:
        return self._ki

    @ki.setter
    def ki(self, value: float) -> None:
        self._ki = float(value)
        self._kiTs = self._ki * self._Ts

    @property
    def Ts(self) -> float:
        return self._Ts

    @Ts.setter
    def Ts(self, value: float) -> None:
        self._Ts = float(value)
        self._kiTs = self._ki * self._Ts

    def reset(self, u: float = 0.0) -> None:
        """Integrator state such that the output is ``u`` for zero error (clipped to the limits)."""
        self.x = min(max(u, self.lo), self.hi)
        self.saturated = False

    def update(self, e: float, lo: float | None = None, hi: float | None = None) -> float:
        """One sample: return the saturated output for error ``e``; optional dynamic limits."""
        if lo is None:
            lo = self.lo
        if hi is None:
            hi = self.hi
        pe = self.kp * e
        x = self.x
        v = pe + x
        u = hi if v > hi else lo if v < lo else v
        self.saturated = u != v
        # integrate, then clamp the integrator so that kp*e + x stays inside the limits
        # (min(max(x, a), b) written out: same result, NaN included, without two builtin calls)
        x = x + self._kiTs * e
        a = lo - pe
        if a > x:
            x = a
        b = hi - pe
        self.x = b if b < x else x
        return u


class LowPass:
    """First-order low-pass ``T dy/dt = u - y`` discretised exactly for a held input."""

    __slots__ = ("a", "y")

    def __init__(self, T: float, Ts: float, y0: float = 0.0) -> None:
        self.a = 0.0 if T <= 0.0 else math.exp(-Ts / T)
        self.y = float(y0)

    def reset(self, y: float) -> None:
        self.y = float(y)

    def update(self, u: float) -> float:
        self.y = self.a * self.y + (1.0 - self.a) * u
        return self.y
