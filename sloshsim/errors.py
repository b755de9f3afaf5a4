"""Exceptions of sloshsim."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .trajectory import Trajectory

__all__ = ["SloshDivergence"]


class SloshDivergence(RuntimeError):
    """A run left the model's domain: non-finite state or the mass beyond the wall.

    Attributes
    ----------
    time : float
        Simulation time (s) at which it happened.
    trajectory : sloshsim.Trajectory or None
        The run up to that time (the finished part is never lost).
    reason : str
        What went wrong.
    trajectories : dict of str to sloshsim.Trajectory
        Set only by a run of several tanks at once (``sloshsim.analog``): every
        tank's run up to that time, by the tank's prefix.
    """

    trajectories: dict[str, Trajectory]

    def __init__(self, reason: str, time: float, trajectory: Trajectory | None = None) -> None:
        self.reason = reason
        self.time = float(time)
        self.trajectory = trajectory
        super().__init__(f"slosh run diverged at t = {self.time:.6g} s: {reason}")
