"""Any axisymmetric tank: the linear slosh parameters from the sloshing eigenproblem.

:class:`AxisymmetricTank` is a tank of revolution — a sphere, a cylinder with
elliptical domes, a cone, or any wall given as radius versus height — partly
filled with liquid.  It is a :class:`sloshsim.Tank`, as
:class:`sloshsim.CylindricalTank` is, so :meth:`sloshsim.BauerModel.from_tank`
takes either kind.  Where the cylinder has closed forms, this tank solves, by
quadratic finite elements on the liquid's meridian section, the two linear
potential-flow problems of azimuthal wavenumber 1 (the fields a lateral or
pitching motion excites):

* the sloshing modes F_n(r, z) cos θ: harmonic, ∂F_n/∂n = 0 on the wetted wall,
  ∂F_n/∂z = κ_n F_n on the free surface; ω_n² = g κ_n;
* the Stokes–Zhukovsky pitch potential Ψ(r, z) cos θ with the free surface held
  flat: ∂Ψ/∂n = z n_r − r n_z on the wall, ∂Ψ/∂z = −r on the lid (z from the
  liquid's centre of gravity).

From them (derivation and the checks in docs/axisymmetric.md), with
N_n = ∫ F_n² r dr, b_n = ∫ F_n r² dr / N_n and c_n = ∫ Ψ F_n r dr / N_n over the
free surface 0 ≤ r ≤ a:

    m_n = ρπ N_n κ_n b_n²,   H_n = c_n / b_n,   C_n = a κ_n,
    I_lid = ρπ ∫∫ (Ψ_r² + Ψ_z² + Ψ²/r²) r dr dz,

and m0, H0, I0, I_s and the wave conversions follow as for any
:class:`sloshsim.Tank`, from the per-mode numbers and K_n = 1 / (κ_n b_n F_n(a)).
One solve per tank serves every parameter (it is cached on the frozen
instance); :func:`fill_sweep` gives the set as the fill level drops.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass, fields, is_dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, TypedDict, Unpack

import numpy as np
import numpy.typing as npt

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .tank import ModeArray, RealArray, Tank

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ._axisym_fem import Solution

__all__ = ["AxisymmetricTank", "FillSweep", "fill_sweep", "DEFAULT_RESOLUTION", "MAX_RESOLUTION", "MAX_MODES"]

#: Elements across the free-surface radius (and down the first radius of wall).
#: 32 gives the cylinder's closed forms to better than 3e-5 (modes 1-3, docs).
DEFAULT_RESOLUTION = 32

#: The finest resolution a tank takes: 64 times the elements of the default, a solve of
#: seconds (the elements grow as its square; far beyond, the mesh alone needs gigabytes).
MAX_RESOLUTION = 256

#: Modes a tank gives (n = 1 … MAX_MODES); the higher ones are the less accurate.
MAX_MODES = 10

# Gauss–Legendre nodes for the volume integrals of the wall (per sub-interval).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(48)

#: A wall given as radius (m) versus height (m): (height, radius) pairs from the bottom up, or a
#: callable ``radius(height)``, vectorized (called with an array) or not (called with a float).
Profile: TypeAlias = (
    Sequence[Sequence[float]]
    | npt.NDArray[np.floating[Any]]
    | Callable[[FloatArray], ArrayLike]
    | Callable[[float], float]
)


class TankOptions(TypedDict, total=False):
    """The keyword arguments of the shape constructors (:meth:`AxisymmetricTank.sphere`, ...)."""

    density: float
    gravity: float
    resolution: int


# -- the wall ------------------------------------------------------------------------


@dataclass(frozen=True)
class _Shape:
    """A wall known in closed form (the constructors'); callable as radius(height)."""

    kind: str
    params: tuple[tuple[str, float], ...]  # ((name, value), ...)

    def __repr__(self) -> str:
        return f"{self.kind}({', '.join(f'{k}={val:g}' for k, val in self.params)})"

    def __call__(self, z: ArrayLike) -> FloatArray:
        z = np.asarray(z, dtype=float)
        p = dict(self.params)
        if self.kind == "sphere":
            R = p["radius"]
            return np.sqrt(np.clip(z * (2.0 * R - z), 0.0, None))
        if self.kind == "capsule":
            R, L = p["radius"], p["cylinder_length"]
            d = p["dome_ratio"] * R
            below = np.clip((d - z) / d, 0.0, 1.0)
            above = np.clip((z - d - L) / d, 0.0, 1.0)
            return R * np.sqrt(np.clip(1.0 - np.maximum(below, above) ** 2, 0.0, None))
        R, t = p["radius"], math.tan(math.radians(p["half_angle_deg"]))  # cone
        return np.clip(z * t if p["apex_down"] else R - z * t, 0.0, None)

    @property
    def top(self) -> float:
        p = dict(self.params)
        if self.kind == "sphere":
            return 2.0 * p["radius"]
        if self.kind == "capsule":
            return 2.0 * p["dome_ratio"] * p["radius"] + p["cylinder_length"]
        return p["radius"] / math.tan(math.radians(p["half_angle_deg"]))

    @property
    def breaks(self) -> tuple[float, ...]:
        p = dict(self.params)
        if self.kind == "capsule":
            d = p["dome_ratio"] * p["radius"]
            return (d, d + p["cylinder_length"]) if p["cylinder_length"] > 0 else (d,)
        return ()


class _Wall:
    """The validated wall: radius(z) vectorized, the tank's top (None: unknown) and corners."""

    def __init__(self, profile: Profile) -> None:
        self.top: float | None = None
        self.breaks: tuple[float, ...] = ()
        self.fn: Callable[[ArrayLike], FloatArray]
        if isinstance(profile, _Shape):
            self.fn, self.top, self.breaks = profile, profile.top, profile.breaks
        elif callable(profile):
            self.fn = _vectorized(profile)
        else:
            z, r = _pairs(profile)

            def interpolated(h: ArrayLike) -> FloatArray:
                return np.interp(np.asarray(h, dtype=float), z, r)

            self.fn = interpolated
            self.top, self.breaks = float(z[-1]), tuple(float(b) for b in z[1:-1])

    def __call__(self, z: ArrayLike) -> FloatArray:
        """The radius at the heights ``z``; ValueError where it is not finite (a NaN the
        check of the wetted heights stepped over still stops the solve, not its result)."""
        with np.errstate(invalid="ignore"):
            r = self.fn(z)
        ok = np.isfinite(r)
        if not np.all(ok):
            bad = np.broadcast_to(np.asarray(z, dtype=float), np.shape(r))[~ok]
            raise ValueError(
                f"profile radius must be finite at every wetted height (got {float(r[~ok][0])!r} at height "
                f"{float(bad[0]):.9g} m)"
            )
        return r

    def slope_below(self, h: float) -> float:
        """dR/dz just below the height h (one-sided)."""
        below = [b for b in self.breaks if b < h * (1.0 - 1e-9)]
        dz = 1e-6 * (h - (max(below) if below else 0.0))
        r = self(np.array([h - dz, h]))
        return float((r[1] - r[0]) / dz)


def _vectorized(fn: Callable[[Any], Any]) -> Callable[[ArrayLike], FloatArray]:
    # fn is the user's radius(height): vectorized, or (if that fails) called point by point.
    def call(z: ArrayLike) -> FloatArray:
        z = np.asarray(z, dtype=float)
        try:
            out = np.asarray(fn(z), dtype=float)
            if out.shape == z.shape:
                return out
        except Exception:  # a scalar-only callable: evaluate point by point below
            pass
        return np.array([float(fn(float(x))) for x in z.ravel()]).reshape(z.shape)

    return call


def _pairs(profile: object) -> tuple[FloatArray, FloatArray]:
    try:
        arr = np.asarray(profile, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"profile must be a callable radius(height) or a sequence of (height, radius) pairs "
            f"(got {type(profile).__name__})"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2:
        raise ValueError(f"profile must be at least two (height, radius) pairs, shape (k, 2) (got shape {arr.shape})")
    if not np.all(np.isfinite(arr)):
        raise ValueError("profile must hold finite numbers (got a NaN or infinity)")
    z, r = arr[:, 0], arr[:, 1]
    if z[0] != 0.0:
        raise ValueError(f"profile must start at height 0, the tank's bottom (got first height {z[0]:g} m)")
    step = np.flatnonzero(np.diff(z) <= 0.0)
    if step.size:
        k = int(step[0]) + 1
        raise ValueError(
            f"profile is not a function of height: heights must increase from the bottom up, but "
            f"pair {k} has height {z[k]:g} m after {z[k - 1]:g} m"
        )
    neg = np.flatnonzero(r < 0.0)
    if neg.size:
        k = int(neg[0])
        raise ValueError(f"profile radius must be >= 0 (got {r[k]:g} m at height {z[k]:g} m)")
    return z, r


def _check_wetted(wall: _Wall, h: float) -> None:
    """ValueError unless the radius is finite and > 0 over the wetted heights (0, h]."""
    if wall.top is not None and h > wall.top * (1.0 + 1e-12):
        raise ValueError(f"fill_height must be in (0, {wall.top:g}] m, inside the tank (got {h:g} m)")
    zs = np.union1d(h * np.linspace(0.0, 1.0, 401)[1:], [b for b in wall.breaks if 0.0 < b < h])
    try:
        with np.errstate(all="ignore"):  # a NaN outside the callable's domain is reported below
            r = wall.fn(zs)
            r0 = float(wall.fn(np.array([0.0]))[0])
    except Exception as exc:
        raise ValueError(f"profile radius(height) failed on the wetted heights 0 ... {h:g} m: {exc}") from None
    if not np.all(np.isfinite(r)) or not math.isfinite(r0):
        bad = zs[~np.isfinite(r)]
        where = f"{bad[0]:g} m" if bad.size else "0 m"
        raise ValueError(
            f"profile radius must be finite at every wetted height (got a non-finite radius at "
            f"height {where}; fill_height {h:g} m may be outside the tank)"
        )
    if r0 < 0.0:
        raise ValueError(f"profile radius must be >= 0 at the bottom (got {r0:g} m)")
    if np.any(r <= 0.0):
        k = int(np.flatnonzero(r <= 0.0)[0])
        raise ValueError(
            f"profile radius must be > 0 at every wetted height in (0, {h:g}] m (got {r[k]:g} m at height {zs[k]:g} m)"
        )


# -- the tank --------------------------------------------------------------------------


@dataclass(frozen=True)
class AxisymmetricTank(Tank):
    """A tank of revolution partly filled with liquid (SI units).

    Parameters
    ----------
    profile : sequence of (height, radius) pairs, or callable
        The wall, radius (m) versus height above the bottom (m).  Pairs run from
        the bottom (height 0) up with increasing heights and are joined by
        straight lines (a first radius > 0 is a flat bottom, 0 a pointed one);
        a callable ``radius(height)`` (vectorized or not) gives a curved wall
        exactly.  The radius must be > 0 at every wetted height in (0, h].
    fill_height : float
        Quiescent liquid depth h above the bottom, m (> 0, inside the tank).
    density : float, optional
        Liquid density ρ, kg/m³ (> 0; keyword only, as the two below).
    gravity : float, optional
        Longitudinal acceleration g, m/s² (> 0).
    resolution : int, optional
        Quadratic elements across the free-surface radius (4 ... :data:`MAX_RESOLUTION`); the wall's
        rows follow (docs/axisymmetric.md).  The default gives the cylinder's
        closed forms to 3e-5 for modes 1-3.

    Notes
    -----
    Mode-dependent quantities take ``n`` (1-based, <= :data:`MAX_MODES`; an int
    or an integer array) and are vectorized over it, like
    :class:`sloshsim.CylindricalTank`.  :attr:`radius` is the free-surface
    radius a, the length Bauer's model is scaled by.  The first use of a
    parameter solves the finite-element problems (tens of milliseconds); the
    solution is cached.  Use :meth:`sphere`, :meth:`capsule` and :meth:`cone`
    for the usual shapes and :func:`dataclasses.replace` for another fill level.
    """

    profile: Profile
    fill_height: float
    _: KW_ONLY
    density: float = 1000.0
    gravity: float = 9.81
    resolution: int = DEFAULT_RESOLUTION

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "fill_height", v.positive("fill_height", self.fill_height))
        set_(self, "density", v.positive("density", self.density))
        set_(self, "gravity", v.positive("gravity", self.gravity))
        set_(self, "resolution", v.integer_in("resolution", self.resolution, 4, MAX_RESOLUTION))
        if not callable(self.profile):
            z, r = _pairs(self.profile)
            set_(self, "profile", tuple(zip(z.tolist(), r.tolist())))
        _check_wetted(self._wall, self.fill_height)

    @cached_property
    def _wall(self) -> _Wall:
        """The validated wall (made, and checked over the wetted heights, by ``__post_init__``)."""
        return _Wall(self.profile)

    # -- constructors ---------------------------------------------------------------
    @classmethod
    def sphere(cls, radius: float, fill_height: float, **kwargs: Unpack[TankOptions]) -> AxisymmetricTank:
        """A sphere of ``radius`` R (m) filled to ``fill_height`` (m, in (0, 2R)).

        ``kwargs``: ``density``, ``gravity``, ``resolution``.
        """
        R = v.positive("radius", radius)
        h = v.positive("fill_height", fill_height)
        if h >= 2.0 * R:
            raise ValueError(f"fill_height must be in (0, {2 * R:g}) m for a sphere of radius {R:g} m (got {h:g} m)")
        return cls(_Shape("sphere", (("radius", R),)), h, **kwargs)

    @classmethod
    def capsule(
        cls,
        radius: float,
        cylinder_length: float,
        dome_ratio: float,
        fill_height: float,
        **kwargs: Unpack[TankOptions],
    ) -> AxisymmetricTank:
        """A cylinder of ``radius`` R and ``cylinder_length`` L (m, >= 0) closed by two
        elliptical domes of height ``dome_ratio`` × R (dome_ratio > 0; 1 is
        hemispherical, 1/√2 the common 2:1-ish propellant dome), standing on its
        axis, filled to ``fill_height`` (m, in (0, L + 2 dome_ratio R)).

        ``kwargs``: ``density``, ``gravity``, ``resolution``.
        """
        R = v.positive("radius", radius)
        L = v.nonnegative("cylinder_length", cylinder_length)
        k = v.positive("dome_ratio", dome_ratio)
        h = v.positive("fill_height", fill_height)
        top = L + 2.0 * k * R
        if h >= top:
            raise ValueError(f"fill_height must be in (0, {top:g}) m for this capsule (got {h:g} m)")
        return cls(_Shape("capsule", (("radius", R), ("cylinder_length", L), ("dome_ratio", k))), h, **kwargs)

    @classmethod
    def cone(
        cls,
        radius: float,
        half_angle_deg: float,
        fill_height: float,
        *,
        apex: Literal["down", "up"] = "down",
        **kwargs: Unpack[TankOptions],
    ) -> AxisymmetricTank:
        """A right circular cone of base ``radius`` R (m) and half-angle ``half_angle_deg``
        (degrees, in (0, 90)), of height R / tan(half-angle), filled to ``fill_height``.

        ``apex="down"``: a funnel, pointed at the bottom, open rim of radius R at the
        top (fill in (0, height]); ``apex="up"``: standing on its base of radius R,
        pointed at the top (fill in (0, height)).  A frustum is a two-pair profile.
        ``kwargs``: ``density``, ``gravity``, ``resolution``.
        """
        R = v.positive("radius", radius)
        alpha = v.in_range("half_angle_deg", half_angle_deg, 0.0, 90.0, closed=False)
        v.choice("apex", apex, ("down", "up"))
        h = v.positive("fill_height", fill_height)
        top = R / math.tan(math.radians(alpha))
        if h > top * (1.0 + 1e-12) or (apex == "up" and h >= top * (1.0 - 1e-12)):
            rng = f"(0, {top:g}]" if apex == "down" else f"(0, {top:g})"
            raise ValueError(f"fill_height must be in {rng} m for this cone (got {h:g} m)")
        return cls(
            _Shape("cone", (("radius", R), ("half_angle_deg", alpha), ("apex_down", float(apex == "down")))),
            h,
            **kwargs,
        )

    # -- geometry and the frozen liquid -----------------------------------------------
    def _integral(self, f: Callable[[FloatArray, FloatArray], FloatArray]) -> float:
        """∫_0^h f(z, R(z)) dz by Gauss–Legendre on pieces split at the profile's corners."""
        h = self.fill_height
        edges = np.union1d(np.linspace(0.0, h, 9), [b for b in self._wall.breaks if 0.0 < b < h])
        lo, hi = edges[:-1, None], edges[1:, None]
        z = 0.5 * (hi + lo) + 0.5 * (hi - lo) * _GL_X
        w = 0.5 * (hi - lo) * _GL_W
        return float(np.sum(w * f(z, self._wall(z))))

    @cached_property
    def _moments(self) -> tuple[float, float, float, float]:
        vol = self._integral(lambda z, r: np.pi * r * r)
        zg = self._integral(lambda z, r: np.pi * z * r * r) / vol
        i_axis = self._integral(lambda z, r: 0.5 * np.pi * r**4)  # ∫ r² dV
        i_z2 = self._integral(lambda z, r: np.pi * (z - zg) ** 2 * r * r)
        return vol, zg, i_axis, i_z2

    @cached_property
    def radius(self) -> float:
        """Free-surface radius a, m (the length Bauer's model is scaled by)."""
        return float(self._wall(np.array([self.fill_height]))[0])

    @property
    def liquid_mass(self) -> float:
        """m = ρ π ∫_0^h R(z)² dz, kg."""
        return self.density * self._moments[0]

    @property
    def cg_height(self) -> float:
        """Height of the quiescent liquid's centre of gravity above the bottom, m."""
        return self._moments[1]

    @property
    def frozen_inertia(self) -> float:
        """The frozen liquid's moment of inertia about a transverse axis through its c.g., kg m²:
        ρπ ∫ [R⁴/4 + (z − z_G)² R²] dz."""
        _, _, i_axis, i_z2 = self._moments
        return self.density * (0.5 * i_axis + i_z2)

    @property
    def polar_inertia(self) -> float:
        """The frozen liquid's moment of inertia about the tank axis, ρπ/2 ∫ R⁴ dz, kg m²
        (given to the sphere, as for :class:`sloshsim.CylindricalTank`)."""
        return self.density * self._moments[2]

    @cached_property
    def contact_angle(self) -> float:
        """Interior angle between the free surface and the wall at the contact line, rad
        (π/2 for a vertical wall; obtuse where the wall closes in, as a sphere above half full)."""
        s = self._wall.slope_below(self.fill_height)
        return float(math.acos(s / math.hypot(1.0, s)))

    # -- the finite-element solution ---------------------------------------------------
    @cached_property
    def _solution(self) -> Solution:
        from . import _axisym_fem as fem

        return fem.solve(
            self._wall,
            self.fill_height,
            self.cg_height,
            n=self.resolution,
            beta=fem.grading_exponent(self.contact_angle),
            breaks=self._wall.breaks,
        )

    # -- the per-mode primitives of a Tank, from the solution ----------------------------------
    max_modes = MAX_MODES

    def _omega(self, n: ModeArray) -> FloatArray:
        """ω_n = sqrt(g κ_n), rad/s."""
        return np.sqrt(self.gravity * self._solution.kappa[n - 1])

    def _slosh_mass(self, n: ModeArray) -> FloatArray:
        """m_n = ρπ N_n κ_n b_n², kg."""
        s, i = self._solution, n - 1
        return self.density * np.pi * s.norm[i] * s.kappa[i] * s.moment[i] ** 2

    def _slosh_height(self, n: ModeArray) -> FloatArray:
        """H_n = c_n / b_n, m above the quiescent liquid's c.g. (positive up)."""
        s, i = self._solution, n - 1
        return s.pitch[i] / s.moment[i]

    def _paraboloid_parameter(self, n: ModeArray) -> FloatArray:
        """C_n = a κ_n = a ω_n²/g: the paraboloid of mode n whose rise (C_n/2a) x² carries
        the potential energy ½ρg∫δ_n² dA of the mode's free surface (docs/axisymmetric.md);
        for the cylinder ε_n tanh(ε_n h/a)."""
        return self.radius * self._solution.kappa[n - 1]

    def _wave_factor(self, n: ModeArray) -> FloatArray:
        """K_n = 1 / (κ_n b_n F_n(a)): slosh-mass displacement per wall wave amplitude of
        mode n (the analog of eq. 2.7)."""
        s, i = self._solution, n - 1
        return 1.0 / (s.kappa[i] * s.moment[i] * s.wall[i])

    # -- pitch ---------------------------------------------------------------------------
    @cached_property
    def lid_inertia(self) -> float:
        """I_lid = ρπ ∫∫ (Ψ_r² + Ψ_z² + Ψ²/r²) r dr dz, kg m²: the liquid's pitch inertia
        about its c.g. with the free surface held flat (Stokes–Zhukovsky)."""
        return float(self.density * np.pi * self._solution.lid)


# -- the parameters as the fill level drops -------------------------------------------------


@dataclass(frozen=True)
class FillSweep:
    """The linear parameters of one tank at a sequence of fill levels.

    Arrays have shape ``(levels,)``, or ``(levels, n_modes)`` for the per-mode
    ones; the nonsloshing mass, its height and inertia are for a model of
    ``n_modes`` modes.
    """

    fill_height: FloatArray  # m
    radius: FloatArray  # free-surface radius a, m
    liquid_mass: FloatArray  # kg
    cg_height: FloatArray  # m above the bottom
    omega: FloatArray  # (levels, n_modes), rad/s
    slosh_mass: FloatArray  # (levels, n_modes), kg
    slosh_height: FloatArray  # (levels, n_modes), m above the c.g.
    paraboloid_parameter: FloatArray  # C_1
    wave_factor: FloatArray  # r_s per wall wave amplitude
    nonsloshing_mass: FloatArray  # kg
    nonsloshing_height: FloatArray  # m above the c.g.
    rigid_inertia: FloatArray  # I0, kg m²
    sphere_inertia: FloatArray  # I_s, kg m²
    tank: Tank  # the tank at the first level

    @property
    def n_modes(self) -> int:
        return self.omega.shape[1]

    def to_dict(self) -> dict[str, Any]:
        """The sweep as plain lists (JSON-ready), one record per level."""
        rows = []
        for k in range(len(self.fill_height)):
            rows.append(
                {
                    "fill_height_m": float(self.fill_height[k]),
                    "radius_m": float(self.radius[k]),
                    "liquid_mass_kg": float(self.liquid_mass[k]),
                    "cg_height_m": float(self.cg_height[k]),
                    "omega_rad_s": self.omega[k].tolist(),
                    "frequency_hz": (self.omega[k] / (2 * np.pi)).tolist(),
                    "slosh_mass_kg": self.slosh_mass[k].tolist(),
                    "slosh_height_m": self.slosh_height[k].tolist(),
                    "C": float(self.paraboloid_parameter[k]),
                    "wave_factor": float(self.wave_factor[k]),
                    "nonsloshing_mass_kg": float(self.nonsloshing_mass[k]),
                    "nonsloshing_height_m": float(self.nonsloshing_height[k]),
                    "rigid_inertia_kg_m2": float(self.rigid_inertia[k]),
                    "sphere_inertia_kg_m2": float(self.sphere_inertia[k]),
                }
            )
        return {"tank": repr(self.tank), "n_modes": self.n_modes, "levels": rows}

    def plot(self, path: str | os.PathLike[str] | None = None) -> Figure:
        """The parameters against the fill level; the matplotlib Figure.

        ``path``: also write it there (PNG).  Drawn by :func:`sloshsim.figures.plot_fill_sweep`.
        """
        from . import figures

        return figures.plot_fill_sweep(self, path)


def fill_sweep(tank: Tank, levels: int | RealArray = 50, *, n_modes: int = 3, lowest: float | None = None) -> FillSweep:
    """The parameter set of ``tank`` as its fill level drops.

    Parameters
    ----------
    tank : Tank
        An :class:`AxisymmetricTank`, a :class:`~sloshsim.CylindricalTank`, or any
        :class:`~sloshsim.Tank` that is a frozen dataclass with a ``fill_height``
        field (each level is ``dataclasses.replace(tank, fill_height=h)``); its
        fill height is the first level.
    levels : int or sequence of float
        The number of levels (>= 2), evenly spaced from ``tank.fill_height`` down
        to ``lowest`` (default ``tank.fill_height / levels``), or the fill heights
        themselves, m (each > 0 and valid for the tank).
    n_modes : int
        Modes per level (>= 1).

    Returns
    -------
    FillSweep
    """
    if not (isinstance(tank, Tank) and is_dataclass(tank) and "fill_height" in {f.name for f in fields(tank)}):
        raise ValueError(
            f"tank must be a Tank that is a dataclass with a fill_height field, such as CylindricalTank "
            f"or AxisymmetricTank (got {type(tank).__name__})"
        )
    n_modes = v.integer_at_least("n_modes", n_modes, 1)
    if isinstance(levels, numbers.Integral) and not isinstance(levels, bool):
        count = v.integer_at_least("levels", levels, 2)
        top = tank.fill_height
        low = top / count if lowest is None else v.in_range("lowest", lowest, 0.0, top, closed=False)
        heights = np.linspace(top, low, count)
    else:
        heights = v.positive_array("levels", levels)
    n = np.arange(1, n_modes + 1)
    cols: dict[str, list[float | FloatArray]] = {
        k: []
        for k in (
            "radius",
            "liquid_mass",
            "cg_height",
            "omega",
            "slosh_mass",
            "slosh_height",
            "paraboloid_parameter",
            "wave_factor",
            "nonsloshing_mass",
            "nonsloshing_height",
            "rigid_inertia",
            "sphere_inertia",
        )
    }
    first: Tank | None = None
    for h in heights:
        t = replace(tank, fill_height=float(h))
        first = t if first is None else first
        for k, val in (
            ("radius", t.radius),
            ("liquid_mass", t.liquid_mass),
            ("cg_height", t.cg_height),
            ("omega", t.omega(n)),
            ("slosh_mass", t.slosh_mass(n)),
            ("slosh_height", t.slosh_height(n)),
            ("paraboloid_parameter", t.paraboloid_parameter),
            ("wave_factor", t.wave_factor),
            ("nonsloshing_mass", t.nonsloshing_mass(n_modes)),
            ("nonsloshing_height", t.nonsloshing_height(n_modes)),
            ("rigid_inertia", t.rigid_inertia(n_modes)),
            ("sphere_inertia", t.sphere_inertia),
        ):
            cols[k].append(val)
    if first is None:  # cannot happen: levels gives at least one height
        raise ValueError("levels must give at least one fill height")
    arrays = {k: np.asarray(val, dtype=float) for k, val in cols.items()}
    for k in ("omega", "slosh_mass", "slosh_height"):
        arrays[k] = arrays[k].reshape(len(heights), n_modes)
    return FillSweep(fill_height=np.asarray(heights, dtype=float), tank=first, **arrays)
