"""The exact periodic orbit near a harmonic-balance solution, by shooting from it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np

from .. import _validate as v
from .._typing import FloatArray
from ..periodic import PeriodicOrbit, shoot, state_from_amplitudes
from ._nonplanar import nonplanar
from ._planar import planar
from ._ritz import _forcing

if TYPE_CHECKING:
    from ._ritz import HBModel

# -- exact periodic orbits ---------------------------------------------------------------------

_GUESSES = ("in-phase", "out-of-phase", "middle", "rotary")


def periodic_orbit(
    model: HBModel,
    nu: float,
    forcing: float,
    *,
    guess: Literal["in-phase", "out-of-phase", "middle", "rotary"] | Sequence[float] | FloatArray | None = None,
    tol: float = 1e-11,
    max_iter: int = 30,
) -> PeriodicOrbit:
    """The exact T-periodic orbit near a harmonic-balance solution (by shooting).

    Parameters
    ----------
    model : BauerModel or PendulumModel (the exact orbit uses the model's own equations)
    nu : float
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    guess : None, "in-phase", "out-of-phase", "middle", "rotary", or array (4,)
        Which harmonic-balance solution to start from (None: "in-phase" when
        it exists, else "out-of-phase"), or an explicit state (η, ζ, η̇, ζ̇)
        at t = 0.  "rotary" takes the nonplanar solution closest to a circle
        (for another one pass its state from :func:`nonplanar` through
        :func:`sloshsim.periodic.state_from_amplitudes`).
    tol, max_iter : see :func:`sloshsim.periodic.shoot`.

    Returns
    -------
    PeriodicOrbit, with ``harmonic_balance`` and ``hb_error`` set when the
    guess came from harmonic balance.
    """
    nu = v.positive("nu", nu)
    f = _forcing(forcing)
    if guess is not None and not isinstance(guess, str):
        s0 = np.asarray(guess, dtype=float)
        if s0.shape != (4,):
            raise ValueError(f"guess must be one of {_GUESSES}, None or a 4-state (got {guess!r})")
        return shoot(model, nu, f, s0, tol=tol, max_iter=max_iter)
    if guess is None:
        pr = planar(model, nu, f)
        labels = list(pr.branch[0])
        guess = "in-phase" if "in-phase" in labels else "out-of-phase"
    v.choice("guess", guess, _GUESSES)
    if guess == "rotary":
        npr = nonplanar(model, nu, f)
        if npr.count[0] == 0:
            raise ValueError(f"no nonplanar harmonic-balance solution at nu = {nu:g}, forcing = {f:g}")
        # The most nearly circular solution: largest ratio of the singular
        # values of [[A, B], [D, E]] (1 for a circle, 0 for a line).
        roundness = [
            np.divide(*np.linalg.svd(np.reshape(list(npr.solution(0, j).values()), (2, 2)), compute_uv=False)[::-1])
            for j in range(npr.count[0])
        ]
        hb = npr.solution(0, int(np.argmax(roundness)))
        planar_flag = False
    else:
        pr = planar(model, nu, f)
        hits = np.flatnonzero(pr.branch[0] == guess)
        if hits.size == 0:
            raise ValueError(
                f"no {guess!r} planar harmonic-balance solution at nu = {nu:g}, forcing = {f:g} "
                f"(branches there: {[b for b in pr.branch[0] if b]})"
            )
        j = hits[0]
        hb = {"A": float(pr.A[0, j]), "B": float(pr.B[0, j]), "D": 0.0, "E": 0.0}
        planar_flag = True
    s0 = state_from_amplitudes(model, nu, hb)
    return shoot(model, nu, f, s0, planar=planar_flag, tol=tol, max_iter=max_iter, harmonic_balance=hb)
