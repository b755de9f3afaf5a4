"""Tanks: the linear parameters of a tank as its fill level drops (:func:`sloshsim.axisym.fill_sweep`)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from ._common import _figure, _suptitle, _written

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..axisym import FillSweep


def plot_fill_sweep(sweep: FillSweep, path: str | os.PathLike[str] | None = None) -> Figure:
    """Four panels against the fill height: f_n, m_n/m with m0/m, H_n and H0, C_1 with I0 and I_s.

    :meth:`sloshsim.axisym.FillSweep.plot` draws this.

    Parameters
    ----------
    sweep : FillSweep
    path : str or path-like, optional
        Also write the figure there (PNG, 110 dpi), atomically.

    Returns
    -------
    matplotlib.figure.Figure
    """
    h = sweep.fill_height
    fig = _figure(10.0, 7.0)
    ax = fig.subplots(2, 2, sharex=True)
    for k in range(sweep.n_modes):
        ax[0, 0].plot(h, sweep.omega[:, k] / (2 * np.pi), label=f"mode {k + 1}")
        ax[0, 1].plot(h, sweep.slosh_mass[:, k] / sweep.liquid_mass, label=f"$m_{k + 1}/m$")
        ax[1, 0].plot(h, sweep.slosh_height[:, k], label=f"$H_{k + 1}$")
    ax[0, 1].plot(h, sweep.nonsloshing_mass / sweep.liquid_mass, "k--", label="$m_0/m$")
    ax[1, 0].plot(h, sweep.nonsloshing_height, "k--", label="$H_0$")
    ax[1, 1].plot(h, sweep.paraboloid_parameter, label="$C_1 = a\\omega_1^2/g$")
    ax2 = ax[1, 1].twinx()
    ax2.plot(h, sweep.rigid_inertia, "C1--", label="$I_0$ (right axis)")
    ax2.plot(h, sweep.sphere_inertia, "C2--", label="$I_s$ (right axis)")
    ax[0, 0].set_ylabel("natural frequency, Hz")
    ax[0, 1].set_ylabel("mass / liquid mass")
    ax[1, 0].set_ylabel("height above the liquid's c.g., m")
    ax[1, 1].set_ylabel("paraboloid parameter")
    ax2.set_ylabel("inertia, kg m$^2$")
    for a in ax.ravel():
        a.grid(alpha=0.3)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.legend(fontsize=8, loc="best")
    # one legend for the two axes of the last panel (two legends there overlapped)
    ax[1, 1].set_zorder(ax2.get_zorder() + 1)
    ax[1, 1].patch.set_visible(False)
    ax[1, 1].legend(handles=ax[1, 1].get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0], fontsize=8)
    for a in ax[1]:
        a.set_xlabel("fill height h, m")
    tank = sweep.tank
    # Only the axisymmetric tank has a profile (the sweep's tank is one of the two kinds).
    profile = getattr(tank, "profile", None)
    name = repr(profile) if profile is not None else f"cylinder of radius {tank.radius:g} m"
    name = name if len(name) <= 60 else name[:57] + "..."
    _suptitle(fig, f"{name}: linear parameters as the fill level drops ({sweep.n_modes}-mode model)")
    return _written(fig, path, dpi=110)
