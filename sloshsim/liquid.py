"""The total liquid system of Bauer's model (§2.1.4, eqs. 2.23–2.33; docs/model.md §8).

A :class:`LiquidModel` is the mechanical model of the whole liquid in a tank
that translates and pitches:

* a rigid **nonsloshing mass** m0 at height H0, with moment of inertia I0 about
  the transverse axes through itself, carried rigidly by the tank;
* one **slosh mass** per mode n, a :class:`~sloshsim.BauerModel` (m_n, ω_n,
  C_n, α_n, γ_n, p) whose paraboloid vertex is H_n above the quiescent c.g.;
* a massless **sphere** of transverse inertia I_s at the quiescent c.g., free to
  rotate relative to the tank but for a damper c_s: the part of the liquid that
  does not follow the tank when it pitches (potential flow leaves it at rest).
  Its inertia about the tank axis is the frozen liquid's polar inertia (which
  an inviscid liquid does not follow in roll either), so that a large c_s locks
  the whole frozen liquid's inertia to the tank.

Heights are m above the quiescent liquid's centre of gravity, positive up.  The
masses add up to the liquid's, m = m0 + Σ m_n (2.23), and the centre of mass
sits at the c.g. at rest, m0 H0 + Σ m_n H_n = 0.  Today's single slosh mass is
the one-mode case (:meth:`LiquidModel.from_bauer`).
"""

from __future__ import annotations

from .model import LiquidModel, PerMode

__all__ = ["LiquidModel", "PerMode"]
