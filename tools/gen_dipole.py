#!/usr/bin/env python3
"""Generate the meshhaze benchmark field: a softened electric dipole in a box.

Domain: the box [-1, 1]^3 (metres).
Field:  two point charges, q1 = +1 at (0, 0, +0.35) and q2 = -1 at (0, 0, -0.35),
        softening eps = 0.08:

            E(x) = sum_i q_i (x - c_i) / (|x - c_i|^2 + eps^2)^(3/2)

Point data, in this order (so the FIRST point array is the vector):
    "E"            3-component float64 vector
    "E_magnitude"  scalar float64, |E|

Output: VTK legacy BINARY, version 5.1 layout (OFFSETS/CONNECTIVITY), written by
meshio.  meshio 5.3.5 always writes the 5.1 OFFSETS/CONNECTIVITY arrays as
vtktypeint64 (it forces ">i8"), so int32 connectivity is not available.

Two mesh modes:
  * default (gmsh): an unstructured tetrahedral mesh from the gmsh Python API,
    graded finer near the two charges with a MathEval background size field
    h(x) = s * min(0.25, 0.02 + 0.35 * min(r1, r2)), r_i = |x - c_i|.
    The scale s is chosen from an empirical fit N(s) ~ 5260 s^-2.93 and then
    corrected once by re-meshing if the count is more than 10 % off target.
    Targets below 300k tets use gmsh's classic Delaunay (Algorithm3D=1);
    larger targets use HXT (Algorithm3D=10), ~6x faster (1M tets in ~5 s).
    gmsh runs single-threaded by default, which makes both bit-reproducible;
    --threads 2 does NOT give identical bytes with HXT (and is no faster here).
  * --lattice: a jittered, graded lattice split into Kuhn simplices
    (6 tets per cube, all sharing the cube's main diagonal), built with numpy.
    Fast for any size and always bit-reproducible.

Every tet is written with positive orientation, det[b-a, c-a, d-a] > 0.

Examples:
    python3 tools/gen_dipole.py                       # meshes/dipole.vtk, ~68k tets
    python3 tools/gen_dipole.py --tets 1000000 -o target/bench-data/dipole_L.vtk
    python3 tools/gen_dipole.py --lattice --tets 10000000 -o target/bench-data/dipole_XL.vtk
"""

import argparse
import os
import sys
import time

import numpy as np

CHARGES = np.array([[0.0, 0.0, 0.35], [0.0, 0.0, -0.35]])
Q = np.array([1.0, -1.0])
EPS = 0.08
BOX_MIN, BOX_MAX = -1.0, 1.0

# Empirical fit of the gmsh Delaunay tet count vs. size-field scale s.
FIT_C = {"delaunay": 5260.0, "hxt": 4530.0}
FIT_P = 2.93


def dipole_field(points):
    """E at each point (n, 3) -> (n, 3), float64."""
    e = np.zeros_like(points, dtype=np.float64)
    for q, c in zip(Q, CHARGES):
        d = points - c
        r2 = np.einsum("ij,ij->i", d, d) + EPS * EPS
        e += q * d / (r2 ** 1.5)[:, None]
    return e


def signed_volumes6(points, tets):
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)


def orient_positive(points, tets):
    v = signed_volumes6(points, tets)
    neg = v < 0
    tets = tets.copy()
    tets[neg, 2], tets[neg, 3] = tets[neg, 3].copy(), tets[neg, 2].copy()
    return tets, int(neg.sum()), int((v == 0).sum())


# --------------------------------------------------------------------------- gmsh
def gmsh_mesh(scale, algo3d, threads, verbose=False):
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 1 if verbose else 0)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", threads)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.model.add("dipole_box")
        gmsh.model.occ.addBox(BOX_MIN, BOX_MIN, BOX_MIN,
                              BOX_MAX - BOX_MIN, BOX_MAX - BOX_MIN, BOX_MAX - BOX_MIN)
        gmsh.model.occ.synchronize()

        def dist_expr(c):
            # mathex does not accept "z--0.35": write the shift with its own sign.
            terms = [f"({v}{-ci:+.17g})^2" for v, ci in zip("xyz", c)]
            return "Sqrt(" + "+".join(terms) + ")"

        r1, r2 = dist_expr(CHARGES[0]), dist_expr(CHARGES[1])
        fld = gmsh.model.mesh.field.add("MathEval")
        gmsh.model.mesh.field.setString(
            fld, "F", f"{scale!r}*Min(0.25, 0.02+0.35*Min({r1},{r2}))")
        gmsh.model.mesh.field.setAsBackgroundMesh(fld)
        for opt in ("Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature",
                    "Mesh.MeshSizeExtendFromBoundary"):
            gmsh.option.setNumber(opt, 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)        # Frontal-Delaunay 2D
        gmsh.option.setNumber("Mesh.Algorithm3D", algo3d)
        gmsh.option.setNumber("Mesh.Optimize", 1)
        gmsh.model.mesh.generate(3)

        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        coords = coords.reshape(-1, 3)
        etypes, _, enodes = gmsh.model.mesh.getElements(3)
        tets_tags = None
        for t, n in zip(etypes, enodes):
            if t == 4:  # 4-node tetrahedron
                tets_tags = n.reshape(-1, 4)
        if tets_tags is None:
            raise RuntimeError("gmsh produced no tetrahedra")
    finally:
        gmsh.finalize()

    # Keep only nodes used by tets, numbered in increasing gmsh tag order.
    order = np.argsort(node_tags)
    node_tags, coords = node_tags[order], coords[order]
    used = np.unique(tets_tags)
    keep = np.isin(node_tags, used)
    node_tags, coords = node_tags[keep], coords[keep]
    tets = np.searchsorted(node_tags, tets_tags).astype(np.int64)
    return np.ascontiguousarray(coords, dtype=np.float64), tets


def build_gmsh(target, algo, threads):
    if algo == "auto":
        algo = "delaunay" if target < 300_000 else "hxt"
    algo3d = {"delaunay": 1, "hxt": 10}[algo]
    scale = (FIT_C[algo] / target) ** (1.0 / FIT_P)
    t0 = time.time()
    pts, tets = gmsh_mesh(scale, algo3d, threads)
    print(f"  gmsh {algo} pass 1: s={scale:.5f} -> {len(tets)} tets "
          f"({time.time() - t0:.1f} s)")
    if abs(len(tets) / target - 1.0) > 0.10:
        scale *= (len(tets) / target) ** (1.0 / FIT_P)
        t0 = time.time()
        pts, tets = gmsh_mesh(scale, algo3d, threads)
        print(f"  gmsh {algo} pass 2: s={scale:.5f} -> {len(tets)} tets "
              f"({time.time() - t0:.1f} s)")
    return pts, tets, f"gmsh-{algo}"


# ------------------------------------------------------------------------ lattice
def graded_axis(n_cells, centers, amp=6.0, width=0.18):
    """n_cells+1 monotone coordinates in [-1, 1], denser near `centers`."""
    t = np.linspace(BOX_MIN, BOX_MAX, 20001)
    dens = np.ones_like(t)
    for c in centers:
        dens += amp * np.exp(-((t - c) / width) ** 2)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(t))])
    cdf /= cdf[-1]
    x = np.interp(np.linspace(0.0, 1.0, n_cells + 1), cdf, t)
    x[0], x[-1] = BOX_MIN, BOX_MAX
    return x


def build_lattice(target, seed):
    n = max(1, int(round((target / 6.0) ** (1.0 / 3.0))))
    ax_xy = graded_axis(n, [0.0])
    ax_z = graded_axis(n, [CHARGES[0, 2], CHARGES[1, 2]])
    X, Y, Z = np.meshgrid(ax_xy, ax_xy, ax_z, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)

    # Jitter: up to +-15 % of the local spacing, tangential only on the boundary.
    rng = np.random.default_rng(seed)
    i, j, k = np.meshgrid(np.arange(n + 1), np.arange(n + 1), np.arange(n + 1),
                          indexing="ij")
    idx = [i.ravel(), j.ravel(), k.ravel()]
    for dim, ax in enumerate((ax_xy, ax_xy, ax_z)):
        h = np.diff(ax)
        ii = idx[dim]
        local = np.minimum(h[np.clip(ii - 1, 0, n - 1)], h[np.clip(ii, 0, n - 1)])
        jit = rng.uniform(-0.15, 0.15, size=len(pts)) * local
        jit[(ii == 0) | (ii == n)] = 0.0
        pts[:, dim] += jit

    def vid(a, b, c):
        return (a * (n + 1) + b) * (n + 1) + c

    ci, cj, ck = (g.ravel() for g in np.meshgrid(np.arange(n), np.arange(n),
                                                 np.arange(n), indexing="ij"))
    # Cube corners v[bits]: bit0 -> +x, bit1 -> +y, bit2 -> +z.
    v = [vid(ci + (b & 1), cj + ((b >> 1) & 1), ck + ((b >> 2) & 1)) for b in range(8)]
    # Kuhn: one tet per permutation of the axes, path 0 -> 7.
    perms = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    tets = []
    for p in perms:
        b1 = 1 << p[0]
        b2 = b1 | (1 << p[1])
        odd = p in ((0, 2, 1), (1, 0, 2), (2, 1, 0))
        # Odd axis permutations give negative volume: swap two vertices.
        quad = [v[0], v[b1], v[7], v[b2]] if odd else [v[0], v[b1], v[b2], v[7]]
        tets.append(np.stack(quad, axis=1))
    tets = np.concatenate(tets, axis=0).astype(np.int64)
    return pts, tets, "lattice-kuhn"


# --------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tets", type=int, default=68000,
                    help="target tet count (roughly; default 68000)")
    ap.add_argument("-o", "--output", default="meshes/dipole.vtk")
    ap.add_argument("--lattice", action="store_true",
                    help="jittered graded Kuhn lattice (numpy) instead of gmsh")
    ap.add_argument("--algo", choices=["auto", "delaunay", "hxt"], default="auto",
                    help="gmsh 3D algorithm (auto: delaunay < 300k tets <= hxt)")
    ap.add_argument("--threads", type=int, default=1,
                    help="gmsh threads (default 1; >1 is not bit-reproducible)")
    ap.add_argument("--seed", type=int, default=20240611, help="lattice jitter seed")
    args = ap.parse_args(argv)

    import meshio

    t0 = time.time()
    if args.lattice:
        pts, tets, mode = build_lattice(args.tets, args.seed)
    else:
        pts, tets, mode = build_gmsh(args.tets, args.algo, args.threads)
    tets, n_flipped, n_zero = orient_positive(pts, tets)
    if args.lattice and (n_flipped or n_zero):
        sys.exit(f"lattice jitter tangled the mesh ({n_flipped} inverted, "
                 f"{n_zero} flat tets); lower the jitter")
    t_mesh = time.time() - t0

    E = dipole_field(pts)
    Emag = np.linalg.norm(E, axis=1)

    out_dir = os.path.dirname(args.output)
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)
    mesh = meshio.Mesh(points=pts, cells=[("tetra", tets)],
                       point_data={"E": E, "E_magnitude": Emag})  # order matters
    t1 = time.time()
    meshio.write(args.output, mesh, file_format="vtk", binary=True)
    t_write = time.time() - t1

    size = os.path.getsize(args.output)
    vol = signed_volumes6(pts, tets) / 6.0
    print(f"mode          : {mode}")
    print(f"output        : {args.output}")
    print(f"nodes         : {len(pts)}")
    print(f"tets          : {len(tets)} (target {args.tets})")
    print(f"re-oriented   : {n_flipped} tets flipped to positive, {n_zero} zero-volume")
    print(f"volume        : total {vol.sum():.9f} (box = 8), min tet {vol.min():.3e}")
    print(f"file size     : {size} bytes ({size / 2**20:.2f} MiB)")
    print(f"|E| min / max : {Emag.min():.6g} / {Emag.max():.6g}")
    print(f"time          : mesh {t_mesh:.2f} s, write {t_write:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
