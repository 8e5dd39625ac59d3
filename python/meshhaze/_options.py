"""Keyword options to scene-file entries (the JSON the native renderer reads).

Every option is a scene file's entry under its own name (docs/cli.md lists them), written as
Python values: numbers, sequences, strings. A few take more convenient forms here: suns,
lamps and sky instead of the ``lights`` table, ``size=(W, H)``, colours as "#RRGGBB" or
"R:G:B" strings, a matplotlib colour map object, and PyVista's names for the same things.
Unknown options and values of the wrong form are refused with ValueError, naming them.
"""

from __future__ import annotations

import numbers
import os
from typing import Any, Iterable, Mapping

import numpy as np

from . import _native

# PyVista's names (add_volume, add_mesh) for the same options.
ALIASES = {"scalars": "array", "clim": "range", "cmap": "colormap", "log_scale": "log"}

# Options that are lights, merged into the `lights` entry.
LIGHTS = ("suns", "lamps", "sky")

# Entries that are colours (a number, [r, g, b] linear, or a colour string).
COLOURS = {"reflectance", "background"}

# Entries that are paths.
PATHS = {"camera"}

# Entries given as the arguments, not as options.
ARGUMENTS = {"field", "surfaces", "series"}

# Entries taken as they are (after numpy values become Python ones): every scene entry the
# native side knows but those read above. Orbits and camera paths among them are refused
# there with the reason (one view per call).
PLAIN = set(_native.SCENE_ENTRIES) - COLOURS - PATHS - ARGUMENTS - {
    "colormap", "bands", "lights", "opacity"}


def _plain(value: Any) -> Any:
    """A value as JSON holds it: numpy scalars and arrays become Python numbers and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _colour(value: Any, what: str) -> Any:
    """A colour: a number, (r, g, b) linear, or "#RRGGBB" / "R:G:B" (as the command line)."""
    if isinstance(value, str):
        try:
            return list(_native.parse_colour(value))
        except ValueError as e:
            raise ValueError(f"{what}: {e}") from None
    return _plain(value)


def _numbers(value: Any, what: str, counts: Iterable[int]) -> list:
    items = _plain(value)
    counts = tuple(counts)
    if isinstance(items, numbers.Real) and not isinstance(items, bool):
        items = [items]
    if not isinstance(items, list) or len(items) not in counts or not all(
        isinstance(x, numbers.Real) and not isinstance(x, bool) for x in items
    ):
        wanted = " or ".join(str(c) for c in counts)
        raise ValueError(f"{what} = {value!r}: {wanted} numbers")
    return [float(x) for x in items]


def _many(value: Any) -> list:
    """One light or a list of them: a list whose first item is a number is one light."""
    value = _plain(value)
    if isinstance(value, (dict, numbers.Real, str)):
        return [value]
    if isinstance(value, list) and value and isinstance(value[0], numbers.Real):
        return [value]
    return list(value)


def _with_colour(light: dict, colour: Any, what: str) -> dict:
    if colour is not None:
        light["color"] = _colour(colour, what)
    return light


def _sun(item: Any) -> dict:
    if isinstance(item, dict):
        light = {"kind": "sun", **item}
        return _with_colour(light, light.pop("color", None), "suns: color")
    *v, colour = item if item and isinstance(item[-1], str) else (*item, None)
    v = _numbers(v, "suns", (3, 4))
    light = {"kind": "sun", "direction": v[:3], "irradiance": v[3] if len(v) == 4 else 1.0}
    return _with_colour(light, colour, "suns: color")


def _lamp(item: Any) -> dict:
    if isinstance(item, dict):
        kind = "goniometric" if "file" in item else "lamp"
        light = {"kind": kind, **item}
        if kind == "goniometric":
            light["file"] = os.fspath(light["file"])
        return _with_colour(light, light.pop("color", None), "lamps: color")
    *v, colour = item if item and isinstance(item[-1], str) else (*item, None)
    v = _numbers(v, "lamps", (4, 9))
    light = {"kind": "lamp", "position": v[:3], "intensity": v[3]}
    if len(v) == 9:
        light["spot"] = {"axis": v[4:7], "angle": v[7], "exponent": v[8]}
    return _with_colour(light, colour, "lamps: color")


def _sky(item: Any) -> dict:
    if isinstance(item, dict):
        light = {"kind": "sky", **item}
        return _with_colour(light, light.pop("color", None), "sky: color")
    if isinstance(item, numbers.Real):
        return {"kind": "sky", "radiance": float(item)}
    *v, colour = item if item and isinstance(item[-1], str) else (*item, None)
    v = _numbers(v, "sky", (1,))
    return _with_colour({"kind": "sky", "radiance": v[0]}, colour, "sky: color")


def _band(item: Any) -> dict:
    item = _plain(item)
    if isinstance(item, dict):
        band = dict(item)
        if "color" in band:
            band["color"] = _colour(band["color"], "bands: color")
        return band
    if isinstance(item, list) and len(item) == 3:
        return {"range": _numbers(item[:2], "bands", (2,)), "color": _colour(item[2], "bands: color")}
    return {"range": _numbers(item, "bands", (2,))}


def _colormap(value: Any, entries: dict) -> None:
    """A colour map: a name, a preset file or one colour as the command line takes them,
    else matplotlib's map of that name; or a matplotlib colour map object (sampled at its
    own resolution, up to 1024 points, interpolated in RGB)."""
    if isinstance(value, (str, os.PathLike)):
        text = os.fspath(value)
        matplotlib_map = None if _native.is_colour_map(text) else _matplotlib_map(text)
        if matplotlib_map is None:
            entries["colormap"] = text
            return
        value = matplotlib_map
    if callable(value) and hasattr(value, "N"):
        n = max(2, min(int(value.N), 1024))
        x = np.linspace(0.0, 1.0, n)
        rgba = np.asarray(value(x), dtype=float)
        entries["colormap"] = str(getattr(value, "name", "matplotlib"))
        entries["colormap_points"] = [[float(u), *map(float, c[:3])] for u, c in zip(x, rgba)]
        return
    raise ValueError(f"colormap = {value!r}: a name, a preset file, a colour or a matplotlib colour map")


def _matplotlib_map(name: str) -> Any:
    """matplotlib's colour map of that name, where matplotlib is there and has one."""
    try:
        import matplotlib
    except ImportError:
        return None
    try:
        return matplotlib.colormaps[name]
    except KeyError:
        return None


# Knots of an opacity transfer, as PyVista samples one (its n_colors), and the knot counts
# tried for fewer (n - 1 divides 255, so that every knot is one of PyVista's samples).
OPACITY_KNOTS = 256
FEWER_KNOTS = (2, 4, 6, 16, 18, 52, 86)


def _fewest_knots(table: np.ndarray) -> np.ndarray:
    """The fewest evenly spaced knots of PyVista's 8-bit table whose linear interpolation
    stays within one step of 8 bits (1/255) of every sample: the table as PyVista's own
    resolution holds it, with far fewer bends to split segments at (a staircase of 256
    quantised samples bends at almost every one)."""
    u = np.linspace(0.0, 1.0, table.size)
    for n in FEWER_KNOTS:
        knots = table[np.round(np.linspace(0, table.size - 1, n)).astype(int)]
        if np.max(np.abs(np.interp(u, np.linspace(0.0, 1.0, n), knots) - table)) <= 1.0 / 255 + 1e-12:
            return knots
    return table


def _opacity(value: Any) -> Any:
    """PyVista's opacity transfer (``add_volume``'s ``opacity``) as the density's factor at
    evenly spaced points of the window: a name ('linear', 'linear_r', 'geom', 'sigmoid',
    'sigmoid_5', 'foreground', ... as PyVista computes them, on the fewest of its samples
    that keep it within one 8-bit step) or a list of values in [0, 1] spread over the
    window (taken as given). None for 'linear', which is meshhaze's own map."""
    if isinstance(value, str) and value == "linear":
        return None
    try:
        from pyvista.plotting.tools import opacity_transfer_function
    except ImportError:
        opacity_transfer_function = None
    if isinstance(value, str):
        if opacity_transfer_function is not None:
            try:
                table = opacity_transfer_function(value, OPACITY_KNOTS) / 255.0
            except (KeyError, ValueError) as e:
                raise ValueError(f"opacity = {value!r}: {e}") from None
            table = _fewest_knots(np.asarray(table, dtype=float))
        elif value == "linear_r":
            table = np.linspace(1.0, 0.0, OPACITY_KNOTS)
        else:
            raise ValueError(f"opacity = {value!r}: PyVista names this transfer; install pyvista, "
                             "or give the values as a list")
        return [float(x) for x in table]
    values = np.asarray(_plain(value), dtype=float).reshape(-1)
    if values.size < 2 or not np.all(np.isfinite(values)) or values.min() < 0 or values.max() > 1:
        raise ValueError(f"opacity = {value!r}: a name, or at least 2 values in [0, 1]")
    if values.size > 1024:
        values = np.interp(np.linspace(0, 1, 1024), np.linspace(0, 1, values.size), values)
    return [float(x) for x in values]


def scene_entries(options: Mapping[str, Any], surfaces: Any) -> dict:
    """The scene entries of keyword options (and the surfaces' paths)."""
    entries: dict = {}
    lights: list = []
    for name, value in options.items():
        if value is None:
            continue
        key = ALIASES.get(name, name)
        if key in entries:
            raise ValueError(f"{name}: given twice (as {key} too)")
        if key in LIGHTS:
            make = {"suns": _sun, "lamps": _lamp, "sky": _sky}[key]
            lights.extend(make(item) for item in _many(value))
        elif key == "colormap":
            _colormap(value, entries)
        elif key == "opacity":
            table = _opacity(value)
            if table is not None:
                entries["opacity"] = table
        elif key == "bands":
            entries["bands"] = [_band(b) for b in _plain(value)]
        elif key == "lights":
            lights.extend(_plain(value))
        elif key in COLOURS:
            entries[key] = _colour(value, key)
        elif key in PATHS:
            entries[key] = os.fspath(value)
        elif key in PLAIN:
            entries[key] = _plain(value)
        elif key in ARGUMENTS:
            raise ValueError(f"{key}: give the field and the surfaces as the arguments")
        else:
            known = sorted(set(_native.SCENE_ENTRIES) - ARGUMENTS | set(ALIASES) | set(LIGHTS)
                           | {"scene", "threads"})
            raise ValueError(f"unknown option '{name}' (options: {', '.join(known)})")
    if lights:
        entries["lights"] = lights
    if "lights" in entries:
        for light in entries["lights"]:
            if isinstance(light, dict) and isinstance(light.get("color"), str):
                light["color"] = _colour(light["color"], "lights: color")
    paths = [surfaces] if isinstance(surfaces, (str, os.PathLike)) else list(surfaces or ())
    if paths:
        entries["surfaces"] = [os.fspath(p) for p in paths]
    return entries

