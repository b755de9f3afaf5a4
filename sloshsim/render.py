"""Offscreen rendering of a run (in progress)."""

from __future__ import annotations


def unavailable_reason():
    return "rendering is not implemented yet"
