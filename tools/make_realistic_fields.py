#!/usr/bin/env python3
"""Write two solver-like test fields: a steel L-bracket's von Mises stress and a can combustor's pressure.

gmsh (OCC, single-threaded, fixed seed and sizes) meshes an L-bracket (100 mm arm, 8 mm thick,
6 mm inner fillet, two bolt holes) as curved tetra10 and a 0.30 m can combustor (swirler annulus,
liner with six dilution pipes, conical contraction to a throat pipe) as linear tetra. The bracket's
linear elasticity (steel; bolt-hole walls clamped, 1 kN down on the arm's end face) and the
combustor's potential flow (Laplace for phi: inflow speeds on the swirler and dilution faces, phi = 0
at the outlet) are assembled here with numpy/scipy and solved by block-Jacobi conjugate gradients.
Written as node arrays: `von_Mises` (Pa; element stress at each element's 10 nodes, averaged over the
elements sharing the node) in `bracket_von_mises.vtu`, and `p` (Pa; Bernoulli p_t - rho |v|^2 / 2
with the volume-averaged nodal velocity, outlet mean 101325 Pa) in `combustor_pressure.vtu`. Both are
meshio binary VTU (zlib), read back with meshio and VTK; reruns give byte-identical files. From the
repository root:

    python3 tools/make_realistic_fields.py --size small --out tests/data
    python3 tools/make_realistic_fields.py --size large --out target/bench-data
"""

import argparse
import os
import time

import gmsh
import meshio
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import vtk
from vtk.util.numpy_support import vtk_to_numpy

SEED = 20260301

# Mesh sizes per --size: the bracket's far size and its size at the fillet and holes (m), the
# combustor's largest and smallest sizes (m) and its elements per 2 pi of surface curvature.
MESH_SIZES = {
    "small": dict(bracket_max=0.009, bracket_min=0.0035,
                  combustor_max=0.020, combustor_min=0.009, combustor_curvature=7),
    "large": dict(bracket_max=0.0036, bracket_min=0.0011,
                  combustor_max=0.0050, combustor_min=0.0018, combustor_curvature=20),
}

# Bracket geometry (metres) and load case.
ARM_LENGTH, FLANGE_HEIGHT, WIDTH, THICKNESS = 0.100, 0.080, 0.050, 0.008
FILLET_RADIUS = 0.006
HOLE_RADIUS, HOLE_Z, HOLE_YS = 0.0045, 0.055, (0.0125, 0.0375)
YOUNG, POISSON = 210e9, 0.3
TIP_FORCE = np.array([0.0, 0.0, -1000.0])  # N, over the arm's end face x = ARM_LENGTH

# Combustor geometry (metres, axis = z, swirler face at z = Z_INLET) and flow.
Z_INLET, Z_LINER, Z_CONE, Z_THROAT, Z_OUTLET = -0.03, 0.0, 0.16, 0.22, 0.27
R_HUB, R_SWIRLER, R_LINER, R_THROAT = 0.015, 0.035, 0.075, 0.030
DILUTION_Z, DILUTION_R, DILUTION_COUNT, DILUTION_TIP = 0.10, 0.008, 6, 0.095
FILLET_SWIRLER, FILLET_CONE, FILLET_DILUTION = 0.003, 0.012, 0.003
U_SWIRLER, U_DILUTION = 20.0, 30.0  # m/s into the domain
RHO, P_OUTLET = 1.2, 101325.0  # kg/m^3 (cold air), Pa


# ----------------------------------------------------------------------------- solving


def triangle_areas(points, tris):
    """Areas of the (flat) triangles with corner point indices tris[:, :3]."""
    p0, p1, p2 = (points[tris[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)


def solve_spd(matrix, rhs, block=1, rtol=1e-10):
    """x with matrix @ x = rhs (symmetric positive definite): conjugate gradients preconditioned
    by the inverse of the matrix's block x block diagonal (block Jacobi; block 3 = one node)."""
    a = sp.bsr_matrix(matrix, blocksize=(block, block))
    a.sort_indices()
    nb = a.shape[0] // block
    rows = np.repeat(np.arange(nb), np.diff(a.indptr))
    on_diag = rows == a.indices
    diag = np.zeros((nb, block, block))
    diag[rows[on_diag]] = a.data[on_diag]
    precond = sp.bsr_matrix((np.linalg.inv(diag), np.arange(nb), np.arange(nb + 1)), shape=a.shape)
    if block == 1:
        a, precond = a.tocsr(), precond.tocsr()
    x, info = spla.cg(a, rhs, rtol=rtol, maxiter=50000, M=precond)
    residual = np.linalg.norm(rhs - a @ x) / np.linalg.norm(rhs)
    assert info == 0 and residual < 1e-7, f"CG did not converge: info {info}, relative residual {residual:.2e}"
    return x


# ----------------------------------------------------------------------------- gmsh


def gmsh_start(name):
    gmsh.initialize(["-nt", "1"])
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", SEED)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay surfaces
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay volumes
    gmsh.model.add(name)


def entities_in_box(lo, hi, dim=2, eps=1e-6):
    """Tags of the model's curves (dim 1) or surfaces (dim 2) lying inside the box [lo, hi] grown by eps."""
    box = [*(np.asarray(lo) - eps), *(np.asarray(hi) + eps)]
    return [tag for _, tag in gmsh.model.getEntitiesInBoundingBox(*box, dim=dim)]


def volume_mesh(cell_type, nodes_per_cell):
    """Points and cells (0-based, VTK node order) of the mesh's tetrahedra of gmsh type cell_type,
    plus a lookup from gmsh node tags to point indices."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    types, _, conn = gmsh.model.mesh.getElements(3)
    (cells,) = [c for t, c in zip(types, conn) if t == cell_type]
    cells = cells.reshape(-1, nodes_per_cell)
    used = np.unique(cells)  # tags of the nodes the tetrahedra use, sorted
    order = np.argsort(tags)
    points = coords.reshape(-1, 3)[order][np.searchsorted(tags[order], used)]

    def lookup(node_tags):
        return np.searchsorted(used, np.asarray(node_tags, dtype=used.dtype))

    cells = lookup(cells)
    if nodes_per_cell == 10:
        # gmsh's type 11 has nodes 8 and 9 on edges (2,3) and (1,3); VTK the other way round.
        cells[:, [8, 9]] = cells[:, [9, 8]]
    return points, cells, lookup


def surface_triangles(surface_tags, lookup):
    """Point indices of the mesh triangles on the given surfaces: (n, 3), or (n, 6) at order 2
    (3 corners, then the mid-edge nodes of edges 01, 12, 20)."""
    tris = []
    for tag in surface_tags:
        types, _, conn = gmsh.model.mesh.getElements(2, tag)
        tris += [c.reshape(-1, {2: 3, 9: 6}[t]) for t, c in zip(types, conn) if t in (2, 9)]
    return lookup(np.concatenate(tris))


def surface_nodes(surface_tags, lookup):
    """Point indices of all mesh nodes on the given surfaces (and their boundary curves)."""
    nodes = [gmsh.model.mesh.getNodes(2, tag, includeBoundary=True)[0] for tag in surface_tags]
    return np.unique(lookup(np.concatenate(nodes)))


def size_field_near(surface_tags, size_min, size_max, dist_min, dist_max):
    """Background mesh size: size_min within dist_min of the surfaces, growing to size_max."""
    dist = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(dist, "SurfacesList", surface_tags)
    gmsh.model.mesh.field.setNumber(dist, "Sampling", 40)
    thr = gmsh.model.mesh.field.add("Threshold")
    gmsh.model.mesh.field.setNumber(thr, "InField", dist)
    gmsh.model.mesh.field.setNumber(thr, "SizeMin", size_min)
    gmsh.model.mesh.field.setNumber(thr, "SizeMax", size_max)
    gmsh.model.mesh.field.setNumber(thr, "DistMin", dist_min)
    gmsh.model.mesh.field.setNumber(thr, "DistMax", dist_max)
    gmsh.model.mesh.field.setAsBackgroundMesh(thr)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)


# ----------------------------------------------------------------------------- bracket


def mesh_bracket(size_max, size_min):
    """Tetra10 mesh of the L-bracket, the clamped nodes (bolt-hole walls) and the end-face triangles."""
    gmsh_start("bracket")
    try:
        occ = gmsh.model.occ
        arm = occ.addBox(0, 0, 0, ARM_LENGTH, WIDTH, THICKNESS)
        flange = occ.addBox(0, 0, 0, THICKNESS, WIDTH, FLANGE_HEIGHT)
        (body,), _ = occ.fuse([(3, arm)], [(3, flange)])
        occ.synchronize()
        t = THICKNESS
        body = occ.fillet([body[1]], entities_in_box((t, 0, t), (t, WIDTH, t), dim=1), [FILLET_RADIUS])
        holes = [(3, occ.addCylinder(-0.001, y, HOLE_Z, t + 0.002, 0, 0, HOLE_RADIUS)) for y in HOLE_YS]
        occ.cut(body, holes)
        occ.synchronize()

        r = HOLE_RADIUS
        hole_surfs = [s for y in HOLE_YS for s in entities_in_box((0, y - r, HOLE_Z - r), (t, y + r, HOLE_Z + r))]
        fillet_surfs = entities_in_box((t, 0, t), (t + FILLET_RADIUS, WIDTH, t + FILLET_RADIUS))
        end_surfs = entities_in_box((ARM_LENGTH, 0, 0), (ARM_LENGTH, WIDTH, t))
        assert len(hole_surfs) >= 2 and len(fillet_surfs) == 1 and len(end_surfs) == 1
        size_field_near(hole_surfs + fillet_surfs, size_min, size_max, 0.002, 0.025)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)
        gmsh.model.mesh.generate(3)

        points, cells, lookup = volume_mesh(11, 10)
        return points, cells, surface_nodes(hole_surfs, lookup), surface_triangles(end_surfs, lookup)
    finally:
        gmsh.finalize()


# Barycentric-style natural coordinates (r, s, t) of the tetra10 nodes, VTK order.
TET10_NODES = np.array([
    [0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
    [0.5, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0], [0, 0, 0.5], [0.5, 0, 0.5], [0, 0.5, 0.5],
])
TET10_EDGES = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]  # VTK nodes 4..9


def tet10_shape_gradients(rst):
    """d N_i / d(r, s, t) of the 10 quadratic shape functions at points rst (q, 3) -> (q, 10, 3)."""
    r, s, t = rst.T
    lam = np.stack([1 - r - s - t, r, s, t], axis=1)  # (q, 4)
    dlam = np.array([[-1, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)  # (4, 3)
    grads = np.empty((len(rst), 10, 3))
    for i in range(4):  # corners: L_i (2 L_i - 1)
        grads[:, i] = (4 * lam[:, i] - 1)[:, None] * dlam[i]
    for k, (i, j) in enumerate(TET10_EDGES):  # mid-edge nodes: 4 L_i L_j
        grads[:, 4 + k] = 4 * (lam[:, i, None] * dlam[j] + lam[:, j, None] * dlam[i])
    return grads


def physical_gradients(points, cells, ref_grads):
    """Shape-function gradients in x, y, z (m, q, 10, 3) and Jacobian determinants (m, q)."""
    xe = points[cells]  # (m, 10, 3)
    jac = np.einsum("mna,qnb->mqab", xe, ref_grads)  # dx_a / dr_b
    det = np.linalg.det(jac)
    inv = np.linalg.inv(jac)  # dr_b / dx_a
    return np.einsum("qnb,mqba->mqna", ref_grads, inv), det


def strain_matrix(grads):
    """Voigt strain-displacement matrices B (..., 6, 30) from gradients (..., 10, 3); dofs node-major."""
    b = np.zeros(grads.shape[:-2] + (6, 30))
    gx, gy, gz = grads[..., 0], grads[..., 1], grads[..., 2]
    b[..., 0, 0::3], b[..., 1, 1::3], b[..., 2, 2::3] = gx, gy, gz
    b[..., 3, 0::3], b[..., 3, 1::3] = gy, gx  # gamma_xy
    b[..., 4, 1::3], b[..., 4, 2::3] = gz, gy  # gamma_yz
    b[..., 5, 0::3], b[..., 5, 2::3] = gz, gx  # gamma_zx
    return b


def elasticity_matrix(young, poisson):
    lam = young * poisson / ((1 + poisson) * (1 - 2 * poisson))
    mu = young / (2 * (1 + poisson))
    d = np.zeros((6, 6))
    d[:3, :3] = lam
    d[np.arange(3), np.arange(3)] += 2 * mu
    d[np.arange(3, 6), np.arange(3, 6)] = mu
    return d


def solve_bracket(points, cells, clamped, end_tri6):
    """Nodal displacements (n, 3) and the node-averaged von Mises stress (n,)."""
    n, d = len(points), elasticity_matrix(YOUNG, POISSON)
    a, b = 0.5854101966249685, 0.1381966011250105  # 4-point, degree-2 Gauss rule on the tet
    gauss = np.array([[b, b, b], [a, b, b], [b, a, b], [b, b, a]])
    dofs = (3 * cells[:, :, None] + np.arange(3)).reshape(len(cells), 30)
    rows, cols = np.broadcast_arrays(dofs[:, :, None], dofs[:, None, :])
    grads, det = physical_gradients(points, cells, tet10_shape_gradients(gauss))
    assert (det > 0).all(), "inverted tetra10"
    bq = strain_matrix(grads)
    ke = np.einsum("mq,mqia,ij,mqjb->mab", det / 24.0, bq, d, bq, optimize=True)
    stiffness = sp.csr_matrix((ke.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * n, 3 * n))

    # Uniform traction over the flat end face: the 6-node triangle's corner loads are 0, mid-edge A/3.
    areas = triangle_areas(points, end_tri6)
    force = np.zeros((n, 3))
    np.add.at(force, end_tri6[:, 3:].ravel(), np.repeat(areas / 3, 3)[:, None] * (TIP_FORCE / areas.sum()))

    free = np.ones(n, bool)
    free[clamped] = False
    free_dofs = np.repeat(free, 3)
    u = np.zeros(3 * n)
    u[free_dofs] = solve_spd(stiffness[free_dofs][:, free_dofs], force.ravel()[free_dofs], block=3)
    u = u.reshape(n, 3)

    # Stress at each element's own nodes, averaged over the elements that share the node.
    grads, _ = physical_gradients(points, cells, tet10_shape_gradients(TET10_NODES))
    strain = np.einsum("mqia,ma->mqi", strain_matrix(grads), u[cells].reshape(len(cells), 30))
    stress = strain @ d.T  # (m, 10, 6): sxx, syy, szz, sxy, syz, szx
    total = np.zeros((n, 6))
    np.add.at(total, cells.ravel(), stress.reshape(-1, 6))
    s = total / np.bincount(cells.ravel(), minlength=n)[:, None]
    von_mises = np.sqrt(0.5 * ((s[:, 0] - s[:, 1]) ** 2 + (s[:, 1] - s[:, 2]) ** 2 + (s[:, 2] - s[:, 0]) ** 2)
                        + 3 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2))
    return u, von_mises


# ----------------------------------------------------------------------------- combustor


def dilution_axes():
    angles = 2 * np.pi * np.arange(DILUTION_COUNT) / DILUTION_COUNT
    return np.stack([np.cos(angles), np.sin(angles)], axis=1)


def mesh_combustor(size_max, size_min, curvature):
    """Tetra mesh of the combustor, the inlet triangles with their inflow speeds, and the outlet nodes."""
    gmsh_start("combustor")
    try:
        occ = gmsh.model.occ
        swirler = occ.addCylinder(0, 0, Z_INLET, 0, 0, Z_LINER - Z_INLET, R_SWIRLER)
        hub = occ.addCylinder(0, 0, Z_INLET - 0.001, 0, 0, Z_LINER - Z_INLET + 0.001, R_HUB)
        (annulus,), _ = occ.cut([(3, swirler)], [(3, hub)])
        liner = occ.addCylinder(0, 0, Z_LINER, 0, 0, Z_CONE - Z_LINER, R_LINER)
        cone = occ.addCone(0, 0, Z_CONE, 0, 0, Z_THROAT - Z_CONE, R_LINER, R_THROAT)
        throat = occ.addCylinder(0, 0, Z_THROAT, 0, 0, Z_OUTLET - Z_THROAT, R_THROAT)
        r0 = R_LINER - 0.005  # the dilution pipes start inside the liner wall
        pipes = [occ.addCylinder(r0 * cx, r0 * cy, DILUTION_Z, (DILUTION_TIP - r0) * cx,
                                 (DILUTION_TIP - r0) * cy, 0, DILUTION_R) for cx, cy in dilution_axes()]
        (body,), _ = occ.fuse([annulus], [(3, v) for v in [liner, cone, throat, *pipes]])
        occ.synchronize()

        # Round the convex edges, where potential flow would be singular, and the liner-cone corner.
        def circle(radius, z):
            return entities_in_box((-radius, -radius, z), (radius, radius, z), dim=1)

        rounds = [(circle(R_SWIRLER, Z_LINER), FILLET_SWIRLER),  # swirler exit and hub edges
                  (circle(R_LINER, Z_CONE), FILLET_CONE), (circle(R_THROAT, Z_THROAT), FILLET_CONE)]
        for cx, cy in dilution_axes():  # where each dilution pipe meets the liner
            c, half = np.array([R_LINER * cx, R_LINER * cy, DILUTION_Z]), DILUTION_R + 0.0015
            rounds.append((entities_in_box(c - half, c + half, dim=1), FILLET_DILUTION))
        curves = [t for edges, _ in rounds for t in edges]
        radii = [r for edges, r in rounds for _ in edges]
        occ.fillet([body[1]], curves, radii)
        occ.synchronize()
        assert len(gmsh.model.getEntities(3)) == 1

        swirler_faces = entities_in_box((-R_SWIRLER, -R_SWIRLER, Z_INLET), (R_SWIRLER, R_SWIRLER, Z_INLET))
        outlet_faces = entities_in_box((-R_THROAT, -R_THROAT, Z_OUTLET), (R_THROAT, R_THROAT, Z_OUTLET))
        dilution_faces = []
        for cx, cy in dilution_axes():
            c = np.array([DILUTION_TIP * cx, DILUTION_TIP * cy, DILUTION_Z])
            dilution_faces += entities_in_box(c - DILUTION_R, c + DILUTION_R)  # the pipe's end disk
        assert len(swirler_faces) == 1 and len(outlet_faces) == 1 and len(dilution_faces) == DILUTION_COUNT

        gmsh.option.setNumber("Mesh.MeshSizeMin", size_min)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size_max)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", curvature)
        gmsh.model.mesh.generate(3)

        points, cells, lookup = volume_mesh(4, 4)
        inlets = [(surface_triangles(swirler_faces, lookup), U_SWIRLER),
                  (surface_triangles(dilution_faces, lookup), U_DILUTION)]
        outlet = surface_nodes(outlet_faces, lookup)
        return points, cells, inlets, outlet
    finally:
        gmsh.finalize()


def solve_combustor(points, cells, inlets, outlet):
    """Nodal velocity (n, 3) of the potential flow and the Bernoulli pressure (n,)."""
    n = len(points)
    xe = points[cells]
    edges = xe[:, 1:] - xe[:, :1]  # (m, 3, 3) rows b-a, c-a, d-a
    det = np.linalg.det(edges)
    assert (det > 0).all(), "inverted tetra"
    inv = np.linalg.inv(edges)  # columns: gradients of the barycentric coords 1..3
    grads = np.concatenate([-inv.sum(axis=2, keepdims=True), inv], axis=2).transpose(0, 2, 1)  # (m, 4, 3)
    volume = det / 6
    ke = volume[:, None, None] * np.einsum("mia,mja->mij", grads, grads)
    rows, cols = np.broadcast_arrays(cells[:, :, None], cells[:, None, :])
    laplace = sp.csr_matrix((ke.ravel(), (rows.ravel(), cols.ravel())), shape=(n, n))

    flux = np.zeros(n)  # d phi / dn = -U (inflow) on the inlet faces: load U * area / 3 per corner
    for tris, speed in inlets:
        np.add.at(flux, tris.ravel(), np.repeat(speed * triangle_areas(points, tris) / 3, 3))
    free = np.ones(n, bool)
    free[outlet] = False
    phi = np.zeros(n)
    phi[free] = solve_spd(laplace[free][:, free].tocsr(), flux[free])

    cell_velocity = np.einsum("mia,mi->ma", grads, phi[cells])
    weight = np.bincount(cells.ravel(), np.repeat(volume, 4), minlength=n)
    velocity = np.stack([np.bincount(cells.ravel(), np.repeat(volume * cell_velocity[:, k], 4), minlength=n)
                         for k in range(3)], axis=1) / weight[:, None]
    dynamic = 0.5 * RHO * (velocity ** 2).sum(axis=1)
    pressure = P_OUTLET + dynamic[outlet].mean() - dynamic
    return velocity, pressure


# ----------------------------------------------------------------------------- output


def write_and_check(path, points, cell_type, cells, name, values):
    """Write the mesh with one point array as binary VTU (zlib), read it back with meshio and VTK
    and compare; return the VTK cell type."""
    mesh = meshio.Mesh(points, [(cell_type, cells.astype(np.int32))], point_data={name: values})
    meshio.write(path, mesh, binary=True, compression="zlib")

    back = meshio.read(path)
    assert np.array_equal(back.points, points) and np.array_equal(back.point_data[name], values)
    assert len(back.cells) == 1 and back.cells[0].type == cell_type and np.array_equal(back.cells[0].data, cells)

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    vtk_type = {"tetra": vtk.VTK_TETRA, "tetra10": vtk.VTK_QUADRATIC_TETRA}[cell_type]
    assert grid.GetNumberOfPoints() == len(points) and grid.GetNumberOfCells() == len(cells)
    assert np.array_equal(vtk_to_numpy(grid.GetPoints().GetData()), points)
    assert (vtk_to_numpy(grid.GetCellTypes()) == vtk_type).all()
    assert np.array_equal(vtk_to_numpy(grid.GetPointData().GetArray(name)), values)
    return vtk_type


def report(path, points, cells, vtk_type, name, values):
    """Print the file's size, counts, bounds and the field's range, percentiles and extremes."""
    q = np.percentile(values, [1, 5, 25, 50, 75, 95, 99])
    lo, hi = points.min(axis=0), points.max(axis=0)
    print(f"{path}: {os.path.getsize(path)} B, {len(points)} nodes, {len(cells)} cells (VTK type {vtk_type})")
    print(f"  bounds x [{lo[0]:.4f}, {hi[0]:.4f}]  y [{lo[1]:.4f}, {hi[1]:.4f}]  z [{lo[2]:.4f}, {hi[2]:.4f}] m")
    print(f"  {name}: min {values.min():.6g}  max {values.max():.6g}")
    print("  percentiles 1/5/25/50/75/95/99: " + " ".join(f"{v:.6g}" for v in q))
    print(f"  max at {np.round(points[values.argmax()], 4)}, min at {np.round(points[values.argmin()], 4)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", choices=sorted(MESH_SIZES), default="small")
    ap.add_argument("--out", default="tests/data")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    sizes = MESH_SIZES[args.size]

    t0 = time.time()
    points, cells, clamped, end_tri6 = mesh_bracket(sizes["bracket_max"], sizes["bracket_min"])
    u, von_mises = solve_bracket(points, cells, clamped, end_tri6)
    path = os.path.join(args.out, "bracket_von_mises.vtu")
    vtk_type = write_and_check(path, points, "tetra10", cells, "von_Mises", von_mises)
    report(path, points, cells, vtk_type, "von_Mises", von_mises)
    print(f"  tip deflection {u[end_tri6.ravel(), 2].mean() * 1e3:.4f} mm, {time.time() - t0:.1f} s")

    t0 = time.time()
    points, cells, inlets, outlet = mesh_combustor(
        sizes["combustor_max"], sizes["combustor_min"], sizes["combustor_curvature"])
    velocity, pressure = solve_combustor(points, cells, inlets, outlet)
    path = os.path.join(args.out, "combustor_pressure.vtu")
    vtk_type = write_and_check(path, points, "tetra", cells, "p", pressure)
    report(path, points, cells, vtk_type, "p", pressure)
    speed = np.linalg.norm(velocity, axis=1)
    print(f"  speed max {speed.max():.2f} m/s, {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main()
