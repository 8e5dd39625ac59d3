//! Bad input ends in an error that names the file and the place, never a panic, a hang or
//! an endless read: one regression test per fault class found by trying files made to the
//! fault (each of these crashed, hung or read without end before its fix).

use std::path::{Path, PathBuf};

use base64::Engine as _;
use meshhaze::io::{ArraySpec, FieldFile, LoadOptions, read_mesh_data, read_surfaces};
use meshhaze::{Error, ErrorClass};

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The error of reading `path` as a mesh file, which must be one.
fn mesh_error(path: &Path) -> Error {
    match read_mesh_data(path) {
        Ok(_) => panic!("{} was read", path.display()),
        Err(e) => e,
    }
}

const PIECE: &str = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="4" NumberOfCells="1">
      <PointData>
        <DataArray type="Float64" Name="NAME" format="ascii">0 1 2 3</DataArray>
      </PointData>
      <Points>
        <DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>
        <DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
      </Cells>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
"#;

fn pvtu(pieces: &[&str]) -> String {
    let sources: String = pieces
        .iter()
        .map(|p| format!("    <Piece Source=\"{p}\"/>\n"))
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\">\n  <PUnstructuredGrid>\n    <PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n{sources}  </PUnstructuredGrid>\n</VTKFile>\n"
    )
}

/// A `.pvtu` that lists itself, two that list each other, and a chain nested deeper than
/// the limit: refused at the piece, saying so (before: a stack overflow).
#[test]
fn pvtu_listings_that_list_themselves_or_each_other_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "piece.vtu", PIECE.replace("NAME", "v"));
    let own = write(dir.path(), "self.pvtu", pvtu(&["piece.vtu", "self.pvtu"]));
    let error = mesh_error(&own).to_string();
    assert!(
        error.contains("self.pvtu: byte ") && error.contains("a cycle"),
        "{error}"
    );
    write(dir.path(), "a.pvtu", pvtu(&["b.pvtu"]));
    let b = write(dir.path(), "b.pvtu", pvtu(&["piece.vtu", "a.pvtu"]));
    let error = mesh_error(&b).to_string();
    assert!(
        error.contains("a cycle") && error.contains("a.pvtu -> ") && error.contains("b.pvtu"),
        "{error}"
    );
    // A chain of 12 listings, each of the next: deeper than 8 is refused; 8 is read.
    for i in 0..12 {
        let next = if i == 11 {
            "piece.vtu".to_string()
        } else {
            format!("chain{}.pvtu", i + 1)
        };
        write(dir.path(), &format!("chain{i}.pvtu"), pvtu(&[&next]));
    }
    let error = mesh_error(&dir.path().join("chain0.pvtu")).to_string();
    assert!(error.contains("nest more than 8 deep"), "{error}");
    let shallow = read_mesh_data(&dir.path().join("chain5.pvtu")).unwrap();
    assert_eq!(shallow.tets.len(), 1);
    // Listings that name the same listing again and again: 20^4 parts, refused past 4,096.
    write(dir.path(), "fan3.pvtu", pvtu(&["piece.vtu"; 20]));
    for level in [2, 1, 0] {
        let child = format!("fan{}.pvtu", level + 1);
        write(
            dir.path(),
            &format!("fan{level}.pvtu"),
            pvtu(&[child.as_str(); 20]),
        );
    }
    let error = mesh_error(&dir.path().join("fan0.pvtu")).to_string();
    assert!(
        error.contains("more than 4096 parts in one load"),
        "{error}"
    );
    // A .pvd whose step lists the .pvd itself.
    let pvd = write(
        dir.path(),
        "loop.pvd",
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"0\" file=\"loop.pvd\"/></Collection></VTKFile>\n",
    );
    let error = mesh_error(&pvd).to_string();
    assert!(
        error.contains("loop.pvd") && error.contains(".vtu and .pvtu files only"),
        "{error}"
    );
}

/// A legacy cell of 0 points, in the classic layout (ASCII 4.2) and in the 5.1 layout:
/// refused with its place (before: an index out of bounds while building the error).
#[test]
fn legacy_cells_of_no_points_are_refused_with_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let head = "# vtk DataFile Version 4.2\nempty cell\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0 1 0 0 0 1 0 0 0 1\n";
    let classic = write(
        dir.path(),
        "classic.vtk",
        format!("{head}CELLS 1 1\n0\nCELL_TYPES 1\n10\n"),
    );
    let layout_5 = write(
        dir.path(),
        "layout5.vtk",
        format!(
            "{}CELLS 2 0\nOFFSETS vtktypeint64\n0 0\nCONNECTIVITY vtktypeint64\n\nCELL_TYPES 1\n10\n",
            head.replace("4.2", "5.1")
        ),
    );
    for path in [classic, layout_5] {
        let error = mesh_error(&path);
        assert_eq!(error.class(), ErrorClass::BadInput, "{error}");
        let text = error.to_string();
        assert!(
            text.contains("cell 0 is a tetra with 0 points") && text.contains(": line "),
            "{text}"
        );
    }
}

/// A BIT array of the dataset's field data is passed over, not decoded (64 doubles per
/// byte); POINT_DATA announcing more tuples than the file has points is refused.
#[test]
fn legacy_counts_beyond_the_points_are_refused_and_unused_bits_not_decoded() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = "POINTS 4 double\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
    let too_many = write(
        dir.path(),
        "many.vtk",
        format!(
            "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\n{mesh}POINT_DATA 1000000000\nSCALARS v bit 1\nLOOKUP_TABLE default\n0 1 0 1\n"
        ),
    );
    let error = mesh_error(&too_many).to_string();
    assert!(
        error.contains("POINT_DATA 1000000000: the file has 4 points") && error.contains("line 11"),
        "{error}"
    );
    let mut binary = b"# vtk DataFile Version 4.2\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nFIELD FieldData 1\nflags 1 800000 bit\n".to_vec();
    binary.extend(std::iter::repeat_n(0xa5u8, 100_000));
    binary.extend_from_slice(b"\nPOINTS 4 double\n");
    for v in [0.0f64, 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.] {
        binary.extend_from_slice(&v.to_be_bytes());
    }
    binary.extend_from_slice(b"\nCELLS 1 5\n");
    for v in [4i32, 0, 1, 2, 3] {
        binary.extend_from_slice(&v.to_be_bytes());
    }
    binary.extend_from_slice(b"\nCELL_TYPES 1\n");
    binary.extend_from_slice(&10i32.to_be_bytes());
    binary.extend_from_slice(b"\n");
    let path = write(dir.path(), "bits.vtk", binary);
    let data = read_mesh_data(&path).unwrap();
    assert_eq!((data.nodes.len(), data.tets.len()), (4, 1));
}

/// A glTF node graph with a cycle, and a node that is its own child: refused naming the
/// node (before: an endless loop).
#[test]
fn gltf_node_cycles_are_refused_naming_the_node() {
    let dir = tempfile::tempdir().unwrap();
    let triangle: Vec<u8> = [0.0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&triangle)
    );
    let gltf = |nodes: &str, count: usize| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{count},"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
"bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":[{{"byteLength":36,"uri":"{uri}"}}]}}"#
        )
    };
    let plain = write(dir.path(), "plain.gltf", gltf(r#"[{"mesh":0}]"#, 3));
    assert_eq!(read_surfaces(&[plain]).unwrap().triangles.len(), 1);
    for (name, nodes, node) in [
        (
            "cycle.gltf",
            r#"[{"mesh":0,"children":[1]},{"name":"back","children":[0]}]"#,
            "node 0",
        ),
        (
            "own.gltf",
            r#"[{"mesh":0,"name":"me","children":[0]}]"#,
            "node 0 ('me')",
        ),
        (
            "shared.gltf",
            r#"[{"children":[1,2]},{"children":[3]},{"children":[3]},{"mesh":0}]"#,
            "node 3",
        ),
    ] {
        let path = write(dir.path(), name, gltf(nodes, 3));
        let error = read_surfaces(&[path]).err().unwrap().to_string();
        assert!(
            error.contains(name) && error.contains(node) && error.contains("reached twice"),
            "{name}: {error}"
        );
    }
    // An accessor whose count runs far past its buffer view: refused before any read.
    let path = write(dir.path(), "long.gltf", gltf(r#"[{"mesh":0}]"#, 1 << 28));
    let error = read_surfaces(&[path]).err().unwrap().to_string();
    assert!(
        error.contains("run past its buffer view of 36 bytes"),
        "{error}"
    );
}

/// Lengths from a file's header used in arithmetic: an inline base64 block whose UInt64
/// header announces nearly 2^64 bytes, and ImageData extents near the ends of i64 (before:
/// an overflow, a panic with overflow checks).
#[test]
fn header_lengths_near_the_integer_limits_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut block = (u64::MAX - 2).to_le_bytes().to_vec();
    block.extend_from_slice(&[0u8; 32]);
    let encoded = base64::engine::general_purpose::STANDARD.encode(&block);
    let vtu = PIECE.replace(
        r#"<DataArray type="Float64" Name="NAME" format="ascii">0 1 2 3</DataArray>"#,
        &format!(r#"<DataArray type="Float64" Name="v" format="binary">{encoded}</DataArray>"#),
    );
    let path = write(dir.path(), "long.vtu", vtu);
    let error = mesh_error(&path);
    assert_eq!(error.class(), ErrorClass::BadInput, "{error}");
    assert!(error.to_string().contains("long.vtu: byte "), "{error}");

    for extent in [
        "0 9223372036854775807 0 1 0 1",
        "-9223372036854775808 9223372036854775807 0 1 0 1",
        "0 18446744073709551615 0 1 0 1",
        "0 1e300 0 1 0 1",
    ] {
        let vti = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">\n<ImageData WholeExtent=\"{extent}\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"{extent}\"><PointData><DataArray type=\"Float64\" Name=\"v\" format=\"ascii\">0 1 2 3 4 5 6 7</DataArray></PointData></Piece>\n</ImageData>\n</VTKFile>\n"
        );
        let path = write(dir.path(), "huge.vti", vti);
        let error = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default())
            .err()
            .unwrap_or_else(|| panic!("{extent} was read"));
        assert!(error.to_string().contains("huge.vti"), "{extent}: {error}");
    }
}

/// NRRD data is read only as far as the header needs: gzip data that inflates far beyond,
/// and a detached data file that never ends (before: inflated, or read, to its end).
#[test]
fn nrrd_data_is_read_only_as_far_as_the_header_needs() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let header =
        |extra: &str| format!("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\n{extra}\n");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..256 {
        gz.write_all(&zeros).unwrap();
    }
    // The header ends with a blank line, the data follows.
    let mut bomb = header("encoding: gzip\n").into_bytes();
    bomb.extend(gz.finish().unwrap());
    let path = write(dir.path(), "bomb.nrrd", bomb);
    let file = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default()).unwrap();
    let FieldFile::Grid(grid) = file else {
        panic!("a grid")
    };
    assert_eq!(grid.grid.values().len(), 64);
    // A detached data file that is not a regular file (an endless device), or one shorter
    // than the header needs: refused before anything is read.
    if Path::new("/dev/zero").exists() {
        let path = write(
            dir.path(),
            "endless.nhdr",
            header("encoding: raw\ndata file: /dev/zero"),
        );
        let error = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default())
            .err()
            .unwrap()
            .to_string();
        assert!(
            error.contains("/dev/zero (line 6) is not a regular file"),
            "{error}"
        );
    }
    write(dir.path(), "short.raw", [0u8; 10]);
    let path = write(
        dir.path(),
        "short.nhdr",
        header("encoding: raw\ndata file: short.raw"),
    );
    let error = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(
        error.contains("need 64 bytes after 0 skipped, the file has 10"),
        "{error}"
    );
    // Gzip data a thousandth the size of what the header needs: it cannot inflate to it.
    let mut tiny = header("encoding: gzip\n")
        .replace("4 4 4", "4000 4000 4000")
        .into_bytes();
    tiny.extend_from_slice(&[
        0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    ]);
    let path = write(dir.path(), "tiny.nrrd", tiny);
    let error = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(error.contains("cannot inflate to that"), "{error}");
}

/// Array names that are not UTF-8 are read, shown with U+FFFD, and `--array` takes that
/// form (before: legacy files were refused).
#[test]
fn array_names_that_are_not_utf8_are_read_and_chosen_by_their_shown_form() {
    let dir = tempfile::tempdir().unwrap();
    let legacy = b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\nSCALARS p\xe9ression double 1\nLOOKUP_TABLE default\n0 1 2 3\n".to_vec();
    let path = write(dir.path(), "latin1.vtk", &legacy);
    let vtu_bytes = {
        let mut b = PIECE.replace("NAME", "T\u{1}").into_bytes();
        let at = b.iter().position(|&c| c == 1).unwrap();
        b[at] = 0xb0; // degree sign in Latin-1
        b
    };
    let vtu = write(dir.path(), "latin1.vtu", vtu_bytes);
    for (path, shown) in [(&path, "p\u{fffd}ression"), (&vtu, "T\u{fffd}")] {
        let data = read_mesh_data(path).unwrap();
        assert_eq!(data.arrays[0].name, shown, "{}", path.display());
        let spec: ArraySpec = shown.parse().unwrap();
        let FieldFile::Mesh(m) = FieldFile::load(path, &spec, &LoadOptions::default()).unwrap()
        else {
            panic!("a mesh")
        };
        assert_eq!(m.field.name, shown);
    }
}

/// An OBJ face of fewer than three vertices, as a file cut short in its last face ends, is
/// refused naming its line (before: dropped without a word).
#[test]
fn obj_faces_cut_short_are_refused_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "cut.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4",
    );
    let error = read_surfaces(&[path]).err().unwrap().to_string();
    assert!(
        error.contains("cut.obj: line 6") && error.contains("a face of 2 vertices"),
        "{error}"
    );
}

/// Found by the mutation test (a glTF triangle, mutations 402 and 1426): a primitive whose
/// POSITION names an accessor the file does not have made the gltf crate's own validation
/// index past its end (a panic); refused first, naming the mesh and the accessor.
#[test]
fn gltf_positions_naming_a_missing_accessor_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let accessors = r#""accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]"#;
    for (name, position, rest, says) in [
        (
            "none.gltf",
            "0",
            accessors.replace("\"accessors\"", "\"acceswors\""),
            "accessor 0 but the file has 0",
        ),
        (
            "far.gltf",
            "9223372036854775807",
            accessors.to_string(),
            "but the file has 1",
        ),
    ] {
        let text = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":{position}}}}}]}}],{rest}}}"#
        );
        let path = write(dir.path(), name, text);
        let error = read_surfaces(&[path]).err().unwrap().to_string();
        assert!(
            error.contains(name)
                && error.contains("mesh 0 primitive 0: POSITION names")
                && error.contains(says),
            "{name}: {error}"
        );
    }
}

/// Found by the mutation test (the floor, 13 of 1,450 mutations; a glTF triangle, mutation
/// 1217): an OBJ face index near the ends of i64 overflowed in tobj's arithmetic, and a glTF
/// accessor of no elements underflowed in the gltf crate's reader. Both refused first, at
/// their line or accessor.
#[test]
fn obj_indices_near_the_integer_limits_and_empty_gltf_accessors_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
    for (face, says) in [
        (
            "f 1//1 2//1 3//-9223372036854775808",
            "face normal index -9223372036854775808: 1 declared before it",
        ),
        (
            "f 1//9223372036854775807 2//1 3//1",
            "face normal index 9223372036854775807: 1 declared in the file",
        ),
        ("f 1 2 4", "face vertex index 4: 3 declared in the file"),
        ("f 1 2 x", "face vertex index 'x' is not a whole number"),
        ("f 0 1 2", "face vertex index 0"),
    ] {
        let path = write(dir.path(), "huge.obj", format!("{head}{face}\n"));
        let error = read_surfaces(&[path]).err().unwrap().to_string();
        assert!(
            error.contains("huge.obj: line 5: ") && error.contains(says),
            "{face}: {error}"
        );
    }
    // Negative indices count back from the last vertex declared before the face.
    let path = write(dir.path(), "relative.obj", format!("{head}f -3 -2 -1\n"));
    assert_eq!(read_surfaces(&[path]).unwrap().triangles.len(), 1);

    let empty = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"bufferView":0,"componentType":5126,"count":0,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]}"#;
    let path = write(dir.path(), "empty.gltf", empty);
    let error = read_surfaces(&[path]).err().unwrap().to_string();
    assert!(error.contains("accessor 0: no elements"), "{error}");
    let scalar = empty.replace(
        "\"count\":0,\"type\":\"VEC3\"",
        "\"count\":9,\"type\":\"SCALAR\"",
    );
    let path = write(dir.path(), "scalar.gltf", scalar);
    let error = read_surfaces(&[path]).err().unwrap().to_string();
    assert!(error.contains("POSITION is Scalar of F32"), "{error}");
}

/// Found by fuzzing (the samples target, 40,759 runs in): scattered samples with a
/// non-finite value under `--nan skip-cells` reached the field with it (a failed debug
/// assertion; in release, an infinite value handed to the tetrahedralisation). The sample is
/// left out; under `--nan zero` it is 0.
#[test]
fn samples_with_a_non_finite_value_are_left_out_or_zeroed() {
    use meshhaze::io::NanPolicy;
    let dir = tempfile::tempdir().unwrap();
    let mut table = String::from("x,y,z,T\n");
    for (i, p) in [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 1, 1],
        [1, 1, 0],
    ]
    .iter()
    .enumerate()
    {
        let value = if i == 4 {
            "inf".to_string()
        } else {
            i.to_string()
        };
        table.push_str(&format!("{},{},{},{value}\n", p[0], p[1], p[2]));
    }
    let path = write(dir.path(), "inf.csv", table);
    for (nan, nodes) in [(NanPolicy::SkipCells, 5), (NanPolicy::Zero, 6)] {
        let options = LoadOptions {
            nan,
            ..LoadOptions::default()
        };
        let FieldFile::Mesh(m) = FieldFile::load(&path, &ArraySpec::default(), &options).unwrap()
        else {
            panic!("a mesh")
        };
        assert_eq!(m.mesh.nodes().len(), nodes, "{nan:?}");
        assert!(m.field.values().iter().all(|v| v.is_finite()), "{nan:?}");
    }
    let refused = FieldFile::load(&path, &ArraySpec::default(), &LoadOptions::default());
    assert!(
        refused
            .err()
            .unwrap()
            .to_string()
            .contains("non-finite value (inf)")
    );
}

/// From a review: glTF buffers named by a percent-encoding that is not UTF-8 (the gltf
/// crate unwraps its decoding) or by a file that is no regular file of at most the buffer's
/// length (an endless device) are refused before the crate reads them; OBJ line elements
/// (`l`, which tobj reads like faces) are checked like faces; texture and normal indices in
/// a file that declares none are left to tobj, which ignores them.
#[test]
fn gltf_uris_and_obj_lines_are_checked_before_the_crates_read_them() {
    let dir = tempfile::tempdir().unwrap();
    let gltf = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":[{{"byteLength":36,"uri":"{uri}"}}]}}"#
        )
    };
    for (name, uri, says) in [
        (
            "percent.gltf",
            "%ff.bin",
            "its percent-encoding is not UTF-8",
        ),
        (
            "device.gltf",
            "/dev/zero",
            "is not a regular file of at most",
        ),
    ] {
        if uri.starts_with("/dev") && !Path::new(uri).exists() {
            continue;
        }
        let path = write(dir.path(), name, gltf(uri));
        let error = read_surfaces(&[path]).err().unwrap().to_string();
        assert!(
            error.contains(name) && error.contains(says),
            "{name}: {error}"
        );
    }
    write(dir.path(), "tri.bin", [0u8; 36]);
    let path = write(dir.path(), "file.gltf", gltf("tri.bin"));
    assert_eq!(read_surfaces(&[path]).unwrap().triangles.len(), 1);

    let path = write(
        dir.path(),
        "line.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nl 1/9223372036854775807 2/1\nf 1 2 3\n",
    );
    let error = read_surfaces(&[path]).err().unwrap().to_string();
    assert!(
        error.contains("line.obj: line 5: line texture coordinate index 9223372036854775807"),
        "{error}"
    );
    let path = write(
        dir.path(),
        "novt.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2/1/1 3/1/1\n",
    );
    assert_eq!(read_surfaces(&[path]).unwrap().triangles.len(), 1);
}
