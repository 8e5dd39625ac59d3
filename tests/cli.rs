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
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("no point array 'pressure'")
            && stderr.contains("'E' (point, 3 components)"),
        "{stderr}"
    );

    let out = meshhaze(&["info", "tests/data/does_not_exist.vtk"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("tests/data/does_not_exist.vtk: No such file"),
        "{}",
        text(&out.stderr)
    );

    let out = meshhaze(&["info", "meshes/dipole.vtk", "--log", "--range", "-1,5"]);
    assert_eq!(out.status.code(), Some(1));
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
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("cut.vtk: byte ") && stderr.contains("remain in the file"),
        "{stderr}"
    );

    let out = meshhaze(&["info", "meshes/floor.obj"]);
    assert_eq!(out.status.code(), Some(1));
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
        let energy = &json["energy"];
        let emitted = energy["emitted"].as_f64().unwrap();
        let out_sum = energy["absorbed_medium"].as_f64().unwrap()
            + energy["absorbed_surfaces"].as_f64().unwrap()
            + energy["escaped"].as_f64().unwrap()
            + energy["truncated"].as_f64().unwrap();
        assert!(
            emitted > 0.0 && ((emitted - out_sum) / emitted).abs() < 1e-6,
            "{energy}"
        );
        assert_eq!(json["pass1"]["photons"], 20000);
        assert_eq!(json["scene"]["rays"], 20000);
    }
    assert_eq!(images[0], images[1]);
}

#[test]
fn rendering_needs_an_output_and_renders_a_floor() {
    let out = meshhaze(&["meshes/dipole.vtk"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("no output"),
        "{}",
        text(&out.stderr)
    );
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
    assert!(json["energy"]["absorbed_surfaces"].as_f64().unwrap() > 0.0);
    let out = meshhaze(&[
        "meshes/dipole.vtk",
        "meshes/floor.obj",
        "-o",
        "x.png",
        "--illumination",
        "y.illum",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("does not hold the surfaces"),
        "{}",
        text(&out.stderr)
    );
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
    let run = |extra: &[&str]| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        meshhaze(&args)
    };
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
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("was made for another mesh or medium: sigma:"),
        "{}",
        text(&out.stderr)
    );
    let out = run(&[
        "-o",
        &path("x.exr"),
        "--illumination",
        &illum,
        "--range",
        "0,1",
    ]);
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
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("checksum mismatch"),
        "{}",
        text(&out.stderr)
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
        "--sweep-spp",
        "1,4",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("converge.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("method,rays,optical,bins,spp,seconds,rmse,rel_rmse,max_abs")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2 * 2 + 2, "{csv}");
    assert_eq!(
        rows.iter()
            .filter(|r| r.starts_with("twopass,2000,2x2x2,2x4,"))
            .count(),
        1,
        "{csv}"
    );
    assert_eq!(
        rows.iter().filter(|r| r.starts_with("pathtrace,")).count(),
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
        table.contains("| twopass | 8000 | 4x4x4 | 2x4 |"),
        "{table}"
    );
    // The reference came in two halves, so its noise is known, and every family has a row
    // of the reach table.
    assert!(
        table.contains("subtracted from every error below"),
        "{table}"
    );
    for family in [
        "| twopass, optical 2x2x2, bins 2x4 |",
        "| twopass, optical 4x4x4, bins 2x4 |",
        "| pathtrace |",
    ] {
        assert!(table.contains(family), "{family}: {table}");
    }
}
