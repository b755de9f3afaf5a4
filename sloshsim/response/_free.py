"""The exact backbone: the free planar periodic orbits of eqs. (2.12–2.13), not their harmonic balance.

:class:`FreeOrbits` integrates the undamped equations over half a period from a
grid of turning points and fits the family's frequency, first harmonic and mean
kinetic energy against amplitude; :func:`exact_backbone` is its frequency at given
first-harmonic amplitudes (rad/s).  :func:`backbone` is the closed-form harmonic
balance of the same curve; the calibration fits either to a measured free decay
(:func:`sloshsim.calibrate.fit_backbone`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import dynamics
from .._typing import ArrayLike, FloatArray
from ..excitation import Still
from ..system import check_bauer

if TYPE_CHECKING:
    from ..model import BauerModel

__all__ = ["FreeOrbits", "exact_backbone"]


class _Turn:
    """The event of :class:`FreeOrbits`: η̇ = 0 from below, which ends the integration."""

    direction = 1.0
    terminal = True

    def __call__(self, t: float, s: FloatArray) -> float:
        return s[2]


class FreeOrbits:
    """The exact free planar periodic orbits of an undamped model, as a family in amplitude.

    For each turning point η0 on a grid the undamped equations (:mod:`sloshsim.dynamics`,
    ω_s = 1: ω_s only scales time) are integrated to the next turning point
    (η̇ = 0 from below, at −η0 by the symmetry η → −η), half a period.  Over that
    half period (dense output, 128 midpoints) come the first-harmonic amplitude
    A1 = (4/T) ∫ η cos(2πt/T) dt and the mean kinetic energy ⟨T⟩; the energy is
    E = V(η0).  The family is smooth and has the parity of the equations, so
    A1 = η0 P_A(η0²), ω = P_W(η0²) and ⟨T⟩ = η0² P_T(η0²) are fitted by
    polynomials of degree 8 in η0² (no end effects in their derivatives, unlike a spline).

    * ``ratio(A)``: ω/ω_s of the orbit with first harmonic A;
    * ``damping_factor(A)``: with damping, dE/dt = −2ω_sγ q̇ᵀMq̇ = −4ω_sγ T, so to first
      order in γ the first harmonic decays at dA1/dt = −4ω_sγ⟨T⟩ dA1/dE; this is
      D(A) = 4⟨T⟩ (dA1/dE) / A1, the decay rate σ over γ_s ω_s (1 for a linear oscillator);
    * ``log_slope(A)``: d ln(ω/ω_s)/d ln A.

    Parameters
    ----------
    model : BauerModel (its α_s, C_s and p are used)
    max_amplitude : float, the largest first-harmonic amplitude needed (< 0.95).
    points : int, grid size (>= 12).
    """

    def __init__(self, model: BauerModel, max_amplitude: float, points: int = 24) -> None:
        from numpy.polynomial import Polynomial
        from scipy.integrate import solve_ivp

        unit = check_bauer(model).replace(omega=1.0, gamma=0.0, drag=0.0)
        self.model = unit
        rhs = dynamics.make_rhs(unit, Still())
        C2 = unit.C**2

        turn = _Turn()
        top = min(1.15 * float(max_amplitude), 0.95)
        eta0 = np.linspace(0.01 * top, top, max(int(points), 12))
        A1, W, Tk = [], [], []
        n = 128
        for e0 in eta0:
            sol = solve_ivp(
                rhs,
                (0.0, 4 * math.pi),
                [e0, 0.0, 0.0, 0.0],
                method="DOP853",
                rtol=1e-11,
                atol=1e-13,
                events=turn,
                dense_output=True,
            )
            if sol.t_events is None or sol.sol is None:  # given events and dense_output, solve_ivp sets both
                raise RuntimeError("solve_ivp returned no events or no dense output")
            if not sol.t_events[0].size:
                raise RuntimeError(f"no free orbit from η0 = {e0:g} (the undamped model does not return)")
            half = float(sol.t_events[0][0])
            # Midpoint rule on the half period: spectrally accurate for a smooth periodic integrand.
            ts = (np.arange(n) + 0.5) * half / n
            y = sol.sol(ts)
            T = 2 * half
            A1.append(4.0 / T * float(np.sum(y[0] * np.cos(2 * math.pi * ts / T))) * half / n)
            W.append(2 * math.pi / T)
            Tk.append(float(np.mean(0.5 * y[2] ** 2 * (1 + C2 * y[0] ** 2))))
        u = eta0**2
        self._PA = Polynomial.fit(u, np.array(A1) / eta0, 8)
        self._PW = Polynomial.fit(u, np.array(W), 8)
        self._PT = Polynomial.fit(u, np.array(Tk) / u, 8)
        self.top = top

    def _eta0(self, A: ArrayLike) -> FloatArray:
        """η0 of the orbit with first harmonic A (Newton on A1(η0) = A, monotonic)."""
        A = np.asarray(A, dtype=float)
        e = A.copy()
        dPA = self._PA.deriv()
        for _ in range(30):
            u = e * e
            f = e * self._PA(u) - A
            df = self._PA(u) + 2 * u * dPA(u)
            step = f / df
            e = e - step
            if np.all(np.abs(step) < 1e-15):
                break
        return e

    def ratio(self, A: ArrayLike) -> FloatArray:
        """ω/ω_s at first-harmonic amplitudes A."""
        e = self._eta0(A)
        return self._PW(e * e)

    def damping_factor(self, A: ArrayLike) -> FloatArray:
        """σ / (γ_s ω_s) of the first harmonic at amplitudes A (to first order in γ_s)."""
        e = self._eta0(A)
        u = e * e
        dA1 = self._PA(u) + 2 * u * self._PA.deriv()(u)  # dA1/dη0
        m = self.model
        p = m.order
        dE = e * (1.0 + m.alpha * u ** (p - 1))  # dV/dη0 with ω_s = 1
        return 4 * u * self._PT(u) * (dA1 / dE) / (e * self._PA(u))

    def log_slope(self, A: ArrayLike) -> FloatArray:
        """d ln(ω/ω_s) / d ln A."""
        e = self._eta0(A)
        u = e * e
        dW = 2 * e * self._PW.deriv()(u)
        dA1 = self._PA(u) + 2 * u * self._PA.deriv()(u)
        return (dW / self._PW(u)) * (e * self._PA(u) / dA1)


def exact_backbone(model: BauerModel, amplitude: ArrayLike) -> FloatArray:
    """Circular frequency (rad/s) of the exact free planar orbits of ``model`` with first-harmonic ``amplitude``.

    The backbone of the full undamped equations (2.12–2.13), not of harmonic
    balance: :func:`backbone` is its one-harmonic approximation (as ν = ω/ω_s).
    See :class:`FreeOrbits`; ``amplitude`` (array, each in (0, 0.95)).
    """
    amp = np.atleast_1d(np.asarray(amplitude, dtype=float))
    fam = FreeOrbits(model, float(np.max(amp)))
    return model.omega * fam.ratio(amp)
