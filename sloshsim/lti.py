"""Linear models of the liquid for control design: state space, frequency response (docs/control.md).

The total liquid system (:class:`~sloshsim.LiquidModel`) linearized about rest,
in the excitation plane (the out-of-plane motions ζ_n are neither driven by
lateral or pitching motion nor seen in F_y or M: left out).  With
ℓ_i = H_i − z_P the heights above the pivot::

    ẍ_n + 2γ_nω_n ẋ_n + ω_n² x_n = −(ÿ + ℓ_n φ̈ − g φ),                 n = 1 … N,
    I_s ψ̈ + c_s ψ̇ = −I_s φ̈                          (the sphere, if I_s, c_s > 0),
    F_y = −m ÿ − (Σ m_i ℓ_i) φ̈ − Σ m_n ẍ_n + m g φ,
    M   = −(Σ m_i ℓ_i) ÿ − (I0 + Σ m_i ℓ_i²) φ̈ − Σ m_n ℓ_n ẍ_n
          + g (Σ m_i ℓ_i) φ + g Σ m_n x_n + c_s ψ̇,

(i over m0 and the modes; for linear-theory parameters Σ m_i ℓ_i = −m z_P),
F_y the liquid's lateral force on the tank and M its pitch moment about the
pivot, tank frame, as :class:`~sloshsim.Trajectory` reports them.

**Inputs.** The force goes as −m ÿ at any frequency: as a function of the
displacement it is improper (∝ s²), which no state-space model is.  So the
state-space inputs are the tank's accelerations: ``"lateral"`` is ÿ (m/s²),
``"pitch"`` is φ̈ (rad/s²), and the pitch angle itself, which gravity needs, is
carried by two augmented states (φ, φ̇), a double integrator of φ̈.  The
accelerations' direct effect (the added mass and inertia) is the feedthrough D.
Per unit displacement (m, or rad) the response is H(iΩ) · (iΩ)²:
:func:`frequency_response` gives it so.  States: x_n (m), ẋ_n (m/s) per mode,
then ψ̇ (rad/s) of the sphere if it is coupled, then φ, φ̇ if pitch is an input.

**Poles.** An undamped mode (γ_n = 0, or ``damping=False``) driven exactly at
its ω_n responds without bound: :func:`frequency_response` returns
``complex(inf, nan)`` there (infinite magnitude, undefined phase) and every
other frequency of the same call as usual.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, TypeVar, get_args, overload

import numpy as np
import numpy.typing as npt

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .liquid import LiquidModel
from .model import BauerModel
from .motion import MAX_PIVOT
from .system import System
from .tank import RealArray

if TYPE_CHECKING:
    import control
    from matplotlib.figure import Figure
    from scipy import signal

__all__ = ["LinearLiquid", "linearize", "frequency_response", "bode_data", "bode_figure", "INPUTS", "OUTPUTS"]

#: One of :data:`INPUTS`: the tank's lateral or pitch acceleration.
Input: TypeAlias = Literal["lateral", "pitch"]
#: One of :data:`OUTPUTS`: the liquid's lateral force or pitch moment.
Output: TypeAlias = Literal["force", "moment"]

INPUTS: tuple[Input, ...] = get_args(Input)
OUTPUTS: tuple[Output, ...] = get_args(Output)

_S = TypeVar("_S", bound=str)


@dataclass(frozen=True)
class LinearLiquid:
    """The state-space matrices of the linearized liquid, with names.

    Attributes
    ----------
    A, B, C, D : arrays (nx×nx, nx×nu, ny×nx, ny×nu)
    states, inputs, outputs : tuples of names (with units)
    model : the LiquidModel linearized; pivot : z_P, m.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    model: LiquidModel
    pivot: float

    def poles(self) -> npt.NDArray[np.inexact[Any]]:
        """Eigenvalues of A (the augmented double integrator's zeros included)."""
        return np.linalg.eigvals(self.A)

    def scipy(self) -> signal.StateSpace:
        """As :class:`scipy.signal.StateSpace`."""
        from scipy import signal

        return signal.StateSpace(self.A, self.B, self.C, self.D)

    def control(self) -> control.StateSpace:
        """As a python-control ``StateSpace`` with named inputs, outputs and states (optional dependency)."""
        try:
            import control
        except ImportError as exc:
            raise ValueError("format 'control' needs python-control (pip install control)") from exc
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            states=list(self.states),
            name="liquid",
        )

    def evaluate(self, s: ArrayLike) -> npt.NDArray[np.complex128]:
        """The transfer matrix H(s) = C (sI − A)⁻¹ B + D at complex frequencies.

        Parameters
        ----------
        s : complex or (k,) array of them

        Returns
        -------
        (k, ny, nu) complex array
            ``complex(inf, nan)`` (infinite magnitude, undefined phase) in the
            entries that have a pole at ``s`` (Notes); every other entry, and
            every other ``s``, is finite.

        Notes
        -----
        A pole at ``s`` is a zero, in floating point, of a mode's characteristic
        polynomial s² + 2γ_nω_n s + ω_n² (the determinant of its 2×2 block of
        ``A``; on the imaginary axis only for an undamped mode, γ_n = 0 or
        ``damping=False``, at s = ±iω_n), of the sphere's s + c_s/I_s, or
        s = 0 where the pitch angle is a state (the double integrator of φ̈:
        its column is infinite there).  An entry whose input does not drive
        the mode or whose output does not see it (a zero residue) keeps its
        finite limit.  A frequency a hair away from the pole is evaluated as
        usual: the response grows as 1/|s − s_pole|.  ``complex(inf, nan)``
        is python-control's value at a pole too (without its warning here).
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        n = self.A.shape[0]
        out = np.empty((len(s), self.C.shape[0], self.B.shape[1]), complex)
        if not n:
            out[:] = self.D
            return out
        sinks = self._sinks()
        phi = [i for i, name in enumerate(self.states) if name in ("phi", "phidot")]
        eye = np.eye(n)
        for k, sk in enumerate(s):
            M = sk * eye - self.A
            hit = [b for b in sinks if _det(M[np.ix_(b, b)]) == 0]
            if hit or (phi and sk == 0):
                out[k] = self._at_pole(M, hit, phi if sk == 0 else [])
            else:
                out[k] = self.C @ np.linalg.solve(M, self.B) + self.D
        return out

    def _sinks(self) -> list[list[int]]:
        """The blocks of states that feed nothing but the outputs: each mode's (x_n, ẋ_n), the sphere's ψ̇."""
        idx = {name: i for i, name in enumerate(self.states)}
        blocks = [[idx["x" + name[4:]], i] for name, i in idx.items() if name.startswith("xdot")]
        if "psidot" in idx:
            blocks.append([idx["psidot"]])
        n = self.A.shape[0]
        return [b for b in blocks if not np.any(self.A[np.setdiff1d(np.arange(n), b)][:, b])]

    def _at_pole(
        self, M: npt.NDArray[np.complex128], hit: list[list[int]], phi: list[int]
    ) -> npt.NDArray[np.complex128]:
        """H at an s where the sink blocks ``hit`` (and the pitch states ``phi``, at s = 0) are singular.

        The rest of the system does not see those blocks: it is solved without
        them, and each singular block adds N(s)/d(s), its numerator N = C_b adj(M_b) Q
        (Q its input, from B and the other states) over its determinant d.  Where
        N(s) ≠ 0 the entry is infinite; where N(s) = 0 it is N′(s)/d′(s).
        """
        gone = {i for b in hit for i in b} | set(phi)
        keep = [i for i in range(M.shape[0]) if i not in gone]
        Mk = M[np.ix_(keep, keep)]
        Xk = np.linalg.solve(Mk, self.B[keep])  # the pitch states, if left out, are 0 in the columns kept
        dXk = -np.linalg.solve(Mk, Xk)  # d/ds of (sI − A)⁻¹ B
        H = (self.C[:, keep] @ Xk + self.D).astype(complex)
        pole = np.zeros(H.shape, bool)
        if phi:
            pole[:, np.any(self.B[phi] != 0, axis=0)] = True  # φ = φ̈/s²
        for b in hit:
            Q = self.B[b] - M[np.ix_(b, keep)] @ Xk
            dQ = -M[np.ix_(b, keep)] @ dXk
            Cb = self.C[:, b]
            if len(b) == 2:
                adj = np.array([[M[b[1], b[1]], -M[b[0], b[1]]], [-M[b[1], b[0]], M[b[0], b[0]]]])
                dN = Cb @ Q + Cb @ adj @ dQ  # adj′ = I
                dd = M[b[0], b[0]] + M[b[1], b[1]]
            else:
                adj = np.ones((1, 1), complex)
                dN = Cb @ dQ
                dd = 1.0
            N = Cb @ adj @ Q
            pole |= N != 0
            if dd == 0:  # a double root (critical damping at s = −ω_n): N′ ≠ 0 is a pole too
                pole |= dN != 0
                seen = np.any(Cb != 0, axis=1)[:, None]  # an output that does not see the block keeps H
                H[seen & (N == 0) & (dN == 0)] = complex(np.nan, np.nan)  # would need N″/d″: not evaluated
            else:
                H += dN / dd
        H[pole] = complex(np.inf, np.nan)
        return H


def _det(m: npt.NDArray[np.complex128]) -> complex:
    """Determinant of a 1×1 or 2×2 block, as its characteristic polynomial is written (exact zeros stay zero)."""
    return complex(m[0, 0] if m.shape[0] == 1 else m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])


def _liquid(model: LiquidModel | BauerModel) -> LiquidModel:
    if not isinstance(model, System):
        raise ValueError(f"liquid_model must be a LiquidModel or a BauerModel (got {type(model).__name__})")
    return model.as_liquid()


def _names(kind: str, given: _S | Iterable[_S], allowed: Sequence[str]) -> tuple[_S, ...]:
    if isinstance(given, str):
        given = (given,)
    if not isinstance(given, Iterable):
        raise ValueError(f"{kind} must be one of {', '.join(allowed)} or a sequence of them (got {given!r})")
    given = tuple(given)
    if not given:
        raise ValueError(f"{kind} must name at least one of {', '.join(allowed)} (got none)")
    for g in given:
        v.choice(kind[:-1] if kind.endswith("s") else kind, g, allowed)
    if len(set(given)) != len(given):
        raise ValueError(f"{kind} must not repeat a name (got {given})")
    return given


@overload
def linearize(
    liquid_model: LiquidModel | BauerModel,
    *,
    inputs: Input | Sequence[Input] = ...,
    outputs: Output | Sequence[Output] = ...,
    damping: bool = ...,
    pivot: float = ...,
    format: Literal["scipy"] = ...,
) -> signal.StateSpace: ...
@overload
def linearize(
    liquid_model: LiquidModel | BauerModel,
    *,
    inputs: Input | Sequence[Input] = ...,
    outputs: Output | Sequence[Output] = ...,
    damping: bool = ...,
    pivot: float = ...,
    format: Literal["control"],
) -> control.StateSpace: ...
@overload
def linearize(
    liquid_model: LiquidModel | BauerModel,
    *,
    inputs: Input | Sequence[Input] = ...,
    outputs: Output | Sequence[Output] = ...,
    damping: bool = ...,
    pivot: float = ...,
    format: Literal["matrices"],
) -> LinearLiquid: ...
def linearize(
    liquid_model: LiquidModel | BauerModel,
    *,
    inputs: Input | Sequence[Input] = INPUTS,
    outputs: Output | Sequence[Output] = OUTPUTS,
    damping: bool = True,
    pivot: float = 0.0,
    format: Literal["scipy", "control", "matrices"] = "scipy",
) -> signal.StateSpace | control.StateSpace | LinearLiquid:
    """The total liquid system linearized about rest (module docstring).

    Parameters
    ----------
    liquid_model : LiquidModel (or a BauerModel: one mode, no rigid mass)
    inputs : sequence of {"lateral", "pitch"}
        The tank's lateral acceleration ÿ (m/s²) and/or pitch acceleration φ̈ (rad/s²).
    outputs : sequence of {"force", "moment"}
        The liquid's lateral force on the tank F_y (N) and/or its pitch moment about
        the pivot M (N m), tank frame.
    damping : bool
        Keep the modes' damping γ_n and the sphere's c_s (False: undamped).
    pivot : float
        Height of the pitch axis above the quiescent c.g., m.
    format : {"scipy", "control", "matrices"}
        A :class:`scipy.signal.StateSpace`, a python-control ``StateSpace`` with
        named signals, or the :class:`LinearLiquid` itself.

    Returns
    -------
    scipy.signal.StateSpace, control.StateSpace or LinearLiquid
    """
    liq = _liquid(liquid_model)
    inputs = _names("inputs", inputs, INPUTS)
    outputs = _names("outputs", outputs, OUTPUTS)
    zp = v.in_range("pivot", pivot, -MAX_PIVOT, MAX_PIVOT)
    damping = v.boolean("damping", damping)
    v.choice("format", format, ("scipy", "control", "matrices"))
    g = liq.gravity
    N = liq.n_modes
    m_n = liq.slosh_masses
    w = liq.frequencies
    gam = np.array([mo.gamma for mo in liq.modes]) if damping else np.zeros(N)
    ell = liq.heights - zp
    ell0 = liq.rigid_height - zp
    mass = liq.mass
    S1 = liq.rigid_mass * ell0 + float(np.sum(m_n * ell))  # Σ m_i ℓ_i
    S2 = liq.rigid_inertia + liq.rigid_mass * ell0**2 + float(np.sum(m_n * ell**2))
    sphere = damping and liq.sphere_inertia > 0.0 and liq.sphere_damping > 0.0
    cs = liq.sphere_damping if sphere else 0.0
    pitch = "pitch" in inputs
    states = [f"{q}{n + 1}" for n in range(N) for q in ("x", "xdot")]
    if sphere:
        states.append("psidot")
    if pitch:
        states += ["phi", "phidot"]
    nx = len(states)
    idx = {s: i for i, s in enumerate(states)}
    A = np.zeros((nx, nx))
    # Columns of the accelerations (ÿ, φ̈) in the state equations and outputs; φ is a state.
    Bacc = np.zeros((nx, 2))
    for n in range(N):
        i, j = idx[f"x{n + 1}"], idx[f"xdot{n + 1}"]
        A[i, j] = 1.0
        A[j, i] = -(w[n] ** 2)
        A[j, j] = -2.0 * gam[n] * w[n]
        Bacc[j] = (-1.0, -ell[n])
        if pitch:
            A[j, idx["phi"]] = g
    if sphere:
        k = idx["psidot"]
        A[k, k] = -cs / liq.sphere_inertia
        Bacc[k] = (0.0, -1.0)
    if pitch:
        A[idx["phi"], idx["phidot"]] = 1.0
        Bacc[idx["phidot"]] = (0.0, 1.0)
    # Outputs: F and M in terms of states and accelerations (ẍ_n substituted from its equation).
    rows_C, rows_D = [], []
    for out in outputs:
        c = np.zeros(nx)
        dd = np.zeros(2)
        if out == "force":
            weights = m_n  # −Σ m_n ẍ_n
            dd[:] = (-mass, -S1)
            if pitch:
                c[idx["phi"]] += mass * g
        else:
            weights = m_n * ell  # −Σ m_n ℓ_n ẍ_n
            dd[:] = (-S1, -S2)
            for n in range(N):
                c[idx[f"x{n + 1}"]] += g * m_n[n]
            if pitch:
                c[idx["phi"]] += g * S1  # the weight's moment: −m g z_P φ for linear theory
            if sphere:
                c[idx["psidot"]] += cs
        for n in range(N):
            j = idx[f"xdot{n + 1}"]
            c -= weights[n] * A[j]  # ẍ_n = A[j] · x + Bacc[j] · (ÿ, φ̈)
            dd -= weights[n] * Bacc[j]
        rows_C.append(c)
        rows_D.append(dd)
    cols = [0 if i == "lateral" else 1 for i in inputs]
    lin = LinearLiquid(
        A=A,
        B=Bacc[:, cols],
        C=np.array(rows_C),
        D=np.array(rows_D)[:, cols],
        states=tuple(states),
        inputs=tuple("ydd" if i == "lateral" else "phidd" for i in inputs),
        outputs=tuple("F_y" if o == "force" else "M_z" for o in outputs),
        model=liq,
        pivot=zp,
    )
    if format == "matrices":
        return lin
    return lin.scipy() if format == "scipy" else lin.control()


@overload
def frequency_response(
    liquid_model: LiquidModel | BauerModel,
    omega: float,
    *,
    motion: Input = ...,
    output: Output = ...,
    damping: bool = ...,
    pivot: float = ...,
) -> complex: ...
@overload
def frequency_response(
    liquid_model: LiquidModel | BauerModel,
    omega: RealArray,
    *,
    motion: Input = ...,
    output: Output = ...,
    damping: bool = ...,
    pivot: float = ...,
) -> npt.NDArray[np.complex128]: ...
def frequency_response(
    liquid_model: LiquidModel | BauerModel,
    omega: float | RealArray,
    *,
    motion: Input = "lateral",
    output: Output = "force",
    damping: bool = True,
    pivot: float = 0.0,
) -> complex | npt.NDArray[np.complex128]:
    """Complex response per unit displacement amplitude at the angular frequencies ``omega``.

    For y = Re(Y e^{iΩt}) (``motion="lateral"``, per m) or φ = Re(Φ e^{iΩt})
    (``"pitch"``, per rad), the liquid's F_y (N) or M (N m) is Re(H Y e^{iΩt}):
    H(Ω) = G(iΩ) · (iΩ)², G the state-space model of :func:`linearize`.

    Parameters
    ----------
    liquid_model : LiquidModel or BauerModel
    omega : float or (k,) array
        Ω, rad/s (> 0).
    motion : {"lateral", "pitch"}
    output : {"force", "moment"}
    damping, pivot : as :func:`linearize`.

    Returns
    -------
    complex or (k,) complex array
        H(Ω) (a complex number for a scalar ``omega``); ``complex(inf, nan)``
        at an Ω that is an undamped mode's natural frequency ω_n (Notes).

    Notes
    -----
    An undamped mode (γ_n = 0, or ``damping=False``) has its poles on the
    imaginary axis, ±iω_n: driven exactly at Ω = ω_n (Ω² = ω_n² in floating
    point, e.g. ``omega=tank.omega(n)``) its steady response is infinite.  That
    entry is returned as ``complex(inf, nan)``, infinite magnitude
    (``abs`` is ``inf``) with an undefined phase (``np.angle`` is ``nan``:
    the phase jumps by 180° across the resonance), without an exception or a
    warning, so that a sweep which hits a pole keeps its other frequencies
    (finite unless they too are a pole).  A hair away the response is the
    usual one, growing as 1/|Ω − ω_n|.  It stays finite at ω_n where the
    mode is not driven or not seen (a zero residue).  For a finite peak give
    the modes a damping ratio γ_n > 0.  See :meth:`LinearLiquid.evaluate`.
    """
    scalar = np.ndim(omega) == 0
    Om = v.positive_array("omega", omega)
    v.choice("motion", motion, INPUTS)
    v.choice("output", output, OUTPUTS)
    lin = linearize(liquid_model, inputs=(motion,), outputs=(output,), damping=damping, pivot=pivot, format="matrices")
    G = lin.evaluate(1j * Om)[:, 0, 0]
    pole = np.isinf(G)
    # Per unit displacement, G (iΩ)²; complex(inf, nan) × (iΩ)² would be nan + nan j: keep the pole's value.
    H = np.where(pole, complex(np.inf, np.nan), np.where(pole, 0.0, G) * (1j * Om) ** 2)
    return complex(H[0]) if scalar else H


def bode_data(
    liquid_model: LiquidModel | BauerModel,
    frequency_hz: ArrayLike,
    *,
    motion: Input = "lateral",
    damping: bool = True,
    pivot: float = 0.0,
) -> dict[str, Any]:
    """Force and moment per unit ``motion`` amplitude at ``frequency_hz`` (Hz): magnitude, phase, modes.

    Parameters
    ----------
    liquid_model : LiquidModel or BauerModel
    frequency_hz : float or (k,) array
        Frequencies, Hz (> 0).
    motion : {"lateral", "pitch"}
    damping, pivot : as :func:`linearize`.

    Returns
    -------
    dict
        Lists of floats: ``frequency_hz``, ``force`` and ``moment`` each with
        ``magnitude`` (N or N m per m or rad), ``phase_deg`` (the response's
        phase relative to the motion, in (−180, 180]), ``real``, ``imag``;
        ``modes_hz`` the slosh frequencies; the units.

    Notes
    -----
    At a frequency that is exactly an undamped mode's (see
    :func:`frequency_response`) the response is infinite: ``magnitude`` is
    ``inf`` and ``phase_deg``, ``real`` and ``imag`` are ``nan`` (the sign is
    undefined); the other frequencies are as usual.  Strict JSON has neither:
    ``sloshsim.config.jsonable`` (which the ``sloshsim bode`` command
    writes through) makes them ``null``; ``json.dumps(..., allow_nan=False)``
    of the dict itself would refuse them.
    """
    liq = _liquid(liquid_model)
    f = v.positive_array("frequency_hz", frequency_hz)
    Om = 2.0 * np.pi * f
    out: dict[str, Any] = {
        "frequency_hz": f.tolist(),
        "motion": motion,
        "pivot_m": float(pivot),
        "modes_hz": (liq.frequencies / (2.0 * np.pi)).tolist(),
        "units": {
            "force": "N/m" if motion == "lateral" else "N/rad",
            "moment": "N m/m" if motion == "lateral" else "N m/rad",
        },
    }
    for output in OUTPUTS:
        H = frequency_response(liq, Om, motion=motion, output=output, damping=damping, pivot=pivot)
        pole = np.isinf(H)
        out[output] = {
            "magnitude": np.abs(H).tolist(),
            "phase_deg": np.degrees(np.angle(H)).tolist(),
            "real": np.where(pole, np.nan, H.real).tolist(),
            "imag": np.where(pole, np.nan, H.imag).tolist(),
        }
    return out


def bode_figure(
    data: Mapping[str, Any], path: str | os.PathLike[str] | None = None, *, title: str | None = None
) -> Figure:
    """Bode plot (magnitude and phase of force and moment) of :func:`bode_data`'s result; the matplotlib Figure.

    ``path``: also write it there (PNG).  Drawn by :func:`sloshsim.figures.bode_figure`.
    """
    from . import figures

    return figures.bode_figure(data, path, title=title)
