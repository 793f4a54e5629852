import os
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the package from the source tree

REPO = HERE.parent.parent
LEVSIM_CLI = os.path.abspath(os.environ.get("LEVSIM_CLI", str(REPO / "build" / "levsim")))
