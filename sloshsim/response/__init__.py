"""Frequency response by harmonic balance (Ritz), docs/model.md §5; derivations in docs/harmonic_balance.md.

With τ = Ωt and the equation of docs/model.md §4 divided by ω_s², the residual of a
trial motion q(τ) is

    ρ = ν² M(q) q'' + 2γν M(q) q' + ν² C² |q'|² q + σ(q) q − ν² f cos τ e_η,

σ = 1 + α|q|^(2p−2).  The Ritz conditions make ρ orthogonal to cos τ and
sin τ.  For η = A cos τ + B sin τ, ζ = D cos τ + E sin τ that is four
algebraic equations in (A, B, D, E) (:func:`ritz_residual`, with an analytic
Jacobian).  The special cases have closed forms:

* planar, damped, amplitude R and lag ψ (η = R cos(τ − ψ)), any order p:
  ``R [1 + ακ_p R^(2p−2)] − ν² R (1 + ½C²R²) = ν² f cos ψ`` and
  ``2γν R (1 + ¼C²R²) = ν² f sin ψ``; as a function of R, ν² solves a
  quadratic, so the whole curve, folds included, is exact;
* nonplanar undamped (B = D = 0), any p, eqs. (2.19–2.20) with the spring
  moments S_c, S_s of :func:`spring_moments`; for p = 2 a cubic in A.

Every function here takes a :class:`sloshsim.BauerModel` or a
:class:`sloshsim.pendulum.PendulumModel`; the pendulum enters through its
expansion to the same (third) order as Bauer's equations, which is Bauer's
model with C = a/L, α = ½(a/L)², p = 2 (:func:`hb_equivalent`).

Layout (private submodules, everything public re-exported here):

* ``_ritz`` — :func:`ritz_residual`, :func:`hb_equivalent`, :func:`spring_moments`,
  :func:`drag_matrix` (the drag's equivalent damping) and the pieces every solver shares;
* ``_planar`` — :func:`planar`, :func:`planar_curve`, :func:`planar_folds`;
* ``_undamped`` — the undamped nonplanar closed form and :func:`nonplanar_curve`;
* ``_damped`` — continuation of the damped nonplanar solutions;
* ``_nonplanar`` — :func:`nonplanar`, over both;
* ``_backbone`` — :func:`backbone` and :func:`linear`;
* ``_free`` — :func:`exact_backbone` and :class:`FreeOrbits`, the exact free planar
  orbits (the backbone of the full equations, not of harmonic balance);
* ``_orbit`` — :func:`periodic_orbit`, the exact orbit by shooting.
"""

from ._backbone import backbone, linear
from ._damped import _newton_fixed  # noqa: F401  (tests drive the damped Newton directly)
from ._free import FreeOrbits, exact_backbone
from ._nonplanar import NonplanarResponse, nonplanar
from ._orbit import periodic_orbit
from ._planar import Fold, PlanarCurve, PlanarResponse, planar, planar_curve, planar_folds
from ._ritz import drag_matrix, hb_equivalent, ritz_residual, spring_moments
from ._undamped import NonplanarCurve, nonplanar_curve

__all__ = [
    "hb_equivalent",
    "spring_moments",
    "ritz_residual",
    "drag_matrix",
    "PlanarResponse",
    "planar",
    "PlanarCurve",
    "planar_curve",
    "Fold",
    "planar_folds",
    "NonplanarResponse",
    "nonplanar",
    "NonplanarCurve",
    "nonplanar_curve",
    "backbone",
    "exact_backbone",
    "FreeOrbits",
    "linear",
    "periodic_orbit",
]
