"""The package against the command line, PyVista and meshio: the same images, bit for bit."""

import threading

import meshio
import numpy as np
import pyvista as pv
import pytest

import meshhaze
from conftest import FIELD, FLOOR, QUICK
from meshhaze._options import _opacity


def test_a_render_from_a_path_is_the_command_lines_exr_bit_for_bit(cli, tmp_path):
    cli(FIELD, FLOOR, "--rays", 20000, "--size", "96x72", "-o", tmp_path / "cli.exr")
    cli(FIELD, FLOOR, "--rays", 20000, "--size", "96x72", "-o", tmp_path / "cli.png")
    image = meshhaze.render(FIELD, [FLOOR], **QUICK)
    assert isinstance(image, meshhaze.Image)
    assert image.shape == (72, 96, 3) and image.dtype == np.float32
    assert image.max() > 0
    assert image.exr() == (tmp_path / "cli.exr").read_bytes()
    meshhaze.save(image, tmp_path / "py.png")
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    assert image._repr_png_() == (tmp_path / "cli.png").read_bytes()


def test_options_reach_the_render_as_the_flags_do(cli, tmp_path):
    flags = ["--rays", 20000, "--size", "64x48", "--sigma", 30, "--kappa", "1:2:3",
             "--phase", "hg:0.5", "--sun", "0.2,0.3,-1,2,#ffd8a8", "--sky", "0.05",
             "--colormap", "viridis", "--range", "2,40", "--log", "--spp", 2, "--seed", 7,
             "--background", "0.01"]
    cli(FIELD, *flags, "-o", tmp_path / "cli.exr")
    image = meshhaze.render(
        FIELD, rays=20000, size=(64, 48), sigma=30, kappa=(1, 2, 3), phase="hg:0.5",
        suns=[(0.2, 0.3, -1, 2, "#ffd8a8")], sky=0.05, cmap="viridis", clim=(2, 40),
        log_scale=True, spp=2, seed=7, background=0.01)
    assert image.exr() == (tmp_path / "cli.exr").read_bytes()


def test_pyvista_and_meshio_reads_render_as_the_path():
    from_path = meshhaze.render(FIELD, [FLOOR], **QUICK)
    from_pyvista = meshhaze.render(pv.read(FIELD), [FLOOR], **QUICK)
    from_meshio = meshhaze.render(meshio.read(FIELD), [FLOOR], **QUICK)
    assert np.array_equal(from_pyvista, from_path)
    assert np.array_equal(from_meshio, from_path)


def hexahedra_grid():
    """A 6x5x4 block of hexahedra built in memory, with a point field and a cell field."""
    grid = pv.ImageData(dimensions=(7, 6, 5), spacing=(0.2, 0.2, 0.2)).cast_to_unstructured_grid()
    centre = np.array([0.6, 0.5, 0.4])
    grid.point_data["blob"] = np.exp(-8 * np.sum((grid.points - centre) ** 2, axis=1))
    grid.cell_data["layer"] = np.asarray(grid.cell_centers().points[:, 2] * 10, dtype=np.float64)
    return grid


def test_a_pyvista_mesh_built_in_memory_renders_with_point_or_cell_data():
    grid = hexahedra_grid()
    point = meshhaze.render(grid, rays=5000, size=(40, 30), array="blob")
    cell = meshhaze.render(grid, rays=5000, size=(40, 30), scalars="layer", cell_data="constant")
    assert point.max() > 0 and cell.max() > 0
    assert not np.array_equal(point, cell)
    # The same cells as plain arrays.
    # (ImageData's cells are voxels, VTK type 11.)
    plain = meshhaze.Field(grid.points, {int(grid.celltypes[0]): grid.cell_connectivity.reshape(-1, 8)},
                           grid.point_data["blob"], name="blob")
    points, tets = plain.counts
    assert points >= grid.n_points and tets >= 5 * grid.n_cells
    assert np.array_equal(meshhaze.render(plain, rays=5000, size=(40, 30)), point)


def test_wedges_from_meshio_and_pyvista_render_as_their_file(tmp_path):
    # Wedges (meshio orders a linear wedge's nodes as gmsh does) and tetrahedra in one file.
    base = pv.ImageData(dimensions=(4, 4, 4), spacing=(0.3, 0.3, 0.3))
    points = np.asarray(base.points)
    index = lambda i, j, k: i + 4 * (j + 4 * k)
    wedges, tets = [], []
    for i in range(3):
        for j in range(3):
            for k in range(3):
                a, b, c, d = index(i, j, k), index(i + 1, j, k), index(i, j + 1, k), index(i + 1, j + 1, k)
                up = lambda n: n + 16
                wedges.append([a, b, c, up(a), up(b), up(c)])
                if k == 0:
                    tets.append([b, d, c, up(d)])
                else:
                    wedges.append([b, d, c, up(b), up(d), up(c)])
    grid = pv.UnstructuredGrid({13: np.array(wedges), 10: np.array(tets)}, points)
    grid.point_data["v"] = np.sin(3 * points[:, 0]) + points[:, 1] * points[:, 2]
    path = tmp_path / "wedges.vtu"
    grid.save(path)
    options = {"rays": 5000, "size": (40, 30)}
    from_path = meshhaze.render(path, **options)
    assert from_path.max() > 0
    assert np.array_equal(meshhaze.render(meshio.read(path), **options), from_path)
    assert np.array_equal(meshhaze.render(pv.read(path), **options), from_path)


def test_a_voxel_grid_as_image_data_renders_as_its_file(tmp_path):
    grid = pv.ImageData(dimensions=(9, 8, 7), spacing=(0.1, 0.1, 0.1), origin=(-0.4, -0.35, -0.3))
    grid.point_data["density"] = np.exp(-20 * np.sum(grid.points ** 2, axis=1))
    path = tmp_path / "grid.vti"
    grid.save(path)
    in_memory = meshhaze.render(grid, rays=5000, size=(40, 30))
    assert in_memory.max() > 0
    assert np.array_equal(in_memory, meshhaze.render(path, rays=5000, size=(40, 30)))
    assert "grid" in meshhaze.info(grid).lower()
    # A grid whose extent does not start at 0 (PyVista's offset) keeps its place.
    part = pv.ImageData(dimensions=(4, 5, 3), spacing=(0.1, 0.2, 0.3), origin=(1, 0, 0),
                        offset=(2, 1, 3))
    part.point_data["density"] = np.ones(part.n_points)
    b = [float(x) for x in part.bounds]
    expected = f"x [{b[0]:.6f}, {b[1]:.6f}]  y [{b[2]:.6f}, {b[3]:.6f}]  z [{b[4]:.6f}, {b[5]:.6f}]"
    assert expected in meshhaze.info(part)


def test_one_renderer_renders_many_views_from_one_pass_1(tmp_path):
    renderer = meshhaze.Renderer(FIELD, [FLOOR], **QUICK)
    front = renderer.render()
    side = renderer.render(camera_position=(3.0, 1.0, 1.5), spp=2)
    assert renderer.report["pass2"]["camera_rays"] > 0
    assert not np.array_equal(front, side)
    # The side view equals a new renderer's render of the same options.
    fresh = meshhaze.render(FIELD, [FLOOR], camera_position=(3.0, 1.0, 1.5), spp=2, **QUICK)
    assert np.array_equal(side, fresh)
    # A saved illumination read again gives the same views.
    renderer.save_illumination(tmp_path / "sample.mhi")
    again = meshhaze.Renderer(FIELD, [FLOOR], illumination=tmp_path / "sample.mhi", **QUICK)
    assert again.is_illuminated
    assert np.array_equal(again.render(), front)
    loaded = meshhaze.Renderer(FIELD, [FLOOR], **QUICK).load_illumination(tmp_path / "sample.mhi")
    assert np.array_equal(loaded.render(camera_position=(3.0, 1.0, 1.5), spp=2), side)
    assert "sigma" in renderer.scene and "nodes: 12236" in renderer.info()


def test_a_matplotlib_colour_map_is_its_control_points(tmp_path):
    from matplotlib.colors import ListedColormap

    preset = tmp_path / "red_blue.json"
    preset.write_text('[{"Name": "red-blue", "ColorSpace": "RGB", '
                      '"RGBPoints": [0, 1, 0, 0, 1, 0, 0, 1]}]')
    by_object = meshhaze.render(FIELD, cmap=ListedColormap(["red", "blue"]), **QUICK)
    by_preset = meshhaze.render(FIELD, colormap=preset, **QUICK)
    assert np.array_equal(by_object, by_preset)
    assert not np.array_equal(by_object, meshhaze.render(FIELD, **QUICK))


def test_pyvista_opacity_transfers_reach_the_density(cli, tmp_path):
    from pyvista.plotting.tools import opacity_transfer_function

    plain = meshhaze.render(FIELD, **QUICK)
    # 'linear' is meshhaze's own map: the same bits.
    assert np.array_equal(meshhaze.render(FIELD, opacity="linear", **QUICK), plain)
    sigmoid = meshhaze.render(FIELD, opacity="sigmoid", **QUICK)
    assert not np.array_equal(sigmoid, plain)
    # PyVista's table on fewer of its samples: within one 8-bit step of all 256 of them.
    table = opacity_transfer_function("sigmoid", 256) / 255.0
    knots = np.asarray(_opacity("sigmoid"))
    assert 2 <= knots.size < 256
    u = np.linspace(0, 1, 256)
    assert np.max(np.abs(np.interp(u, np.linspace(0, 1, knots.size), knots) - table)) <= 1 / 255 + 1e-12
    # The full table renders within the noise of the fewer knots' render.
    full = meshhaze.render(FIELD, opacity=list(table), **QUICK)
    assert abs(float(full.mean()) / float(sigmoid.mean()) - 1) < 0.02
    # The command line's flag with the same factors: the same bits.
    cli(FIELD, "--rays", 20000, "--size", "96x72", "--opacity", ",".join(repr(float(x)) for x in knots),
        "-o", tmp_path / "cli.exr")
    assert sigmoid.exr() == (tmp_path / "cli.exr").read_bytes()
    # A reversed ramp puts the haze where the values are low: another picture.
    reversed_ = meshhaze.render(FIELD, opacity=[1.0, 0.0], **QUICK)
    assert abs(float(reversed_.mean()) / float(plain.mean()) - 1) > 0.05


def test_images_do_not_depend_on_the_thread_count():
    one = meshhaze.render(FIELD, threads=1, **QUICK)
    two = meshhaze.render(FIELD, threads=2, **QUICK)
    assert np.array_equal(one, two)


def test_progress_reaches_the_callback_and_other_threads_run_meanwhile():
    calls = []
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
            stop.wait(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    try:
        meshhaze.render(FIELD, rays=200000, size=(96, 72),
                        progress=lambda stage, done, total: calls.append((stage, done, total)))
    finally:
        stop.set()
        counter.join()
    stages = {stage for stage, _, _ in calls}
    assert "pass 1: photons" in stages and "pass 2: render" in stages, stages
    assert all(0 <= done <= total for _, done, total in calls)
    # The GIL was released while rendering: the counting thread kept running.
    assert ticks[0] > 20, ticks


def test_a_callback_that_raises_stops_the_render_with_its_exception():
    class Enough(Exception):
        pass

    def progress(stage, done, total):
        raise Enough(stage)

    with pytest.raises(Enough):
        meshhaze.render(FIELD, rays=2_000_000, size=(96, 72), progress=progress)


def test_save_writes_any_array_and_checks_the_path(tmp_path):
    ramp = np.linspace(0, 1, 24 * 16 * 3, dtype=np.float32).reshape(16, 24, 3)
    assert meshhaze.save(ramp, tmp_path / "ramp.exr") is None
    assert isinstance(meshhaze.save(ramp, tmp_path / "ramp.png", exposure=0.0), float)
    assert (tmp_path / "ramp.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="png|exr"):
        meshhaze.save(ramp, tmp_path / "ramp.tif")
    with pytest.raises(ValueError, match="height, width, 3"):
        meshhaze.save(np.zeros((4, 4)), tmp_path / "flat.png")
