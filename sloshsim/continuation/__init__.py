"""Pseudo-arclength continuation in ν of exact periodic orbits (planar and rotary).

A T-periodic response to y_T = y0 cos Ωt (T = 2π/Ω) is a fixed point of the
period map P(s0; ν) = s(T) of eqs. (2.12–2.13).  The forcing fixes the phase, so
the orbits are isolated and no phase condition is needed.  This module

* integrates the period map together with its exact derivatives ∂P/∂s0 (the
  monodromy matrix) and ∂P/∂ν, by a fixed-step 8th-order Runge–Kutta scheme
  whose variational part is the exact derivative of the discrete map
  ("internal differentiation"), so Newton converges quadratically;
* follows the planar branch (ζ ≡ 0) and the rotary branches born where the
  planar branch loses out-of-plane stability (both swirl directions), through
  folds, by pseudo-arclength continuation with a bordered Newton corrector,
  and the rotary branches born at no pitchfork from harmonic-balance seeds;
* locates folds, branch (pitchfork) points and stability changes to 1e-10 in ν
  by Brent's method on a smooth test function along the branch.

Internally everything is nondimensional: τ = ω_s t, θ = Ω t = ν τ, and the
state u = (η, ζ, η̇/ω_s, ζ̇/ω_s) at θ = 0.  The equations are not re-derived
here: the state is advanced by :func:`sloshsim.dynamics.make_rhs` on the same
model with ω_s = 1 (which *is* the nondimensional form, since ω_s only scales
time), and the rates and Jacobian at every Runge–Kutta stage come from
:func:`sloshsim.dynamics.tangent` at once (``jacobian_batch`` is
:func:`sloshsim.dynamics.jacobian`, which is vectorized over states).  Public
results carry physical states (rates in 1/s).

Layout (private submodules, everything public re-exported here):

* ``_periodmap`` — :class:`PeriodMap` (the map and its exact derivatives),
  ``jacobian_batch``, :func:`to_physical` / :func:`to_unit`;
* ``_branch`` — the results: :class:`Branch`, :class:`Event`, the kinds,
  :class:`ContinuationError`, :data:`STABILITY_TOL`;
* ``_tracer`` — the corrector and the tracer of one branch, with event location;
* ``_continue`` — :func:`planar_branch`, :func:`rotary_branches`,
  :func:`seeded_rotary_branches`, :func:`continue_branches`.
"""

from ._branch import STABILITY_TOL, Branch, BranchEnd, BranchKind, ContinuationError, Event, EventKind
from ._continue import continue_branches, planar_branch, rotary_branches, seeded_rotary_branches
from ._periodmap import MapValue, PeriodMap, jacobian_batch, to_physical, to_unit

__all__ = [
    "Branch",
    "BranchKind",
    "BranchEnd",
    "Event",
    "EventKind",
    "ContinuationError",
    "PeriodMap",
    "jacobian_batch",
    "planar_branch",
    "rotary_branches",
    "continue_branches",
    "seeded_rotary_branches",
    "STABILITY_TOL",
    "MapValue",
    "to_physical",
    "to_unit",
]
