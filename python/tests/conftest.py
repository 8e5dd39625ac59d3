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
    """Runs the command line (MESHHAZE_BIN, else the newer of the debug and release builds)
    with arguments."""
    builds = [p for p in (ROOT / "target/debug/meshhaze", ROOT / "target/release/meshhaze")
              if p.is_file()]
    given = os.environ.get("MESHHAZE_BIN")
    binary = pathlib.Path(given) if given else max(builds, key=lambda p: p.stat().st_mtime,
                                                     default=None)
    if binary is None:
        pytest.fail("no meshhaze binary: build it with cargo build (or set MESHHAZE_BIN)")

    def run(*args):
        subprocess.run([str(binary), *map(str, args), "--quiet"], check=True, cwd=ROOT)

    return run
