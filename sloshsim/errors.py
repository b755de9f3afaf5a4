"""Exceptions of sloshsim."""

from __future__ import annotations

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
    """

    def __init__(self, reason: str, time: float, trajectory=None):
        self.reason = reason
        self.time = float(time)
        self.trajectory = trajectory
        super().__init__(f"slosh run diverged at t = {self.time:.6g} s: {reason}")
