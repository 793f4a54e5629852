"""Installs the package; with a liblevsim.so.0 at $LEVSIM_LIBRARY or in the
build tree beside python/ (../build), a copy of it goes into the package
(levsim/_native/), so that the installed package runs without the library
on the system's path.  Without one, the package loads the system's
liblevsim.so.0 (cmake --install) at import."""
import os
import pathlib
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py


class build_with_library(build_py):
    def run(self):
        super().run()
        here = pathlib.Path(__file__).resolve().parent
        src = os.environ.get("LEVSIM_LIBRARY") or str(here.parent / "build" / "liblevsim.so.0")
        if os.path.isfile(src):
            dst = pathlib.Path(self.build_lib) / "levsim" / "_native"
            dst.mkdir(parents=True, exist_ok=True)
            shutil.copy2(os.path.realpath(src), dst / "liblevsim.so.0")


setup(cmdclass={"build_py": build_with_library})
