"""Exact T-periodic orbits of the reference equations by shooting.

Harmonic balance (:mod:`sloshsim.response`) is an approximation: it keeps the
first harmonic only.  This module finds the exact periodic motion of the ODE
under the forcing y_T = y0 cos Ωt, so that the approximation can be measured.

The unknown is the state s0 = (η, ζ, η̇, ζ̇) at t = 0.  Newton's method solves
the periodicity condition φ_T(s0) − s0 = 0, T = 2π/Ω, with the monodromy
matrix Φ = ∂φ_T/∂s0 (integrated beside the state from the analytic Jacobian)
giving the exact Jacobian Φ − I.  A planar orbit (ζ ≡ ζ̇ ≡ 0 is invariant,
because the forcing is along η and the equations are symmetric in ζ → −ζ) is
solved in the in-plane 2×2 block only, so Newton cannot drift off the plane.

Works for :class:`sloshsim.BauerModel` (equations in :mod:`sloshsim.dynamics`)
and :class:`sloshsim.pendulum.PendulumModel` (its own equations).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, Harmonic
from .system import check_model

if TYPE_CHECKING:
    from .model import BauerModel
    from .pendulum import PendulumModel

    #: The models with their own equations here: Bauer's and the pendulum.
    OrbitModel: TypeAlias = BauerModel | PendulumModel

#: A model's ``make_rhs(model, excitation)`` and ``flow_with_monodromy(model, excitation, s0, t0, t1, *, rtol, atol)``.

__all__ = ["PeriodicOrbit", "ShootingError", "shoot", "fourier_amplitudes", "state_from_amplitudes"]

#: Samples per period for the Fourier coefficients and maxima of a converged
#: orbit.  The periodic trapezoidal rule is spectrally accurate for the
#: Fourier coefficients; the maxima are sampled (relative error ≲ (π/N)²/2 ≈ 2e-5).
N_SAMPLES = 512

_IN_PLANE = np.array([0, 2])


class ShootingError(RuntimeError):
    """Newton's method on the periodicity residual did not converge.

    Attributes
    ----------
    residual : float
        Last scaled periodicity residual ‖S (φ_T(s0) − s0)‖, S = diag(1, 1, 1/Ω, 1/Ω).
    state : numpy.ndarray, shape (4,)
        Last iterate s0.
    iterations : int
    """

    def __init__(self, message: str, residual: float, state: ArrayLike, iterations: int) -> None:
        self.residual = float(residual)
        self.state = np.asarray(state, dtype=float)
        self.iterations = int(iterations)
        super().__init__(f"{message} (last residual {self.residual:.3e} after {self.iterations} iterations)")


@dataclass(frozen=True, eq=False)
class PeriodicOrbit:
    """An exact periodic orbit of the reference ODE under y_T = y0 cos Ωt.

    Attributes
    ----------
    model : BauerModel or PendulumModel
    nu : float
        ν = Ω/ω_s.
    forcing : float
        f = y0/a.
    state0 : numpy.ndarray, shape (4,)
        (η, ζ, η̇, ζ̇) at t = 0, where y_T is at its maximum y0; rates in 1/s.
    period : float
        T = 2π/Ω, s.
    monodromy : numpy.ndarray, shape (4, 4)
        State-transition matrix Φ(T, 0) at the converged orbit (its
        eigenvalues are the Floquet multipliers).
    amplitudes : dict
        First-harmonic Fourier coefficients of the exact orbit,
        η ≈ A cos Ωt + B sin Ωt and ζ ≈ D cos Ωt + E sin Ωt (keys
        ``"A", "B", "D", "E"``), and the maxima over one period
        ``"max_eta"`` = max |η|, ``"max_zeta"`` = max |ζ|, ``"max_r"`` = max |q|.
    kind : str
        ``"planar"`` (ζ ≡ 0) or ``"nonplanar"``.
    harmonic_balance : dict or None
        The harmonic-balance amplitudes (keys A, B, D, E) the guess came from.
    hb_error : float or None
        ‖X_hb − X‖ / ‖X‖ with X = (A, B, D, E): the relative error of the
        harmonic-balance first harmonic (amplitude and phase) against the exact orbit.
    residual : float
        Final scaled periodicity residual ‖S (φ_T(s0) − s0)‖, S = diag(1, 1, 1/Ω, 1/Ω).
    iterations : int
        Newton iterations used.
    """

    model: OrbitModel
    nu: float
    forcing: float
    state0: FloatArray
    period: float
    monodromy: FloatArray
    amplitudes: dict[str, float]
    kind: Literal["planar", "nonplanar"]
    harmonic_balance: dict[str, float] | None
    hb_error: float | None
    residual: float
    iterations: int

    @property
    def frequency(self) -> float:
        """Ω, rad/s."""
        return 2.0 * math.pi / self.period

    @property
    def excitation(self) -> Harmonic:
        return Harmonic.from_ratio(self.model, self.nu, self.forcing)

    @property
    def multipliers(self) -> npt.NDArray[np.inexact[Any]]:
        """Eigenvalues of the monodromy matrix, shape (4,) (a real array when all of them are real)."""
        return np.linalg.eigvals(self.monodromy)

    def sample(self, n: int = N_SAMPLES) -> tuple[FloatArray, FloatArray]:
        """Times (n,) over one period and states (n, 4) there."""
        n = v.integer_at_least("n", n, 2)
        return _sample(self.model, self.excitation, self.state0, self.period, n)


def _check_orbit_model(model: OrbitModel) -> OrbitModel:
    """``model`` if it is one mass of four states with its own period map (a BauerModel or a PendulumModel)."""
    if check_model(model).state_size != 4:
        raise ValueError(f"model must be a BauerModel or a PendulumModel (got {type(model).__name__})")
    return model


def _sample(
    model: OrbitModel,
    excitation: Excitation,
    state0: ArrayLike,
    period: float,
    n: int,
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> tuple[FloatArray, FloatArray]:
    t = np.arange(n, dtype=float) * (period / n)
    sol = solve_ivp(
        _check_orbit_model(model).rhs(excitation),
        (0.0, period),
        np.asarray(state0, float),
        method="DOP853",
        t_eval=t,
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return t, sol.y.T


def fourier_amplitudes(states: ArrayLike, n_per_period: int | None = None) -> dict[str, float]:
    """First-harmonic coefficients and maxima of one period sampled uniformly.

    Parameters
    ----------
    states : array, shape (n, 4)
        (η, ζ, η̇, ζ̇) at t_j = j T / n, j = 0 … n−1 (the endpoint excluded).

    Returns
    -------
    dict with keys A, B, D, E (η ≈ A cos Ωt + B sin Ωt, ζ ≈ D cos Ωt + E sin Ωt)
    and max_eta, max_zeta, max_r.
    """
    s = np.asarray(states, dtype=float)
    n = s.shape[0]
    th = 2.0 * np.pi * np.arange(n) / n
    c, sn = np.cos(th), np.sin(th)
    eta, zeta = s[:, 0], s[:, 1]
    return {
        "A": float(2.0 / n * eta @ c),
        "B": float(2.0 / n * eta @ sn),
        "D": float(2.0 / n * zeta @ c),
        "E": float(2.0 / n * zeta @ sn),
        "max_eta": float(np.max(np.abs(eta))),
        "max_zeta": float(np.max(np.abs(zeta))),
        "max_r": float(np.max(np.hypot(eta, zeta))),
    }


def state_from_amplitudes(
    model: OrbitModel, nu: float, amplitudes: Mapping[str, float | None] | Sequence[float] | FloatArray
) -> FloatArray:
    """The state at t = 0 of η = A cos Ωt + B sin Ωt, ζ = D cos Ωt + E sin Ωt.

    ``amplitudes`` is a dict with keys A, B, D, E (missing keys are 0) or a
    4-sequence (A, B, D, E).  Returns (A, D, Ω B, Ω E), shape (4,).
    """
    if isinstance(amplitudes, dict):
        A, B, D, E = (float(amplitudes.get(k) or 0.0) for k in "ABDE")
    else:
        A, B, D, E = (float(x) for x in amplitudes)
    Om = nu * model.omega
    return np.array([A, D, Om * B, Om * E])


def _hb_error(hb: Mapping[str, float | None] | None, amps: Mapping[str, float]) -> float | None:
    if hb is None:
        return None
    x_hb = np.array([float(hb.get(k) or 0.0) for k in "ABDE"])
    x = np.array([amps[k] for k in "ABDE"])
    norm = np.linalg.norm(x)
    return float(np.linalg.norm(x_hb - x) / norm) if norm > 0 else float(np.linalg.norm(x_hb))


def shoot(
    model: OrbitModel,
    nu: float,
    forcing: float,
    state0_guess: ArrayLike,
    *,
    planar: bool | None = None,
    tol: float = 1e-11,
    max_iter: int = 30,
    harmonic_balance: Mapping[str, float] | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> PeriodicOrbit:
    """Newton shooting for the T-periodic orbit near ``state0_guess``.

    Parameters
    ----------
    model : BauerModel or PendulumModel
    nu : float
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0); the tank moves y_T = y0 cos Ωt.
    state0_guess : array, shape (4,)
        (η, ζ, η̇, ζ̇) at t = 0, rates in 1/s.
    planar : bool or None
        Solve in the plane ζ ≡ 0 (in-plane 2×2 block of Φ − I).  None: planar
        when the guess has ζ = ζ̇ = 0.
    tol : float
        Convergence threshold of the scaled residual ‖S (φ_T(s0) − s0)‖,
        S = diag(1, 1, 1/Ω, 1/Ω) (nondimensional, like η).
    max_iter : int
        Newton iterations allowed.
    harmonic_balance : dict, optional
        HB amplitudes (A, B, D, E) the guess came from; stored on the result
        with the relative error ``hb_error``.
    rtol, atol : float
        Integrator tolerances of the flow; they must be well below ``tol``.

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    ShootingError
        If the residual is not below ``tol`` after ``max_iter`` iterations.
    """
    nu = v.positive("nu", nu)
    forcing = v.nonnegative("forcing", forcing)
    tol = v.positive("tol", tol)
    max_iter = v.integer_at_least("max_iter", max_iter, 1)
    s = np.asarray(state0_guess, dtype=float).copy()
    if s.shape != (4,) or not np.all(np.isfinite(s)):
        raise ValueError(f"state0_guess must be 4 finite numbers (η, ζ, η̇, ζ̇) (got {state0_guess!r})")
    if planar is None:
        planar = bool(s[1] == 0.0 and s[3] == 0.0)
    if planar:
        s[[1, 3]] = 0.0
    _check_orbit_model(model)
    exc = Harmonic.from_ratio(model, nu, forcing)
    Om = nu * model.omega
    T = 2.0 * math.pi / Om
    scale = np.array([1.0, 1.0, 1.0 / Om, 1.0 / Om])
    idx = _IN_PLANE if planar else np.arange(4)

    def evaluate(state: FloatArray) -> tuple[FloatArray, FloatArray, float] | None:
        if state[0] ** 2 + state[1] ** 2 >= 1.0:
            return None
        try:
            sT, Phi = model.flow_with_monodromy(exc, state, 0.0, T, rtol=rtol, atol=atol)
        except (RuntimeError, FloatingPointError, ValueError):
            return None
        r = sT - state
        if not np.all(np.isfinite(r)):
            return None
        return r, Phi, float(np.linalg.norm((scale * r)[idx]))

    ev = evaluate(s)
    if ev is None:
        raise ShootingError("the guess leaves the tank or the integration fails", math.inf, s, 0)
    r, Phi, res = ev
    it = 0
    while res > tol:
        if it >= max_iter:
            raise ShootingError(f"shooting did not converge at nu = {nu:g}, forcing = {forcing:g}", res, s, it)
        it += 1
        J = Phi[np.ix_(idx, idx)] - np.eye(len(idx))
        try:
            step = np.linalg.solve(J, -r[idx])
        except np.linalg.LinAlgError:
            raise ShootingError(
                "singular periodicity Jacobian (a fold or bifurcation of the orbit?)", res, s, it
            ) from None
        # Backtrack when a full step leaves the domain or increases the residual.
        lam = 1.0
        for _ in range(12):
            trial = s.copy()
            trial[idx] += lam * step
            ev = evaluate(trial)
            if ev is not None and (ev[2] < res or lam < 1e-3 or ev[2] <= tol):
                break
            lam *= 0.5
        if ev is None:
            raise ShootingError("Newton step left the tank or the integration failed", res, s, it)
        s = trial
        r, Phi, res = ev
    _, states = _sample(model, exc, s, T, N_SAMPLES, rtol=rtol, atol=atol)
    amps = fourier_amplitudes(states)
    kind: Literal["planar", "nonplanar"] = "planar" if planar or amps["max_zeta"] < 1e-9 else "nonplanar"
    return PeriodicOrbit(
        model=model,
        nu=nu,
        forcing=forcing,
        state0=s,
        period=T,
        monodromy=Phi,
        amplitudes=amps,
        kind=kind,
        harmonic_balance=dict(harmonic_balance) if harmonic_balance is not None else None,
        hb_error=_hb_error(harmonic_balance, amps),
        residual=res,
        iterations=it,
    )
