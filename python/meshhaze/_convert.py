"""Fields from what Python programs hold: paths, pyvista datasets, meshio meshes, arrays.

Every mesh becomes VTK's cell list (points, n + 1 offsets, connectivity, VTK cell types)
and its point and cell arrays, in the order the object holds them, which the native side
reads as a reader reads a file: a mesh read by PyVista or meshio renders as its file does.
Arrays already float64 (points, values) or uint64 (cells) and contiguous are handed over
without a copy on the Python side.
"""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from . import _native

# meshio's cell type names and the VTK types. meshio keeps VTK's node order but for a few
# types (the linear wedge takes gmsh's), which `meshio_to_vtk_order` puts back.
MESHIO_TYPES = {
    "vertex": 1, "line": 3, "triangle": 5, "polygon": 7, "quad": 9, "tetra": 10,
    "hexahedron": 12, "wedge": 13, "pyramid": 14, "line3": 21, "triangle6": 22, "quad8": 23,
    "tetra10": 24, "hexahedron20": 25, "wedge15": 26, "pyramid13": 27, "quad9": 28,
    "hexahedron27": 29, "wedge18": 32, "hexahedron24": 33, "triangle7": 34, "line4": 35,
}

# A block of cells of one kind given by its node count alone (Field(points, cells)).
TYPES_BY_NODES = {4: 10, 8: 12, 6: 13, 5: 14, 10: 24, 20: 25}

POLYHEDRON = 42


def _float64(values: Any, tuples: int, what: str) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    elif array.ndim > 2:
        array = array.reshape(array.shape[0], -1)
    if array.shape[0] != tuples:
        raise ValueError(f"{what}: {array.shape[0]} tuples for {tuples}")
    return array


def _uint64(values: Any, what: str) -> np.ndarray:
    array = np.asarray(values)
    if array.size and (not np.issubdtype(array.dtype, np.integer) or array.min() < 0):
        raise ValueError(f"{what}: indices are whole numbers >= 0")
    return np.ascontiguousarray(array.reshape(-1), dtype=np.uint64)


def _arrays(point_data: Mapping, cell_data: Mapping, n_points: int, n_cells: int) -> list:
    """(name, association, values) for every array; strings and other non-numbers skipped."""
    out = []
    for association, data, tuples in (("point", point_data, n_points), ("cell", cell_data, n_cells)):
        for name, values in data.items():
            array = np.asarray(values)
            if not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
                continue
            out.append((str(name), association, _float64(array, tuples, f"{association} array '{name}'")))
    return out


class Field:
    """A field of plain arrays: ``Field(points, cells, values)``.

    ``points``: (n, 3). ``cells``: an (m, k) array of one kind (k = 4 tetrahedra, 8
    hexahedra, 6 wedges, 5 pyramids, 10 quadratic tetrahedra, 20 quadratic hexahedra, in
    VTK's node order), a dict {VTK type or meshio name: (m, k) array}, VTK's
    ``(offsets, connectivity, types)``, or None for scattered samples. ``values``: one value
    per point (the array named ``name``); more arrays by ``point_data`` and ``cell_data``
    (dicts of name: array).
    """

    def __init__(
        self,
        points: Any,
        cells: Any = None,
        values: Any = None,
        *,
        point_data: Optional[Mapping[str, Any]] = None,
        cell_data: Optional[Mapping[str, Any]] = None,
        name: str = "values",
        label: str = "meshhaze.Field",
    ) -> None:
        points = np.ascontiguousarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"{label}: points of shape {points.shape}, not (n, 3)")
        offsets, connectivity, types = _cell_list(cells, label)
        point_data = dict(point_data or {})
        if values is not None:
            point_data = {name: values, **point_data}
        arrays = _arrays(point_data, dict(cell_data or {}), len(points), len(types))
        self.mesh = _native.Mesh.cells(label, points, offsets, connectivity, types, arrays)

    @property
    def counts(self) -> Tuple[int, int]:
        """(points, tets the cells became)."""
        return self.mesh.counts


def _cell_list(cells: Any, label: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    if cells is None:
        return np.zeros(1, np.uint64), np.zeros(0, np.uint64), np.zeros(0, np.uint64)
    if isinstance(cells, tuple) and len(cells) == 3:
        offsets, connectivity, types = cells
        return (_uint64(offsets, f"{label}: offsets"), _uint64(connectivity, f"{label}: connectivity"),
                _uint64(types, f"{label}: types"))
    blocks = []
    for kind, block in cells.items() if isinstance(cells, Mapping) else [(None, cells)]:
        block = np.asarray(block)
        if block.ndim != 2:
            raise ValueError(f"{label}: cells of shape {block.shape}, not (m, nodes per cell)")
        if kind is None:
            kind = TYPES_BY_NODES.get(block.shape[1])
            if kind is None:
                raise ValueError(
                    f"{label}: cells of {block.shape[1]} nodes; give {{VTK type: cells}} for this kind")
        elif isinstance(kind, str):
            if kind not in MESHIO_TYPES:
                raise ValueError(f"{label}: cell type '{kind}' is not one meshhaze reads")
            kind = MESHIO_TYPES[kind]
        blocks.append((int(kind), block))
    return _blocks_as_cell_list(blocks, label)


def _blocks_as_cell_list(blocks: list, label: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """VTK's cell list of blocks (VTK type, (m, k) node indices), in the blocks' order."""
    offsets, connectivity, types = [np.zeros(1, np.uint64)], [], []
    end = 0
    for kind, block in blocks:
        m, k = block.shape
        connectivity.append(_uint64(block, f"{label}: cells"))
        offsets.append(end + k * np.arange(1, m + 1, dtype=np.uint64))
        types.append(np.full(m, kind, np.uint64))
        end += m * k
    return (np.concatenate(offsets), np.concatenate(connectivity) if connectivity else
            np.zeros(0, np.uint64), np.concatenate(types) if types else np.zeros(0, np.uint64))


def _is_pyvista(obj: Any) -> bool:
    return type(obj).__module__.split(".")[0] == "pyvista"


def _from_pyvista(obj: Any) -> Any:
    kind = type(obj).__name__
    if kind == "MultiBlock":
        obj = obj.combine()
        kind = type(obj).__name__
    label = f"pyvista {kind}"
    point_data = {k: obj.point_data[k] for k in obj.point_data.keys()}
    cell_data = {k: obj.cell_data[k] for k in obj.cell_data.keys()}
    if kind in ("ImageData", "UniformGrid"):
        direction = np.asarray(getattr(obj, "direction_matrix", np.eye(3)))
        if not np.allclose(direction, np.eye(3)):
            raise ValueError(f"{label}: a rotated grid (direction matrix not the identity); "
                             "cast it to an UnstructuredGrid")
        dims = [int(d) for d in obj.dimensions]
        cells = int(np.prod([max(d - 1, 1) for d in dims]))
        arrays = _arrays(point_data, cell_data, int(np.prod(dims)), cells)
        # The first point is at origin + offset * spacing (a grid cut from another keeps
        # its extent's start as the offset).
        spacing = np.asarray(obj.spacing, dtype=float)
        first = np.asarray(obj.origin, dtype=float) + np.asarray(getattr(obj, "offset", (0, 0, 0))) * spacing
        return _native.Mesh.lattice(label, dims, [float(x) for x in first],
                                    [float(x) for x in spacing], arrays)
    if kind != "UnstructuredGrid":
        obj = obj.cast_to_unstructured_grid()
        point_data = {k: obj.point_data[k] for k in obj.point_data.keys()}
        cell_data = {k: obj.cell_data[k] for k in obj.cell_data.keys()}
    types = np.asarray(obj.celltypes, dtype=np.uint64)
    offsets = np.asarray(getattr(obj, "cell_offsets", None) if hasattr(obj, "cell_offsets")
                         else obj.offset, dtype=np.uint64)
    connectivity = np.asarray(obj.cell_connectivity, dtype=np.uint64)
    if (types == POLYHEDRON).any():
        offsets, connectivity = _polyhedra_as_face_streams(obj, types, offsets, connectivity)
    arrays = _arrays(point_data, cell_data, obj.n_points, obj.n_cells)
    points = np.ascontiguousarray(obj.points, dtype=np.float64)
    return _native.Mesh.cells(label, points, offsets, connectivity, types, arrays)


def _polyhedra_as_face_streams(obj: Any, types, offsets, connectivity):
    """The cell list with each polyhedron's nodes replaced by its face stream (the number of
    faces, then each face's point count and points), as legacy files and .vtu readers give."""
    new_offsets = [0]
    parts = []
    for c, cell_type in enumerate(types):
        if cell_type == POLYHEDRON:
            faces = obj.get_cell(c).faces
            stream = [len(faces)]
            for face in faces:
                ids = list(face.point_ids)
                stream += [len(ids), *ids]
            part = np.asarray(stream, dtype=np.uint64)
        else:
            part = connectivity[offsets[c]:offsets[c + 1]]
        parts.append(part)
        new_offsets.append(new_offsets[-1] + len(part))
    return np.asarray(new_offsets, dtype=np.uint64), np.concatenate(parts).astype(np.uint64)


def _is_meshio(obj: Any) -> bool:
    return type(obj).__module__.split(".")[0] == "meshio"


def _from_meshio(obj: Any) -> Any:
    from meshio._vtk_common import meshio_to_vtk_order

    label = "meshio Mesh"
    cells = []
    for block in obj.cells:
        if block.type.startswith("polyhedron"):
            raise ValueError(f"{label}: polyhedron cells; read the file by its path instead")
        if block.type not in MESHIO_TYPES:
            raise ValueError(f"{label}: cell type '{block.type}' is not one meshhaze reads")
        data = np.asarray(block.data)
        order = meshio_to_vtk_order(block.type)
        if order is not None:
            data = data[:, order]
        cells.append((MESHIO_TYPES[block.type], data))
    offsets, connectivity, types = _blocks_as_cell_list(cells, label)
    n_cells = len(types)
    cell_data = {}
    for name, per_block in obj.cell_data.items():
        parts = [np.asarray(p) for p in per_block]
        if parts:
            cell_data[name] = np.concatenate([p.reshape(len(p), -1) for p in parts])
    arrays = _arrays(dict(obj.point_data), cell_data, len(obj.points), n_cells)
    points = np.ascontiguousarray(obj.points, dtype=np.float64)
    if points.shape[1] == 2:
        points = np.ascontiguousarray(np.column_stack([points, np.zeros(len(points))]))
    return _native.Mesh.cells(label, points, offsets, connectivity, types, arrays)


def source_of(field: Any) -> Any:
    """What the native renderer takes for `field`: a path, or a native mesh (its arrays are
    chosen as a file's are)."""
    if isinstance(field, (str, os.PathLike)):
        return os.fspath(field)
    if isinstance(field, Field):
        return field.mesh
    if isinstance(field, _native.Mesh):
        return field
    if _is_pyvista(field):
        return _from_pyvista(field)
    if _is_meshio(field):
        return _from_meshio(field)
    raise ValueError(
        f"the field: {type(field).__name__} is not a path, a pyvista dataset, a meshio Mesh "
        "or a meshhaze.Field")
