"""The passive physics' configuration: one typed record per row, mirrored by the C plugin's structs.

What the passive stage needs to know about a compiled model — each slosh mass's
joint addresses and coefficients (:class:`MassConfig`), each prescribed
coordinate's joint and motion (:class:`DriveConfig`, :class:`MotionConfig`), how
the constraint rows group into blocks and the Baumgarte rate
(:class:`PassiveConfig`) — is built once per model from names
(:meth:`sloshsim.analog.MultiSimulation._plan`) and read by both engines of
that physics:

* the Python callback of :mod:`sloshsim.analog._handler` takes the records;
* the compiled plugin (``sloshsim_passive.c``) gets them as the instance's
  attributes (:meth:`PassiveConfig.attributes`): per record, its fields in
  order as whitespace-separated numbers.  The C source declares one struct per
  record with the same field names in the same order (``MassConfig``,
  ``DriveConfig``, ``MotionConfig``), read by one function
  (``config_from_model``); tests/test_analog.py holds the two declarations
  equal.

Rows: the masses' paraboloid rows first (0 … n_mass − 1), then the drives'.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from typing import Any, ClassVar

import mujoco

from ..excitation import Chirp, Excitation, Harmonic, PiecewiseTable, Prescribed, Still
from . import _native

__all__ = [
    "MotionKind",
    "MotionConfig",
    "MassConfig",
    "DriveConfig",
    "PassiveConfig",
    "UserdataView",
    "plugin_fields",
]


class MotionKind(IntEnum):
    """How the plugin generates a drive's prescribed coordinate x(t) (C: ``enum MotionKind``)."""

    #: x = 0.
    STILL = 0
    #: x = x0 cos(Ω t): :class:`~sloshsim.Harmonic`.
    HARMONIC = 1
    #: The linear sweep of :class:`~sloshsim.Chirp`, then its end frequency held.
    CHIRP = 2
    #: Piecewise polynomials x, ẋ, ẍ (a :class:`~sloshsim.Prescribed` of a planned move's
    #: path or a measured record's spline: :func:`piecewise_tables`).
    PIECEWISE = 3


def piecewise_tables(ex: Excitation) -> tuple[PiecewiseTable, PiecewiseTable, PiecewiseTable] | None:
    """(x, ẋ, ẍ) tables of a Prescribed whose three functions are piecewise polynomials, else None.

    A function is one when it has a ``piecewise()`` method (a
    :class:`~sloshsim.plan.Path`'s, a measured motion's); a user's own function
    is not, and runs on the Python callback.
    """
    if not isinstance(ex, Prescribed):
        return None
    fns = (ex.disp, ex.vel, ex.accel)
    getters = [getattr(f, "piecewise", None) for f in fns]
    if not all(callable(g) for g in getters):
        return None
    tables = tuple(g() for g in getters if callable(g))
    if not all(isinstance(t, PiecewiseTable) for t in tables):
        return None
    x, v, a = tables
    return x, v, a


def plugin_fields(record: type) -> tuple[str, ...]:
    """The fields of a record class that the plugin reads, in the order it reads them."""
    return tuple(f.name for f in dataclasses.fields(record) if f.metadata.get("plugin", True))


def _numbers(record: MassConfig | DriveConfig) -> list[str]:
    """The plugin fields of ``record`` as the plugin parses them (ints exactly, floats by repr)."""
    out = []
    for f in dataclasses.fields(record):
        if not f.metadata.get("plugin", True):
            continue
        x = getattr(record, f.name)
        out.append(str(int(x)) if f.type == "int" else repr(float(x)))
    return out


@dataclass(frozen=True)
class MotionConfig:
    """One drive's prescribed motion as the plugin generates it: the plugin state of that drive.

    The plugin state holds one of these per drive (:data:`SIZE` numbers), so the
    members of a batch that share one compiled model each follow their own.

    Attributes
    ----------
    kind : MotionKind
    amplitude : float
        x0, m for a slide, rad for a hinge.
    frequency : float
        Ω of a harmonic, the start frequency of a chirp, rad/s.
    end_frequency : float
        A chirp's end frequency, rad/s (0 otherwise).
    sweep_time : float
        A chirp's sweep time T, s (0 otherwise).
    table : int
        A piecewise motion's tables x, ẋ, ẍ, one after the other, start at this
        index of the instance's ``tables`` (-1 otherwise).
    """

    kind: MotionKind
    amplitude: float = 0.0
    frequency: float = 0.0
    end_frequency: float = 0.0
    sweep_time: float = 0.0
    table: int = -1

    #: Numbers per drive in the plugin state.
    SIZE: ClassVar[int] = 6

    @classmethod
    def of(cls, ex: Excitation, tables: Mapping[int, int] | None = None) -> MotionConfig | None:
        """The plugin's form of ``ex``, or None if the plugin cannot generate it.

        ``tables``: where each piecewise motion's tables start, by ``id`` of the
        excitation (:meth:`PassiveConfig.tables`).
        """
        if isinstance(ex, Still):
            return cls(MotionKind.STILL)
        if isinstance(ex, Harmonic):
            return cls(MotionKind.HARMONIC, ex.amplitude, ex.frequency)
        if isinstance(ex, Chirp):
            return cls(MotionKind.CHIRP, ex.amplitude, ex.start_frequency, ex.end_frequency, ex.sweep_time)
        if piecewise_tables(ex) is not None:
            return cls(MotionKind.PIECEWISE, table=(tables or {}).get(id(ex), -1))
        return None

    @classmethod
    def require(cls, ex: Excitation, tables: Mapping[int, int] | None = None) -> MotionConfig:
        """:meth:`of` for a motion the compiled physics must run; ValueError for any other."""
        got = cls.of(ex, tables)
        if got is None:
            raise ValueError(
                f"the compiled physics runs Harmonic, Chirp, Still and piecewise-polynomial Prescribed "
                f"motions only (got {type(ex).__name__})"
            )
        if got.kind == MotionKind.PIECEWISE and got.table < 0:
            raise ValueError("a piecewise motion must be among the plugin instance's tables (PassiveConfig.extra)")
        return got

    def state(self) -> list[float]:
        """The :data:`SIZE` numbers of this motion in the plugin state."""
        return [float(x) for x in dataclasses.astuple(self)]


@dataclass(frozen=True)
class MassConfig:
    """One slosh mass: its joints, its paraboloid row and its force coefficients.

    Attributes
    ----------
    qposadr : int
        qpos address of the mass's x joint (its y and z joints follow).
    dofadr : int
        dof address of its x joint (y and z follow).
    row : int
        Its paraboloid constraint row (the masses' rows come first, in order).
    curvature : float
        κ = C/2a of the paraboloid z = κ(x² + y²), 1/m.
    spring : float
        k_s of the radial spring k_s r^(2p−1), N/m^(2p−1).
    exponent : int
        p − 1 (0: a linear spring).
    correction : float
        k_c = m(ω² − gC/a) of the linear correction spring, N/m.
    damping : float
        c̄ of the damping −c̄ v_rel on all three relative velocities, N s/m.
    drag : float
        c_d = m δ/a of the quadratic damping −c_d |v_rel| v_rel on the same
        three velocities, kg/m (0: none, and nothing is added).
    """

    qposadr: int
    dofadr: int
    row: int
    curvature: float
    spring: float
    exponent: int
    correction: float
    damping: float
    drag: float


@dataclass(frozen=True)
class DriveConfig:
    """One prescribed coordinate (a tank's slide or pitch hinge) held to its motion by a drive row.

    Attributes
    ----------
    qposadr : int
        qpos address of the joint.
    dofadr : int
        dof address of the joint.
    row : int
        Its drive row (after every paraboloid row).
    excitation : Excitation
        The prescribed coordinate x(t), m or rad.  Not a plugin field: the
        plugin takes it as a :class:`MotionConfig` in its state.
    """

    qposadr: int
    dofadr: int
    row: int
    excitation: Excitation = field(metadata={"plugin": False})


@dataclass(frozen=True)
class PassiveConfig:
    """Every constraint row of one compiled model: what either passive engine runs on.

    Attributes
    ----------
    masses : tuple of MassConfig
        One per slosh mass, rows 0 … n_mass − 1.
    drives : tuple of DriveConfig
        One per prescribed coordinate, the rows after.
    blocks : tuple of tuples of int
        The rows that couple, one block per kinematic tree (G M⁻¹ Gᵀ is block
        diagonal by tree).
    beta : float
        Baumgarte rate, 1/s.
    output : int
        The plugin writes the multipliers, one per row, to ``userdata[output:]``
        (-1: nowhere; the Python callback keeps them in a list).
    extra : tuple of Excitation
        More motions whose piecewise tables the instance carries besides the
        drives' own (the members of a batch: each picks its own in its state).
    """

    masses: tuple[MassConfig, ...]
    drives: tuple[DriveConfig, ...]
    blocks: tuple[tuple[int, ...], ...]
    beta: float
    output: int = -1
    extra: tuple[Excitation, ...] = ()

    @property
    def rows(self) -> int:
        """The number of constraint rows (and of multipliers)."""
        return len(self.masses) + len(self.drives)

    def tables(self) -> tuple[list[float], dict[int, int]]:
        """The instance's ``tables``: every piecewise motion's x, ẋ, ẍ tables (the drives', then
        :attr:`extra`), and where each starts, by ``id`` of the excitation."""
        numbers, where = self._tables
        return list(numbers), dict(where)

    def __getstate__(self) -> dict[str, Any]:
        # The cached tables name their motions by id(): a copy (pickled, deep-copied) rebuilds them.
        return {k: x for k, x in self.__dict__.items() if k != "_tables"}

    @cached_property
    def _tables(self) -> tuple[tuple[float, ...], dict[int, int]]:
        # Once per configuration: a batch asks for every member's state, each needing `where`.
        numbers: list[float] = []
        where: dict[int, int] = {}
        for ex in (*(d.excitation for d in self.drives), *self.extra):
            tabs = piecewise_tables(ex)
            if tabs is None or id(ex) in where:
                continue
            where[id(ex)] = len(numbers)
            for tab in tabs:
                numbers.extend(tab.numbers())
        return tuple(numbers), where

    def state(self, motions: Mapping[int, Excitation] | None = None) -> list[float]:
        """The plugin state: each drive's :class:`MotionConfig`, its own or ``motions[row]``."""
        motions = motions or {}
        where = self._tables[1]
        return [x for d in self.drives for x in MotionConfig.require(motions.get(d.row, d.excitation), where).state()]

    def attributes(self) -> dict[str, str]:
        """The plugin instance's attributes: per record, its fields in order (C: ``config_from_model``)."""
        return {
            "masses": " ".join(x for m in self.masses for x in _numbers(m)),
            "drives": " ".join(x for d in self.drives for x in _numbers(d)),
            "motions": " ".join(repr(x) for x in self.state()),
            "beta": repr(float(self.beta)),
            "blocks": " ".join(str(int(x)) for blk in self.blocks for x in (len(blk), *blk)),
            "output": str(int(self.output)),
            "tables": " ".join(repr(x) for x in self._tables[0]),
        }

    def add_to(self, spec: mujoco.MjSpec) -> None:
        """Add the plugin instance with this configuration to ``spec``, and the userdata it writes."""
        spec.activate_plugin(_native.PLUGIN)
        plugin = spec.add_plugin(name="sloshsim_passive", plugin_name=_native.PLUGIN, active=True)
        plugin.config = self.attributes()
        spec.nuserdata = max(self.output, 0) + self.rows


class UserdataView:
    """The plugin's multipliers in ``data.userdata``, indexed like the Python handler's list."""

    def __init__(self, data: mujoco.MjData, start: int, k: int) -> None:
        self._data, self._start, self._k = data, start, k

    def __getitem__(self, i: int) -> float:
        if not 0 <= i < self._k:
            raise IndexError(i)
        return float(self._data.userdata[self._start + i])

    def __len__(self) -> int:
        return self._k
