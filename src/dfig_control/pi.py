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

    __slots__ = ("kp", "ki", "Ts", "lo", "hi", "x", "saturated")

    def __init__(self, kp: float, ki: float, Ts: float, lo: float = -math.inf, hi: float = math.inf) -> None:
        if lo > hi:
            raise ValueError(f"PI limits: lo = {lo} > hi = {hi}")
        self.kp, self.ki, self.Ts, self.lo, self.hi = float(kp), float(ki), float(Ts), float(lo), float(hi)
        self.x = 0.0
        self.saturated = False

    def reset(self, u: float = 0.0) -> None:
        """Integrator state such that the output is ``u`` for zero error (clipped to the limits)."""
        self.x = min(max(u, self.lo), self.hi)
        self.saturated = False

    def update(self, e: float, lo: float | None = None, hi: float | None = None) -> float:
        """One sample: return the saturated output for error ``e``; optional dynamic limits."""
        lo = self.lo if lo is None else lo
        hi = self.hi if hi is None else hi
        v = self.kp * e + self.x
        u = hi if v > hi else lo if v < lo else v
        self.saturated = u != v
        # integrate, then clamp the integrator so that kp*e + x stays inside the limits
        x = self.x + self.ki * self.Ts * e
        self.x = min(max(x, lo - self.kp * e), hi - self.kp * e)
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
