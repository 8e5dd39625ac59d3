//! The real binary: exit codes, messages on stderr, what `info` prints.

use std::path::Path;
use std::process::{Command, Output};

fn meshhaze(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshhaze"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

/// Channel `c` of a report's energy entry `name` ([R, G, B]).
fn energy_channel(report: &serde_json::Value, name: &str, c: usize) -> f64 {
    let entry = &report["energy"][name];
    assert_eq!(entry.as_array().map(Vec::len), Some(3), "{name}: {entry}");
    entry[c].as_f64().unwrap()
}

/// A run's report balances its energy in each channel: what was emitted was absorbed,
/// escaped or truncated, to 1e-6.
fn assert_energy_balance(report: &serde_json::Value) {
    for c in 0..3 {
        let e = |name: &str| energy_channel(report, name, c);
        let emitted = e("emitted");
        let out_sum = e("absorbed_medium") + e("absorbed_surfaces") + e("escaped") + e("truncated");
        assert!(
            emitted > 0.0 && ((emitted - out_sum) / emitted).abs() < 1e-6,
            "channel {c}: {}",
            report["energy"]
        );
    }
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn info_describes_the_sample_field() {
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("meshes/dipole.vtk")
            .exists()
    );
    let out = meshhaze(&["info", "meshes/dipole.vtk"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for expected in [
        "nodes: 12236",
        "67607 tetra (VTK type 10)",
        "'E' (point, 3 components)",
        "field: 'E:magnitude'",
        "0 inverted",
        "memory:",
        "time: read",
    ] {
        assert!(
            stdout.contains(expected),
            "missing {expected:?} in:\n{stdout}"
        );
    }
    // The default array is said on stderr.
    assert!(text(&out.stderr).contains("rendering 'E:magnitude' (the first point array"));
}

#[test]
fn a_chosen_array_and_window_are_used() {
    let out = meshhaze(&[
        "info",
        "meshes/dipole.vtk",
        "--array",
        "E_magnitude",
        "--range",
        "0,60",
        "--above",
        "cut",
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(stdout.contains("field: 'E_magnitude'"), "{stdout}");
    assert!(
        stdout.contains("window [0.000000e0, 6.000000e1], Linear scale, above the window Cut"),
        "{stdout}"
    );
    assert!(
        text(&out.stderr).is_empty(),
        "no default-array note when --array is given"
    );
}

#[test]
fn errors_exit_non_zero_and_name_the_problem() {
    let out = meshhaze(&["info", "meshes/dipole.vtk", "--array", "pressure"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "an option that does not fit the data"
    );
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("no array 'pressure'") && stderr.contains("'E' (point, 3 components)"),
        "{stderr}"
    );

    let out = meshhaze(&["info", "tests/data/does_not_exist.vtk"]);
    assert_eq!(out.status.code(), Some(4), "a file that cannot be read");
    assert!(
        text(&out.stderr).contains("tests/data/does_not_exist.vtk: No such file"),
        "{}",
        text(&out.stderr)
    );

    let out = meshhaze(&["info", "meshes/dipole.vtk", "--log", "--range", "-1,5"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("must lie above 0 for a log scale"),
        "{}",
        text(&out.stderr)
    );

    let out = meshhaze(&["info", "meshes/dipole.vtk", "--range", "5"]);
    assert_eq!(out.status.code(), Some(2), "usage errors exit with 2");

    let dir = tempfile::tempdir().unwrap();
    let truncated = dir.path().join("cut.vtk");
    let bytes =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/dipole.vtk")).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 3]).unwrap();
    let out = meshhaze(&["info", truncated.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3), "a malformed file");
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("cut.vtk: byte ") && stderr.contains("remain in the file"),
        "{stderr}"
    );

    let out = meshhaze(&["info", "meshes/floor.obj"]);
    assert_eq!(out.status.code(), Some(3), "not a field file");
    assert!(
        text(&out.stderr).contains("unknown file type"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn the_image_is_the_same_bit_for_bit_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut images = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.exr"));
        let report = dir.path().join(format!("t{threads}.json"));
        let run = meshhaze(&[
            "tests/data/small_51_binary.vtk",
            "--array",
            "lin",
            "--rays",
            "20000",
            "--size",
            "48x32",
            "--spp",
            "2",
            "--threads",
            threads,
            "-q",
            "-o",
            out.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
        ]);
        assert!(run.status.success(), "{}", text(&run.stderr));
        images.push(std::fs::read(&out).unwrap());
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        assert_energy_balance(&json);
        assert_eq!(json["pass1"]["photons"], 20000);
        assert_eq!(json["scene"]["rays"], 20000);
    }
    assert_eq!(images[0], images[1]);
}

/// Every output is checked before any work: a missing folder or an unknown extension is
/// refused before the field is even read (here it does not exist, and that is not what the
/// error says).
#[test]
fn outputs_are_checked_before_the_work_starts() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/folder");
    let cases: [(Vec<String>, i32, &str); 5] = [
        (
            vec!["-o".into(), missing.join("a.png").display().to_string()],
            4,
            "no folder",
        ),
        (
            vec!["-o".into(), "a.jpg".into()],
            2,
            "written as .png or .exr",
        ),
        (
            vec![
                "-o".into(),
                "a.png".into(),
                "--report".into(),
                missing.join("r.json").display().to_string(),
            ],
            4,
            "the report",
        ),
        (
            vec![
                "-o".into(),
                "a.png".into(),
                "--save-illumination".into(),
                dir.path().display().to_string(),
            ],
            2,
            "names a folder",
        ),
        (
            vec![
                "resample".into(),
                "--grid".into(),
                "8".into(),
                "-o".into(),
                "a.nrrd".into(),
            ],
            2,
            "written as .vti or .vol",
        ),
    ];
    for (args, code, says) in cases {
        let mut all = vec!["tests/data/does_not_exist.vtk".to_string()];
        if args[0] == "resample" {
            all.insert(0, "resample".into());
            all.extend(args[1..].iter().cloned());
        } else {
            all.extend(args.iter().cloned());
        }
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        let out = meshhaze(&all);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{all:?}: {stderr}");
        assert!(
            stderr.contains(says) && !stderr.contains("does_not_exist"),
            "{all:?}: {stderr}"
        );
    }
}

#[test]
fn a_floor_is_rendered_and_the_scene_printed() {
    let dir = tempfile::tempdir().unwrap();
    let image = dir.path().join("floor.png");
    let report = dir.path().join("floor.json");
    let out = meshhaze(&[
        "meshes/dipole.vtk",
        "meshes/floor.obj",
        "--array",
        "E_magnitude",
        "--range",
        "2,60",
        "--rays",
        "20000",
        "--size",
        "64x64",
        "-q",
        "-o",
        image.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(json["surfaces"]["triangles"], 2);
    assert!(energy_channel(&json, "absorbed_surfaces", 0) > 0.0);
    let out = meshhaze(&["meshes/dipole.vtk", "--print-scene", "--sun=0,0,-1,2"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = text(&out.stdout);
    for expected in [
        "sigma = ",
        "phase = \"haze\"",
        "kind = \"sun\"",
        "irradiance = 2.0",
        "rays = 500000",
    ] {
        assert!(
            scene.contains(expected),
            "{expected:?} missing in:\n{scene}"
        );
    }
}

#[test]
fn a_saved_illumination_gives_the_same_image_and_is_refused_for_another_medium() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let base = [
        "tests/data/small_51_binary.vtk",
        "--array",
        "lin",
        "--rays",
        "20000",
        "--size",
        "40x30",
        "-q",
    ];
    let run = |extra: &[&str]| meshhaze(&[&base[..], extra].concat());
    let (fresh, illum, reused) = (path("fresh.exr"), path("pass1.illum"), path("reused.exr"));
    let out = run(&["-o", &fresh, "--save-illumination", &illum]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(&[
        "-o",
        &reused,
        "--illumination",
        &illum,
        "--report",
        &path("r.json"),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read(&fresh).unwrap(),
        std::fs::read(&reused).unwrap()
    );
    let report = std::fs::read_to_string(path("r.json")).unwrap();
    assert!(report.contains("illumination read from a file"), "{report}");
    // The node shadows came with it: no shadow ray was traced.
    assert!(
        report.contains("node shadows: read with the illumination"),
        "{report}"
    );
    assert!(report.contains("\"shadow_rays\": 0"), "{report}");
    // Another render-pass absorption is a new look at the same illumination: accepted.
    let out = run(&[
        "-o",
        &path("look.exr"),
        "--illumination",
        &illum,
        "--kappa-render",
        "0",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Another medium or another field: refused, saying what differs.
    let out = run(&[
        "-o",
        &path("x.exr"),
        "--illumination",
        &illum,
        "--sigma",
        "3",
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a file that does not fit the flags"
    );
    assert!(
        text(&out.stderr).contains("made with other settings")
            && text(&out.stderr).contains("(file) vs 3.0 (this run)"),
        "{}",
        text(&out.stderr)
    );
    // Another field with the same settings: its values differ.
    let out = meshhaze(&[
        "tests/data/vtu_more/series_1.vtu",
        "-q",
        "-o",
        &path("x.exr"),
        "--illumination",
        &illum,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("mesh, values and transfer"),
        "{}",
        text(&out.stderr)
    );
    // A damaged file: refused by its checksum.
    let mut bytes = std::fs::read(&illum).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0xff;
    std::fs::write(&illum, &bytes).unwrap();
    let out = run(&["-o", &path("x.exr"), "--illumination", &illum]);
    assert_eq!(out.status.code(), Some(3), "a damaged file");
    assert!(
        text(&out.stderr).contains("checksum mismatch"),
        "{}",
        text(&out.stderr)
    );
}

/// A scene with a floor: pass 1's store on the surfaces is saved with the illumination, so a
/// new view renders from the file alone, and the very same view gives the very same bytes
/// (an image of many EXR blocks). Other surfaces, or none, are refused, saying so; a scene
/// with no pass 1 writes no file and says why.
#[test]
fn a_saved_illumination_keeps_the_light_on_the_surfaces() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let base = [
        "meshes/dipole.vtk",
        "--array",
        "E_magnitude",
        "--range",
        "2,60",
        "--rays",
        "20000",
        "--size",
        "160x120",
        "-q",
    ];
    let run = |extra: &[&str]| meshhaze(&[&base[..], extra].concat());
    let (fresh, illum, reused) = (path("fresh.exr"), path("floor.illum"), path("reused.exr"));
    let out = run(&[
        "meshes/floor.obj",
        "-o",
        &fresh,
        "--save-illumination",
        &illum,
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report = path("r.json");
    let out = run(&[
        "meshes/floor.obj",
        "-o",
        &reused,
        "--illumination",
        &illum,
        "--report",
        &report,
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read(&fresh).unwrap(),
        std::fs::read(&reused).unwrap()
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let left_out = json["left_out"].to_string();
    for expected in [
        "pass 1: illumination read from a file",
        "surfaces' irradiance store: read with the illumination",
        // Camera, sun and floor lie outside the bounds of the mesh's nodes: no point
        // location needed the tet BVH.
        "tet BVH: not built",
    ] {
        assert!(
            left_out.contains(expected),
            "{expected:?} not in {left_out}"
        );
    }
    assert_eq!(json["pass1"], serde_json::Value::Null);
    assert!(json["timings"]["illumination_read"].as_f64().unwrap() > 0.0);
    // A new view from the file is the one a whole run at that view gives: the floor gets
    // pass 1's light from the file.
    let view = ["--camera-position", "3,-3,1.5", "meshes/floor.obj"];
    let (from_file, whole) = (path("view.exr"), path("view_whole.exr"));
    let out = run(&[&view[..], &["-o", &from_file, "--illumination", &illum]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(&[&view[..], &["-o", &whole]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read(&from_file).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    assert_ne!(
        std::fs::read(&from_file).unwrap(),
        std::fs::read(&fresh).unwrap(),
        "the view did not change"
    );
    // Other surfaces (another reflectance), or none: refused, saying what differs.
    for extra in [&["meshes/floor.obj", "--reflectance", "0.5"][..], &[][..]] {
        let mut args = extra.to_vec();
        args.extend_from_slice(&["-o", "x.exr", "--illumination", &illum]);
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let stderr = text(&out.stderr);
        assert!(stderr.contains("surfaces: "), "{extra:?}: {stderr}");
    }
    // No light, no pass 1: no file, and a warning that says why.
    let none = path("none.illum");
    let out = run(&[
        "meshes/floor.obj",
        "--sun",
        "0,0,-1,0",
        "-o",
        &path("dark.exr"),
        "--save-illumination",
        &none,
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(!Path::new(&none).exists());
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("not written: this scene ran no pass 1 (no light power"),
        "{stderr}"
    );
}

#[test]
fn converge_writes_the_table_the_csv_and_both_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = meshhaze(&[
        "converge",
        "tests/data/small_51_binary.vtk",
        "--array",
        "lin",
        "--size",
        "16x12",
        "-q",
        "--out-dir",
        dir.path().to_str().unwrap(),
        "--reference-spp",
        "16",
        "--sweep-rays",
        "2000,8000",
        "--sweep-optical",
        "2,4",
        "--sweep-bins",
        "2x4",
        "--sweep-estimator",
        "collision,track-length",
        "--split-noise",
        "--sweep-spp",
        "1,4",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("converge.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "method,estimator,rays,optical,bins,spp,seconds,rmse,rel_rmse,max_abs,rel_noise,rel_bias,mean_ratio"
        )
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2 * 2 * 2 + 2, "{csv}");
    for estimator in ["collision", "track-length"] {
        let row = format!("twopass,{estimator},2000,2x2x2,2x4,");
        assert_eq!(
            rows.iter().filter(|r| r.starts_with(&row)).count(),
            1,
            "{csv}"
        );
    }
    // Two-pass points carry their noise and bias, finite and not both 0; path-traced ones
    // leave the columns empty.
    for row in &rows {
        let fields: Vec<&str> = row.split(',').collect();
        let split: Vec<f64> = fields[10..12]
            .iter()
            .filter_map(|f| f.parse().ok())
            .collect();
        if row.starts_with("twopass,") {
            assert!(
                split.len() == 2
                    && split.iter().all(|v| v.is_finite())
                    && split[0] + split[1] > 0.0,
                "{row}"
            );
        } else {
            assert!(split.is_empty(), "{row}");
        }
    }
    assert_eq!(
        rows.iter().filter(|r| r.starts_with("pathtrace,,")).count(),
        2,
        "{csv}"
    );
    for name in [
        "converge.md",
        "converge.png",
        "converge.svg",
        "reference.exr",
        "reference_a.exr",
        "reference_b.exr",
    ] {
        assert!(
            std::fs::metadata(dir.path().join(name)).unwrap().len() > 100,
            "{name}"
        );
    }
    let table = text(&out.stdout);
    assert!(
        table.contains("| twopass | track-length | 8000 | 4x4x4 | 2x4 |"),
        "{table}"
    );
    // The reference came in two halves, so its noise is known, and every family has a row
    // of the reach table.
    assert!(
        table.contains("subtracted from every error below"),
        "{table}"
    );
    for family in [
        "| twopass, collision, optical 2x2x2, bins 2x4 |",
        "| twopass, track-length, optical 4x4x4, bins 2x4 |",
        "| pathtrace |",
    ] {
        assert!(table.contains(family), "{family}: {table}");
    }
}

/// Scattered samples through the binary: `info` says how they became cells,
/// `tetrahedralize` writes the mesh, `resample --onto` carries the field to another mesh's
/// nodes (exactly, for a linear field inside the hull) and sets the outside ones.
#[test]
fn samples_are_tetrahedralized_and_resampled_onto_another_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let samples = dir.path().join("samples.csv");
    let mut csv = String::from("x,y,z,T\n");
    // A 5^3 lattice jittered by a fixed rule, and the box corners: a convex hull of [0,1]^3.
    for i in 0..125u32 {
        let (a, b, c) = (i % 5, i / 5 % 5, i / 25);
        let jitter = |k: u32| f64::from((i * 7 + k * 13) % 11) / 110.0 - 0.045;
        let on_side = |v: u32| v == 0 || v == 4;
        let coordinate = |v: u32, k: u32| {
            let x = f64::from(v) / 4.0;
            if on_side(v) { x } else { x + jitter(k) }
        };
        let p = [coordinate(a, 0), coordinate(b, 1), coordinate(c, 2)];
        let t = p[0] + 2.0 * p[1] - p[2];
        csv.push_str(&format!("{:?},{:?},{:?},{:?}\n", p[0], p[1], p[2], t));
    }
    std::fs::write(&samples, csv).unwrap();
    let samples = samples.to_str().unwrap();

    let out = meshhaze(&["info", samples]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for expected in [
        "samples: 125 points, 0 duplicates",
        "3D Delaunay",
        "volume 1.000000e0",
    ] {
        assert!(
            stdout.contains(expected),
            "missing {expected:?} in:\n{stdout}"
        );
    }

    let mesh = dir.path().join("mesh.vtu");
    let out = meshhaze(&["tetrahedralize", samples, "-o", mesh.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let written = meshhaze::io::read_mesh_data(&mesh).unwrap();
    assert_eq!(written.nodes.len(), 125);

    // The target: the sample mesh (legacy .vtk) scaled by 1.2 about the centre, so some of
    // its nodes lie outside the samples' hull.
    let target = dir.path().join("target.vtk");
    let scaled: Vec<glam::DVec3> = written
        .nodes
        .iter()
        .map(|&p| glam::DVec3::splat(0.5) + 1.2 * (p - glam::DVec3::splat(0.5)))
        .collect();
    meshhaze::io::vtk_legacy::write(&target, &scaled, &written.tets, &[]).unwrap();
    let onto = dir.path().join("onto.vtu");
    let out = meshhaze(&[
        "resample",
        samples,
        "--onto",
        target.to_str().unwrap(),
        "--outside",
        "-1",
        "-o",
        onto.to_str().unwrap(),
        "-q",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let back = meshhaze::io::read_mesh_data(&onto).unwrap();
    let values = &back.arrays.iter().find(|a| a.name == "T").unwrap().values;
    let (mut inside, mut outside) = (0, 0);
    for (p, &v) in back.nodes.iter().zip(values) {
        let in_hull = (0..3).all(|k| (0.0..=1.0).contains(&p[k]));
        // The samples' hull is the unit box exactly (its corners and faces are sampled).
        assert_eq!(in_hull, v != -1.0, "{p}: {v}");
        if v == -1.0 {
            outside += 1;
        } else {
            inside += 1;
            assert!((v - (p.x + 2.0 * p.y - p.z)).abs() < 1e-12, "{p}: {v}");
        }
    }
    assert!(
        inside > 20 && outside > 20,
        "{inside} inside, {outside} outside"
    );
    assert!(text(&out.stderr).contains(&format!("{outside} outside")));
}

/// `--cell-data constant` through info and a render whose window leaves some cells empty
/// (the walk then skips them with their own values).
#[test]
fn cell_data_constant_is_said_and_renders_with_empty_cells_skipped() {
    let file = "tests/data/gmsh/box_41_binary.msh";
    let out = meshhaze(&["info", file, "--array", "cid", "--cell-data", "constant"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("field: 'cid' (cell data, constant per cell)"),
        "{}",
        text(&out.stdout)
    );
    // On point data the flag has nothing to act on, and says so.
    let point = meshhaze(&["info", file, "--array", "lin", "--cell-data", "constant"]);
    assert!(point.status.success(), "{}", text(&point.stderr));
    assert!(
        text(&point.stderr).contains("--cell-data constant applies to cell arrays only"),
        "{}",
        text(&point.stderr)
    );
    let dir = tempfile::tempdir().unwrap();
    let (image, report) = (dir.path().join("cid.png"), dir.path().join("cid.json"));
    let run = meshhaze(&[
        file,
        "--array",
        "cid",
        "--cell-data",
        "constant",
        "--range",
        "21000,24000",
        "--rays",
        "5000",
        "--size",
        "32x24",
        "-o",
        image.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    let stderr = text(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("constant over its tets (--cell-data constant)"),
        "{stderr}"
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let left_out = json["left_out"].to_string();
    assert!(left_out.contains("rays jump over them"), "{left_out}");
    assert_energy_balance(&json);
}

/// BENCHMARK.md's scene in the one place this test keeps it: rho = clamp(v / 60, 0, 1),
/// sigma 8 and kappa 2 per metre, Henyey-Greenstein 0.6, the floor, one sun of 1 W/m^2 along
/// (-0.4, -0.3, -1), the pinhole camera at (0, -4.5, 1.2) looking at (0, 0, -0.2) with 35
/// degrees, 512 x 512, background 0.
const BENCHMARK_MD: &str = r#"
field = "meshes/dipole.vtk"
surfaces = ["meshes/floor.obj"]
array = "E_magnitude"
range = [0.0, 60.0]
log = false
above = "clamp"
sigma = 8.0
kappa = 2.0
kappa_render = 2.0
phase = "hg:0.6"
camera_position = [0.0, -4.5, 1.2]
focal_point = [0.0, 0.0, -0.2]
view_up = [0.0, 0.0, 1.0]
view_angle = 35.0
size = [512, 512]
background = 0.0

[[lights]]
kind = "sun"
direction = [-0.4, -0.3, -1.0]
irradiance = 1.0
"#;

/// scenes/benchmark.toml is BENCHMARK.md's scene (the one issue 9's peer figures were
/// measured on) as meshhaze reads it, and renders with its floor receiving light.
#[test]
fn the_benchmark_scene_is_the_one_of_benchmark_md() {
    let out = meshhaze(&["--scene", "scenes/benchmark.toml", "--print-scene"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene: toml::Value = toml::from_str(&text(&out.stdout)).unwrap();
    let expected: toml::Value = toml::from_str(BENCHMARK_MD).unwrap();
    for (key, value) in expected.as_table().unwrap() {
        assert_eq!(&scene[key.as_str()], value, "{key}");
    }

    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("benchmark.json");
    let out = meshhaze(&[
        "--scene",
        "scenes/benchmark.toml",
        "--size",
        "24x24",
        "--rays",
        "20000",
        "-q",
        "--report",
        report.to_str().unwrap(),
        "-o",
        dir.path().join("benchmark.exr").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_energy_balance(&report);
    for c in 0..3 {
        assert!(energy_channel(&report, "absorbed_surfaces", c) > 0.0);
        assert!(energy_channel(&report, "absorbed_medium", c) > 0.0);
    }
}

/// The colour flags: a colour map, bands (one without a colour), coloured lights, a coloured
/// background and reflectance print as a scene that `--scene` reads back to the same scene;
/// the PNG of a colour render holds colours; bad colours, unknown maps and broken preset
/// files are refused before any work, naming what is wrong.
#[test]
fn colour_flags_print_a_scene_that_reads_back_and_render_in_colour() {
    let dir = tempfile::tempdir().unwrap();
    let flags = [
        "meshes/dipole.vtk",
        "meshes/floor.obj",
        "--array",
        "E_magnitude",
        "--range",
        "2,60",
        "--colormap",
        "viridis",
        "--band",
        "2,10,#ff0000",
        "--band",
        "-1,0.5",
        "--band=20,60,0:0.5:1",
        "--sun=0.3,0.2,-1,2,#ff8000",
        "--lamp=0,0,1,0.5,0.2:0.4:1",
        "--sky=0.05,0.5:0.7:1",
        "--background=#202030",
        "--reflectance=#cccccc",
        "--clip-plane=0,0,-0.5,0,0.2,1",
        "--clip-box=-1,-1,-1,1,1,0.8",
    ];
    let out = meshhaze(&[&flags[..], &["--print-scene"]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = text(&out.stdout);
    let parsed: toml::Value = toml::from_str(&scene).unwrap();
    assert_eq!(parsed["colormap"].as_str(), Some("viridis"));
    let bands = parsed["bands"].as_array().unwrap();
    let numbers = |v: &toml::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    assert_eq!(bands.len(), 3);
    assert_eq!(numbers(&bands[0]["range"]), [2.0, 10.0]);
    assert_eq!(numbers(&bands[0]["color"]), [1.0, 0.0, 0.0]);
    assert_eq!(numbers(&bands[1]["range"]), [-1.0, 0.5]);
    assert!(bands[1].get("color").is_none());
    assert_eq!(numbers(&bands[2]["color"]), [0.0, 0.5, 1.0]);
    let lights = parsed["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 3);
    assert_eq!(numbers(&lights[1]["color"]), [0.2, 0.4, 1.0]);
    assert_eq!(
        numbers(&parsed["clip_planes"].as_array().unwrap()[0]),
        [0.0, 0.0, -0.5, 0.0, 0.2, 1.0]
    );
    assert_eq!(
        numbers(&parsed["clip_box"]),
        [-1.0, -1.0, -1.0, 1.0, 1.0, 0.8]
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &scene).unwrap();
    let again = meshhaze(&["--scene", path.to_str().unwrap(), "--print-scene"]);
    assert!(again.status.success(), "{}", text(&again.stderr));
    assert_eq!(text(&again.stdout), scene);

    let png = dir.path().join("colour.png");
    let report = dir.path().join("colour.json");
    let out = meshhaze(
        &[
            &flags[..],
            &[
                "--rays",
                "20000",
                "--size",
                "48x48",
                "-q",
                "-o",
                png.to_str().unwrap(),
                "--report",
                report.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut buf).unwrap();
    let coloured = buf
        .chunks_exact(3)
        .filter(|p| p[0] != p[1] || p[1] != p[2])
        .count();
    assert!(coloured > 48 * 48 / 2, "{coloured} coloured pixels");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_energy_balance(&json);
    assert_ne!(
        energy_channel(&json, "emitted", 0),
        energy_channel(&json, "emitted", 2)
    );

    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "[{\"Name\": \"b\",\n \"RGBPoints\": [0, 1, 1]}]").unwrap();
    // Exit 2 for a bad flag, 3 for a bad preset file.
    for (bad, says, code) in [
        (vec!["--band", "1,2,#zz0000"], "six hexadecimal digits", 2),
        (vec!["--band", "1"], "expected 2 numbers", 2),
        (vec!["--band", "3,1"], "lo <= hi", 2),
        (vec!["--sun=0,0,-1,1,1:2"], "R:G:B", 2),
        (vec!["--colormap", "no-such-map"], "Cool to Warm", 2),
        (
            vec!["--colormap", broken.to_str().unwrap()],
            "holds 3 numbers",
            3,
        ),
        (vec!["--colormap", "2:0:0"], "in [0, 1]", 2),
        (vec!["--background", "#12"], "six hexadecimal digits", 2),
        (
            vec!["--clip-box=1,1,1,0,0,0"],
            "the first below the second",
            2,
        ),
        (vec!["--clip-plane=0,0,0,0,0,0"], "the normal not zero", 2),
        (vec!["--clip-plane=0,0,0,1"], "expected 6 numbers", 2),
    ] {
        let output = dir.path().join("never.png");
        let out = meshhaze(
            &[
                &["meshes/dipole.vtk", "-q", "-o", output.to_str().unwrap()][..],
                &bad[..],
            ]
            .concat(),
        );
        assert_eq!(
            out.status.code(),
            Some(code),
            "{bad:?}: {}",
            text(&out.stderr)
        );
        assert!(
            text(&out.stderr).contains(says),
            "{bad:?}: {}",
            text(&out.stderr)
        );
        assert!(!output.exists());
    }
}
