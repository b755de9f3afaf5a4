"""Linear theory: the potential-flow free surface (eq. 2.1) and the linear spring-mass analog.

docs/model.md §6.  The free surface of a flat-bottomed circular cylinder shaken
laterally, y_T = y0 cos Ωt, is (elevation positive upward, θ from the
excitation axis)

    x̄(r, θ, t) = (2Ω²y0 / (g/a)) cos θ cos Ωt Σ_n J1(ε_n r/a) / ((ε_n² − 1) J1(ε_n) (1 − ν_n²)),

ν_n = Ω/ω_n.  Its first-mode term is the linear spring-mass analog (the
linearized equations of docs/model.md §4), η = ν² f cos Ωt / (1 − ν²), through the
conversion (2.7) between slosh-mass displacement and wall wave amplitude,
r_s = K x̄_w with K = (ε1² − 1) / (2 ε1 tanh(ε1 h/a)) (``CylindricalTank.wave_factor``).

The shape functions here (``first_mode_shape``, ``slosh_surface``) are what a
renderer needs to draw the liquid surface of a simulated state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, overload

import numpy as np
from scipy import special

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .tank import CylindricalTank, RealArray, Tank, bessel_roots

if TYPE_CHECKING:
    from .model import BauerModel
    from .pendulum import PendulumModel

__all__ = [
    "wave_factor",
    "mode_shape",
    "first_mode_shape",
    "surface_elevation",
    "wall_wave_response",
    "slosh_surface",
    "modal_surface",
    "LinearResponse",
    "spring_mass_response",
]

_EPS1 = float(bessel_roots(1)[0])


def _out(x: ArrayLike) -> float | FloatArray:
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


def wave_factor(model: BauerModel | PendulumModel, tank: Tank | None = None) -> float:
    """K = r_s / x̄_w of eq. (2.7), nondimensional.

    With a ``tank`` this is ``tank.wave_factor``.  Without one, the depth
    enters through the model's own frequency: ω_s² = (g/a) ε1 tanh(ε1 h/a)
    gives tanh(ε1 h/a) = ω_s² a / (g ε1), so K = (ε1² − 1) g / (2 ω_s² a).
    That is exact for a model made by ``BauerModel.from_tank`` (or
    ``PendulumModel.from_bauer`` of one) and raises when ω_s is too high to
    be a first sloshing frequency of a cylinder of that radius (tanh ≥ 1).
    """
    if tank is not None:
        if not isinstance(tank, Tank):
            raise ValueError(
                f"tank must be a tank (CylindricalTank, RectangularTank, ...) or None (got {type(tank).__name__})"
            )
        return tank.wave_factor
    th = model.omega**2 * model.radius / (model.gravity * _EPS1)
    if not th < 1.0:
        raise ValueError(
            f"model.omega = {model.omega:g} rad/s exceeds the deep-liquid first-mode frequency "
            f"sqrt(g ε1 / a) = {np.sqrt(model.gravity * _EPS1 / model.radius):g} rad/s of a cylinder of "
            f"radius {model.radius:g} m; pass tank= to convert amplitudes to wave heights"
        )
    return float((_EPS1**2 - 1.0) / (2.0 * _EPS1 * th))


def _rho(name: str, rho: ArrayLike) -> FloatArray:
    rho = np.asarray(rho, dtype=float)
    bad = ~np.isfinite(rho) | (rho < 0.0) | (rho > 1.0)
    if np.any(bad):
        first = float(rho[bad].ravel()[0])
        got = f"{first!r}" if rho.ndim == 0 else f"{first!r} among {rho.size} values"
        raise ValueError(f"{name} must be r/a in [0, 1] (got {got})")
    return rho


@overload
def mode_shape(n: int, rho: float) -> float: ...
@overload
def mode_shape(n: int, rho: RealArray) -> FloatArray: ...
def mode_shape(n: int, rho: float | RealArray) -> float | FloatArray:
    """J1(ε_n ρ) / J1(ε_n): radial shape of mode n, 1 at the wall; ρ = r/a in [0, 1]."""
    n = v.integer_at_least("n", n, 1)
    eps = bessel_roots(n)[n - 1]
    arr = _rho("rho", rho)
    return _out(special.j1(eps * arr) / special.j1(eps))


@overload
def first_mode_shape(rho: float) -> float: ...
@overload
def first_mode_shape(rho: RealArray) -> FloatArray: ...
def first_mode_shape(rho: float | RealArray) -> float | FloatArray:
    """J1(ε1 ρ) / J1(ε1) (eq. 2.2): the first-mode surface shape, 0 on the axis, 1 at the wall.

    ``rho`` = r/a in [0, 1], any shape; multiply by x̄_w cos(θ − θ_s) for the elevation.
    """
    return mode_shape(1, rho)


def _frequency(frequency: ArrayLike) -> FloatArray:
    Om = np.asarray(frequency, dtype=float)
    if np.any(~np.isfinite(Om)) or np.any(Om <= 0):
        raise ValueError(f"frequency must be finite and > 0 rad/s (got {frequency!r})")
    return Om


def surface_elevation(
    tank: CylindricalTank,
    r: ArrayLike,
    theta: ArrayLike,
    *,
    amplitude: float,
    frequency: ArrayLike,
    t: ArrayLike | None = None,
    n_modes: int = 10,
) -> float | FloatArray:
    """Linear free-surface elevation x̄ of eq. (2.1), m (positive upward).

    Parameters
    ----------
    tank : CylindricalTank
    r : array
        Radius, m, in [0, a].
    theta : array
        Azimuth from the excitation axis, rad.
    amplitude : float
        y0, m (>= 0), of y_T = y0 cos Ωt.
    frequency : array
        Ω, rad/s (> 0).
    t : array or None
        Time, s.  None: the amplitude of the cos Ωt oscillation (the
        elevation at t = 0).
    n_modes : int
        Modes summed (>= 1).

    Returns
    -------
    float or array, the broadcast shape of ``r``, ``theta``, ``frequency`` (and ``t``).
    """
    if not isinstance(tank, CylindricalTank):
        raise ValueError(f"tank must be a CylindricalTank (got {type(tank).__name__})")
    y0 = v.nonnegative("amplitude", amplitude)
    n_modes = v.integer_at_least("n_modes", n_modes, 1)
    a = tank.radius
    rho = _rho("r / radius", np.asarray(r, dtype=float) / a)
    th = np.asarray(theta, dtype=float)
    Om = _frequency(frequency)
    n = np.arange(1, n_modes + 1)
    eps = np.asarray(tank.epsilon(n))
    om = np.asarray(tank.omega(n))
    rho_b, th_b, Om_b = np.broadcast_arrays(rho, th, Om)
    nu2 = (Om_b[..., None] / om) ** 2
    terms = special.j1(eps * rho_b[..., None]) / ((eps**2 - 1.0) * special.j1(eps) * (1.0 - nu2))
    out = 2.0 * Om_b**2 * y0 / (tank.gravity / a) * np.cos(th_b) * np.sum(terms, axis=-1)
    if t is not None:
        out = out * np.cos(Om_b * np.asarray(t, dtype=float))
    return _out(out)


@overload
def wall_wave_response(tank: CylindricalTank, amplitude: float, frequency: float, *, n_modes: int = 10) -> float: ...
@overload
def wall_wave_response(
    tank: CylindricalTank, amplitude: float, frequency: RealArray, *, n_modes: int = 10
) -> FloatArray: ...
def wall_wave_response(
    tank: CylindricalTank, amplitude: float, frequency: float | RealArray, *, n_modes: int = 10
) -> float | FloatArray:
    """Wall wave amplitude x̄_w (m) at θ = 0 versus Ω (eq. 2.1 at r = a).

    Positive: in phase with the tank displacement.  This is
    ``tank.wall_wave_amplitude`` (one implementation), summed over ``n_modes``.
    """
    return tank.wall_wave_amplitude(amplitude, frequency, n_modes=n_modes)


def slosh_surface(
    tank: CylindricalTank, eta: ArrayLike, zeta: ArrayLike, r: ArrayLike, theta: ArrayLike
) -> float | FloatArray:
    """First-mode free surface of a slosh-mass state, m (positive upward).

    The surface is x̄_w J1(ε1 r/a)/J1(ε1) cos(θ − θ_s), with the mass at
    r_s = a |q| and azimuth θ_s = atan2(ζ, η), and x̄_w = r_s / K (eq. 2.7):
    high on the side where the mass is (docs/model.md §6).

    ``eta``, ``zeta`` (nondimensional) broadcast against ``r`` (m, in [0, a]) and ``theta`` (rad).
    """
    if not isinstance(tank, CylindricalTank):
        raise ValueError(f"tank must be a CylindricalTank (got {type(tank).__name__})")
    eta = np.asarray(eta, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    # cos(θ − θ_s) |q| = η cos θ + ζ sin θ: no division by |q| at rest.
    th = np.asarray(theta, dtype=float)
    proj = eta * np.cos(th) + zeta * np.sin(th)
    return _out(tank.radius / tank.wave_factor * proj * first_mode_shape(np.asarray(r, dtype=float) / tank.radius))


def modal_surface(tank: CylindricalTank, modes: ArrayLike, r: ArrayLike, theta: ArrayLike) -> float | FloatArray:
    """Free surface of N slosh modes, m (positive upward): the sum of each mode's shape.

    Mode n at (η_n, ζ_n) contributes (a |q_n| / K_n) J1(ε_n r/a)/J1(ε_n) cos(θ − θ_n),
    K_n = ``tank.mode_wave_factor(n)`` (eq. 2.7 for mode n): its wall amplitude from
    its slosh-mass displacement.  ``modes``: (..., N, 2) array of (η_n, ζ_n),
    broadcast against ``r`` (m) and ``theta`` (rad); N = 1 is :func:`slosh_surface`.
    """
    if not isinstance(tank, CylindricalTank):
        raise ValueError(f"tank must be a CylindricalTank (got {type(tank).__name__})")
    q = np.asarray(modes, dtype=float)
    if q.ndim < 2 or q.shape[-1] != 2:
        raise ValueError(f"modes must be an (..., N, 2) array of (η_n, ζ_n) (got shape {q.shape})")
    N = q.shape[-2]
    n = np.arange(1, N + 1)
    eps = bessel_roots(N)
    amp = tank.radius / np.asarray(tank.mode_wave_factor(n)) / special.j1(eps)  # per unit |q_n|
    rho = _rho("r / a", np.asarray(r, dtype=float) / tank.radius)
    th = np.asarray(theta, dtype=float)
    out: float | FloatArray = 0.0
    for k in range(N):
        proj = q[..., k, 0] * np.cos(th) + q[..., k, 1] * np.sin(th)
        out = out + amp[k] * proj * special.j1(eps[k] * rho)
    return _out(out)


@dataclass(frozen=True, eq=False)
class LinearResponse:
    """Steady response of the linear spring-mass analog, η = A cos Ωt + B sin Ωt.

    Arrays of shape (n,), n = number of frequencies.

    Attributes
    ----------
    nu : ν = Ω/ω_s.
    forcing : f = y0/a.
    A, B : Fourier coefficients of η.
    amplitude : signed amplitude, ±sqrt(A² + B²), + when in phase (A > 0).
    phase : lag ψ in [0, π] of η behind y_T: η = |amplitude| cos(Ωt − ψ).
    wave_height : signed wall wave amplitude x̄_w / a = amplitude / K (eq. 2.7);
        NaN when the model's frequency is not a tank frequency and no tank was given.
    """

    nu: FloatArray
    forcing: float
    A: FloatArray
    B: FloatArray
    amplitude: FloatArray
    phase: FloatArray
    wave_height: FloatArray


def spring_mass_response(
    model: BauerModel | PendulumModel, nu: ArrayLike, forcing: float, *, tank: CylindricalTank | None = None
) -> LinearResponse:
    """Linear spring-mass analog (the linearized equations of docs/model.md §4).

    η̈ + 2ω_sγ η̇ + ω_s² η = Ω² f cos Ωt gives, with D = (1 − ν²)² + (2γν)²,
    A = ν² f (1 − ν²) / D and B = 2γν · ν² f / D.

    Parameters
    ----------
    model : BauerModel or PendulumModel
        ω_s, γ and (for wave heights) a and g are used.
    nu : float or array
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    tank : CylindricalTank, optional
        For the wave-height conversion; see :func:`wave_factor`.
    """
    nu = _nu(nu)
    f = v.nonnegative("forcing", forcing)
    g = model.gamma
    nu2 = nu * nu
    den = (1.0 - nu2) ** 2 + (2.0 * g * nu) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        A = nu2 * f * (1.0 - nu2) / den
        B = 2.0 * g * nu * nu2 * f / den
    R = np.hypot(A, B)
    amp = np.where(A >= 0, R, -R)
    try:
        K = wave_factor(model, tank)
    except ValueError:
        if tank is not None:
            raise
        K = np.nan
    return LinearResponse(nu=nu, forcing=f, A=A, B=B, amplitude=amp, phase=np.arctan2(B, A), wave_height=amp / K)


def _nu(nu: ArrayLike) -> FloatArray:
    return v.positive_array("nu", nu)
