"""The package's annotations reach a user's code: mypy, run on a user's script the way a
user runs it (default settings, the installed package), sees sloshsim's real types,
accepts the README's calls and rejects a wrong argument type, a misspelt keyword, an
option string outside its choices and an unchecked Optional at their call sites.

In an installed copy mypy reads the package through its ``py.typed`` marker (without
it every sloshsim name would be ``Any`` and the wrong calls would pass); from a source
checkout (an editable install) it is pointed at the checkout.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import sloshsim

# One worker runs them all (xdist's loadgroup): the first run fills the module's mypy cache
# (about 2 min for sloshsim, numpy and scipy) and the others read it; spread over two
# workers, each filled a cache of its own.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("mypy")]


@pytest.fixture(scope="module")
def mypy_cache(tmp_path_factory):
    """One cache for the module's runs: the first analyses sloshsim, numpy and scipy."""
    return tmp_path_factory.mktemp("mypy_cache")


def _mypy(tmp_path: Path, cache: Path, source: str) -> list[str]:
    """mypy's messages about the user's script (not about the libraries it follows)."""
    script = tmp_path / "user_script.py"
    script.write_text(textwrap.dedent(source))
    config = tmp_path / "mypy.ini"
    config.write_text("[mypy]\n")  # a user's defaults, not this project's configuration
    env = dict(os.environ)
    root = Path(sloshsim.__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file() and (root / "sloshsim" / "__init__.py").is_file():
        env["MYPYPATH"] = str(root)  # a source checkout: mypy cannot follow an editable install's finder
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(config), "--cache-dir", str(cache), script.name],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode in (0, 1), result.stdout + result.stderr  # 2 would be mypy's own failure
    return [line for line in result.stdout.splitlines() if line.startswith(script.name)]


README_CALLS = """
    import numpy as np
    import sloshsim

    tank = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
    model = sloshsim.BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01)
    excitation = sloshsim.Harmonic.from_ratio(model, nu=0.95, forcing=0.005)
    run = sloshsim.reference.simulate(model, excitation, duration=20.0)
    mj = sloshsim.analog.simulate(model, excitation, 20.0, t_eval=run.t)
    liquid = sloshsim.LiquidModel.from_tank(tank, n_modes=3, gamma=0.01)
    motion = sloshsim.TankMotion(lateral=sloshsim.Harmonic(0.001, 10.0), pitch=sloshsim.Harmonic(0.02, 10.0))
    total = sloshsim.reference.simulate(liquid, motion, 20.0)
    worst: float = float(np.max(np.abs(mj.eta - run.eta)))
    reveal_type(model)
    reveal_type(run)
    reveal_type(run.force)
    reveal_type(mj)
"""


def test_readme_calls_type_check_with_the_package_types(tmp_path, mypy_cache):
    messages = _mypy(tmp_path, mypy_cache, README_CALLS)
    errors = [m for m in messages if ": error:" in m]
    assert errors == []
    revealed = [m.split("Revealed type is ", 1)[1] for m in messages if "Revealed type is" in m]
    assert len(revealed) == 4, messages
    model_t, run_t, force_t, mj_t = revealed
    # Not Any: mypy read the package's annotations.
    assert "BauerModel" in model_t
    assert "Trajectory" in run_t
    assert "ndarray" in force_t
    assert "Trajectory" in mj_t  # through the lazily imported sloshsim.analog


@pytest.mark.parametrize(
    ("call", "code"),
    [
        # a string where the tank's radius is a float
        ('sloshsim.CylindricalTank(radius="0.15", fill_height=0.3)', "arg-type"),
        # a model where the excitation goes
        ("sloshsim.reference.simulate(model, model, duration=20.0)", "arg-type"),
        # a keyword the function does not have
        ("sloshsim.Harmonic.from_ratio(model, nu=0.95, forcng=0.005)", "call-arg"),
        # the duration as a string
        ('sloshsim.reference.simulate(model, sloshsim.Still(), duration="20")', "arg-type"),
        # a misspelt engine option, passed on through **options
        ("sloshsim.reference.simulate(model, sloshsim.Still(), 20.0, rtoll=1e-8)", "call-arg"),
        # an option string that is not one of the choices, through the lazy sloshsim.analog
        ('sloshsim.analog.simulate(model, sloshsim.Still(), 20.0, callback="fast")', "arg-type"),
        # an Optional used without a check: a Move's path may be None
        ("sloshsim.plan.rest_to_rest(model, 0.6, duration=2.0).path.duration", "union-attr"),
    ],
)
def test_wrong_calls_are_rejected_at_the_call_site(tmp_path, mypy_cache, call, code):
    source = f"""
        import sloshsim

        tank = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
        model = sloshsim.BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01)
        {call}
    """
    messages = _mypy(tmp_path, mypy_cache, source)
    line = 6  # the call's line in the dedented script (after the leading blank line)
    errors = [m for m in messages if ": error:" in m]
    assert errors, f"mypy accepted {call!r}"
    assert all(re.match(rf"user_script\.py:{line}: error: .*\[{code}\]$", m) for m in errors), errors
