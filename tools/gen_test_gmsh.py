#!/usr/bin/env python3
"""Write the Gmsh .msh reader-test files into tests/data/gmsh/.

gmsh itself (Python API, gmsh 4.15.2) is the writer.  One tetrahedral mesh of
the box [0,1] x [0,2] x [0,1] (OCC box, mesh size 0.35, single thread, fixed
random seed), with its boundary triangles, edge lines and corner points kept in
the file (element types 15, 1, 2, 4), and with SPARSE, UNORDERED tags:

    node tags     = a seeded random permutation of 1000 + 7*k   (k = 0..N-1)
    element tags  = a seeded random permutation of 20000 + 5*k  (all elements)

Views (gmsh post-processing API, model-based data, appended to the mesh file):

    "lin"  NodeData, scalar, 2x - 3y + 0.5z + 1           (step 0, time 0)
           and the same view at step 1, time 1.0: 2*(2x - 3y + 0.5z + 1)
    "vec"  NodeData, 3 components, (x, y, z)
    "cid"  ElementData, scalar, value = element tag, tets only

    box_41_ascii.msh    MSH 4.1 ASCII      box_41_binary.msh   MSH 4.1 binary
    box_22_ascii.msh    MSH 2.2 ASCII      box_22_binary.msh   MSH 2.2 binary
    expected.json       reference values (see tests/data/README.md)

Every file is read back with gmsh (must give exactly the reference values, up
to the ASCII rounding noted below) and with meshio 5.3.5 (what meshio can and
cannot read is recorded in expected.json, not worked around).

Run from the repository root:   python3 tools/gen_test_gmsh.py [--out tests/data/gmsh]
"""

import argparse
import contextlib
import io
import json
import os
import re
import sys
import tempfile
import traceback

from gmsh_files import write_with_views

import numpy as np

BOX = (1.0, 2.0, 1.0)
MESH_SIZE = 0.35
SEED = 20240611
NODE_TAG0, NODE_STEP = 1000, 7
ELEM_TAG0, ELEM_STEP = 20000, 5
MODEL = "box"

FILES = [
    # name, MshFileVersion, Binary
    ("box_41_ascii.msh", 4.1, 0),
    ("box_41_binary.msh", 4.1, 1),
    ("box_22_ascii.msh", 2.2, 0),
    ("box_22_binary.msh", 2.2, 1),
]


def lin_field(p):
    return 2.0 * p[:, 0] - 3.0 * p[:, 1] + 0.5 * p[:, 2] + 1.0


def g16(x):
    """What gmsh prints for a double in ASCII files ("%.16g")."""
    return float("%.16g" % x)


# --------------------------------------------------------------------------- writing

def build_and_write(out):
    """Mesh, renumber, add views, write the four files.  Returns the reference
    data taken from the gmsh API (before writing)."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.model.add(MODEL)
        gmsh.model.occ.addBox(0, 0, 0, *BOX)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", MESH_SIZE)
        gmsh.option.setNumber("Mesh.MeshSizeMax", MESH_SIZE)
        gmsh.model.mesh.generate(3)

        rng = np.random.default_rng(SEED)
        old_n, _, _ = gmsh.model.mesh.getNodes()
        new_n = NODE_TAG0 + NODE_STEP * rng.permutation(len(old_n))
        gmsh.model.mesh.renumberNodes(old_n, new_n)
        _, etags, _ = gmsh.model.mesh.getElements()
        old_e = np.concatenate(etags)
        new_e = ELEM_TAG0 + ELEM_STEP * rng.permutation(len(old_e))
        gmsh.model.mesh.renumberElements(old_e, new_e)

        # Reference data from the API, in storage (= MSH 4.1 file) order.
        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        node_tags = [int(t) for t in node_tags]
        coords = coords.reshape(-1, 3)
        counts = {}
        for dim, tag in gmsh.model.getEntities():
            for t, et, _ in zip(*gmsh.model.mesh.getElements(dim, tag)):
                counts[str(int(t))] = counts.get(str(int(t)), 0) + len(et)
        tet_tags, tet_nodes = gmsh.model.mesh.getElementsByType(4)
        tet_tags = [int(t) for t in tet_tags]
        tets = tet_nodes.reshape(-1, 4).astype(np.int64).tolist()
        # Element order of every entity/type block in storage order (for MSH 2.2).
        elem_order = []
        for dim, tag in gmsh.model.getEntities():
            for t, et, _ in zip(*gmsh.model.mesh.getElements(dim, tag)):
                elem_order.extend(int(e) for e in et)

        lin = lin_field(coords)
        v_lin = gmsh.view.add("lin")
        gmsh.view.addModelData(v_lin, 0, MODEL, "NodeData", node_tags,
                               lin[:, None].tolist(), time=0.0, numComponents=1)
        gmsh.view.addModelData(v_lin, 1, MODEL, "NodeData", node_tags,
                               (2.0 * lin)[:, None].tolist(), time=1.0, numComponents=1)
        v_vec = gmsh.view.add("vec")
        gmsh.view.addModelData(v_vec, 0, MODEL, "NodeData", node_tags,
                               coords.tolist(), time=0.0, numComponents=3)
        v_cid = gmsh.view.add("cid")
        gmsh.view.addModelData(v_cid, 0, MODEL, "ElementData", tet_tags,
                               [[float(t)] for t in tet_tags], time=0.0, numComponents=1)

        for name, version, binary in FILES:
            path = os.path.join(out, name)
            # $MeshFormat, ..., $Elements, then the views, without a second copy of the mesh.
            write_with_views(gmsh, path, (v_lin, v_vec, v_cid), version, binary)
    finally:
        gmsh.finalize()

    ref = {
        "node_tags": node_tags,
        "coords": coords,
        "tets": tets,
        "tet_tags": tet_tags,
        "counts": counts,
        "lin": lin,
        "elem_order": elem_order,
    }
    return ref


# --------------------------------------------------------------------------- reading back

SECTION_RE = re.compile(rb"(?:^|(?<=\n))\$([A-Za-z]+)(?=\r?\n)")


def sections(path):
    """$Section names in file order ($End... lines included), scanning bytes."""
    with open(path, "rb") as f:
        data = f.read()
    names = [m.group(1).decode() for m in SECTION_RE.finditer(data)]
    # Sanity: properly paired, no stray '$' match inside binary data.
    stack = []
    for n in names:
        if n.startswith("End"):
            assert stack and stack.pop() == n[3:], (path, names)
        else:
            assert not stack, (path, names)
            stack.append(n)
    assert not stack, (path, names)
    return ["$" + n for n in names]


def gmsh_readback(path):
    """Nodes, tets, counts and views as gmsh itself reads them from `path`."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        nt, xyz, _ = gmsh.model.mesh.getNodes()
        nodes = {int(t): tuple(map(float, c)) for t, c in zip(nt, xyz.reshape(-1, 3))}
        counts = {}
        for dim, tag in gmsh.model.getEntities():
            for t, et, _ in zip(*gmsh.model.mesh.getElements(dim, tag)):
                counts[str(int(t))] = counts.get(str(int(t)), 0) + len(et)
        tt, tn = gmsh.model.mesh.getElementsByType(4)
        views = []
        for v in gmsh.view.getTags():
            name = gmsh.option.getString("View[%d].Name" % gmsh.view.getIndex(v))
            nsteps = int(gmsh.option.getNumber("View[%d].NbTimeStep" % gmsh.view.getIndex(v)))
            for s in range(nsteps):
                dtype, tags, data, time, ncomp = gmsh.view.getModelData(v, s)
                views.append({"name": name, "step": s, "type": dtype, "time": time,
                              "ncomp": ncomp,
                              "values": {int(t): [float(x) for x in d]
                                         for t, d in zip(tags, data)}})
        return {"nodes": nodes, "counts": counts, "tet_tags": [int(t) for t in tt],
                "tets": tn.reshape(-1, 4).astype(np.int64).tolist(), "views": views}
    finally:
        gmsh.finalize()


def max_rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def check_gmsh(path, exp, ascii_):
    """Compare gmsh's reading of `path` with the expected block `exp`.
    Binary: bit-exact.  ASCII: exactly float('%.16g' % value)."""
    r = gmsh_readback(path)
    conv = g16 if ascii_ else float
    assert set(r["nodes"]) == set(int(t) for t in exp["nodes"]), path
    for t, c in exp["nodes"].items():
        assert r["nodes"][int(t)] == tuple(conv(x) for x in c), (path, t)
    assert r["tets"] == exp["tets"] and r["tet_tags"] == exp["tet_tags"], path
    assert r["counts"] == exp["counts"], path
    want = {("lin", 0): exp["views"]["lin"], ("vec", 0): exp["views"]["vec"],
            ("cid", 0): exp["views"]["cid"], ("lin", 1): exp["views"]["lin_step1"]}
    got = {(v["name"], v["step"]): v for v in r["views"]}
    assert set(got) == set(want), (path, list(got))
    for key, vals in want.items():
        v = got[key]
        assert v["time"] == (1.0 if key[1] == 1 else 0.0), (path, key, v["time"])
        assert set(v["values"]) == set(int(t) for t in vals), (path, key)
        for t, x in vals.items():
            x = x if isinstance(x, list) else [x]
            assert v["values"][int(t)] == [conv(y) for y in x], (path, key, t)
    return r


def _last_frame(exc):
    tb = traceback.extract_tb(exc.__traceback__)[-1]
    return "%s:%d %s" % ("/".join(tb.filename.split(os.sep)[-2:]), tb.lineno, tb.name)


def meshio_readback(path, exp, ascii_, line_key):
    """What meshio 5.3.5 makes of the file. Never raises; returns a summary."""
    import meshio

    res = {}
    sink = io.StringIO()
    try:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            m = meshio.read(path)
    except BaseException as e:  # record, do not work around (meshio.read may sys.exit)
        res["ok"] = False
        res["error"] = "%s: %s" % (type(e).__name__, e)
        # meshio.read swallows ReadError and exits; ask its gmsh reader for the cause.
        try:
            meshio.gmsh.read(path)
        except Exception as e2:
            res["cause"] = "%s(%s) at %s" % (type(e2).__name__, e2, _last_frame(e2))
        return res
    res["ok"] = True
    res["points"] = int(len(m.points))
    res["cell_blocks"] = [[c.type, int(len(c.data))] for c in m.cells]
    ntet = sum(len(c.data) for c in m.cells if c.type == "tetra")
    res["tetra"] = int(ntet)
    res["tetra_count_ok"] = ntet == len(exp["tets"])
    res["point_data"] = {k: list(np.shape(v)) for k, v in m.point_data.items()}
    res["cell_data"] = {k: [list(np.shape(a)) for a in v] for k, v in m.cell_data.items()}

    # meshio keeps the file's node order: point i <-> i-th node of the $Nodes section.
    conv = g16 if ascii_ else float
    order = exp["node_tags_in_file_order"]
    pts = np.array([[conv(x) for x in exp["nodes"][str(t)]] for t in order])
    res["points_equal_file_order"] = bool(m.points.shape == pts.shape
                                          and np.array_equal(m.points, pts))
    if not res["points_equal_file_order"]:
        return res
    idx = {t: i for i, t in enumerate(order)}
    want_tets = np.array([[idx[n] for n in tet] for tet in exp["tets"]])
    got = [c.data for c in m.cells if c.type == "tetra"]
    res["tets_equal"] = bool(got and np.array_equal(np.concatenate(got), want_tets))

    # Candidate orders for a point array: node file order, or the order of the
    # data lines (ascending gmsh tag; for 2.2 that is ascending 4.1 tag).
    by_line = sorted(order, key=lambda t: line_key[t])

    def classify(a, view):
        a = np.asarray(a).reshape(len(order), -1)
        for label, o in (("file node order (correct)", order),
                         ("data-line order (tags ignored: WRONG nodes)", by_line)):
            for step, name in ((0, view), (1, view + "_step1")):
                if name not in exp["views"]:
                    continue
                w = np.array([conv(x) for t in o
                              for x in np.atleast_1d(exp["views"][name][str(t)])])
                if np.array_equal(a.ravel(), w):
                    return "%s values, %s" % (name, label)
        return "matches nothing"

    for k in ("lin", "vec"):
        if k in m.point_data:
            res[k] = classify(m.point_data[k], k)
    if "cid" in m.cell_data:
        blocks = [(c.type, np.asarray(a).reshape(-1))
                  for c, a in zip(m.cells, m.cell_data["cid"])]
        tet_vals = [a for t, a in blocks if t == "tetra"]
        cid = np.array([exp["views"]["cid"][str(t)] for t in exp["tet_tags"]])
        res["cid_tetra_equal"] = bool(tet_vals and np.array_equal(
            np.concatenate(tet_vals), cid))
    return res


def strip_element_data(src, dst):
    """Copy of src without the $ElementData block (diagnostic for meshio only)."""
    with open(src, "rb") as f:
        data = f.read()
    i = data.index(b"\n$ElementData\n") + 1
    j = data.index(b"$EndElementData\n", i) + len(b"$EndElementData\n")
    with open(dst, "wb") as f:
        f.write(data[:i] + data[j:])


def check_data_line_order(path, key):
    """ASCII: the data lines of every $NodeData/$ElementData block are in
    ascending key order (key: node number in the file -> gmsh's own tag)."""
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    nblocks = 0
    while i < len(lines):
        if lines[i] == "$NodeData":
            ns = int(lines[i + 1])
            nr = int(lines[i + 2 + ns])
            ni = int(lines[i + 3 + ns + nr])
            ints = [int(x) for x in lines[i + 4 + ns + nr:i + 4 + ns + nr + ni]]
            start = i + 4 + ns + nr + ni
            tags = [int(l.split()[0]) for l in lines[start:start + ints[2]]]
            assert lines[start + ints[2]] == "$EndNodeData", path
            k = [key[t] for t in tags]
            assert k == sorted(k), path
            nblocks += 1
        i += 1
    assert nblocks == 3, (path, nblocks)


def header_lines(path, section, n):
    """First n lines after the first `section` line (ASCII files only)."""
    with open(path) as f:
        lines = f.read().split("\n")
    i = lines.index(section)
    return lines[i:i + n + 1]


# --------------------------------------------------------------------------- main

def compact_json(obj):
    """json.dumps(indent=1) with lists of numbers kept on one line."""
    text = json.dumps(obj, indent=1)
    text = re.sub(r"\[\s+([-+0-9.eE,\s]+?)\s+\]",
                  lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    assert json.loads(text) == obj
    return text + "\n"


def expected_blocks(ref):
    tags, coords = ref["node_tags"], ref["coords"]
    lin = ref["lin"]
    e41 = {
        "node_tags_in_file_order": tags,
        "nodes": {str(t): [float(x) for x in c] for t, c in zip(tags, coords)},
        "tets": ref["tets"],
        "tet_tags": ref["tet_tags"],
        "counts": ref["counts"],
        "views": {
            "lin": {str(t): float(v) for t, v in zip(tags, lin)},
            "vec": {str(t): [float(x) for x in c] for t, c in zip(tags, coords)},
            "cid": {str(t): float(t) for t in ref["tet_tags"]},
            "lin_step1": {str(t): float(2.0 * v) for t, v in zip(tags, lin)},
        },
    }
    # MSH 2.2: gmsh writes nodes 1..N in storage order and elements 1..M in
    # entity order (the numbers, not the tags).  Values stay the same numbers.
    nmap = {t: i + 1 for i, t in enumerate(tags)}
    emap = {t: i + 1 for i, t in enumerate(ref["elem_order"])}
    e22 = {
        "node_tags_in_file_order": list(range(1, len(tags) + 1)),
        "nodes": {str(nmap[t]): v for t, v in zip(tags, e41["nodes"].values())},
        "tets": [[nmap[n] for n in tet] for tet in ref["tets"]],
        "tet_tags": [emap[t] for t in ref["tet_tags"]],
        "counts": ref["counts"],
        "views": {
            k: {str((emap if k == "cid" else nmap)[int(t)]): v for t, v in d.items()}
            for k, d in e41["views"].items()
        },
        "node_number_of_41_tag": {str(t): nmap[t] for t in tags},
        "element_number_of_41_tag": {str(t): emap[t] for t in ref["elem_order"]},
    }
    return e41, e22


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("tests", "data", "gmsh"),
                    help="output directory (default: tests/data/gmsh)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    import gmsh
    import meshio

    ref = build_and_write(args.out)
    e41, e22 = expected_blocks(ref)

    # ASCII rounding: gmsh prints doubles with %.16g, not always round-trip.
    allvals = np.concatenate([ref["coords"].ravel(), ref["lin"], 2.0 * ref["lin"]])
    g = np.array([g16(x) for x in allvals])
    n_diff = int(np.sum(g != allvals))
    ascii_err = max_rel(g, allvals)
    ascii_ulp = float(np.max(np.abs(g - allvals) / np.spacing(np.abs(allvals))))

    secs, mio, mio_nocid, files = {}, {}, {}, {}
    for name, version, binary in FILES:
        path = os.path.join(args.out, name)
        exp = e41 if version == 4.1 else e22
        check_gmsh(path, exp, ascii_=not binary)
        secs[name] = sections(path)
        key = ({t: t for t in ref["node_tags"]} if version == 4.1 else
               {i + 1: t for i, t in enumerate(ref["node_tags"])})
        if not binary:
            check_data_line_order(path, key)
        mio[name] = meshio_readback(path, exp, not binary, key)
        with tempfile.TemporaryDirectory() as tmp:
            stripped = os.path.join(tmp, name)
            strip_element_data(path, stripped)
            mio_nocid[name] = meshio_readback(stripped, exp, not binary, key)
        files[name] = {"size": os.path.getsize(path), "Mesh.MshFileVersion": version,
                       "Mesh.Binary": binary,
                       "reference": "top level" if version == 4.1 else "msh22"}

    tags = np.array(ref["node_tags"])
    notes = [
        "Written by gmsh %s: gmsh.write(file) for the mesh (Mesh.SaveAll 0, no physical "
        "groups, so every element is saved), then PostProcessing.SaveMesh 0 and "
        "gmsh.view.write(v, file, append=True) for the views lin, vec, cid in that order."
        % gmsh.__version__,
        "MSH 4.1 files keep the sparse tags: node tags are a random permutation of "
        "1000+7k (min %d, max %d), not in file order; element tags a permutation of "
        "20000+5k over all %d elements." % (tags.min(), tags.max(), len(ref["elem_order"])),
        "MSH 2.2 files do NOT keep the tags: gmsh renumbers nodes 1..N in storage order and "
        "elements 1..M in entity order (points, lines, triangles, tets); $NodeData and "
        "$ElementData use those numbers too. Mesh.Renumber 0 does not change this. The "
        "reference for the 2.2 files is the 'msh22' block (same coordinates and values; "
        "'cid' values are still the 4.1 element tags, so there cid != element number).",
        "Each view.write call also writes an $InterpolationScheme section "
        "(PostProcessing.SaveInterpolationMatrices 1, gmsh default) before the data blocks, "
        "in ASCII even in binary files; a reader must skip it. No second $MeshFormat "
        "(SaveMesh 0).",
        "View 'lin' has 2 steps: gmsh writes two $NodeData blocks with the same name "
        "\"lin\": real tag = time (0 / 1), integer tags = step (0 / 1), components (1), "
        "count (N), partition (0). $NodeData/$ElementData headers: 1 string tag (name), "
        "1 real tag (time), 4 integer tags (step, components, count, partition 0) in both "
        "2.2 and 4.1. Data lines are '<tag> <values>' in ascending order of gmsh's internal "
        "tag (4.1: ascending tag, not node storage order; 2.2: ascending 4.1 tag, so the 2.2 "
        "numbers in the data lines are NOT ascending, e.g. the first $NodeData line is node "
        "%d). Readers must use the tag of each line."
        % e22["node_number_of_41_tag"][str(min(ref["node_tags"]))],
        "$ElementData 'cid' (tets only) has 2 string tags: \"cid\" and "
        "\"INTERPOLATION_SCHEME\" (the name of the preceding $InterpolationScheme); the "
        "$NodeData blocks have only the name.",
        "Binary 4.1: int32 1 after the '4.1 1 8' line; $Nodes/$Elements/data bodies binary "
        "little-endian (size_t = 8-byte counts/tags in $Nodes/$Elements, entity headers int32 "
        "dim/tag/(parametric|type) + size_t count); data lines are int32 tag + doubles after "
        "an ASCII tag header. Binary 2.2: node = int32 number + 3 doubles; every element is "
        "its own block: int32 header (type, 1, 2 tags) + int32 number, physical 0, "
        "elementary, nodes (681 headers). A newline follows each binary body.",
        "ASCII 4.1 element, $Entities and interpolation-matrix lines end with a space.",
        "ASCII files print doubles with %%.16g, which is not always round-trip: %d of %d "
        "coordinate/lin values differ from the float64 in this file (by up to %g ulp, max "
        "rel %.2e); binary files are bit-exact. The ASCII files hold exactly "
        "float('%%.16g' %% v); compare them with a tolerance (or round the reference "
        "the same way)." % (n_diff, len(allvals), ascii_ulp, ascii_err),
        "Each file was read back by gmsh (nodes, tets, counts, all views equal) and by "
        "meshio %s (results under 'meshio'): meshio reads none of the four files. ASCII: "
        "ValueError, it cannot hold $ElementData that covers only the tets. Binary: its "
        "binary $NodeData reader requires the data-line tags to be exactly 1..N in order "
        "(ReadError, then meshio.read calls sys.exit(1)). 'meshio_without_cid' is a "
        "diagnostic on temporary copies with the $ElementData block cut out (not committed): "
        "the ASCII files then load with the right points and tets, but meshio ignores the "
        "tag of each data line, so 'lin'/'vec' land on the wrong nodes, and the second "
        "\"lin\" block (step 1) overwrites the first; the binary files still fail."
        % meshio.__version__,
    ]

    expected = {
        "written_by": "tools/gen_test_gmsh.py (gmsh %s, meshio %s, numpy %s)"
        % (gmsh.__version__, meshio.__version__, np.__version__),
        "mesh": "OCC box [0,1]x[0,2]x[0,1], Mesh.MeshSizeMin/Max %g, NumThreads 1, "
                "RandomSeed 1; renumberNodes/renumberElements with numpy seed %d"
                % (MESH_SIZE, SEED),
        "files": files,
        **{k: v for k, v in e41.items()},
        "msh22": e22,
        "sections": secs,
        "meshio": mio,
        "meshio_without_cid": mio_nocid,
        "notes": " ".join(notes),
    }
    with open(os.path.join(args.out, "expected.json"), "w", newline="\n") as f:
        f.write(compact_json(expected))

    # Summary
    print("nodes %d, tets %d, counts %s" % (len(tags), len(ref["tets"]), ref["counts"]))
    print("node tags %d..%d, file order sorted: %s" % (
        tags.min(), tags.max(), bool(np.all(np.diff(tags) > 0))))
    tt = np.array(ref["tet_tags"])
    print("tet tags %d..%d" % (tt.min(), tt.max()))
    print("ascii %%.16g differs for %d/%d values, max rel %.3g" % (n_diff, len(allvals),
                                                                  ascii_err))
    for name, *_ in FILES:
        print("%-20s %7d B  %s" % (name, files[name]["size"], " ".join(secs[name])))
        print("    meshio:", json.dumps(mio[name]))
    a41 = os.path.join(args.out, "box_41_ascii.msh")
    for name, *_ in FILES:
        print("    meshio w/o cid:", json.dumps(mio_nocid[name]))
    print("\n".join(header_lines(a41, "$NodeData", 10)))
    print("\n".join(header_lines(a41, "$ElementData", 10)))
    print("expected.json", os.path.getsize(os.path.join(args.out, "expected.json")), "B")
    return 0


if __name__ == "__main__":
    sys.exit(main())
