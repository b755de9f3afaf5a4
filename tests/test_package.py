"""The package's public surface: what `import sloshsim` gives and what it costs."""

import importlib
import inspect
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import sloshsim

PUBLIC_MODULES = (
    "analog",
    "axisym",
    "calibrate",
    "continuation",
    "dynamics",
    "engines",
    "examples",
    "excitation",
    "figures",
    "linear",
    "liquid",
    "lti",
    "model",
    "motion",
    "pendulum",
    "periodic",
    "plan",
    "potential",
    "reference",
    "regimes",
    "render",
    "response",
    "stability",
    "sweep",
    "tank",
    "total",
    "trajectory",
)
#: Public modules that are packages of private submodules, one concern each.
SUBPACKAGES = ("analog", "calibrate", "cli", "continuation", "figures", "plan", "render", "response")
REPO = Path(__file__).resolve().parents[1]


def test_every_exported_name_resolves():
    for name in sloshsim.__all__:
        assert getattr(sloshsim, name) is not None, name
    assert sorted(sloshsim.__all__) == list(sloshsim.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        _ = sloshsim.nonsense


def test_plain_import_loads_neither_mujoco_nor_matplotlib():
    # The theory must be usable (and the CLI's --help quick) without MuJoCo or a plotting backend.
    code = "import sys, sloshsim; print('mujoco' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_lazy_modules_are_the_real_modules():
    import sloshsim.analog
    import sloshsim.render

    assert sloshsim.analog is sys.modules["sloshsim.analog"]
    assert sloshsim.render is sys.modules["sloshsim.render"]
    assert "analog" in dir(sloshsim)


@pytest.mark.parametrize("module", PUBLIC_MODULES)
def test_public_functions_and_classes_are_documented(module):
    mod = __import__(f"sloshsim.{module}", fromlist=["_"])
    assert mod.__doc__ and mod.__doc__.strip(), module
    names = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
    missing = []
    for name in names:
        obj = getattr(mod, name)
        # Defined in the module, or in one of its private submodules if it is a package.
        home = getattr(obj, "__module__", None) or ""
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and (
            home == mod.__name__ or home.startswith(mod.__name__ + ".")
        ):
            if not (obj.__doc__ and obj.__doc__.strip()):
                missing.append(name)
    assert not missing, f"sloshsim.{module}: undocumented {missing}"


@pytest.mark.parametrize("package", SUBPACKAGES)
def test_every_submodule_says_its_concern(package):
    pkg = importlib.import_module(f"sloshsim.{package}")
    names = [f"{pkg.__name__}.{m.name}" for m in pkgutil.iter_modules(pkg.__path__)]
    assert names, package
    for name in names:
        mod = importlib.import_module(name)
        assert mod.__doc__ and mod.__doc__.strip(), f"{name} has no docstring"


def test_every_package_is_listed_for_installation():
    # pyproject lists the packages one by one: a package left out is missing from an
    # installed copy (pip install .), though a source tree or an editable install works.
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        ".".join(("sloshsim",) + init.parent.relative_to(REPO / "sloshsim").parts)
        for init in (REPO / "sloshsim").rglob("__init__.py")
        if "__pycache__" not in init.parts
    }
    assert found | {"sloshsim.mjcf", "sloshsim.samples"} == listed  # data packages outside sloshsim/
    assert set(SUBPACKAGES) == {name.split(".")[1] for name in found if name.count(".") == 1}


def test_version_comes_from_the_package_metadata():
    from importlib.metadata import version

    assert sloshsim.__version__ == version("sloshsim")
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "sloshsim", "--version"], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == f"sloshsim {version('sloshsim')}"


def test_the_package_says_it_is_typed():
    # PEP 561: without py.typed in the installed copy a user's type checker treats
    # every sloshsim name as Any (tests/test_typing.py checks what it then sees).
    from importlib.resources import files

    assert files("sloshsim").joinpath("py.typed").is_file()
    package_data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in package_data["sloshsim"]


def test_the_example_vehicle_is_shipped_with_its_hull():
    # docs/analog.md mounts tanks on the body "hull" of mjcf/rocket.xml: the file is package
    # data (sloshsim.mjcf), found by mjcf_path from a checkout and from an installed copy.
    import mujoco

    from sloshsim.assets import ROCKET_XML, mjcf_path

    package_data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "*.xml" in package_data["sloshsim.mjcf"]
    m = mujoco.MjModel.from_xml_path(str(mjcf_path(ROCKET_XML)))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hull") >= 0
