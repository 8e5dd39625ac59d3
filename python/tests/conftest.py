"""Shared fixtures: the repository's sample files and the command line's binary."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIELD = ROOT / "meshes" / "dipole.vtk"
FLOOR = ROOT / "meshes" / "floor.obj"
# Small and quick, but lit, coloured and over a floor (the first look).
QUICK = {"rays": 20000, "size": (96, 72)}


@pytest.fixture(scope="session")
def cli():
    """Runs the command line (MESHHAZE_BIN, else the debug or release build) with arguments."""
    candidates = [os.environ.get("MESHHAZE_BIN"), ROOT / "target/release/meshhaze",
                  ROOT / "target/debug/meshhaze"]
    binary = next((pathlib.Path(c) for c in candidates if c and pathlib.Path(c).is_file()), None)
    if binary is None:
        pytest.fail("no meshhaze binary: build it with cargo build (or set MESHHAZE_BIN)")

    def run(*args):
        subprocess.run([str(binary), *map(str, args), "--quiet"], check=True, cwd=ROOT)

    return run
