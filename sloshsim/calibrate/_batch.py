"""Many planar runs at once: the fits' fast engine.

A record is simulated from rest, where ζ stays 0, so its model is the planar
equation of (2.12):

    (1 + C²η²)(η̈ + 2ωγη̇ + δ w η̇) + C²η̇²η + ω²(1 + α η^(2p−2)) η = F(t),   F = −ÿ_T/a,

w = |η̇| √(1 + C²η²) (the quadratic damping δ_s, ``drag``: its term is skipped
where δ_s = 0, so those runs are the drag-free ones to the bit), for one forcing and many parameter sets.  :class:`PlanarBatch` integrates it
for K parameter sets side by side with the 12-stage, 8th-order Dormand–Prince
scheme at a fixed step (``steps_per_period`` per period of the fastest ω), the
K runs as the components of numpy arrays, so K runs cost little more than one:
a global search screens dozens of parameter sets, and a Jacobian's columns
are one call.  Samples at any times (a record's, shifted by a sensor delay) come
from the quintic Hermite interpolant of η, η̇, η̈ on the step grid, η̈ at them from
the equation.  At 32 steps per period it meets the reference engine (DOP853 at
rtol 1e-11) to 1e-8 of the motion's scale (``tests/test_calibrate_global.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _dop853 as _dop
from .._typing import FloatArray

__all__ = ["PlanarBatch", "Runs"]

_S = _dop.STAGES
_A = np.array(_dop.A, dtype=float)
_B = np.array(_dop.B, dtype=float)
_C = np.array(_dop.C, dtype=float)
_A_C = np.ascontiguousarray(_A)


def _acceleration(
    eta: FloatArray,
    vel: FloatArray,
    F: FloatArray | float,
    al: FloatArray,
    c2: FloatArray,
    w2: FloatArray,
    d: FloatArray,
    pm1: int,
    dr: FloatArray | None = None,
) -> FloatArray:
    """η̈ of the planar equation: (F − (C²η̇² + ω²(1 + αη^(2p−2))) η) / (1 + C²η²) − 2ωγ η̇ (d = 2ωγ),

    and with the drag ``dr`` = δ_s also − δ_s |η̇| √(1 + C²η²) η̇ (skipped where every δ_s is 0).
    """
    ee2 = eta * eta
    sig = 1.0 + al * (ee2 if pm1 == 1 else ee2**pm1)
    k = c2 * vel * vel + w2 * sig
    acc = (F - k * eta) / (1.0 + c2 * ee2) - d * vel
    if dr is not None and np.any(dr):
        acc = acc - dr * np.abs(vel) * np.sqrt(1.0 + c2 * ee2) * vel
    return acc


@dataclass(frozen=True, eq=False)
class Runs:
    """K planar runs on the step grid: η, η̇, η̈ of shape (n + 1, K); ``diverged`` (K,) where |η| reached 1.

    ``drag`` (K,) is δ_s of each run (None: drag-free).
    """

    t: FloatArray
    eta: FloatArray
    eta_dot: FloatArray
    eta_ddot: FloatArray
    diverged: np.ndarray
    alpha: FloatArray
    C: FloatArray
    gamma: FloatArray
    omega: FloatArray
    order: int
    drag: FloatArray | None = None

    def subset(self, cols: np.ndarray) -> Runs:
        """The runs of columns ``cols``."""
        return Runs(
            self.t,
            self.eta[:, cols],
            self.eta_dot[:, cols],
            self.eta_ddot[:, cols],
            self.diverged[cols],
            self.alpha[cols],
            self.C[cols],
            self.gamma[cols],
            self.omega[cols],
            self.order,
            None if self.drag is None else self.drag[cols],
        )


class PlanarBatch:
    """The planar equation under one tank acceleration, for many parameter sets at once.

    Parameters
    ----------
    acceleration : callable
        ÿ_T(t), m/s², vectorized over an array of engine times (0 at the start, from rest).
    radius : float
        a, m.
    duration : float
        s, the span integrated.
    omega_max : float
        The fastest ω_s that will be asked for, rad/s (it sets the step).
    steps_per_period : int
        Steps per period 2π/omega_max (default 32).
    """

    def __init__(
        self,
        acceleration: Callable[[FloatArray], FloatArray],
        radius: float,
        duration: float,
        omega_max: float,
        *,
        steps_per_period: int = 32,
    ) -> None:
        n = max(1, math.ceil(duration * omega_max * steps_per_period / (2.0 * math.pi)))
        self.h = duration / n
        self.n = n
        self.duration = duration
        self.radius = radius
        self.omega_max = omega_max
        self.acceleration = acceleration
        self.t: FloatArray = np.arange(n + 1, dtype=np.float64) * self.h
        stage_t = self.t[:-1, None] + _C[None, :] * self.h
        self.F_stage: FloatArray = -np.asarray(acceleration(stage_t), dtype=np.float64) / radius  # (n, 12)
        self.F_grid: FloatArray = -np.asarray(acceleration(self.t), dtype=np.float64) / radius  # (n + 1,)

    def run(
        self,
        alpha: FloatArray,
        C: FloatArray,
        gamma: FloatArray,
        omega: FloatArray,
        order: int = 2,
        *,
        drag: FloatArray | float = 0.0,
        F_stage: FloatArray | None = None,
        F_grid: FloatArray | None = None,
        compiled: bool = True,
    ) -> Runs:
        """Integrate from rest for each parameter set (arrays of one length K, or scalars).

        ``drag``: δ_s of each run (default 0, the drag-free equation).

        ``F_stage`` (n, 12, K) and ``F_grid`` (n + 1, K) replace the forcing per run
        (the displacement bootstrap drives each run by its own acceleration).
        ``compiled``: use the C kernel (:mod:`~sloshsim.calibrate._compiled`) where it
        is available; False, or where it is not, the numpy loop (same arithmetic).
        """
        al, c, g, w, dr = np.broadcast_arrays(
            *(np.atleast_1d(np.asarray(x, dtype=float)) for x in (alpha, C, gamma, omega, drag))
        )
        K = al.shape[0]
        c2 = c * c
        w2 = w * w
        d = 2.0 * w * g
        pm1 = int(order) - 1
        drag_or_none = dr if np.any(dr) else None
        Fs = self.F_stage if F_stage is None else F_stage
        Fg = self.F_grid if F_grid is None else F_grid
        h = self.h
        n = self.n
        eta = np.zeros((n + 1, K))
        vel = np.zeros((n + 1, K))
        if compiled:
            from ._compiled import kernel

            fn = kernel()
            if fn is not None:
                self._run_compiled(fn, (al, c, g, w, dr), int(order), Fs, eta, vel)
                return self._runs(eta, vel, Fg, al, c, g, w, int(order), dr)
        ke = np.zeros((_S, K))
        kv = np.zeros((_S, K))
        e = np.zeros(K)
        v = np.zeros(K)
        A = _A
        B = _B
        with np.errstate(over="ignore", invalid="ignore"):
            for i in range(n):
                Fi = Fs[i]
                for s in range(_S):
                    if s == 0:
                        es, vs = e, v
                    else:
                        row = A[s, :s]
                        es = e + h * (row @ ke[:s])
                        vs = v + h * (row @ kv[:s])
                    ke[s] = vs
                    kv[s] = _acceleration(es, vs, Fi[s], al, c2, w2, d, pm1, drag_or_none)
                e = e + h * (B @ ke)
                v = v + h * (B @ kv)
                eta[i + 1] = e
                vel[i + 1] = v
        return self._runs(eta, vel, Fg, al, c, g, w, int(order), dr)

    def _runs(
        self,
        eta: FloatArray,
        vel: FloatArray,
        Fg: FloatArray,
        al: FloatArray,
        c: FloatArray,
        g: FloatArray,
        w: FloatArray,
        order: int,
        dr: FloatArray,
    ) -> Runs:
        """The runs with η̈ on the grid from the equation and the ones that reached the wall marked."""
        F = Fg if Fg.ndim == 2 else Fg[:, None]
        with np.errstate(over="ignore", invalid="ignore"):
            ddot = _acceleration(eta, vel, F, al, c * c, w * w, 2.0 * w * g, order - 1, dr)
        bad = ~np.isfinite(eta) | (np.abs(eta) >= 1.0)
        return Runs(self.t, eta, vel, ddot, np.any(bad, axis=0), al, c, g, w, order, dr)

    def _run_compiled(
        self, fn: object, params: tuple[FloatArray, ...], order: int, Fs: FloatArray, eta: FloatArray, vel: FloatArray
    ) -> None:
        """Fill ``eta`` and ``vel`` (n + 1, K) by the C kernel."""
        import ctypes

        K = eta.shape[1]
        per_run = Fs.ndim == 3
        Fs = np.ascontiguousarray(Fs, dtype=float)
        args = [np.ascontiguousarray(x, dtype=float) for x in params]
        dp = ctypes.POINTER(ctypes.c_double)

        def ptr(x: FloatArray) -> object:
            return x.ctypes.data_as(dp)

        fn(  # type: ignore[operator]
            self.n,
            K,
            self.h,
            ptr(_A_C),
            ptr(_B),
            ptr(Fs),
            int(per_run),
            *(ptr(x) for x in args),
            order,
            ptr(eta),
            ptr(vel),
        )

    def sample(
        self, runs: Runs, tau: FloatArray, *, F_tau: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """η, η̇ and η̈ at engine times ``tau`` (m,) for every run: shapes (m, K).

        The quintic Hermite interpolant of (η, η̇, η̈) between grid points; η̈ itself
        from the equation at the interpolated state.  Times outside [0, duration]
        give zeros (before the start the liquid is at rest; after the end the run says nothing).
        """
        tau = np.asarray(tau, dtype=float)
        h = self.h
        x = np.clip(tau, 0.0, self.duration) / h
        j = np.minimum(np.floor(x).astype(int), self.n - 1)
        u = (x - j)[:, None]
        y0, y1 = runs.eta[j], runs.eta[j + 1]
        d0, d1 = runs.eta_dot[j] * h, runs.eta_dot[j + 1] * h
        a0, a1 = runs.eta_ddot[j] * h * h, runs.eta_ddot[j + 1] * h * h
        u2 = u * u
        u3 = u2 * u
        # quintic Hermite basis and its derivative in u
        h0 = 1 - 10 * u3 + 15 * u2 * u2 - 6 * u3 * u2
        h1 = u - 6 * u3 + 8 * u2 * u2 - 3 * u3 * u2
        h2 = 0.5 * u2 - 1.5 * u3 + 1.5 * u2 * u2 - 0.5 * u3 * u2
        h3 = 0.5 * u3 - u2 * u2 + 0.5 * u3 * u2
        h4 = -4 * u3 + 7 * u2 * u2 - 3 * u3 * u2
        h5 = 10 * u3 - 15 * u2 * u2 + 6 * u3 * u2
        eta = h0 * y0 + h1 * d0 + h2 * a0 + h3 * a1 + h4 * d1 + h5 * y1
        dh0 = -30 * u2 + 60 * u3 - 30 * u2 * u2
        dh1 = 1 - 18 * u2 + 32 * u3 - 15 * u2 * u2
        dh2 = u - 4.5 * u2 + 6 * u3 - 2.5 * u2 * u2
        dh3 = 1.5 * u2 - 4 * u3 + 2.5 * u2 * u2
        dh4 = -12 * u2 + 28 * u3 - 15 * u2 * u2
        dh5 = 30 * u2 - 60 * u3 + 30 * u2 * u2
        vel = (dh0 * y0 + dh1 * d0 + dh2 * a0 + dh3 * a1 + dh4 * d1 + dh5 * y1) / h
        outside = (tau < 0.0) | (tau > self.duration)
        if F_tau is None:
            F = -np.asarray(self.acceleration(np.clip(tau, 0.0, self.duration)), dtype=float)[:, None] / self.radius
        else:  # each run's own forcing at tau, (m, K)
            F = np.asarray(F_tau, dtype=float)
        acc = _acceleration(
            eta,
            vel,
            F,
            runs.alpha,
            runs.C * runs.C,
            runs.omega**2,
            2.0 * runs.omega * runs.gamma,
            runs.order - 1,
            runs.drag,
        )
        if np.any(outside):  # the model says nothing there: zero, as the fits compare it
            eta[outside] = 0.0
            vel[outside] = 0.0
            acc[outside] = 0.0
        return eta, vel, acc
