"""Every kind of error: a Python exception with meshhaze's message, never a crash."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import meshhaze
from conftest import FIELD, QUICK, ROOT


def test_a_missing_file_is_file_not_found_naming_it(tmp_path):
    missing = tmp_path / "nowhere.vtk"
    with pytest.raises(FileNotFoundError, match="nowhere.vtk"):
        meshhaze.render(missing)
    with pytest.raises(FileNotFoundError, match="floor_missing.obj"):
        meshhaze.render(FIELD, [tmp_path / "floor_missing.obj"], **QUICK)


def test_a_malformed_file_is_a_value_error_naming_the_file_and_place(tmp_path):
    bad = tmp_path / "bad.vtk"
    bad.write_bytes(b"# vtk DataFile Version 3.0\nbad\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 float\n0 0 0 1 nope\n")
    with pytest.raises(ValueError, match=r"bad\.vtk: line \d+"):
        meshhaze.render(bad)


@pytest.mark.parametrize("options, message", [
    ({"sigm": 3}, "unknown option 'sigm'"),
    ({"sigma": -1}, "sigma"),
    ({"size": "big"}, "size"),
    ({"phase": "hg:7"}, "hg"),
    ({"array": "no_such_array"}, "no_such_array"),
    ({"suns": [(0, 0)]}, "suns"),
    ({"colormap": "no-such-map"}, "no-such-map"),
    ({"opacity": "no-such-transfer"}, "opacity"),
    ({"opacity": [0.5, 1.5]}, "opacity"),
    ({"orbit": 12}, "orbit: one view per call"),
    ({"scalars": "E", "array": "E"}, "given twice"),
])
def test_bad_options_are_value_errors_naming_them(options, message):
    with pytest.raises(ValueError, match=message):
        meshhaze.render(FIELD, **{**QUICK, **options})


def test_a_view_refuses_what_changes_pass_1():
    renderer = meshhaze.Renderer(FIELD, **QUICK)
    with pytest.raises(ValueError, match="sigma is not a view option"):
        renderer.render(sigma=3)


def test_an_illumination_of_another_scene_is_refused_naming_what_differs(tmp_path):
    renderer = meshhaze.Renderer(FIELD, **QUICK).illuminate()
    renderer.save_illumination(tmp_path / "a.mhi")
    other = meshhaze.Renderer(FIELD, sigma=55, **QUICK)
    with pytest.raises(ValueError, match="sigma"):
        other.load_illumination(tmp_path / "a.mhi")
    with pytest.raises(FileNotFoundError):
        other.load_illumination(tmp_path / "none.mhi")


def test_bad_meshes_in_memory_name_the_entry():
    points = np.eye(4)[:, :3]
    with pytest.raises(ValueError, match=r"entry 3: cell 0 references point 9"):
        meshhaze.Field(points, np.array([[0, 1, 2, 9]]), np.ones(4))
    with pytest.raises(ValueError, match="3 tuples for 4"):
        meshhaze.Field(points, np.array([[0, 1, 2, 3]]), np.ones(3))
    with pytest.raises(ValueError, match=r"not \(n, 3\)"):
        meshhaze.Field(np.zeros((4, 2)), np.array([[0, 1, 2, 3]]))
    with pytest.raises(ValueError, match="whole numbers"):
        meshhaze.Field(points, np.array([[0, 1, 2, -3]]))
    with pytest.raises(ValueError, match="not a path"):
        meshhaze.render(object())


def test_ctrl_c_interrupts_a_render_and_the_interpreter_goes_on():
    # In a child process: SIGINT as soon as pass 1's photons are under way, in a render of
    # 10^8 photons. The last progress seen says pass 1 had not finished.
    script = textwrap.dedent(f"""
        import os, signal, threading, meshhaze
        seen = []
        def progress(stage, done, total):
            if not seen and stage == "pass 1: photons":
                # From another thread, as a terminal's Ctrl-C comes: while the render waits.
                threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
            if stage == "pass 1: photons":
                seen.append((stage, done, total))
        try:
            meshhaze.render({str(FIELD)!r}, rays=100_000_000, size=(64, 48), progress=progress)
            print("finished")
        except KeyboardInterrupt:
            stage, done, total = seen[-1]
            print("interrupted in", stage, "at", done, "of", total)
        image = meshhaze.render({str(FIELD)!r}, rays=2000, size=(16, 12))
        print("then rendered", image.shape)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "interrupted in pass 1: photons at" in out.stdout, out.stdout
    done, total = [int(x) for x in out.stdout.split(" at ")[1].split()[0:3:2]]
    assert done < total
    assert "then rendered (12, 16, 3)" in out.stdout, out.stdout
