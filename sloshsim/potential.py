"""Linear potential flow of the liquid in a flat-bottomed cylinder that translates and pitches.

The independent linear solution the total liquid system is checked against
(docs/total_system.md §2): the force and moment on the tank for harmonic
lateral motion y = Re(Y e^{iΩt}) or pitch φ = Re(Φ e^{iΩt}) about a pivot z_P
above the quiescent c.g., computed from the velocity potential itself — the
liquid's linear and angular momentum as boundary integrals of the potential,
by Gauss–Legendre quadrature — not from the mechanical model's masses,
heights and inertias.

The potential (θ from the excitation axis, z from the c.g., every term ∝ cos θ):

    Φ = cos θ [ẏ_G r + φ̇ Ψ(r, z) + Σ_n A_n J1(k_n r) cosh(k_n (z + h/2)) / cosh(k_n h)],

k_n = ε_n/a, y_G = y − z_P φ the lateral motion of the c.g. (a rotation about the
pivot is one about the c.g. and that translation).  Ψ is the Stokes–Zhukovsky function of the pitching tank with a
rigid lid, Ψ = r z + Σ_m c_m J1(k_m r) sinh(k_m z) with
c_m = −4a² / (ε_m (ε_m² − 1) J1(ε_m) cosh(ε_m h/2a)); the free-surface modes
δ_n (relative elevation J1(k_n r) cos θ) obey the free-surface conditions
projected on J1(k_n r),

    δ̈_n + ω_n² δ_n = −k_n T_n (b_n ÿ_G + c̃_n φ̈ − g b_n φ),   A_n = δ̇_n / (k_n T_n),

T_n = tanh(k_n h), b_n and c̃_n the projections of r and Ψ(r, h/2) (by
quadrature).  Then, with P_Y = ρ∮Φ n_Y dS and L = ρ∮Φ ((Z − z_P) n_Y − Y n_Z) dS,

    F_y = −Ṗ_Y + m g φ                       (tank frame),
    M   = −L̇ + g (−m z_P φ + ρ ∫∫ Y δ dA)   (about the pivot, in the sense of φ).

``n_modes`` truncates the free surface to its first modes: the others stay
locked to the tank ("the rest moving rigidly"), which is what a mechanical model
with that many slosh masses describes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy import special

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .tank import CylindricalTank, bessel_roots

__all__ = ["PotentialResponse", "cylinder_response", "CONVERGED_MODES"]

#: Modes of the free surface in the "converged" series (n_modes=None): the
#: force and moment terms fall as ε_n⁻³ to ε_n⁻⁴, so 400 modes leave ~1e-9.
CONVERGED_MODES = 400
#: Terms of the Stokes–Zhukovsky series Ψ.
PSI_TERMS = 1500
#: Gauss–Legendre nodes per boundary segment.
NODES = 400


@dataclass(frozen=True)
class PotentialResponse:
    """Force and moment per unit amplitude of harmonic motion, from linear potential flow.

    Attributes
    ----------
    frequency : (k,) Ω, rad/s.
    motion : "lateral" (per m of y) or "pitch" (per rad of φ).
    force : (k,) complex F_y on the tank, tank frame, N per unit amplitude.
    moment : (k,) complex M about the pivot (sense of φ), N m per unit amplitude.
    n_modes : free-surface modes kept.
    """

    frequency: FloatArray
    motion: Literal["lateral", "pitch"]
    force: npt.NDArray[np.complex128]
    moment: npt.NDArray[np.complex128]
    n_modes: int


def _gauss(lo: float, hi: float, n: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (hi - lo) * x + 0.5 * (hi + lo), 0.5 * (hi - lo) * w


def cylinder_response(
    tank: CylindricalTank,
    frequency: ArrayLike,
    *,
    motion: Literal["lateral", "pitch"] = "lateral",
    pivot: float = 0.0,
    n_modes: int | None = None,
) -> PotentialResponse:
    """Linear potential-flow force and moment on ``tank`` for harmonic motion (module docstring).

    Parameters
    ----------
    tank : CylindricalTank
    frequency : float or (k,) array
        Ω, rad/s (> 0; a natural frequency of a kept mode is singular).
    motion : {"lateral", "pitch"}
    pivot : float
        Height of the pitch axis (and moment point) above the quiescent c.g., m.
    n_modes : int or None
        Free-surface modes kept (the rest locked to the tank); None: the
        converged series (:data:`CONVERGED_MODES`).

    Returns
    -------
    PotentialResponse
    """
    if not isinstance(tank, CylindricalTank):
        raise ValueError(f"tank must be a CylindricalTank (got {type(tank).__name__})")
    Om = v.positive_array("frequency", frequency)
    v.choice("motion", motion, ("lateral", "pitch"))
    zp = v.finite("pivot", pivot)
    N = CONVERGED_MODES if n_modes is None else v.integer_at_least("n_modes", n_modes, 1)
    a, h, g, rho = tank.radius, tank.fill_height, tank.gravity, tank.density
    m = tank.liquid_mass

    eps_psi = bessel_roots(PSI_TERMS)
    k_psi = eps_psi / a
    # c_m cosh(ε_m h/2a); the cosh is divided out again below without overflowing.
    c_bar = -4.0 * a * a / (eps_psi * (eps_psi**2 - 1.0) * special.j1(eps_psi))

    def psi(r: ArrayLike, z: ArrayLike) -> FloatArray:
        r, z = np.broadcast_arrays(np.asarray(r, float), np.asarray(z, float))
        # sinh(k z) / cosh(k h/2) written with exponentials that cannot overflow.
        kz = k_psi * z[..., None]
        kh = k_psi * h / 2.0
        ratio = 0.5 * (np.exp(kz - kh) - np.exp(-kz - kh)) / (0.5 * (1.0 + np.exp(-2.0 * kh)))
        terms = c_bar * special.j1(k_psi * r[..., None]) * ratio
        return r * z + terms.sum(axis=-1)

    eps = bessel_roots(N)
    k = eps / a
    T = np.tanh(k * h)
    w2 = g * k * T
    rr, wr = _gauss(0.0, a, NODES)
    zz, wz = _gauss(-h / 2.0, h / 2.0, NODES)
    J = special.j1(k[:, None] * rr[None, :])  # (N, nodes)
    norm = (J * J * rr) @ wr  # ∫ J1² r dr
    b = (J * rr * rr) @ wr / norm  # projection of r
    ctil = (J * psi(rr, h / 2.0) * rr) @ wr / norm  # projection of Ψ(r, h/2)
    first = (J * rr * rr) @ wr  # ∫ r J1 r dr, for ∫∫ Y δ dA

    def cosh_ratio(z: ArrayLike) -> FloatArray:
        # cosh(k(z + h/2)) / cosh(k h), overflow-free, shape (N, len(z)).
        z = np.atleast_1d(z)
        e1 = np.exp(k[:, None] * (z[None, :] + h / 2.0 - h))
        e2 = np.exp(-k[:, None] * (z[None, :] + h / 2.0 + h))
        return (e1 + e2) / (1.0 + np.exp(-2.0 * k * h))[:, None]

    side = cosh_ratio(zz) * special.j1(eps)[:, None]  # mode potential on r = a
    top = J * cosh_ratio(np.array([h / 2.0]))  # on z = h/2
    bottom = J * cosh_ratio(np.array([-h / 2.0]))  # on z = −h/2
    psi_side = psi(np.full_like(zz, a), zz)
    psi_top = psi(rr, np.full_like(rr, h / 2.0))
    psi_bottom = psi(rr, np.full_like(rr, -h / 2.0))

    force = np.empty(Om.shape, complex)
    moment = np.empty(Om.shape, complex)
    for i, W in enumerate(Om):
        iw = 1j * W
        P0 = 0.0 if motion == "lateral" else 1.0
        # Rotation about the pivot is rotation about the c.g. plus a lateral motion of the
        # c.g. by −z_P φ: Y0 is the c.g.'s lateral amplitude.
        Y0 = 1.0 if motion == "lateral" else -zp
        # Mode amplitudes from the projected free-surface conditions (ÿ = −Ω² y, φ̈ = −Ω² φ).
        forcing = -k * T * (b * (-W * W * Y0) + ctil * (-W * W * P0) - g * b * P0)
        delta = forcing / (w2 - W * W)
        A = iw * delta / (k * T)
        # Boundary values of Φ / cos θ (complex amplitudes).
        phi_side = iw * Y0 * a + iw * P0 * psi_side + A @ side
        phi_top = iw * Y0 * rr + iw * P0 * psi_top + A @ top
        phi_bottom = iw * Y0 * rr + iw * P0 * psi_bottom + A @ bottom
        # ∫ cos² θ dθ = π on every term.
        P_Y = rho * np.pi * a * (phi_side @ wz)
        L = rho * np.pi * (a * (phi_side * (zz - zp)) @ wz + (phi_bottom * rr * rr) @ wr - (phi_top * rr * rr) @ wr)
        shift = rho * np.pi * (delta @ first)  # ρ ∫∫ Y δ dA
        force[i] = -iw * P_Y + m * g * P0
        moment[i] = -iw * L + g * (-m * zp * P0 + shift)
    return PotentialResponse(frequency=Om, motion=motion, force=force, moment=moment, n_modes=N)
