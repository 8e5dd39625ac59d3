//! Readers: the same mesh written by meshio in three legacy VTK layouts and by hand in two
//! TetGen variants loads to the same nodes, tets and values; every kind of bad input gives
//! an error that names the file and the place, and nothing panics.

use std::path::{Path, PathBuf};

use meshhaze::field::{NodalField, Shape};
use meshhaze::io::{ArraySpec, FieldMesh, MeshData, read_mesh_data, vtk_legacy};
use meshhaze::mesh::TetMesh;

mod common;

use common::json_floats as floats;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn read(name: &str) -> MeshData {
    read_mesh_data(&data_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn array<'a>(data: &'a MeshData, name: &str) -> &'a [f64] {
    &data
        .arrays
        .iter()
        .find(|a| a.name == name)
        .unwrap_or_else(|| panic!("no array {name}"))
        .values
}

#[test]
fn every_layout_and_encoding_loads_the_same_mesh() {
    let reference = read("small_51_binary.vtk");
    assert_eq!(reference.nodes.len(), 85);
    assert_eq!(reference.tets.len(), 303);
    for name in [
        "small_51_ascii.vtk",
        "small_42_ascii.vtk",
        "small.node",
        "small0.ele",
    ] {
        let other = read(name);
        assert_eq!(other.nodes, reference.nodes, "{name}: nodes");
        assert_eq!(other.tets, reference.tets, "{name}: tets");
    }
    let lin = array(&reference, "lin");
    for name in ["small_51_ascii.vtk", "small_42_ascii.vtk"] {
        let other = read(name);
        assert_eq!(array(&other, "lin"), lin, "{name}");
        assert_eq!(array(&other, "vec"), array(&reference, "vec"), "{name}");
    }
    // TetGen: attribute 0 is lin, attribute 1 is vec.x.
    assert_eq!(array(&read("small.node"), "0"), lin);
    assert_eq!(array(&read("small0.node"), "0"), lin);
    let vec_x: Vec<f64> = array(&reference, "vec").chunks(3).map(|c| c[0]).collect();
    assert_eq!(array(&read("small.node"), "1"), vec_x.as_slice());
    // lin = 2x - 3y + 0.5z + 1 and vec = position, as written.
    for (i, p) in reference.nodes.iter().enumerate() {
        assert!((lin[i] - (2.0 * p.x - 3.0 * p.y + 0.5 * p.z + 1.0)).abs() < 1e-12);
    }
}

/// The index of the mesh node at `p` (meshes are renumbered on load).
fn node_at(mesh: &TetMesh, p: glam::DVec3) -> u32 {
    mesh.nodes()
        .iter()
        .position(|&q| q == p)
        .expect("a node there") as u32
}

#[test]
fn inverted_tets_are_fixed_on_load() {
    let loaded = FieldMesh::load(
        &data_dir().join("small_42_ascii.vtk"),
        &ArraySpec::default(),
    )
    .unwrap();
    assert_eq!(loaded.mesh.stats().inverted_fixed, 44);
    assert_eq!(loaded.mesh.stats().degenerate, 0);
    loaded.mesh.validate().unwrap();
    let volume = loaded.mesh.quality().total_volume;
    assert!((volume - 2.0).abs() < 1e-12, "{volume}");
}

#[test]
fn scalars_lookup_tables_field_arrays_and_vector_magnitudes() {
    let path = data_dir().join("tiny_field_scalars_lut.vtk");
    let data = read_mesh_data(&path).unwrap();
    assert_eq!(array(&data, "temp"), &[10.0, 11.5, 12.0, -3.25, 100.0]);
    assert_eq!(array(&data, "pressure"), &[0.5, 1.5, 2.5, 3.5, 4.5]);
    assert_eq!(
        data.arrays
            .iter()
            .find(|a| a.name == "velocity")
            .unwrap()
            .components,
        3
    );
    // Default: the first point array.
    let loaded = FieldMesh::load(&path, &ArraySpec::default()).unwrap();
    assert_eq!(loaded.field.name, "temp");
    // A vector array is its magnitude unless a component is asked for.
    let spec: ArraySpec = "velocity".parse().unwrap();
    let loaded = FieldMesh::load(&path, &spec).unwrap();
    assert_eq!(loaded.field.name, "velocity:magnitude");
    // The mesh is renumbered along a Hilbert curve: file node i is found by its position.
    let node = |loaded: &FieldMesh, i: usize| node_at(&loaded.mesh, data.nodes[i]);
    assert!((loaded.field.value(node(&loaded, 3)) - 14f64.sqrt()).abs() < 1e-6);
    let spec: ArraySpec = "velocity:2".parse().unwrap();
    let loaded = FieldMesh::load(&path, &spec).unwrap();
    for (i, want) in [0.0, 0.0, 1.0, -3.0, 0.75].into_iter().enumerate() {
        assert_eq!(loaded.field.value(node(&loaded, i)), want);
    }
    // Interpolation at the centroid of tet 0 is the mean of its node values.
    let mesh = &loaded.mesh;
    let centroid = mesh.tet_points(0).iter().sum::<glam::DVec3>() / 4.0;
    let mean = mesh
        .tet(0)
        .iter()
        .map(|&n| loaded.field.value(n))
        .sum::<f64>()
        / 4.0;
    assert!((loaded.field.interpolate(mesh, 0, centroid).unwrap() - mean).abs() < 1e-12);
}

#[test]
fn the_writer_round_trips_through_the_reader() {
    let reference = read("small_51_binary.vtk");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.vtk");
    let lin = array(&reference, "lin").to_vec();
    vtk_legacy::write(
        &path,
        &reference.nodes,
        &reference.tets,
        &[("lin values", &lin)],
    )
    .unwrap();
    let back = read_mesh_data(&path).unwrap();
    assert_eq!(back.nodes, reference.nodes);
    assert_eq!(back.tets, reference.tets);
    assert_eq!(array(&back, "lin values"), lin.as_slice());
}

/// Writes `bytes` as a file named `name` and returns the load error text.
fn load_error(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    let err = FieldMesh::load(&path, &ArraySpec::default()).expect_err("bad input must be refused");
    let text = err.to_string();
    assert!(text.contains(name), "the error must name the file: {text}");
    text
}

/// `count` copies of `bytes`, each with 4 bytes overwritten at places and with values drawn
/// by xorshift64 from `seed`.
fn corruptions(bytes: &[u8], seed: u64, count: usize) -> impl Iterator<Item = Vec<u8>> + '_ {
    let mut state = seed;
    (0..count).map(move |_| {
        let mut corrupt = bytes.to_vec();
        for _ in 0..4 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = (state % corrupt.len() as u64) as usize;
            corrupt[at] = (state >> 32) as u8;
        }
        corrupt
    })
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(data_dir().join(name)).unwrap()
}

fn replace_once(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let at = bytes
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap_or_else(|| panic!("fixture lacks {from:?}"));
    [&bytes[..at], to.as_bytes(), &bytes[at + from.len()..]].concat()
}

/// small_51_ascii.vtk with the value of node 3 in array 'lin' replaced by nan.
fn nan_in_lin() -> Vec<u8> {
    let text = String::from_utf8(fixture("small_51_ascii.vtk")).unwrap();
    let header = "lin 1 85 double\n";
    let start = text.find(header).unwrap() + header.len();
    let line_end = start + text[start..].find('\n').unwrap();
    let mut values: Vec<&str> = text[start..line_end].split(' ').collect();
    values[3] = "nan";
    format!(
        "{}{}{}",
        &text[..start],
        values.join(" "),
        &text[line_end..]
    )
    .into_bytes()
}

#[test]
fn bad_input_names_the_file_the_place_and_the_problem() {
    let ascii = fixture("small_42_ascii.vtk");
    let binary = fixture("small_51_binary.vtk");
    let cases: Vec<(&str, Vec<u8>, &[&str])> = vec![
        ("empty.vtk", Vec::new(), &["file: the file is empty"]),
        (
            "truncated.vtk",
            binary[..binary.len() / 2].to_vec(),
            &["byte ", "remain"],
        ),
        (
            "truncated_ascii.vtk",
            ascii[..ascii.len() / 2].to_vec(),
            &["line ", "unexpected end of file"],
        ),
        (
            "huge.vtk",
            replace_once(&ascii, "CELLS 303 1515", "CELLS 1000000000000 1515"),
            &["line 7", "1000000000000 cells"],
        ),
        (
            "huge_binary.vtk",
            replace_once(&binary, "CELLS 304 1212", "CELLS 1000000000001 1212"),
            &["byte ", "1000000000001 values announced"],
        ),
        (
            "huge_points.vtk",
            replace_once(&ascii, "POINTS 85 double", "POINTS 1000000000000 double"),
            &["line 5", "remain"],
        ),
        (
            "short_cells.vtk",
            replace_once(&ascii, "CELLS 303 1515", "CELLS 303 1514"),
            &["line ", "cell 302 has 4 points"],
        ),
        (
            "types_count.vtk",
            replace_once(&ascii, "CELL_TYPES 303", "CELL_TYPES 302"),
            &["line 1826", "more values than its header announces"],
        ),
        (
            "nan.vtk",
            nan_in_lin(),
            &["line 1833", "non-finite value (NaN) at node 3"],
        ),
        (
            "text.vtk",
            replace_once(&ascii, "POINTS 85 double\n", "POINTS 85 double\nabc "),
            &["line 6", "'abc', not a number"],
        ),
        (
            "header.vtk",
            b"hello\n".to_vec(),
            &["line 1", "# vtk DataFile Version"],
        ),
        (
            "rectilinear.vtk",
            b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET RECTILINEAR_GRID\n".to_vec(),
            &["RECTILINEAR_GRID", "UNSTRUCTURED_GRID"],
        ),
        (
            "utf8.vtk",
            replace_once(&ascii, "POINTS 85 double", "POINTS 85 \u{fffd}double"),
            &["line 5", "unknown data type"],
        ),
    ];
    for (name, bytes, expected) in cases {
        let text = load_error(name, &bytes);
        for fragment in expected {
            assert!(
                text.contains(fragment),
                "{name}: expected {fragment:?} in: {text}"
            );
        }
    }
}

#[test]
fn an_index_out_of_range_is_named_with_its_cell_and_line() {
    let ascii = String::from_utf8(fixture("small_42_ascii.vtk")).unwrap();
    // The first record is "4\na\nb\nc\nd": replace node a of cell 0.
    let start = ascii.find("CELLS 303 1515\n").unwrap() + "CELLS 303 1515\n".len();
    let line_of_cells = ascii[..start].lines().count();
    let mut lines: Vec<&str> = ascii.lines().collect();
    lines[line_of_cells + 1] = "85";
    let text = load_error("index.vtk", lines.join("\n").as_bytes());
    assert!(
        text.contains(&format!("line {}", line_of_cells + 2)),
        "{text}"
    );
    assert!(
        text.contains("cell 0 references point 85 but the file has 85 points"),
        "{text}"
    );
}

/// The field's range (the default window) is that of the nodes the cells use: a point no
/// cell uses, whatever its value, takes no part.
#[test]
fn the_range_leaves_out_nodes_no_cell_uses() {
    let text = "# vtk DataFile Version 3.0\nunused\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 float\n\
        0 0 0 1 0 0 0 1 0 0 0 1 5 5 5\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n\
        POINT_DATA 5\nSCALARS v double 1\nLOOKUP_TABLE default\n1 2 3 4 100\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unused.vtk");
    std::fs::write(&path, text).unwrap();
    let loaded = FieldMesh::load(&path, &"v".parse().unwrap()).unwrap();
    assert_eq!(loaded.field.range(), (1.0, 4.0));
}

/// Found by fuzzing (vtk_legacy, 2026-12-16): a classic CELLS record whose point count is
/// near 2^64 wrapped the record's end around and sliced backwards. It is refused by cell.
#[test]
fn a_cell_record_with_an_absurd_point_count_is_refused() {
    let text = "# vtk DataFile Version 3.0\nhuge\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n\
        0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n18446744073709551615 0 1 2 3\nCELL_TYPES 1\n10\n";
    let message = load_error("huge.vtk", text.as_bytes());
    assert!(
        message.contains("huge.vtk")
            && message.contains("cell 0 has")
            && message.contains("points"),
        "{message}"
    );
}

#[test]
fn non_tetrahedral_cells_are_refused_by_type_and_count() {
    let text = "# vtk DataFile Version 4.2\nmixed\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 float\n\
        0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n\
        CELLS 4 21\n8 0 1 2 3 4 5 6 7\n4 0 1 3 4\n2 0 1\n3 0 1 2\nCELL_TYPES 4\n72\n10\n3\n5\n";
    let message = load_error("hex.vtk", text.as_bytes());
    assert!(
        message.contains("1 Lagrange hexahedron (type 72)"),
        "{message}"
    );
    assert!(message.contains("1 tetra"), "{message}");
    // Lower-dimensional cells alone are skipped, not refused.
    let tets_and_lines = text
        .replace("72\n10\n3\n5\n", "10\n10\n3\n5\n")
        .replace("CELLS 4 21\n8 0 1 2 3 4 5 6 7", "CELLS 4 17\n4 1 2 3 6");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ok.vtk");
    std::fs::write(&path, tets_and_lines).unwrap();
    let data = read_mesh_data(&path).unwrap();
    assert_eq!((data.tets.len(), data.skipped_cells), (2, 2));
}

#[test]
fn bad_tetgen_input_is_named() {
    let node = fixture("small0.node");
    let ele = fixture("small0.ele");
    let dir = tempfile::tempdir().unwrap();
    let write = |node: &[u8], ele: &[u8]| {
        std::fs::write(dir.path().join("m.node"), node).unwrap();
        std::fs::write(dir.path().join("m.ele"), ele).unwrap();
        FieldMesh::load(&dir.path().join("m.node"), &ArraySpec::default())
            .unwrap_err()
            .to_string()
    };
    let node_text = String::from_utf8(node.clone()).unwrap();
    let ele_text = String::from_utf8(ele.clone()).unwrap();
    let out_of_range = ele_text.replacen("\n0 ", "\n0 85 ", 1);
    let message = write(&node, out_of_range.as_bytes());
    assert!(
        message.contains("m.ele") && message.contains("line ") && message.contains("node 85"),
        "{message}"
    );
    let message = write(&node, b"");
    assert!(
        message.contains("m.ele") && message.contains("empty"),
        "{message}"
    );
    let message = write(node_text.replacen("\n0 ", "\n3 ", 1).as_bytes(), &ele);
    assert!(
        message.contains("m.node") && message.contains("index 3"),
        "{message}"
    );
    let message = write(
        node_text
            .replacen("85 3 1 0", "850000000 3 1 0", 1)
            .as_bytes(),
        &ele,
    );
    assert!(message.contains("remain"), "{message}");
    let message = write(&node, ele_text.replacen("303 4 0", "303 7 0", 1).as_bytes());
    assert!(message.contains("7 nodes per tetrahedron"), "{message}");
}

/// TetGen's `-o2` output: 10-node tets whose mid-edge nodes come in an order of TetGen's own
/// (here each tet's is shuffled) are matched to their edges by position and keep their
/// quadratic function; a mid-edge node off every edge's midpoint is refused by line.
#[test]
fn tetgen_10_node_tets_are_matched_by_position_and_keep_their_quadratic_function() {
    let quadratic = |p: glam::DVec3| p.x * p.y - 2.0 * p.z * p.z + p.x + 0.5;
    let base = read("small.node");
    let (corners, tets) = (base.nodes.clone(), base.tets.clone());
    let mut nodes = corners.clone();
    let mut midpoint = std::collections::BTreeMap::new();
    let mut rng = StdRng::seed_from_u64(19);
    let mut records = Vec::new();
    for tet in &tets {
        let mut mids: Vec<u32> = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
            .iter()
            .map(|&(i, j)| {
                let key = (tet[i].min(tet[j]), tet[i].max(tet[j]));
                *midpoint.entry(key).or_insert_with(|| {
                    let p = 0.5 * (corners[key.0 as usize] + corners[key.1 as usize]);
                    nodes.push(p);
                    (nodes.len() - 1) as u32
                })
            })
            .collect();
        for i in (1..mids.len()).rev() {
            mids.swap(i, rng.random_range(0..=i));
        }
        records.push([tet.to_vec(), mids].concat());
    }
    let mut node_text = format!("{} 3 1 0\n", nodes.len());
    for (i, p) in nodes.iter().enumerate() {
        node_text.push_str(&format!(
            "{i} {:?} {:?} {:?} {:?}\n",
            p.x,
            p.y,
            p.z,
            quadratic(*p)
        ));
    }
    let mut ele_text = format!("{} 10 0\n", records.len());
    for (i, r) in records.iter().enumerate() {
        let ids: Vec<String> = r.iter().map(u32::to_string).collect();
        ele_text.push_str(&format!("{i} {}\n", ids.join(" ")));
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("q.node"), &node_text).unwrap();
    std::fs::write(dir.path().join("q.ele"), &ele_text).unwrap();
    let loaded = FieldMesh::load(&dir.path().join("q.ele"), &ArraySpec::default()).unwrap();
    assert_eq!(loaded.cell_counts.get(&24), Some(&tets.len()));
    let report = loaded.parents.as_ref().unwrap();
    assert_eq!(report.cells.get(&Shape::QuadraticTetra), Some(&tets.len()));
    assert_eq!(report.estimated, 0);
    let mesh = &loaded.mesh;
    assert_eq!(mesh.tet_count(), tets.len());
    mesh.validate().unwrap();
    // At random points of random cells, the value is the quadratic (a shuffled order taken
    // as VTK's would put mid-edge values on the wrong edges).
    let index = meshhaze::accel::MeshIndex::build(mesh);
    for _ in 0..5_000 {
        let tet = tets[rng.random_range(0..tets.len())];
        let w: [f64; 4] = std::array::from_fn(|_| rng.random::<f64>());
        let sum: f64 = w.iter().sum();
        let p: glam::DVec3 = (0..4).map(|k| w[k] / sum * corners[tet[k] as usize]).sum();
        let t = index.locate(mesh, p).expect("inside");
        let rendered = loaded.field.interpolate(mesh, t, p).unwrap();
        assert!((rendered - quadratic(p)).abs() < 1e-12, "{p}: {rendered}");
    }
    // 1-based, with a region attribute per tet: the same mesh and field.
    let one_based_nodes: String = node_text
        .lines()
        .enumerate()
        .map(|(k, line)| match k {
            0 => format!("{line}\n"),
            _ => {
                let (index, rest) = line.split_once(' ').unwrap();
                format!("{} {rest}\n", index.parse::<usize>().unwrap() + 1)
            }
        })
        .collect();
    let mut one_based_ele = format!("{} 10 1\n", records.len());
    for (i, r) in records.iter().enumerate() {
        let ids: Vec<String> = r.iter().map(|n| (n + 1).to_string()).collect();
        one_based_ele.push_str(&format!("{} {} 7\n", i + 1, ids.join(" ")));
    }
    std::fs::write(dir.path().join("one.node"), &one_based_nodes).unwrap();
    std::fs::write(dir.path().join("one.ele"), &one_based_ele).unwrap();
    let one = FieldMesh::load(&dir.path().join("one.ele"), &ArraySpec::default()).unwrap();
    assert_eq!(one.mesh.nodes(), loaded.mesh.nodes());
    assert_eq!(one.field.values(), loaded.field.values());
    assert_eq!(one.field.parents(), loaded.field.parents());
    // The first tet's first mid-edge node moved off its edge.
    let moved = records[0][4] as usize;
    let line = node_text.lines().nth(moved + 1).unwrap();
    let p = nodes[moved] + glam::DVec3::splat(1e-2);
    let node_moved = node_text.replacen(
        line,
        &format!("{moved} {:?} {:?} {:?} 0.0", p.x, p.y, p.z),
        1,
    );
    std::fs::write(dir.path().join("q.node"), node_moved).unwrap();
    let message = FieldMesh::load(&dir.path().join("q.ele"), &ArraySpec::default())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("q.ele")
            && message.contains("line 2")
            && message.contains("tetrahedron 0")
            && message.contains("no edge's midpoint"),
        "{message}"
    );
}

#[test]
fn no_prefix_or_corruption_of_a_file_panics() {
    for name in [
        "small_51_binary.vtk",
        "small_42_ascii.vtk",
        "tiny_field_scalars_lut.vtk",
    ] {
        let bytes = fixture(name);
        let path = Path::new(name);
        for len in (0..bytes.len()).step_by(7) {
            if let Ok(data) = vtk_legacy::parse(path, &bytes[..len]) {
                let _ = TetMesh::new(data.nodes, data.tets);
            }
        }
        for corrupt in corruptions(&bytes, 0x9e37_79b9_7f4a_7c15, 3000) {
            if let Ok(data) = vtk_legacy::parse(path, &corrupt) {
                if let Ok(mesh) = TetMesh::new(data.nodes, data.tets) {
                    let _ = mesh.validate();
                }
            }
        }
    }
}

/// The same mesh written as .vtu by meshio 5.3.5 and by VTK 9.7.2 (tools/gen_test_vtu.py) in
/// every encoding they write: ascii (meshio rounds to 12 digits), inline base64 with the
/// header in one stream with the data or on its own (zlib), appended raw and base64, zlib,
/// UInt64 headers, Float32 points, Int64 connectivity and offsets, UInt8 or Int64 types.
#[test]
fn vtu_files_written_by_meshio_and_vtk_load_the_same_mesh() {
    let dir = data_dir().join("vtu");
    let expected = common::read_json(dir.join("expected.json"));
    let points = floats(&expected["points"]);
    let tets: Vec<[u32; 4]> = common::json_tets(&expected["tets"])
        .into_iter()
        .map(|t| t.map(|n| n as u32))
        .collect();
    let (lin, vec) = (floats(&expected["lin"]), floats(&expected["vec"]));
    let files = expected["files"].as_object().unwrap();
    let mut checked = 0;
    for (name, about) in files {
        if name == "vtk_mixed_cells.vtu" {
            continue;
        }
        let data = read(&format!("vtu/{name}"));
        let exact = about.get("exact").and_then(|e| e.as_bool()).unwrap_or(true);
        // meshio's ascii keeps 12 significant digits; Float32 points keep 7.
        let tolerance = if !exact {
            1e-11
        } else if name.contains("float32") {
            1e-7
        } else {
            0.0
        };
        let close = |a: f64, b: f64| (a - b).abs() <= tolerance * b.abs().max(1.0);
        let coordinates: Vec<f64> = data.nodes.iter().flat_map(|p| p.to_array()).collect();
        assert_eq!(coordinates.len(), points.len(), "{name}");
        let mismatch = coordinates
            .iter()
            .zip(&points)
            .position(|(a, b)| !close(*a, *b));
        assert!(
            mismatch.is_none(),
            "{name}: coordinate {mismatch:?}: {:?} vs {:?}",
            mismatch.map(|i| coordinates[i]),
            mismatch.map(|i| points[i])
        );
        assert_eq!(data.tets, tets, "{name}: tets");
        let (a_lin, a_vec) = (array(&data, "lin"), array(&data, "vec"));
        assert!(
            a_lin.iter().zip(&lin).all(|(a, b)| close(*a, *b)),
            "{name}: lin"
        );
        assert!(
            a_vec.iter().zip(&vec).all(|(a, b)| close(*a, *b)),
            "{name}: vec"
        );
        assert_eq!(a_vec.len(), 255, "{name}");
        checked += 1;
    }
    assert_eq!(checked, 9);
    // A mesh with a triangle and a hexahedron among the tets: the triangle skipped, the
    // hexahedron split into 12 tets around a centre node.
    let mixed = FieldMesh::load(&dir.join("vtk_mixed_cells.vtu"), &ArraySpec::default()).unwrap();
    assert_eq!(mixed.split_cells.get(&12), Some(&1));
    assert_eq!(mixed.cell_counts.get(&10), Some(&303));
    assert_eq!(mixed.mesh.tet_count(), 303 + 12);
    assert_eq!(mixed.skipped_cells, 1);
}

#[test]
fn no_prefix_or_corruption_of_a_vtu_or_vti_file_panics() {
    for name in [
        "vtu/vtk_appended_raw_zlib.vtu",
        "vtu/meshio_binary_zlib.vtu",
        "vtu/vtk_defaults.vtu",
        "grids/binary_zlib.vti",
        "grids/appended_zlib_uint64.vti",
    ] {
        let bytes = fixture(name);
        let path = Path::new(name);
        let parse = |b: &[u8]| {
            if name.ends_with(".vtu") {
                let _ = meshhaze::io::vtu::parse(path, b);
            } else {
                let _ = meshhaze::io::vti::parse(path, b);
            }
        };
        for len in (0..bytes.len()).step_by(13) {
            parse(&bytes[..len]);
        }
        for corrupt in corruptions(&bytes, 0x2545_f491_4f6c_dd1d, 1500) {
            parse(&corrupt);
        }
    }
}

fn gmsh_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gmsh")
}

/// Gmsh's own files (tools/gen_test_gmsh.py, gmsh 4.15.2) in 4.1 and 2.2, ASCII and binary,
/// with sparse, unordered node tags, points, lines and triangles to skip, two time steps of
/// a node view and an element view: the same nodes, tets and values as gmsh itself reads.
#[test]
fn gmsh_files_load_with_their_views_in_every_version_and_encoding() {
    let expected = common::read_json(gmsh_dir().join("expected.json"));
    for name in [
        "box_41_ascii.msh",
        "box_41_binary.msh",
        "box_22_ascii.msh",
        "box_22_binary.msh",
    ] {
        let reference = if name.contains("22") {
            &expected["msh22"]
        } else {
            &expected
        };
        // ASCII files print doubles with %.16g: within 2 ulp.
        let tolerance = if name.contains("ascii") { 1e-15 } else { 0.0 };
        let close = |a: f64, b: f64| (a - b).abs() <= tolerance * a.abs().max(b.abs());
        let data = read_mesh_data(&gmsh_dir().join(name)).unwrap_or_else(|e| panic!("{e}"));
        let tags: Vec<String> = reference["node_tags_in_file_order"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_u64().unwrap().to_string())
            .collect();
        assert_eq!(data.nodes.len(), tags.len(), "{name}");
        for (p, tag) in data.nodes.iter().zip(&tags) {
            let xyz = &reference["nodes"][tag];
            for k in 0..3 {
                assert!(close(p[k], xyz[k].as_f64().unwrap()), "{name}: node {tag}");
            }
        }
        let index_of = |tag: u64| tags.iter().position(|t| *t == tag.to_string()).unwrap() as u32;
        let tets: Vec<[u32; 4]> = common::json_tets(&reference["tets"])
            .into_iter()
            .map(|t| t.map(index_of))
            .collect();
        assert_eq!(data.tets, tets, "{name}");
        assert_eq!(
            data.skipped_cells,
            8 + 48 + 252,
            "{name}: points, lines, triangles"
        );
        let array = |n: &str| {
            data.arrays
                .iter()
                .find(|a| a.name == n)
                .unwrap_or_else(|| panic!("{name}: no '{n}'"))
        };
        for (view, array_name, scale) in [("lin", "lin", 1.0), ("lin", "lin#1", 2.0)] {
            let a = array(array_name);
            assert_eq!(a.association, meshhaze::io::Association::Point);
            for (i, tag) in tags.iter().enumerate() {
                let v = scale * reference["views"][view][tag].as_f64().unwrap();
                assert!(
                    close(a.values[i], v),
                    "{name}: {array_name} at node {tag}: {} vs {v}",
                    a.values[i]
                );
            }
        }
        let vec = array("vec");
        assert_eq!(vec.components, 3);
        for (i, tag) in tags.iter().enumerate() {
            for k in 0..3 {
                let v = reference["views"]["vec"][tag][k].as_f64().unwrap();
                assert!(close(vec.values[3 * i + k], v), "{name}: vec at {tag}");
            }
        }
        // The element view covers the tets only; the other cells have no value (NaN).
        let cid = array("cid");
        assert_eq!(cid.association, meshhaze::io::Association::Cell);
        assert_eq!(cid.values.len(), 681);
        let tet_tags = reference["tet_tags"].as_array().unwrap();
        for (t, &cell) in data.tet_cells.iter().enumerate() {
            let tag = tet_tags[t].as_u64().unwrap().to_string();
            let v = reference["views"]["cid"][&tag].as_f64().unwrap();
            assert_eq!(cid.values[cell as usize], v, "{name}: cid of tet {tag}");
        }
        assert_eq!(cid.values.iter().filter(|v| v.is_nan()).count(), 681 - 373);
        // Rendered as the field: the chosen view, and the cell view averaged to the nodes.
        let mesh = FieldMesh::load(&gmsh_dir().join(name), &"lin".parse().unwrap()).unwrap();
        assert_eq!(mesh.mesh.tet_count(), 373);
        let cells = FieldMesh::load(&gmsh_dir().join(name), &"cid".parse().unwrap()).unwrap();
        assert_eq!(cells.source, meshhaze::io::Association::Cell);
    }
}

#[test]
fn damaged_gmsh_files_name_the_place_and_the_problem() {
    let text = std::fs::read_to_string(gmsh_dir().join("box_41_ascii.msh")).unwrap();
    let binary = std::fs::read(gmsh_dir().join("box_41_binary.msh")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let nodes_at = text.find("$Nodes").unwrap();
    let first_element_line = text[text.find("$Elements").unwrap()..]
        .lines()
        .nth(3)
        .unwrap()
        .to_string();
    let mut bad_tag = first_element_line
        .split_whitespace()
        .map(String::from)
        .collect::<Vec<_>>();
    bad_tag[1] = "99999999".into();
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "version.msh",
            text.replacen("4.1 0 8", "3.0 0 8", 1).into_bytes(),
            vec!["MSH format 3.0"],
        ),
        (
            "truncated.msh",
            text.as_bytes()[..nodes_at + 400].to_vec(),
            vec!["line 35", "only 387 bytes remain"],
        ),
        (
            "unknown_node.msh",
            text.replacen(&first_element_line, &bad_tag.join(" "), 1)
                .into_bytes(),
            vec!["node tag 99999999", "line"],
        ),
        (
            "count.msh",
            text.replacen("$EndNodes", "1 2 3\n$EndNodes", 1)
                .into_bytes(),
            vec!["expected $EndNodes"],
        ),
        (
            "binary_truncated.msh",
            binary[..binary.len() / 2].to_vec(),
            vec!["byte"],
        ),
    ];
    for (file, bytes, wanted) in cases {
        let path = dir.path().join(file);
        std::fs::write(&path, bytes).unwrap();
        let message = match read_mesh_data(&path) {
            Ok(_) => panic!("{file}: a damaged file was read"),
            Err(e) => e.to_string(),
        };
        for w in wanted {
            assert!(message.contains(w), "{file}: expected {w:?} in: {message}");
        }
    }
    // Truncation at every 97th byte of both encodings: an error, never a panic.
    for source in [text.as_bytes(), &binary[..]] {
        for cut in (0..source.len()).step_by(97) {
            let _ = meshhaze::io::gmsh::parse(std::path::Path::new("cut.msh"), &source[..cut]);
        }
    }
}

/// A linear function of the cell centroids, averaged to the nodes by volume, is the same
/// function at every interior node of a Kuhn lattice (the star of a node is centrally
/// symmetric, so its volume-weighted centroid is the node).
#[test]
fn cell_data_averaged_to_nodes_reproduces_a_linear_cell_field_inside() {
    let lattice = common::Lattice::new(4, 0.25);
    let (nodes, tets) = lattice.build();
    let f = |p: glam::DVec3| 2.0 * p.x - p.y + 0.5 * p.z + 1.0;
    let per_tet: Vec<f64> = tets
        .iter()
        .map(|t| f(t.iter().map(|&n| nodes[n as usize]).sum::<glam::DVec3>() / 4.0))
        .collect();
    let values = meshhaze::io::cell_to_nodes(&nodes, &tets, &per_tet);
    let mut interior = 0;
    for (p, v) in nodes.iter().zip(&values) {
        if (0..3).all(|k| p[k] > 1e-9 && p[k] < 1.0 - 1e-9) {
            interior += 1;
            assert!((v - f(*p)).abs() < 1e-12, "{p}: {v} vs {}", f(*p));
        }
    }
    assert_eq!(interior, 27);
    // Constant cell data stays constant, at every node.
    let constant = meshhaze::io::cell_to_nodes(&nodes, &tets, &vec![3.5; tets.len()]);
    assert!(constant.iter().all(|&v| (v - 3.5).abs() < 1e-14));
    // Weighted by volume: two tets on the face (a, b, c), of volumes 1/6 (value 1) and 5/6
    // (value 0), give its nodes 1/6 (a plain mean would give 1/2).
    let nodes = [
        glam::DVec3::ZERO,
        glam::DVec3::X,
        glam::DVec3::Y,
        glam::DVec3::Z,
        glam::DVec3::new(0.0, 0.0, -5.0),
    ];
    let values = meshhaze::io::cell_to_nodes(&nodes, &[[0, 1, 2, 3], [0, 2, 1, 4]], &[1.0, 0.0]);
    for (v, expected) in values
        .iter()
        .zip([1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 1.0, 0.0])
    {
        assert!((v - expected).abs() < 1e-15, "{values:?}");
    }
}

/// A NaN at node 3: refused by default (naming node and line), taken as 0 with `--nan
/// zero`, and with `--nan skip-cells` exactly the tets around node 3 are left out; a NaN on
/// a cell of a cell array leaves out that tet alone.
#[test]
fn non_finite_values_are_refused_zeroed_or_their_tets_left_out() {
    use meshhaze::io::{FieldFile, LoadOptions, NanPolicy};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.vtk");
    std::fs::write(&path, nan_in_lin()).unwrap();
    let spec: ArraySpec = "lin".parse().unwrap();
    let load = |nan: NanPolicy, path: &Path, spec: &ArraySpec| {
        let options = LoadOptions {
            nan,
            ..LoadOptions::default()
        };
        match FieldFile::load(path, spec, &options) {
            Ok(FieldFile::Mesh(m)) => Ok(m),
            Ok(FieldFile::Grid(_)) => panic!("a mesh"),
            Err(e) => Err(e.to_string()),
        }
    };
    let refused = load(NanPolicy::Refuse, &path, &spec).unwrap_err();
    assert!(
        refused.contains("at node 3") && refused.contains("--nan"),
        "{refused}"
    );
    let whole = FieldMesh::load(&data_dir().join("small_51_ascii.vtk"), &spec).unwrap();
    let file = read_mesh_data(&path).unwrap();
    let p3 = file.nodes[3];
    let zero = load(NanPolicy::Zero, &path, &spec).unwrap();
    assert_eq!(zero.field.value(node_at(&zero.mesh, p3)), 0.0);
    assert_eq!(zero.non_finite.values, 1);
    assert_eq!(zero.mesh.tet_count(), whole.mesh.tet_count());
    let skipped = load(NanPolicy::SkipCells, &path, &spec).unwrap();
    let around = file.tets.iter().filter(|t| t.contains(&3)).count();
    assert!(around > 0);
    assert_eq!(skipped.non_finite.tets_left_out, around);
    assert_eq!(skipped.mesh.tet_count(), whole.mesh.tet_count() - around);
    let nodes = skipped.mesh.nodes();
    assert!(
        skipped
            .mesh
            .tets()
            .all(|t| t.iter().all(|&n| nodes[n as usize] != p3))
    );
    assert!(skipped.field.values().iter().all(|v| v.is_finite()));

    // Cell data: one NaN cell value.
    let mut data = read_mesh_data(&data_dir().join("small_51_ascii.vtk")).unwrap();
    let mut cell_values: Vec<f64> = (0..data.tets.len()).map(|c| c as f64).collect();
    cell_values[7] = f64::NAN;
    let cells = dir.path().join("cells.vtk");
    data.arrays.clear();
    let bytes = {
        vtk_legacy::write(&cells, &data.nodes, &data.tets, &[]).unwrap();
        // The writer writes BINARY (big-endian): append the cell array the same way.
        let mut b = std::fs::read(&cells).unwrap();
        b.extend_from_slice(
            format!(
                "CELL_DATA {}\nSCALARS c double 1\nLOOKUP_TABLE default\n",
                data.tets.len()
            )
            .as_bytes(),
        );
        for v in &cell_values {
            b.extend_from_slice(&v.to_be_bytes());
        }
        b.push(b'\n');
        b
    };
    std::fs::write(&cells, bytes).unwrap();
    data.tets.clear();
    let spec: ArraySpec = "c".parse().unwrap();
    assert!(
        load(NanPolicy::Refuse, &cells, &spec)
            .unwrap_err()
            .contains("at cell 7")
    );
    let skipped = load(NanPolicy::SkipCells, &cells, &spec).unwrap();
    assert_eq!(skipped.non_finite.tets_left_out, 1);
    assert_eq!(skipped.source, meshhaze::io::Association::Cell);
    assert_eq!(skipped.mesh.tet_count(), whole.mesh.tet_count() - 1);
}

fn vtu_more() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vtu_more")
}

fn vtu_more_expected() -> serde_json::Value {
    common::read_json(vtu_more().join("expected.json"))
}

/// VTK 9.7.2's LZ4 (raw blocks) and LZMA (xz streams) compressors, appended and inline,
/// UInt64 and UInt32 headers, and zlib and LZ4 over many 1 KiB blocks: bit-exact values.
#[test]
fn lz4_lzma_and_multi_block_vtu_files_load_bit_exactly() {
    let e = vtu_more_expected();
    // Rows flattened: x0 y0 z0 x1 ...
    let points = floats(&e["points"]);
    for name in [
        "lz4_appended.vtu",
        "lz4_binary.vtu",
        "lzma_appended.vtu",
        "lzma_binary.vtu",
        "lz4_uint32_blocks.vtu",
        "zlib_blocks.vtu",
    ] {
        let data =
            read_mesh_data(&vtu_more().join(name)).unwrap_or_else(|err| panic!("{name}: {err}"));
        let xyz: Vec<f64> = data.nodes.iter().flat_map(|p| p.to_array()).collect();
        assert_eq!(xyz, points, "{name}: points");
        assert_eq!(data.tets.len(), 384, "{name}");
        let get = |n: &str| &data.arrays.iter().find(|a| a.name == n).unwrap().values;
        assert_eq!(get("lin"), &floats(&e["lin"]), "{name}: lin");
        assert_eq!(get("vec"), &floats(&e["vec"]), "{name}: vec");
        assert_eq!(get("cid"), &floats(&e["cid"]), "{name}: cid");
    }
    // A damaged LZ4 block and an xz stream cut short are errors, not panics.
    let bytes = std::fs::read(vtu_more().join("lzma_appended.vtu")).unwrap();
    let at = bytes
        .windows(6)
        .position(|w| w == [0xfd, b'7', b'z', b'X', b'Z', 0])
        .unwrap();
    for (i, damage) in [(at + 20, 0x55u8), (at + 40, 0xaa)].into_iter().enumerate() {
        let mut bad = bytes.clone();
        bad[damage.0] ^= damage.1;
        let path =
            std::env::temp_dir().join(format!("meshhaze_bad_lzma_{}_{i}.vtu", std::process::id()));
        std::fs::write(&path, &bad).unwrap();
        let result = read_mesh_data(&path);
        let _ = std::fs::remove_file(&path);
        assert!(result.is_err(), "a damaged xz stream was read");
    }
}

/// A .pvtu whose three pieces duplicate their interface nodes (as VTK writes them): welded
/// back to the whole grid's 125 nodes, with its tets, point and cell values.
#[test]
fn pvtu_pieces_are_merged_with_shared_nodes_welded() {
    let e = vtu_more_expected();
    let data = read_mesh_data(&vtu_more().join("parallel.pvtu")).unwrap();
    assert_eq!(data.nodes.len(), 125, "189 piece nodes weld to 125");
    assert_eq!(data.tets.len(), 384);
    let whole = common::json_points(&e["points"]);
    let lin = floats(&e["lin"]);
    let at = |p: glam::DVec3| whole.iter().position(|&q| q == p).unwrap();
    let merged_lin = &data.arrays.iter().find(|a| a.name == "lin").unwrap().values;
    for (i, &p) in data.nodes.iter().enumerate() {
        assert_eq!(merged_lin[i], lin[at(p)]);
    }
    let tets: Vec<[usize; 4]> = common::json_tets(&e["tets"])
        .into_iter()
        .map(|t| t.map(|n| n as usize))
        .collect();
    for (t, tet) in data.tets.iter().enumerate() {
        assert_eq!(tet.map(|n| at(data.nodes[n as usize])), tets[t], "tet {t}");
    }
    let cid = &data.arrays.iter().find(|a| a.name == "cid").unwrap().values;
    assert_eq!(cid, &floats(&e["cid"]));
    let mesh = FieldMesh::load(&vtu_more().join("parallel.pvtu"), &"lin".parse().unwrap()).unwrap();
    // The outer surface alone (6 sides x 16 squares x 2 triangles): no crack between pieces.
    assert_eq!(mesh.mesh.stats().boundary_faces, 6 * 16 * 2);
}

/// A .pvd time series: the first step by default, --step and --time choose, the order of
/// the DataSet elements does not matter, a wrong time lists the times, and the two parts
/// of one step are merged.
#[test]
fn pvd_steps_are_chosen_by_time_or_index() {
    use meshhaze::io::{TimeChoice, read_mesh_data_at};
    let e = vtu_more_expected();
    let lin = floats(&e["lin"]);
    let lin_of = |file: &str, choice: TimeChoice| {
        let data = read_mesh_data_at(&vtu_more().join(file), choice).unwrap();
        data.arrays
            .iter()
            .find(|a| a.name == "lin")
            .unwrap()
            .values
            .clone()
    };
    for file in ["series.pvd", "series_unordered.pvd"] {
        for (choice, scale) in [
            (TimeChoice::First, 1.0),
            (TimeChoice::Step(1), 2.0),
            (TimeChoice::Step(2), 3.0),
            (TimeChoice::Time(0.5), 2.0),
            (TimeChoice::Time(1.25), 3.0),
        ] {
            let got = lin_of(file, choice);
            let want: Vec<f64> = lin.iter().map(|v| v * scale).collect();
            assert_eq!(got, want, "{file} {choice:?}");
        }
        let message = read_mesh_data_at(&vtu_more().join(file), TimeChoice::Time(0.7))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("no step at time 0.7") && message.contains("0, 0.5, 1.25"),
            "{message}"
        );
    }
    let parts = read_mesh_data_at(&vtu_more().join("multipart.pvd"), TimeChoice::First).unwrap();
    assert_eq!(parts.tets.len(), 256);
    // The two parts' nodes, welded: the distinct whole-grid points they map to.
    let mut distinct: Vec<u64> = (0..2)
        .flat_map(|k| {
            e["parallel"]["pieces"][k]["point_map"]
                .as_array()
                .unwrap()
                .clone()
        })
        .map(|v| v.as_u64().unwrap())
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(parts.nodes.len(), distinct.len());
    assert!(distinct.len() < 2 * 63, "the parts share nodes");
}

/// The review's cases: an LZMA block whose header announces another size than its chunks
/// is refused before inflating; a cell array of a .pvtu follows its cells through the
/// merge (its nodal average is that of the whole grid); a NaN at a node no tet uses does
/// not stop the file; a cell array on samples is refused with the reason.
#[test]
fn lzma_sizes_pvtu_cell_data_unused_nan_and_sample_cell_arrays() {
    let dir = tempfile::tempdir().unwrap();
    // LZMA: the first array's compression header (UInt64 words: blocks, block size, last
    // block size, compressed sizes) with its last block size halved.
    let mut bytes = std::fs::read(vtu_more().join("lzma_appended.vtu")).unwrap();
    let data_at = bytes
        .windows(13)
        .position(|w| w == b"<AppendedData")
        .unwrap();
    let start = data_at + bytes[data_at..].iter().position(|&b| b == b'_').unwrap() + 1;
    let word = |b: &[u8], i: usize| {
        u64::from_le_bytes(b[start + 8 * i..start + 8 * i + 8].try_into().unwrap())
    };
    let (blocks, last) = (word(&bytes, 0), word(&bytes, 2));
    assert_eq!(blocks, 1);
    bytes[start + 16..start + 24].copy_from_slice(&(last / 2).to_le_bytes());
    let path = dir.path().join("lzma_size.vtu");
    std::fs::write(&path, bytes).unwrap();
    let message = read_mesh_data(&path).unwrap_err().to_string();
    assert!(message.contains("the header announces"), "{message}");

    // The .pvtu's cell array averaged to nodes equals the whole grid's, node by node.
    let merged =
        FieldMesh::load(&vtu_more().join("parallel.pvtu"), &"cid".parse().unwrap()).unwrap();
    let whole =
        FieldMesh::load(&vtu_more().join("zlib_blocks.vtu"), &"cid".parse().unwrap()).unwrap();
    assert_eq!(merged.source, meshhaze::io::Association::Cell);
    for (i, &p) in merged.mesh.nodes().iter().enumerate() {
        let j = node_at(&whole.mesh, p);
        assert!(
            (merged.field.value(i as u32) - whole.field.value(j)).abs() < 1e-12,
            "{p}"
        );
    }

    // A NaN at a node no tet uses.
    let nodes = vec![
        glam::DVec3::ZERO,
        glam::DVec3::X,
        glam::DVec3::Y,
        glam::DVec3::Z,
        glam::DVec3::ONE,
    ];
    let values = [1.0, 2.0, 3.0, 4.0, f64::NAN];
    let unused = dir.path().join("unused.vtk");
    vtk_legacy::write(&unused, &nodes, &[[0, 1, 2, 3]], &[("v", &values)]).unwrap();
    let loaded = FieldMesh::load(&unused, &ArraySpec::default()).unwrap();
    assert_eq!(loaded.mesh.tet_count(), 1);
    assert_eq!(loaded.non_finite.values, 0);

    // Samples with a cell array only.
    let mut text =
        String::from("# vtk DataFile Version 3.0\ns\nASCII\nDATASET POLYDATA\nPOINTS 5 double\n");
    for p in &nodes {
        text.push_str(&format!("{} {} {}\n", p.x, p.y, p.z));
    }
    text.push_str("VERTICES 5 10\n1 0\n1 1\n1 2\n1 3\n1 4\nCELL_DATA 5\nSCALARS c double 1\nLOOKUP_TABLE default\n1\n2\n3\n4\n5\n");
    let samples = dir.path().join("cells.vtk");
    std::fs::write(&samples, text).unwrap();
    let message = FieldMesh::load(&samples, &"c".parse().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("is a cell array") && message.contains("no volume cells"),
        "{message}"
    );
}

/// The nodes of each parent cell of a loaded mesh, sorted (to compare two loadings).
fn sorted_parent_cells(m: &FieldMesh) -> Vec<Vec<u32>> {
    let mut cells: Vec<Vec<u32>> = m
        .field
        .parents()
        .unwrap()
        .cells()
        .iter()
        .map(|c| c.nodes().to_vec())
        .collect();
    cells.sort_unstable();
    cells
}

/// The corners of a hexahedron in VTK's order, `corner(a, b, c)` giving the lattice point at
/// offsets a, b, c in {0, 1}.
fn hexahedron_at(corner: impl Fn(usize, usize, usize) -> usize) -> [usize; 8] {
    std::array::from_fn(|k| {
        let r = Shape::Hexahedron.reference(k).as_uvec3();
        corner(r.x as usize, r.y as usize, r.z as usize)
    })
}

/// A legacy ASCII VTK unstructured grid: `points`, `cells` (VTK type, point indices) and
/// one point array `name` with `values`.
fn legacy_vtk(
    points: &[glam::DVec3],
    cells: &[(u8, Vec<usize>)],
    name: &str,
    values: &[f64],
) -> String {
    let mut text = format!(
        "# vtk DataFile Version 4.2\nmeshhaze test\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n",
        points.len()
    );
    for p in points {
        text.push_str(&format!("{:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    let size: usize = cells.iter().map(|(_, v)| v.len() + 1).sum();
    text.push_str(&format!("CELLS {} {size}\n", cells.len()));
    for (_, v) in cells {
        let ids: Vec<String> = v.iter().map(usize::to_string).collect();
        text.push_str(&format!("{} {}\n", v.len(), ids.join(" ")));
    }
    text.push_str(&format!("CELL_TYPES {}\n", cells.len()));
    for (t, _) in cells {
        text.push_str(&format!("{t}\n"));
    }
    text.push_str(&format!(
        "POINT_DATA {}\nSCALARS {name} double 1\nLOOKUP_TABLE default\n",
        values.len()
    ));
    for v in values {
        text.push_str(&format!("{v:?}\n"));
    }
    text
}

/// A mesh of 4^3 jittered cubes, each a hexahedron, two wedges (whole columns, so that
/// their triangles meet triangles) or six pyramids around an added centre, in columns by
/// (i + j) mod 3, with node numbers shuffled so that the quad diagonals go every way; written
/// as a legacy ASCII VTK with the linear point array `lin`.
fn mixed_cell_mesh_vtk(linear: impl Fn(glam::DVec3) -> f64) -> String {
    let n = 4usize;
    let mut rng = StdRng::seed_from_u64(5);
    let mut points: Vec<glam::DVec3> = Vec::new();
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                let mut p = glam::DVec3::new(i as f64, j as f64, k as f64) / n as f64;
                for (axis, c) in [(0, i), (1, j), (2, k)] {
                    if c > 0 && c < n {
                        p[axis] += (rng.random::<f64>() - 0.5) * 0.1 / n as f64;
                    }
                }
                points.push(p);
            }
        }
    }
    let corner = |i: usize, j: usize, k: usize| (k * (n + 1) + j) * (n + 1) + i;
    // A shuffled numbering: file index of lattice point q.
    let mut shuffled: Vec<usize> = (0..points.len()).collect();
    for i in (1..shuffled.len()).rev() {
        shuffled.swap(i, rng.random_range(0..=i));
    }
    let mut cells: Vec<(u8, Vec<usize>)> = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let h = hexahedron_at(|a, b, c| corner(i + a, j + b, k + c));
                match (i + j) % 3 {
                    0 => cells.push((12, h.to_vec())),
                    1 => {
                        cells.push((13, vec![h[0], h[1], h[2], h[4], h[5], h[6]]));
                        cells.push((13, vec![h[0], h[2], h[3], h[4], h[6], h[7]]));
                    }
                    _ => {
                        let centre = points.len();
                        points.push(h.iter().map(|&q| points[q]).sum::<glam::DVec3>() / 8.0);
                        shuffled.push(centre);
                        for face in [
                            [0, 1, 2, 3],
                            [4, 7, 6, 5],
                            [0, 4, 5, 1],
                            [1, 5, 6, 2],
                            [2, 6, 7, 3],
                            [3, 7, 4, 0],
                        ] {
                            let mut v: Vec<usize> = face.iter().map(|&f| h[f]).collect();
                            v.push(centre);
                            cells.push((14, v));
                        }
                    }
                }
            }
        }
    }
    // File order: point q is written at position file_of[q].
    let mut file_of = vec![0; points.len()];
    for (position, &q) in shuffled.iter().enumerate() {
        file_of[q] = position;
    }
    let in_file: Vec<glam::DVec3> = shuffled.iter().map(|&q| points[q]).collect();
    let cells: Vec<(u8, Vec<usize>)> = cells
        .into_iter()
        .map(|(t, v)| (t, v.iter().map(|&q| file_of[q]).collect()))
        .collect();
    let values: Vec<f64> = in_file.iter().map(|&p| linear(p)).collect();
    legacy_vtk(&in_file, &cells, "lin", &values)
}

/// Hexahedra, wedges and pyramids split into tets: a valid mesh with no crack (its boundary
/// is the box's 6 x 16 quads in 2 triangles each), the box's volume, the linear field at
/// every node (hexahedron centres included), and cell counts before and after the split.
#[test]
fn hexahedra_wedges_and_pyramids_split_conformingly() {
    let linear = |p: glam::DVec3| 2.0 * p.x - p.y + 0.5 * p.z + 1.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mixed.vtk");
    std::fs::write(&path, mixed_cell_mesh_vtk(linear)).unwrap();
    let loaded = FieldMesh::load(&path, &"lin".parse().unwrap()).unwrap();
    let mesh = &loaded.mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.stats().non_manifold_faces, 0);
    assert_eq!(mesh.stats().degenerate, 0);
    assert_eq!(
        mesh.stats().boundary_faces,
        6 * 16 * 2,
        "no crack between cells"
    );
    assert!((mesh.quality().total_volume - 1.0).abs() < 1e-12);
    for (i, &p) in mesh.nodes().iter().enumerate() {
        assert!(
            (loaded.field.value(i as u32) - linear(p)).abs() < 1e-12,
            "{p}"
        );
    }
    let hexes = loaded.split_cells[&12];
    let wedges = loaded.split_cells[&13];
    let pyramids = loaded.split_cells[&14];
    assert_eq!(hexes + wedges / 2 + pyramids / 6, 64);
    assert_eq!(mesh.tet_count(), 12 * hexes + 3 * wedges + 2 * pyramids);
    assert!(hexes > 0 && wedges > 0 && pyramids > 0);
}

/// A smooth field that is no polynomial: each cell's function differs from its neighbours'
/// extended, so a tet given the wrong parent shows.
fn wavy(p: glam::DVec3) -> f64 {
    (12.9898 * p.x + 78.233 * p.y + 37.719 * p.z).sin() + 0.3 * (5.0 * p.x * p.y).cos()
}

/// Every split cell of the file at `path` keeps its own function through loading (the
/// tets' parents, renumbering): at a random inner reference point r of each cell, x(r)
/// and u(r) from the file's own nodes and values of `name`, and the loaded field at x(r),
/// agree.
fn assert_each_cell_keeps_its_function(path: &Path, name: &str, seed: u64) {
    let data = read_mesh_data(path).unwrap();
    let values = array(&data, name);
    let loaded = FieldMesh::load(path, &name.parse().unwrap()).unwrap();
    let mesh = &loaded.mesh;
    let index = meshhaze::accel::MeshIndex::build(mesh);
    let mut rng = StdRng::seed_from_u64(seed);
    assert!(!data.parents.is_empty());
    for (c, cell) in data.parents.iter().enumerate() {
        // Inside the reference shape, away from its faces.
        let r = loop {
            let r = glam::DVec3::new(rng.random(), rng.random(), rng.random()) * 0.8
                + glam::DVec3::splat(0.1);
            let inner = match cell.shape {
                Shape::Hexahedron | Shape::Pyramid | Shape::QuadraticPyramid => {
                    r.z < 0.8 || cell.shape == Shape::Hexahedron
                }
                Shape::Wedge | Shape::QuadraticWedge => r.x + r.y < 0.8,
                Shape::QuadraticTetra => r.element_sum() < 0.8,
                Shape::QuadraticHexahedron => true,
            };
            if inner {
                break r;
            }
        };
        let (n, _) = cell.shape.functions(r);
        let x: glam::DVec3 = cell
            .nodes()
            .iter()
            .zip(&n)
            .map(|(&k, w)| *w * data.nodes[k as usize])
            .sum();
        let u: f64 = cell
            .nodes()
            .iter()
            .zip(&n)
            .map(|(&k, w)| w * values[k as usize])
            .sum();
        let t = index.locate(mesh, x).expect("inside");
        let got = loaded.field.interpolate(mesh, t, x).unwrap();
        assert!(
            (got - u).abs() < 1e-9,
            "cell {c} ({:?}) at {x}: {got} vs {u}",
            cell.shape
        );
    }
}

/// Rays across the box [0, size] through `loaded`'s medium: the integral of the walked value
/// along each stays within the tolerance of the pieces (times the chord) of the integral of
/// `exact`, by 5-point Gauss-Legendre on the chord, which is exact for the polynomials of
/// degree at most 9 that trilinear and quadratic fields are along a line. The same values
/// walked linear per tet (`split_only`) miss it by more than 10 times that, somewhere.
fn assert_rays_follow(
    loaded: &FieldMesh,
    split_only: &NodalField,
    size: glam::DVec3,
    exact: impl Fn(glam::DVec3) -> f64,
) {
    use meshhaze::accel::{MeshIndex, Ray};
    use meshhaze::field::{Outside, Scale, Transfer};
    use meshhaze::optics::medium::{Medium, TetMedium};
    use std::ops::ControlFlow;
    let mesh = &loaded.mesh;
    let index = MeshIndex::build(mesh);
    let (lo, hi) = loaded.field.range();
    let transfer = Transfer::new(lo, hi, Scale::Linear, Outside::Clamp).unwrap();
    let tolerance = meshhaze::optics::pieces::tolerance((lo, hi), (lo, hi));
    let medium = TetMedium::new(mesh, &loaded.field, &index, transfer.clone());
    let linear = TetMedium::new(mesh, split_only, &index, transfer);
    let walked = |medium: &TetMedium, ray: Ray| {
        let mut integral = 0.0;
        medium.walk(ray, f64::NEG_INFINITY, f64::INFINITY, None, &mut |s| {
            integral += 0.5 * (s.v_in + s.v_out) * (s.t_out - s.t_in);
            ControlFlow::Continue(())
        });
        integral
    };
    const GAUSS: [(f64, f64); 5] = [
        (0.0, 0.568_888_888_888_888_9),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let mut rng = StdRng::seed_from_u64(21);
    let mut split_worst: f64 = 0.0;
    for _ in 0..300 {
        let mut inside = || size * glam::DVec3::new(rng.random(), rng.random(), rng.random());
        let (a, b) = (inside(), inside());
        let direction = (b - a).normalize();
        let ray = Ray::new(a - 3.0 * size.length() * direction, direction);
        // The chord: the ray's parameters in the box.
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for axis in 0..3 {
            let (u, v) = (
                (0.0 - ray.origin[axis]) / direction[axis],
                (size[axis] - ray.origin[axis]) / direction[axis],
            );
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
        }
        let expected: f64 = GAUSS
            .iter()
            .map(|&(x, w)| {
                0.5 * (t1 - t0) * w * exact(ray.at(0.5 * (t0 + t1) + 0.5 * (t1 - t0) * x))
            })
            .sum();
        let error = (walked(&medium, ray) - expected).abs();
        assert!(
            error <= tolerance * (t1 - t0) * (1.0 + 1e-6) + 1e-12,
            "{ray:?}: off by {error}, allowed {}",
            tolerance * (t1 - t0)
        );
        split_worst = split_worst.max((walked(&linear, ray) - expected).abs() / (t1 - t0));
    }
    assert!(
        split_worst > 10.0 * tolerance,
        "{split_worst} vs {tolerance}"
    );
}

/// A box of hexahedra and voxels (every other cell) on unevenly spaced planes, with the
/// trilinear point array `tri`, as legacy ASCII VTK.
fn hexahedron_grid_vtk(trilinear: impl Fn(glam::DVec3) -> f64) -> String {
    let planes = [
        vec![0.0, 0.3, 0.7, 1.2, 1.5],
        vec![0.0, 0.5, 0.8, 1.4],
        vec![0.0, 0.2, 0.6, 0.9, 1.3, 1.6],
    ];
    let count = planes.each_ref().map(Vec::len);
    let point = |i: usize, j: usize, k: usize| (k * count[1] + j) * count[0] + i;
    let mut points = Vec::new();
    for &z in &planes[2] {
        for &y in &planes[1] {
            for &x in &planes[0] {
                points.push(glam::DVec3::new(x, y, z));
            }
        }
    }
    let mut cells = Vec::new();
    for k in 0..count[2] - 1 {
        for j in 0..count[1] - 1 {
            for i in 0..count[0] - 1 {
                let c = |di: usize, dj: usize, dk: usize| point(i + di, j + dj, k + dk);
                // A voxel's corners x fastest.
                let voxel = (0..8).map(|k| c(k & 1, k >> 1 & 1, k >> 2 & 1));
                cells.push(if (i + j + k) % 2 == 0 {
                    (12, hexahedron_at(c).to_vec())
                } else {
                    (11, voxel.collect())
                });
            }
        }
    }
    let values: Vec<f64> = points.iter().map(|&p| trilinear(p)).collect();
    legacy_vtk(&points, &cells, "tri", &values)
}

/// A trilinear field on hexahedra and voxels is the hexahedra's own function: exact at any
/// point (where the 12 tets' linear function is not), and rays follow it within the stated
/// tolerance.
#[test]
fn a_trilinear_field_on_hexahedra_and_voxels_is_reproduced_exactly_at_any_point() {
    let trilinear = |p: glam::DVec3| {
        1.0 + p.x + 2.0 * p.y - p.z + 3.0 * p.x * p.y - 2.0 * p.y * p.z
            + p.x * p.z
            + 4.0 * p.x * p.y * p.z
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hexahedra.vtk");
    std::fs::write(&path, hexahedron_grid_vtk(trilinear)).unwrap();
    let loaded = FieldMesh::load(&path, &"tri".parse().unwrap()).unwrap();
    let mesh = &loaded.mesh;
    mesh.validate().unwrap();
    assert_eq!(loaded.split_cells.get(&12).copied().unwrap_or(0), 30);
    assert_eq!(loaded.split_cells.get(&11).copied().unwrap_or(0), 30);
    let report = loaded.parents.as_ref().expect("a parent report");
    assert_eq!(report.cells.get(&Shape::Hexahedron), Some(&60));
    assert_eq!(report.estimated, 0);
    let size = glam::DVec3::new(1.5, 1.4, 1.6);
    let split_only = NodalField::new("tri", loaded.field.values().to_vec());
    let index = meshhaze::accel::MeshIndex::build(mesh);
    let mut rng = StdRng::seed_from_u64(16);
    let mut split_error: f64 = 0.0;
    for _ in 0..20_000 {
        let p = size * glam::DVec3::new(rng.random(), rng.random(), rng.random());
        let t = index.locate(mesh, p).expect("inside the box");
        let rendered = loaded.field.interpolate(mesh, t, p).unwrap();
        assert!((rendered - trilinear(p)).abs() < 1e-12, "{p}: {rendered}");
        split_error =
            split_error.max((split_only.interpolate(mesh, t, p).unwrap() - trilinear(p)).abs());
    }
    assert!(split_error > 1e-2, "{split_error}");
    assert_rays_follow(&loaded, &split_only, size, trilinear);
    std::fs::write(&path, hexahedron_grid_vtk(wavy)).unwrap();
    assert_each_cell_keeps_its_function(&path, "tri", 20);
}

/// A box of 3^3 cubes on unevenly spaced planes: 20-node hexahedra, and columns of two
/// 15-node wedges per cube (whole columns, so that triangles meet triangles), with `f` at
/// every node (corners and mid-edge nodes, shared), as legacy ASCII VTK (types 25 and 26).
fn quadratic_cell_grid_vtk(f: impl Fn(glam::DVec3) -> f64) -> String {
    let planes = [
        vec![0.0, 0.4, 0.7, 1.2],
        vec![0.0, 0.3, 0.9, 1.1],
        vec![0.0, 0.5, 0.6, 1.3],
    ];
    let mut points: Vec<glam::DVec3> = Vec::new();
    for &z in &planes[2] {
        for &y in &planes[1] {
            for &x in &planes[0] {
                points.push(glam::DVec3::new(x, y, z));
            }
        }
    }
    let corner = |i: usize, j: usize, k: usize| (k * 4 + j) * 4 + i;
    let mut mids = std::collections::BTreeMap::new();
    let mut mid = |a: usize, b: usize, points: &mut Vec<glam::DVec3>| {
        *mids.entry((a.min(b), a.max(b))).or_insert_with(|| {
            points.push(0.5 * (points[a] + points[b]));
            points.len() - 1
        })
    };
    let mut cells: Vec<(u8, Vec<usize>)> = Vec::new();
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                let h = hexahedron_at(|a, b, c| corner(i + a, j + b, k + c));
                let with_mids = |v: Vec<usize>,
                                 edges: &[(usize, usize)],
                                 points: &mut Vec<glam::DVec3>,
                                 mid: &mut dyn FnMut(
                    usize,
                    usize,
                    &mut Vec<glam::DVec3>,
                ) -> usize| {
                    let mut all = v.clone();
                    for &(a, b) in edges {
                        all.push(mid(v[a], v[b], points));
                    }
                    all
                };
                if (i + j) % 2 == 0 {
                    let edges = meshhaze::mesh::cell::QUADRATIC_HEXAHEDRON_EDGES;
                    cells.push((25, with_mids(h.to_vec(), &edges, &mut points, &mut mid)));
                } else {
                    let edges = meshhaze::mesh::cell::QUADRATIC_WEDGE_EDGES;
                    for w in [[0, 1, 2, 4, 5, 6], [0, 2, 3, 4, 6, 7]] {
                        let v = w.iter().map(|&c| h[c]).collect();
                        cells.push((26, with_mids(v, &edges, &mut points, &mut mid)));
                    }
                }
            }
        }
    }
    let values: Vec<f64> = points.iter().map(|&p| f(p)).collect();
    legacy_vtk(&points, &cells, "u", &values)
}

/// 20-node hexahedra and 15-node wedges: walked as their corners' split (no crack between
/// them), and a quadratic field (in both cells' spaces) exact at any point; with values no
/// polynomial holds, each keeps its own function.
#[test]
fn quadratic_hexahedra_and_wedges_keep_their_serendipity_functions() {
    let quadratic = |p: glam::DVec3| p.x * p.x - p.y * p.z + 2.0 * p.x * p.z + p.y + 1.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("quadratic.vtk");
    std::fs::write(&path, quadratic_cell_grid_vtk(quadratic)).unwrap();
    let loaded = FieldMesh::load(&path, &"u".parse().unwrap()).unwrap();
    let mesh = &loaded.mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.stats().boundary_faces, 6 * 9 * 2, "no crack");
    assert!((mesh.quality().total_volume - 1.2 * 1.1 * 1.3).abs() < 1e-12);
    let report = loaded.parents.as_ref().unwrap();
    let hexahedra = report.cells[&Shape::QuadraticHexahedron];
    assert_eq!((hexahedra, report.cells[&Shape::QuadraticWedge]), (15, 24));
    assert_eq!(
        report.estimated, hexahedra,
        "only the 20-node hexahedra (quartic on lines)"
    );
    let size = glam::DVec3::new(1.2, 1.1, 1.3);
    assert_exact_in_box(&loaded, size, quadratic, 1e-11, (20_000, 24));
    std::fs::write(&path, quadratic_cell_grid_vtk(wavy)).unwrap();
    assert_each_cell_keeps_its_function(&path, "u", 25);
}

/// gmsh's own 20-node hexahedra and 15-node prisms (its node order, not VTK's) and
/// meshio's conversion of the hexahedra: every mid-edge node, put in VTK's order, sits at
/// the midpoint of the edge that order gives it; the .msh and .vtu give the same cells; the
/// quadratic field is exact inside.
#[test]
fn gmsh_serendipity_cells_are_put_in_vtk_order() {
    let quadratic = |p: glam::DVec3| p.x * p.x - p.y * p.z + 2.0 * p.x * p.z + p.y + 1.0;
    let dir = data_dir().join("quadratic");
    let mut loaded = Vec::new();
    for (name, shape, count) in [
        ("hex20.msh", Shape::QuadraticHexahedron, 8),
        ("hex20.vtu", Shape::QuadraticHexahedron, 8),
        ("wedge15.msh", Shape::QuadraticWedge, 208),
    ] {
        let m = FieldMesh::load(&dir.join(name), &"u".parse().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_quadratic_box(&m, name, shape, count);
        let size = glam::DVec3::new(1.0, 1.2, 0.8);
        assert_exact_in_box(&m, size, quadratic, 1e-11, (5_000, 26));
        loaded.push(m);
    }
    assert_eq!(loaded[0].mesh.nodes(), loaded[1].mesh.nodes());
    assert_eq!(
        sorted_parent_cells(&loaded[0]),
        sorted_parent_cells(&loaded[1])
    );
}

/// A loaded mesh of the box [0, 1] x [0, 1.2] x [0, 0.8] (tests/data/quadratic) holds
/// `count` quadratic cells of `shape`, fills the box, and has each mid-edge node, in VTK's
/// order, at the midpoint of the edge that order gives it.
fn assert_quadratic_box(m: &FieldMesh, name: &str, shape: Shape, count: usize) {
    m.mesh.validate().unwrap();
    assert!(
        (m.mesh.quality().total_volume - 0.96).abs() < 1e-12,
        "{name}"
    );
    assert_eq!(
        m.parents.as_ref().unwrap().cells.get(&shape),
        Some(&count),
        "{name}"
    );
    let nodes = m.mesh.nodes();
    for cell in m.field.parents().unwrap().cells() {
        let (first, edges) = cell.shape.mid_edges().unwrap();
        for (k, &(i, j)) in edges.iter().enumerate() {
            let [a, b, c] = [i, j, first + k].map(|l| nodes[cell.nodes[l] as usize]);
            assert!(
                c.distance(0.5 * (a + b)) < 1e-12,
                "{name}: node {}",
                first + k
            );
        }
    }
}

/// Distorted hexahedra, wedges and pyramids (the jittered mixed mesh) reproduce a linear
/// field at any point: their isoparametric maps do exactly, and Newton's method finds the
/// reference point to 1e-10 of the cell's size.
#[test]
fn distorted_hexahedra_wedges_and_pyramids_reproduce_a_linear_field_at_any_point() {
    let linear = |p: glam::DVec3| 2.0 * p.x - p.y + 0.5 * p.z + 1.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mixed.vtk");
    std::fs::write(&path, mixed_cell_mesh_vtk(linear)).unwrap();
    let loaded = FieldMesh::load(&path, &"lin".parse().unwrap()).unwrap();
    let report = loaded.parents.as_ref().expect("a parent report");
    for shape in [Shape::Hexahedron, Shape::Wedge, Shape::Pyramid] {
        assert!(
            report.cells.get(&shape).is_some_and(|&n| n > 0),
            "{shape:?}"
        );
    }
    assert!(report.estimated >= report.cells[&Shape::Pyramid]);
    assert_exact_in_box(&loaded, glam::DVec3::ONE, linear, 1e-9, (20_000, 17));
    std::fs::write(&path, mixed_cell_mesh_vtk(wavy)).unwrap();
    assert_each_cell_keeps_its_function(&path, "lin", 21);
}

/// At `count` random points of the box [0, size] (drawn from `seed`), each inside a tet of
/// `m`, the loaded field is `exact` to within `tolerance`.
fn assert_exact_in_box(
    m: &FieldMesh,
    size: glam::DVec3,
    exact: impl Fn(glam::DVec3) -> f64,
    tolerance: f64,
    (count, seed): (usize, u64),
) {
    let index = meshhaze::accel::MeshIndex::build(&m.mesh);
    let mut rng = StdRng::seed_from_u64(seed);
    for _ in 0..count {
        let p = size * glam::DVec3::new(rng.random(), rng.random(), rng.random());
        let t = index.locate(&m.mesh, p).expect("inside the box");
        let value = m.field.interpolate(&m.mesh, t, p).unwrap();
        assert!(
            (value - exact(p)).abs() < tolerance,
            "{} {p}: {value} vs {}",
            m.path.display(),
            exact(p)
        );
    }
}

/// The area of a mesh's boundary: a box's own surface when its cells meet without a crack.
fn boundary_area(mesh: &TetMesh) -> f64 {
    boundary_triangles(mesh)
        .iter()
        .map(|[a, b, c]| 0.5 * (*b - *a).cross(*c - *a).length())
        .sum()
}

/// The faces of a mesh's tets that no other tet shares, as sorted node triples.
fn boundary_triangles(mesh: &TetMesh) -> Vec<[glam::DVec3; 3]> {
    mesh.boundary_faces()
        .iter()
        .map(|&f| mesh.face_nodes(f).map(|n| mesh.nodes()[n as usize]))
        .collect()
}

#[test]
fn quadratic_tets_from_gmsh_and_meshio_keep_their_quadratic_function() {
    let dir = data_dir().join("quadratic");
    let load = |name: &str, array: &str| {
        FieldMesh::load(&dir.join(name), &array.parse().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let quadratic = |p: glam::DVec3| p.x * p.x + 2.0 * p.y * p.z - p.z + 0.5 * p.x * p.y;
    let linear = |p: glam::DVec3| p.x - 2.0 * p.y + 3.0 * p.z;
    let reference = load("box2.vtu", "quad");
    let parents = 159;
    assert_eq!(reference.cell_counts.get(&24), Some(&parents));
    assert_eq!(reference.split_cells.get(&24), Some(&parents));
    let sorted_tets = |m: &FieldMesh| {
        let mut tets: Vec<[u32; 4]> = m
            .mesh
            .tets()
            .map(|mut t| {
                t.sort_unstable();
                t
            })
            .collect();
        tets.sort_unstable();
        tets
    };
    // gmsh's own file (its node order for the last two mid-edge nodes) and meshio's legacy
    // file give the same nodes, tets and values as meshio's VTU.
    for name in ["box2.msh", "box2.vtk"] {
        let other = load(name, "quad");
        assert_eq!(other.mesh.nodes(), reference.mesh.nodes(), "{name}");
        assert_eq!(sorted_tets(&other), sorted_tets(&reference), "{name}");
        // Gmsh's last two mid-edge nodes swapped to VTK's order: the same parent cells.
        assert_eq!(
            sorted_parent_cells(&other),
            sorted_parent_cells(&reference),
            "{name}"
        );
        for (a, b) in other.field.values().iter().zip(reference.field.values()) {
            assert!((a - b).abs() < 1e-14, "{name}: {a} {b}");
        }
    }
    let mesh = &reference.mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.tet_count(), parents);
    assert_eq!(mesh.stats().degenerate, 0);
    assert!((mesh.quality().total_volume - 1.0 * 1.2 * 0.8).abs() < 1e-12);
    // No crack: every face without a neighbour lies in a face of the box.
    let on_box = |p: glam::DVec3| {
        [p.x, p.y, p.z]
            .iter()
            .zip([1.0, 1.2, 0.8])
            .map(|(&c, side)| c.abs() < 1e-12 || (c - side).abs() < 1e-12)
            .collect::<Vec<bool>>()
    };
    for triangle in boundary_triangles(mesh) {
        let flags = triangle.map(on_box);
        assert!(
            (0..3).any(|axis| flags.iter().all(|f| f[axis])),
            "a boundary face inside the box: {triangle:?}"
        );
    }
    // Inside, the value is the cells' own quadratic function (exact, where the corner tets' linear
    // function is not) and a linear field stays exact; rays follow the quadratic within the
    // stated tolerance.
    let report = reference.parents.as_ref().expect("a parent report");
    assert_eq!(report.cells.get(&Shape::QuadraticTetra), Some(&parents));
    assert_eq!(report.estimated, 0);
    let lin = load("box2.vtu", "lin");
    let split_only = NodalField::new("quad", reference.field.values().to_vec());
    let index = meshhaze::accel::MeshIndex::build(mesh);
    let mut rng = StdRng::seed_from_u64(15);
    let mut split_error: f64 = 0.0;
    for _ in 0..20_000 {
        let p = glam::DVec3::new(
            rng.random_range(0.0..1.0),
            rng.random_range(0.0..1.2),
            rng.random_range(0.0..0.8),
        );
        let t = index.locate(mesh, p).expect("inside the box");
        let rendered = reference.field.interpolate(mesh, t, p).unwrap();
        assert!((rendered - quadratic(p)).abs() < 1e-12, "{p}: {rendered}");
        split_error =
            split_error.max((split_only.interpolate(mesh, t, p).unwrap() - quadratic(p)).abs());
        let rendered_linear = lin.field.interpolate(&lin.mesh, t, p).unwrap();
        assert!((rendered_linear - linear(p)).abs() < 1e-12);
    }
    assert!(split_error > 1e-2, "{split_error}");
    let size = glam::DVec3::new(1.0, 1.2, 0.8);
    assert_rays_follow(&reference, &split_only, size, quadratic);
    // With values no quadratic holds, each cell keeps its own function.
    let text = std::fs::read_to_string(dir.join("box2.vtk")).unwrap();
    let header = "quad 1 358 double\n";
    let at = text.find(header).unwrap() + header.len();
    let end = at + text[at..].find('\n').unwrap();
    let nodes = read_mesh_data(&dir.join("box2.vtk")).unwrap().nodes;
    let values: Vec<String> = nodes.iter().map(|&p| format!("{:?}", wavy(p))).collect();
    let scratch = tempfile::tempdir().unwrap();
    let path = scratch.path().join("wavy.vtk");
    std::fs::write(
        &path,
        format!("{}{}{}", &text[..at], values.join(" "), &text[end..]),
    )
    .unwrap();
    assert_each_cell_keeps_its_function(&path, "quad", 22);
}

#[test]
fn curved_quadratic_tets_are_counted_and_walked_through_their_corners() {
    let path = data_dir().join("quadratic/ball2.vtu");
    let ball = FieldMesh::load(&path, &ArraySpec::default()).unwrap();
    let report = ball.parents.as_ref().unwrap();
    // tools/gen_test_quadratic.py: 78 tetra10, every one with a mid-edge node on the sphere.
    assert_eq!(report.cells.get(&Shape::QuadraticTetra), Some(&78));
    assert_eq!(report.estimated, 78);
    let mesh = &ball.mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.stats().degenerate, 0);
    // No crack: every boundary face has its three nodes on the sphere.
    for triangle in boundary_triangles(mesh) {
        assert!(
            triangle.iter().all(|p| (p.length() - 1.0).abs() < 1e-9),
            "{triangle:?}"
        );
    }
    let ball_volume = 4.0 / 3.0 * std::f64::consts::PI;
    // Walked straight through the corners: a coarse inscribed polyhedron (78 tets).
    let volume = mesh.quality().total_volume / ball_volume;
    assert!((volume - 0.862).abs() < 0.005, "{volume}");
}

#[test]
fn a_gmsh_mesh_repeated_before_its_views_loads_once_and_a_different_one_is_refused() {
    // gmsh's default PostProcessing.SaveMesh 1 writes the mesh sections again before each
    // view it appends: build such a file from box2.msh (mesh, then views).
    let text = std::fs::read_to_string(data_dir().join("quadratic/box2.msh")).unwrap();
    let end = text.find("$EndElements\n").unwrap() + "$EndElements\n".len();
    let (mesh, views) = text.split_at(end);
    let dir = tempfile::tempdir().unwrap();
    let repeated = dir.path().join("repeated.msh");
    std::fs::write(&repeated, format!("{mesh}{mesh}{views}")).unwrap();
    let spec: ArraySpec = "quad".parse().unwrap();
    let once = FieldMesh::load(&data_dir().join("quadratic/box2.msh"), &spec).unwrap();
    let twice = FieldMesh::load(&repeated, &spec).unwrap();
    assert_eq!(twice.mesh.nodes(), once.mesh.nodes());
    assert_eq!(
        twice.mesh.tets().collect::<Vec<_>>(),
        once.mesh.tets().collect::<Vec<_>>()
    );
    assert_eq!(twice.field.values(), once.field.values());

    // The second copy with one coordinate changed, or one node of one element: refused
    // at the second section.
    let second_line = |section: &str| {
        let first = text.find(section).unwrap();
        mesh[..first].lines().count() + mesh.lines().count() + 1
    };
    let moved = {
        let end_nodes = mesh.find("\n$EndNodes").unwrap();
        let last = mesh[..end_nodes].rfind('\n').unwrap() + 1; // the last node's coordinates
        format!("{}0.123 0.456 0.789{}", &mesh[..last], &mesh[end_nodes..])
    };
    let elements_at = mesh.find("$Elements").unwrap();
    let renumbered = {
        let tail = &mesh[elements_at..];
        let line = tail.lines().nth(3).unwrap(); // the first element
        let mut fields: Vec<&str> = line.split_whitespace().collect();
        fields.swap(1, 2);
        mesh[..elements_at].to_string() + &tail.replacen(line, &fields.join(" "), 1)
    };
    for (altered, section) in [(moved, "$Nodes"), (renumbered, "$Elements")] {
        let path = dir.path().join("altered.msh");
        std::fs::write(&path, format!("{mesh}{altered}{views}")).unwrap();
        let message = FieldMesh::load(&path, &spec).err().unwrap().to_string();
        let expected = format!("line {}", second_line(section));
        assert!(
            message.contains(&expected) && message.contains(&format!("a second {section} section")),
            "{message} (expected {expected})"
        );
    }
}

/// An ASCII .vtu of tets, for hand-made piece sets.
fn vtu_of_tets(points: &[[f64; 3]], tets: &[[u32; 4]]) -> String {
    let coordinates: Vec<String> = points.iter().flatten().map(|c| c.to_string()).collect();
    let connectivity: Vec<String> = tets.iter().flatten().map(|n| n.to_string()).collect();
    let offsets: Vec<String> = (1..=tets.len()).map(|k| (4 * k).to_string()).collect();
    format!(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n\
         <UnstructuredGrid><Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n\
         <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">{}</DataArray></Points>\n\
         <Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">{}</DataArray>\n\
         <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">{}</DataArray>\n\
         <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">{}</DataArray></Cells>\n\
         </Piece></UnstructuredGrid></VTKFile>\n",
        points.len(),
        tets.len(),
        coordinates.join(" "),
        connectivity.join(" "),
        offsets.join(" "),
        vec!["10"; tets.len()].join(" ")
    )
}

/// A .pvtu of two pieces, one hexahedron each, side by side: the merged mesh keeps both
/// parents, with their nodes welded, and each keeps its own function.
#[test]
fn pvtu_pieces_keep_their_hexahedra_functions() {
    let trilinear = |p: glam::DVec3| 1.0 + p.x - p.y * p.z + 2.0 * p.x * p.y * p.z;
    let dir = tempfile::tempdir().unwrap();
    for k in 0..2 {
        let corners: Vec<glam::DVec3> = (0..8)
            .map(|c| {
                let r = meshhaze::field::Shape::Hexahedron.reference(c);
                glam::DVec3::new(r.x + k as f64, r.y, r.z)
            })
            .collect();
        let coordinates: Vec<String> = corners
            .iter()
            .flat_map(|p| p.to_array())
            .map(|c| c.to_string())
            .collect();
        let values: Vec<String> = corners.iter().map(|&p| wavy(p).to_string()).collect();
        let exact: Vec<String> = corners.iter().map(|&p| trilinear(p).to_string()).collect();
        let piece = format!(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n\
             <UnstructuredGrid><Piece NumberOfPoints=\"8\" NumberOfCells=\"1\">\n\
             <PointData><DataArray type=\"Float64\" Name=\"tri\" format=\"ascii\">{}</DataArray>\n\
             <DataArray type=\"Float64\" Name=\"exact\" format=\"ascii\">{}</DataArray></PointData>\n\
             <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">{}</DataArray></Points>\n\
             <Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3 4 5 6 7</DataArray>\n\
             <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">8</DataArray>\n\
             <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">12</DataArray></Cells>\n\
             </Piece></UnstructuredGrid></VTKFile>\n",
            values.join(" "),
            exact.join(" "),
            coordinates.join(" ")
        );
        std::fs::write(dir.path().join(format!("hex_{k}.vtu")), piece).unwrap();
    }
    let listing = dir.path().join("hex.pvtu");
    std::fs::write(
        &listing,
        "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n\
         <PUnstructuredGrid GhostLevel=\"0\"><PPointData><PDataArray type=\"Float64\" Name=\"tri\"/><PDataArray type=\"Float64\" Name=\"exact\"/></PPointData>\n\
         <PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n\
         <Piece Source=\"hex_0.vtu\"/><Piece Source=\"hex_1.vtu\"/></PUnstructuredGrid></VTKFile>\n",
    )
    .unwrap();
    let loaded = FieldMesh::load(&listing, &"tri".parse().unwrap()).unwrap();
    // 16 corners, 4 welded, and 2 centres.
    assert_eq!(loaded.mesh.nodes().len(), 16 - 4 + 2);
    let report = loaded.parents.as_ref().unwrap();
    assert_eq!(report.cells.get(&Shape::Hexahedron), Some(&2));
    assert_eq!(report.estimated, 0);
    let mesh = &loaded.mesh;
    assert_eq!(
        mesh.stats().boundary_faces,
        10 * 2,
        "no crack at the shared face"
    );
    assert_each_cell_keeps_its_function(&listing, "tri", 18);
    // Independently of the reader: a trilinear field is exact at any point of both.
    let exact = FieldMesh::load(&listing, &"exact".parse().unwrap()).unwrap();
    let size = glam::DVec3::new(2.0, 1.0, 1.0);
    assert_exact_in_box(&exact, size, trilinear, 1e-12, (2_000, 23));
}

/// Welding joins equal nodes of different pieces only: a crack inside one piece (two tets
/// on one face, each with its own copies of its nodes) stays open.
#[test]
fn pvtu_welding_keeps_a_crack_inside_a_piece_open() {
    let (o, x, y, z) = (
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    );
    // Piece 0: tet A = (o, x, y, z), and tet B on A's face (x, y, z) through copies of it.
    let piece0 = vtu_of_tets(
        &[o, x, y, z, x, y, z, [1.0, 1.0, 1.0]],
        &[[0, 1, 2, 3], [4, 5, 6, 7]],
    );
    // Piece 1: tet C on A's face (o, x, y), with its own copies (VTK's piece interface).
    let piece1 = vtu_of_tets(&[o, x, y, [0.0, 0.0, -1.0]], &[[0, 1, 2, 3]]);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("crack_0.vtu"), piece0).unwrap();
    std::fs::write(dir.path().join("crack_1.vtu"), piece1).unwrap();
    let listing = dir.path().join("crack.pvtu");
    std::fs::write(
        &listing,
        "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n\
         <PUnstructuredGrid GhostLevel=\"0\"><PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n\
         <Piece Source=\"crack_0.vtu\"/><Piece Source=\"crack_1.vtu\"/></PUnstructuredGrid></VTKFile>\n",
    )
    .unwrap();
    let data = read_mesh_data(&listing).unwrap();
    assert_eq!(
        data.nodes.len(),
        8 + 4 - 3,
        "o, x, y of piece 1 welded; the crack kept"
    );
    let mesh = TetMesh::new(data.nodes, data.tets).unwrap();
    assert_eq!(
        mesh.stats().boundary_faces,
        3 * 4 - 2,
        "A and C share a face; A and B do not"
    );
}

/// `--cell-data constant`: each tet carries its own cell's value (gmsh's element view
/// `cid` = the element tag), the node values stay the volume-weighted averages.
#[test]
fn cell_data_constant_keeps_each_cells_value_on_its_tets() {
    use meshhaze::io::{CellData, FieldFile, LoadOptions};
    let path = gmsh_dir().join("box_41_binary.msh");
    let spec: ArraySpec = "cid".parse().unwrap();
    let load = |cell_data| {
        let options = LoadOptions {
            cell_data,
            ..LoadOptions::default()
        };
        match FieldFile::load(&path, &spec, &options).unwrap() {
            FieldFile::Mesh(m) => m,
            FieldFile::Grid(_) => panic!("a mesh"),
        }
    };
    let constant = load(CellData::Constant);
    let nodal = load(CellData::Nodal);
    assert!(nodal.field.cell_values().is_none());
    assert_eq!(constant.field.values(), nodal.field.values());
    // The file's own value of each tet, found by its corners.
    let data = read_mesh_data(&path).unwrap();
    let cid = array(&data, "cid");
    let key = |corners: [glam::DVec3; 4]| {
        let mut bits = corners.map(|p| p.to_array().map(f64::to_bits));
        bits.sort_unstable();
        bits
    };
    let by_corners: std::collections::HashMap<_, f64> = data
        .tets
        .iter()
        .zip(&data.tet_cells)
        .map(|(tet, &c)| (key(tet.map(|n| data.nodes[n as usize])), cid[c as usize]))
        .collect();
    let mesh = &constant.mesh;
    let per_tet = constant.field.cell_values().expect("constant per tet");
    assert_eq!(per_tet.len(), mesh.tet_count());
    for t in 0..mesh.tet_count() as u32 {
        assert_eq!(per_tet[t as usize], by_corners[&key(mesh.tet_points(t))]);
        let centroid = mesh.tet_points(t).iter().sum::<glam::DVec3>() / 4.0;
        assert_eq!(
            constant.field.interpolate(mesh, t, centroid),
            Some(per_tet[t as usize])
        );
    }
    // Empty-space skipping keeps each occupied tet's own value: window [21000, 24000] over
    // the tags 20000 + 5k leaves some cells empty.
    let transfer = meshhaze::field::Transfer::new(
        21000.0,
        24000.0,
        meshhaze::field::Scale::Linear,
        meshhaze::field::Outside::Clamp,
    )
    .unwrap();
    let (sub, sub_field) =
        meshhaze::optics::medium::occupied_submesh(mesh, &constant.field, &transfer)
            .submesh
            .expect("enough empty cells to skip");
    assert!(sub.tet_count() < mesh.tet_count() && sub.tet_count() > 0);
    let full_by_nodes: std::collections::HashMap<[u32; 4], f64> = (0..mesh.tet_count() as u32)
        .map(|t| {
            let mut nodes = mesh.tet(t);
            nodes.sort_unstable();
            (nodes, per_tet[t as usize])
        })
        .collect();
    let sub_values = sub_field.cell_values().unwrap();
    assert_eq!(sub_values.len(), sub.tet_count());
    for t in 0..sub.tet_count() as u32 {
        let mut nodes = sub.tet(t);
        nodes.sort_unstable();
        assert_eq!(sub_values[t as usize], full_by_nodes[&nodes]);
        assert!(sub_values[t as usize] > 21000.0);
    }
    let (lo, hi) = constant.field.range();
    let expected = per_tet
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert_eq!((lo, hi), expected);
}

/// `--nan skip-cells` on a quadratic mesh: a cell that touches the NaN only through a
/// mid-edge node (in no tet) is left out whole, since its function uses that node; the
/// others keep theirs.
#[test]
fn quadratic_cells_touching_a_nan_mid_edge_node_are_skipped_whole() {
    use meshhaze::io::{FieldFile, LoadOptions, NanPolicy};
    let data = read_mesh_data(&data_dir().join("quadratic/box2.vtk")).unwrap();
    let mid = data.parents[0].nodes()[4] as usize;
    let touching = data
        .parents
        .iter()
        .filter(|c| c.nodes().contains(&(mid as u32)))
        .count();
    assert!(touching > 0);
    // The value of "quad" at that node becomes NaN.
    let text = std::fs::read_to_string(data_dir().join("quadratic/box2.vtk")).unwrap();
    let header = "quad 1 358 double\n";
    let at = text.find(header).unwrap() + header.len();
    let end = at + text[at..].find("\n").unwrap();
    let mut values: Vec<String> = text[at..end].split(' ').map(str::to_string).collect();
    values[mid] = "nan".to_string();
    let with_nan = format!("{}{}{}", &text[..at], values.join(" "), &text[end..]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.vtk");
    std::fs::write(&path, with_nan).unwrap();
    let options = LoadOptions {
        nan: NanPolicy::SkipCells,
        ..LoadOptions::default()
    };
    let FieldFile::Mesh(m) = FieldFile::load(&path, &"quad".parse().unwrap(), &options).unwrap()
    else {
        panic!("a mesh");
    };
    assert_eq!(m.non_finite.values, 1);
    let report = m.parents.as_ref().unwrap();
    assert_eq!(
        report.cells.get(&Shape::QuadraticTetra),
        Some(&(159 - touching))
    );
    assert_eq!(m.mesh.tet_count(), 159 - touching);
    let parents = m.field.parents().unwrap();
    for t in 0..m.mesh.tet_count() as u32 {
        assert!(parents.of_tet(t).is_some());
        let p = m.mesh.tet_points(t).iter().sum::<glam::DVec3>() / 4.0;
        assert!(m.field.interpolate(&m.mesh, t, p).unwrap().is_finite());
    }
}

/// tests/data/polyhedra (tools/gen_test_polyhedra.py): a checkerboard of hexahedra and
/// polyhedra whose boundary faces carry extra vertices (pentagons, hexagons), written by
/// VTK 9.7.2 (VTU 2.3's face arrays, ASCII and appended zlib; legacy 4.2 and 5.1) and in the
/// VTU layout of VTK 9.0-9.3 (`faces`, `faceoffsets`). All load to the same mesh: the box's
/// volume, no crack (the boundary's area is the box's), the hexahedra's and polyhedra's cell
/// values on their tets, and the linear point field exact at any point.
#[test]
fn polyhedra_load_alike_from_every_vtk_layout() {
    use meshhaze::io::{CellData, FieldFile, LoadOptions};
    let dir = data_dir().join("polyhedra");
    let expected = common::read_json(dir.join("polyhedra_expected.json"));
    let linear = |p: glam::DVec3| 2.0 * p.x - p.y + 0.5 * p.z + 1.0;
    let mut meshes = Vec::new();
    for name in [
        "mixed_vtk97.vtu",
        "mixed_vtk97_binary.vtu",
        "mixed_meshio.vtu",
        "mixed_42.vtk",
        "mixed_51.vtk",
    ] {
        let path = dir.join(name);
        let m =
            FieldMesh::load(&path, &"u".parse().unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mesh = &m.mesh;
        mesh.validate().unwrap();
        assert_eq!(m.cell_counts.get(&42), Some(&6), "{name}");
        assert_eq!(m.cell_counts.get(&12), Some(&6), "{name}");
        assert_eq!(
            m.split_cells.get(&42),
            expected["polyhedra"].as_u64().map(|n| n as usize).as_ref()
        );
        // Per polyhedron: 2 tets per quad, n per larger face.
        let tets: usize = expected["face_vertices_per_polyhedron"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|faces| faces.as_array().unwrap().iter())
            .map(|n| match n.as_u64().unwrap() {
                4 => 2,
                n => n as usize,
            })
            .sum();
        assert_eq!(m.polyhedron_tets, tets, "{name}");
        assert_eq!(mesh.tet_count(), 6 * 12 + tets, "{name}");
        let quality = mesh.quality();
        assert!((quality.total_volume - 2.0).abs() < 1e-12, "{name}");
        assert_eq!(mesh.stats().degenerate, 0, "{name}: no flat tet");
        let area = boundary_area(mesh);
        assert!((area - 10.0).abs() < 1e-12, "{name}: boundary area {area}");
        assert_exact_in_box(
            &m,
            glam::DVec3::new(2.0, 1.0, 1.0),
            linear,
            1e-12,
            (2_000, 42),
        );
        // Piecewise constant cell data: each tet carries its cell's index.
        let options = LoadOptions {
            cell_data: CellData::Constant,
            ..LoadOptions::default()
        };
        let FieldFile::Mesh(by_cell) = FieldFile::load(&path, &"c".parse().unwrap(), &options)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
        else {
            panic!("{name}: a mesh")
        };
        // Cell k = i + 3 (j + 2 l) is the cuboid between planes i, j, l and the next ones.
        let planes = [
            vec![0.0, 0.7, 1.3, 2.0],
            vec![0.0, 0.5, 1.0],
            vec![0.0, 0.6, 1.0],
        ];
        let values = by_cell.field.cell_values().expect("constant per cell");
        let mut tets_per_cell = [0usize; 12];
        for (t, &v) in values.iter().enumerate() {
            let k = v as usize;
            let (i, j, l) = (k % 3, k / 3 % 2, k / 6);
            let centroid = 0.25
                * by_cell
                    .mesh
                    .tet_points(t as u32)
                    .iter()
                    .sum::<glam::DVec3>();
            for (axis, c) in [(0, i), (1, j), (2, l)] {
                let (lo, hi) = (planes[axis][c], planes[axis][c + 1]);
                assert!(
                    (lo..=hi).contains(&centroid[axis]),
                    "{name}: a tet of cell {k} at {centroid}"
                );
            }
            tets_per_cell[k] += 1;
        }
        assert!(
            tets_per_cell.iter().all(|&n| n >= 12),
            "{name}: {tets_per_cell:?}"
        );
        meshes.push(m);
    }
    for m in &meshes[1..] {
        assert_eq!(m.mesh.nodes().len(), meshes[0].mesh.nodes().len());
        for (a, b) in m.mesh.nodes().iter().zip(meshes[0].mesh.nodes()) {
            assert!(a.distance(*b) < 1e-12, "{}: {a} vs {b}", m.path.display());
        }
    }
}

/// Broken polyhedra are refused by cell, with what is wrong: an open surface (a face left
/// out), a face of 2 points, a point out of range, a face stream longer than its faces, and
/// VTU polyhedra without face arrays or with a face offset past the faces.
#[test]
fn broken_polyhedra_are_named_by_cell_and_problem() {
    // A unit cube as one polyhedron, in legacy 4.2 (the record is the face stream).
    let cube = |stream: &str| {
        format!(
            "# vtk DataFile Version 4.2\ncube\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n\
             0 0 0 1 0 0 0 1 0 1 1 0 0 0 1 1 0 1 0 1 1 1 1 1\nCELLS 1 {}\n{} {stream}\nCELL_TYPES 1\n42\n\
             POINT_DATA 8\nSCALARS u double 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n",
            stream.split_whitespace().count() + 1,
            stream.split_whitespace().count()
        )
    };
    let faces = "4 0 2 3 1 4 4 5 7 6 4 0 1 5 4 4 2 6 7 3 4 0 4 6 2 4 1 3 7 5";
    let good = cube(&format!("6 {faces}"));
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.vtk"), &good).unwrap();
    let m = FieldMesh::load(&dir.path().join("good.vtk"), &"u".parse().unwrap()).unwrap();
    assert!((m.mesh.quality().total_volume - 1.0).abs() < 1e-14);
    for (stream, expected) in [
        (
            "5 4 0 2 3 1 4 4 5 7 6 4 0 1 5 4 4 2 6 7 3 4 0 4 6 2".to_string(),
            "edge (1, 3) is on 1 of them",
        ),
        (
            format!("6 {}", faces.replacen("4 0 2 3 1", "2 0 2", 1)),
            "face 0 has 2 points",
        ),
        (
            format!("6 {}", faces.replacen("4 0 2 3 1", "4 0 2 3 9", 1)),
            "references point 9",
        ),
        (
            format!("6 {faces} 4"),
            "the 6 faces end at entry 31 but the stream has 32",
        ),
        (
            format!("6 {}", faces.replacen("4 0 2 3 1", "4 0 2 0 1", 1)),
            "lists point 0 twice",
        ),
        ("3 3 0 1 2 3 0 1 4 3 0 2 4".to_string(), "3 faces"),
    ] {
        let message = load_error("poly.vtk", cube(&stream).as_bytes());
        assert!(
            message.contains("cell 0 (a polyhedron)") && message.contains(expected),
            "{expected}: {message}"
        );
    }
    // VTU, the old layout: faceoffsets past the faces, or missing.
    let vtu = std::fs::read_to_string(data_dir().join("polyhedra/mixed_meshio.vtu")).unwrap();
    let message = load_error(
        "poly.vtu",
        vtu.replacen("-1 33 -1 70", "-1 33 -1 700", 1).as_bytes(),
    );
    assert!(message.contains("faceoffsets entry 3 is 700"), "{message}");
    let start = vtu
        .find("<DataArray type=\"Int64\" Name=\"faceoffsets\"")
        .unwrap();
    let end = start + vtu[start..].find("</DataArray>").unwrap() + "</DataArray>".len();
    let without = format!("{}{}", &vtu[..start], &vtu[end..]);
    let message = load_error("poly.vtu", without.as_bytes());
    assert!(message.contains("'faceoffsets'"), "{message}");
    // VTU 2.3, its polyhedron_to_faces rewritten: a face index past the faces, and a face
    // used by three cells (which would also let a small file repeat a large face without
    // bound).
    let vtu = std::fs::read_to_string(data_dir().join("polyhedra/mixed_vtk97.vtu")).unwrap();
    let start = vtu.find("Name=\"polyhedron_to_faces\"").unwrap();
    let open = start + vtu[start..].find('>').unwrap() + 1;
    let close = start + vtu[start..].find("</DataArray>").unwrap();
    let entries: Vec<&str> = vtu[open..close].split_whitespace().collect();
    let with_first = |first: &[&str]| {
        let mut e = entries.clone();
        e[..first.len()].copy_from_slice(first);
        format!("{}{}{}", &vtu[..open], e.join(" "), &vtu[close..])
    };
    for (first, expected) in [
        (&["99"][..], "polyhedron_to_faces entry 0 is face 99"),
        (&["0", "0", "0"][..], "entry 2 uses face 0 a third time"),
    ] {
        let message = load_error("poly.vtu", with_first(first).as_bytes());
        assert!(message.contains(expected), "{message}");
    }
}

/// 13-node pyramids from gmsh (its node order, sparse shuffled tags) and from VTK 9.7.2
/// (tools/gen_test_pyramid13.py): the mid-edge nodes land where VTK's order puts them, both
/// files give the same cells, and at 4 points in each cell (VTK's own x(r) and
/// vtkQuadraticPyramid's weights, tests/data/quadratic/pyramid13_vtk_samples.json) the
/// loaded field gives VTK's value.
#[test]
fn quadratic_pyramids_give_vtks_values_from_gmsh_and_vtu() {
    let dir = data_dir().join("quadratic");
    let samples = common::read_json(dir.join("pyramid13_vtk_samples.json"));
    let points = floats(&samples["points"]);
    let values = floats(&samples["values"]);
    assert_eq!(values.len(), 192);
    let mut loaded = Vec::new();
    for name in ["pyramid13.msh", "pyramid13.vtu"] {
        let m = FieldMesh::load(&dir.join(name), &"u".parse().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_quadratic_box(&m, name, Shape::QuadraticPyramid, 48);
        let index = meshhaze::accel::MeshIndex::build(&m.mesh);
        for (p, &expected) in points.chunks_exact(3).zip(&values) {
            let p = glam::DVec3::from_slice(p);
            let t = index.locate(&m.mesh, p).expect("inside");
            let got = m.field.interpolate(&m.mesh, t, p).unwrap();
            assert!(
                (got - expected).abs() < 1e-9,
                "{name} {p}: {got} vs VTK's {expected}"
            );
        }
        loaded.push(m);
    }
    let corners = |m: &FieldMesh| {
        let mut cells: Vec<Vec<[u64; 3]>> = m
            .field
            .parents()
            .unwrap()
            .cells()
            .iter()
            .map(|c| {
                c.nodes()
                    .iter()
                    .map(|&n| m.mesh.nodes()[n as usize].to_array().map(f64::to_bits))
                    .collect()
            })
            .collect();
        cells.sort_unstable();
        cells
    };
    assert_eq!(corners(&loaded[0]), corners(&loaded[1]));
}

/// Two cubes as polyhedra whose shared face is a pentagon (a point on its bottom edge, so
/// both bottoms are pentagons too): the pentagon's centre node is one node for both cells,
/// so they meet without a crack; a linear field stays exact. And a polyhedron meets a
/// hexahedron on a quad without a crack.
#[test]
fn polyhedra_sharing_a_pentagon_share_its_centre_node() {
    let points: Vec<glam::DVec3> = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [2.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
        [2.0, 1.0, 1.0],
        [1.0, 0.5, 0.0],
    ]
    .map(glam::DVec3::from)
    .to_vec();
    let stream = |faces: &[&[usize]]| {
        let mut s = vec![faces.len()];
        for f in faces {
            s.push(f.len());
            s.extend_from_slice(f);
        }
        s
    };
    let shared: &[usize] = &[1, 12, 4, 10, 7];
    let cells = [
        (
            42,
            stream(&[
                &[0, 1, 12, 4, 3],
                &[6, 7, 10, 9],
                &[0, 1, 7, 6],
                &[3, 4, 10, 9],
                &[0, 3, 9, 6],
                shared,
            ]),
        ),
        (
            42,
            stream(&[
                &[1, 2, 5, 4, 12],
                &[7, 8, 11, 10],
                &[1, 2, 8, 7],
                &[4, 5, 11, 10],
                &[2, 5, 11, 8],
                // The other way round, as the other cell sees it.
                &[7, 10, 4, 12, 1],
            ]),
        ),
    ];
    let m = load_two_cubes(&points, &cells);
    // 13 points, 2 cell centres and 3 pentagon centres (both bottoms and the shared face).
    assert_eq!(m.mesh.nodes().len(), 18);
    // A polyhedron beside a hexahedron: their quad, listed from a corner next to its
    // smallest, is cut alike from both sides.
    let cells = [
        (
            42,
            stream(&[
                &[0, 1, 4, 3],
                &[6, 7, 10, 9],
                &[0, 1, 7, 6],
                &[3, 4, 10, 9],
                &[0, 3, 9, 6],
                &[4, 10, 7, 1],
            ]),
        ),
        (12, vec![1, 2, 5, 4, 7, 8, 11, 10]),
    ];
    load_two_cubes(&points[..12], &cells);
}

/// The two unit cubes of [`polyhedra_sharing_a_pentagon_share_its_centre_node`], loaded
/// with a linear field and checked: the volume, no crack (the boundary's area is the
/// box's), the field exact at any point.
fn load_two_cubes(points: &[glam::DVec3], cells: &[(u8, Vec<usize>)]) -> FieldMesh {
    let linear = |p: glam::DVec3| 3.0 * p.x - 2.0 * p.y + p.z;
    let values: Vec<f64> = points.iter().map(|&p| linear(p)).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.vtk");
    std::fs::write(&path, legacy_vtk(points, cells, "u", &values)).unwrap();
    let m = FieldMesh::load(&path, &"u".parse().unwrap()).unwrap();
    let mesh = &m.mesh;
    mesh.validate().unwrap();
    assert!((mesh.quality().total_volume - 2.0).abs() < 1e-14);
    let area = boundary_area(mesh);
    assert!(
        (area - 10.0).abs() < 1e-12,
        "no crack: boundary area {area}"
    );
    assert_exact_in_box(
        &m,
        glam::DVec3::new(2.0, 1.0, 1.0),
        linear,
        1e-12,
        (1_000, 43),
    );
    m
}

/// A tet written as a polyhedron with a point on one edge: its two faces at that edge are
/// quads with three points on a line, which the smallest-vertex cut would leave with a flat
/// triangle; they are fanned from a centre node instead, so no tet is flat.
#[test]
fn a_polyhedron_quad_with_three_points_on_a_line_makes_no_flat_tet() {
    let points: Vec<glam::DVec3> = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.5, 0.0, 0.0],
    ]
    .map(glam::DVec3::from)
    .to_vec();
    let stream = vec![4, 4, 0, 4, 1, 2, 4, 0, 3, 1, 4, 3, 0, 2, 3, 3, 1, 2, 3];
    let linear = |p: glam::DVec3| p.x - 3.0 * p.y + 2.0 * p.z;
    let values: Vec<f64> = points.iter().map(|&p| linear(p)).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tet.vtk");
    std::fs::write(&path, legacy_vtk(&points, &[(42, stream)], "u", &values)).unwrap();
    let m = FieldMesh::load(&path, &"u".parse().unwrap()).unwrap();
    m.mesh.validate().unwrap();
    assert_eq!(m.mesh.stats().degenerate, 0);
    assert!((m.mesh.quality().total_volume - 1.0 / 6.0).abs() < 1e-15);
    // 5 points, the cell's centre and the two quads'.
    assert_eq!(m.mesh.nodes().len(), 8);
    let index = meshhaze::accel::MeshIndex::build(&m.mesh);
    let p = glam::DVec3::new(0.2, 0.1, 0.3);
    let t = index.locate(&m.mesh, p).unwrap();
    assert!((m.field.interpolate(&m.mesh, t, p).unwrap() - linear(p)).abs() < 1e-14);
}

/// The polyhedra's VTU files (both layouts) with their piece repeated, moved by +2 in x:
/// the second piece's face streams take its own points (indices shifted by the first
/// piece's, counts not), so the two boxes hold volume 4, each has its own surface (pieces
/// are not welded in a `.vtu`), and the linear field is exact in both.
#[test]
fn polyhedra_in_a_second_vtu_piece_take_that_pieces_points() {
    let linear = |p: glam::DVec3| 2.0 * p.x - p.y + 0.5 * p.z + 1.0;
    for name in ["mixed_vtk97.vtu", "mixed_meshio.vtu"] {
        let text = std::fs::read_to_string(data_dir().join("polyhedra").join(name)).unwrap();
        let start = text.find("<Piece").unwrap();
        let end = text.find("</Piece>").unwrap() + "</Piece>".len();
        let mut moved = text[start..end].to_string();
        // The numbers of the DataArray `array`, each replaced by f(index, value).
        let rewrite = |piece: &mut String, array: &str, f: &dyn Fn(usize, f64) -> f64| {
            let at = piece.find(&format!("Name=\"{array}\"")).unwrap();
            let open = at + piece[at..].find('>').unwrap() + 1;
            let close = open + piece[open..].find('<').unwrap();
            let numbers: Vec<String> = piece[open..close]
                .split_whitespace()
                .enumerate()
                .map(|(i, v)| format!("{:?}", f(i, v.parse().unwrap())))
                .collect();
            piece.replace_range(open..close, &format!("\n{}\n", numbers.join(" ")));
        };
        rewrite(&mut moved, "Points", &|i, x| {
            if i % 3 == 0 { x + 2.0 } else { x }
        });
        rewrite(&mut moved, "u", &|_, u| u + 4.0);
        let two = format!("{}{moved}{}", &text[..end], &text[end..]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, two).unwrap();
        let m =
            FieldMesh::load(&path, &"u".parse().unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mesh = &m.mesh;
        mesh.validate().unwrap();
        assert_eq!(m.cell_counts.get(&42), Some(&12), "{name}");
        assert!((mesh.quality().total_volume - 4.0).abs() < 1e-12, "{name}");
        let area = boundary_area(mesh);
        assert!((area - 20.0).abs() < 1e-12, "{name}: boundary area {area}");
        assert_exact_in_box(
            &m,
            glam::DVec3::new(4.0, 1.0, 1.0),
            linear,
            1e-12,
            (2_000, 44),
        );
    }
}
