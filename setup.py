"""Build step of sloshsim: compile the passive physics plugin (the rest is pyproject.toml).

``pip install .`` builds the wheel with setuptools; this adds one step to its
build_py: compiling ``sloshsim/analog/sloshsim_passive.c`` into the package
against the headers and libmujoco of the ``mujoco`` wheel in the build
environment (a C compiler is needed, Python headers are not).  If it cannot be
built, the install goes on and sloshsim uses its Python callback, saying so once.
"""

import importlib.util
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildWithPlugin(build_py):
    def run(self):
        super().run()
        # _native.py imports only the standard library at the top: load it without the package.
        spec = importlib.util.spec_from_file_location(
            "_sloshsim_native", Path(__file__).parent / "sloshsim" / "analog" / "_native.py"
        )
        native = importlib.util.module_from_spec(spec)
        # the fits' compiled engine: a plain C library (the numpy loop serves without it)
        spec_p = importlib.util.spec_from_file_location(
            "_sloshsim_compiled", Path(__file__).parent / "sloshsim" / "calibrate" / "_compiled.py"
        )
        planar = importlib.util.module_from_spec(spec_p)
        try:
            spec_p.loader.exec_module(planar)
            out = planar.build(Path(self.build_lib) / "sloshsim" / "calibrate")
            print(f"sloshsim: built the fits' compiled engine {out.name}")
        except Exception as exc:
            print(f"sloshsim: WARNING: the fits' compiled engine was not built ({exc}); the numpy loop serves")
        try:
            spec.loader.exec_module(native)
            out = native.build(Path(self.build_lib) / "sloshsim" / "analog", packaged=True)
            print(f"sloshsim: built the compiled passive physics {out.name}")
        except Exception as exc:  # the Python callback remains
            print(
                f"sloshsim: WARNING: the compiled passive physics was not built ({exc}); "
                f"sloshsim will use its Python callback"
            )


setup(cmdclass={"build_py": BuildWithPlugin})
