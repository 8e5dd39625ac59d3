"""meshhaze in Python: scalar fields on meshes rendered as physically lit haze.

    import meshhaze
    image = meshhaze.render("field.vtk", ["floor.obj"], colormap="viridis", size=(640, 480))
    meshhaze.save(image, "field.png")

``render`` returns a :class:`Image`, a numpy array (H, W, 3) of float32 linear radiance.
A field is a path, a pyvista dataset (UnstructuredGrid, ImageData, StructuredGrid, PolyData,
MultiBlock), a meshio Mesh, or :class:`Field` of plain arrays. Options are the command
line's with underscores (``kappa_render``, ``size=(W, H)``); PyVista's names work where they
mean the same (``scalars``, ``clim``, ``cmap``, ``log_scale``). :class:`Renderer` keeps one
pass 1 for many views. docs/python.md has the whole interface.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._convert import Field, source_of
from ._options import scene_entries

__all__ = [
    "Field",
    "Image",
    "Renderer",
    "colormaps",
    "info",
    "render",
    "save",
    "tqdm_progress",
]

__version__ = _native.VERSION

Progress = Callable[[str, int, int], Any]


class Image(np.ndarray):
    """A rendered image: (height, width, 3) float32 linear radiance (W / (m^2 sr)).

    ``report`` is the run's report (a dict: timings per pass, photons, energy, memory, what
    was left out). The image shows itself in Jupyter (``_repr_png_``) as its PNG would.
    Arrays derived from it (slices, arithmetic) are Images without the render's display
    planes: they are displayed from their radiance alone.
    """

    report: Optional[dict]

    def __new__(cls, pixels: np.ndarray, extras: Any = None, report: Optional[dict] = None):
        image = np.asarray(pixels, dtype=np.float32).view(cls)
        image._extras = extras
        image.report = report
        return image

    def __array_finalize__(self, obj: Any) -> None:
        self._extras = None
        self.report = None

    def png(self, exposure: Optional[float] = None) -> bytes:
        """The PNG's bytes, as ``save(image, "x.png")`` writes them."""
        data, _ = _native.encode(_pixels(self), "png", _extras_of(self), exposure)
        return data

    def exr(self) -> bytes:
        """The EXR's bytes (linear radiance, float32), as ``save(image, "x.exr")`` writes them."""
        data, _ = _native.encode(_pixels(self), "exr", None, None)
        return data

    def _repr_png_(self) -> bytes:
        return self.png()


def _pixels(image: np.ndarray) -> np.ndarray:
    pixels = np.ascontiguousarray(np.asarray(image), dtype=np.float32)
    if pixels.ndim != 3:
        raise ValueError(f"an image of shape {pixels.shape}: (height, width, 3) linear radiance")
    return pixels


def _extras_of(image: np.ndarray) -> Any:
    return getattr(image, "_extras", None)


def save(image: np.ndarray, path: Union[str, os.PathLike], exposure: Optional[float] = None) -> Optional[float]:
    """Writes an image by its extension: ``.png`` (exposed, tone-mapped, sRGB, with the
    legend the render asked for) or ``.exr`` (linear radiance, float32), atomically.

    ``exposure`` (EV) overrides the render's; without it a PNG takes the render's own
    (automatic where none was set). Returns the EV a PNG used, None for an EXR. Any
    (H, W, 3) array is accepted; the render's own display planes are used when the array
    is the render's result.
    """
    return _native.write(_pixels(image), os.fspath(path), _extras_of(image), exposure)


class Renderer:
    """One prepared scene: the field loaded once, pass 1 run once, any number of views.

    ``Renderer(field, surfaces=(), **options)`` takes every option of :func:`render`; the
    view options among them (camera, size, spp, exposure, ...) are the default view's.
    ``render(**view_options)`` renders a view, running pass 1 first if none was run or read.
    """

    def __init__(
        self,
        field: Any,
        surfaces: Union[str, os.PathLike, Iterable[Union[str, os.PathLike]]] = (),
        *,
        scene: Optional[Union[str, os.PathLike]] = None,
        illumination: Optional[Union[str, os.PathLike]] = None,
        threads: Optional[int] = None,
        **options: Any,
    ) -> None:
        source = source_of(field)
        entries = scene_entries(options, surfaces)
        self._threads = _threads(threads)
        self._native = _native.Renderer(
            source,
            json.dumps(entries),
            None if scene is None else os.fspath(scene),
            None if illumination is None else os.fspath(illumination),
            self._threads,
        )
        self._source = source
        self._entries = entries

    def illuminate(self, progress: Optional[Progress] = None) -> "Renderer":
        """Runs pass 1 (photons into the optical voxels) and the node shadows."""
        self._native.illuminate(progress, self._threads)
        return self

    def render(self, progress: Optional[Progress] = None, **view_options: Any) -> Image:
        """Renders a view: the scene's own, changed by ``view_options`` (camera_position,
        focal_point, view_up, view_angle, camera, parallel_projection, parallel_scale, size,
        spp, adaptive, seed, background, backdrop, kappa_render, exposure, tonemap,
        exposure_key, legend). Other options change pass 1: they are refused here."""
        view = scene_entries(view_options, ())
        pixels, extras, report = self._native.render(json.dumps(view), progress, self._threads)
        return Image(pixels, extras, json.loads(report))

    def save_illumination(self, path: Union[str, os.PathLike]) -> None:
        """Saves pass 1's result for later runs (``illumination=`` or ``load_illumination``)."""
        self._native.save_illumination(os.fspath(path))

    def load_illumination(self, path: Union[str, os.PathLike]) -> "Renderer":
        """Reads a saved illumination instead of running pass 1; refused if it was made for
        another field, medium, lights or pass-1 settings (naming what differs)."""
        self._native.use_illumination(os.fspath(path))
        return self

    @property
    def is_illuminated(self) -> bool:
        return self._native.is_illuminated

    @property
    def report(self) -> Optional[dict]:
        """The last render's report (None before one)."""
        text = self._native.report
        return json.loads(text) if text else None

    @property
    def scene(self) -> str:
        """The resolved scene as a scene file (TOML) that ``meshhaze --scene`` reads."""
        return self._native.scene

    @property
    def load_report(self) -> str:
        """What loading the field decided: array, time step, cells, values."""
        return self._native.load_report

    def info(self) -> str:
        """What ``meshhaze info`` prints of the field."""
        return _native.info(self._source, json.dumps(_load_entries(self._entries)))


def _load_entries(entries: Mapping[str, Any]) -> dict:
    keys = ("array", "range", "log", "above", "nan", "cell_data", "samples",
            "sample_interpolation", "slab_thickness", "time", "step")
    return {k: entries[k] for k in keys if k in entries}


def _threads(threads: Optional[int]) -> Optional[int]:
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ValueError(f"threads = {threads!r}: a whole number >= 1")
    return int(threads)


def render(
    field: Any,
    surfaces: Union[str, os.PathLike, Iterable[Union[str, os.PathLike]]] = (),
    *,
    progress: Optional[Progress] = None,
    **options: Any,
) -> Image:
    """Renders ``field`` (over ``surfaces``: OBJ or glTF files) as the command line does
    with the same options, and returns the image: (H, W, 3) float32 linear radiance.

    Options: array (or scalars), range (or clim), log (or log_scale), above, sigma, kappa,
    kappa_render, phase, suns, lamps, sky, rays, optical, bins, estimator, camera_position,
    focal_point, view_up, view_angle, size=(W, H), spp, background, seed, threads,
    colormap (or cmap: a name or a matplotlib colour map), bands, method, scene="file.toml",
    and every other entry of a scene file. ``progress(stage, done, total)`` is called
    about ten times a second (see :func:`tqdm_progress`); Ctrl-C interrupts the render.
    """
    return Renderer(field, surfaces, **options).render(progress=progress)


def info(field: Any, **options: Any) -> str:
    """What ``meshhaze info`` prints of a field: counts, arrays, bounds, the window. Takes
    the options that choose and load the array (array, range, log, above, nan, cell_data,
    samples, time, step, ...)."""
    entries = scene_entries(options, ())
    ignored = sorted(set(entries) - set(_load_entries(entries)))
    if ignored:
        raise ValueError(f"info takes the options that load the field, not {', '.join(ignored)}")
    return _native.info(source_of(field), json.dumps(entries))


def colormaps() -> list:
    """The built-in colour maps' names (ParaView's)."""
    return list(_native.colormap_names())


def tqdm_progress(**tqdm_options: Any) -> Progress:
    """A progress callback that shows one tqdm bar per stage (pass 1, node shadows, pass 2)."""
    from tqdm.auto import tqdm

    state: dict = {"stage": None, "bar": None}

    def progress(stage: str, done: int, total: int) -> None:
        bar = state["bar"]
        # A new stage, or the same stage begun again (the next render's pass 2).
        if bar is None or stage != state["stage"] or done < bar.n or state.get("closed"):
            if bar is not None and not state.get("closed"):
                bar.close()
            bar = state["bar"] = tqdm(total=total, desc=stage, **tqdm_options)
            state["stage"], state["closed"] = stage, False
        bar.update(done - bar.n)
        if done >= total:
            bar.close()
            state["closed"] = True

    return progress
