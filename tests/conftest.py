"""Test-wide setup.

MuJoCo reads MUJOCO_GL once, when it is first imported, to choose its OpenGL
backend.  Whichever test module imports mujoco first decides for the whole
session, so the choice is made here, before any test module is imported:
EGL (Mesa's software EGL on CI, no display needed).  A user's own MUJOCO_GL
is kept.
"""

import os
import sys

if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")


import pytest  # noqa: E402


@pytest.fixture(params=["python", "auto"])
def callback_mode(request, monkeypatch):
    """Run a test on the Python passive callback and on the compiled plugin ("auto":
    compiled wherever it can run, i.e. for every motion but a Prescribed one)."""
    from sloshsim.analog import _sim

    monkeypatch.setattr(_sim, "DEFAULT_CALLBACK", request.param)
    return request.param


def _rank(item: pytest.Item) -> tuple[int, int]:
    """(0, i) for the documented blocks that take minutes (tests/test_docs_blocks.py's LONG,
    i its place there: the longest first), (1, 0) for its other slow blocks, (2, 0) for
    every other test."""
    if item.path.name != "test_docs_blocks.py" or item.get_closest_marker("slow") is None:
        return (2, 0)
    block = item.callspec.params.get("block") if hasattr(item, "callspec") else None
    long = getattr(item.module, "LONG", {})
    for i, (page, text) in enumerate(long):
        if block is not None and page == block.page and text in block.body:
            return (0, i)
    return (1, 0)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The longest tests first, the rest in pytest's order.

    The suite runs on several worker processes (pyproject.toml: ``-n auto``, each test
    handed to whichever worker is free, in this order).  A block of several minutes
    handed out last would leave the other workers idle while it runs; handed out first,
    the short tests fill in around it.  Only the documented blocks move: each runs in
    a subprocess of its own, so no module fixture is set up twice for it.
    """
    items.sort(key=_rank)  # stable: the order within each rank is kept
