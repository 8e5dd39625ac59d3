//! Views as users make them, through the binary: the default output name, ParaView camera
//! files (read, and written so they read back), parallel projection, orbits, camera paths,
//! time series (a `.pvd`'s steps and a glob's files), animated PNGs, a saved illumination
//! that supplies its own pass-1 settings, and the default image's framing and exposure.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn meshhaze_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshhaze"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn meshhaze(args: &[&str]) -> Output {
    meshhaze_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{}", text(&out.stderr));
    text(&out.stderr)
}

fn data(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(path)
        .to_string_lossy()
        .into_owned()
}

/// A small, quick render of the sample dipole.
const SMALL: [&str; 9] = [
    "meshes/dipole.vtk",
    "--rays",
    "4000",
    "--size",
    "40x30",
    "-q",
    "--array",
    "E_magnitude",
    "--seed=3",
];

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Without -o, the image is the field's stem with .png in the current folder, and the
/// binary says so; --print-scene alone still only prints.
#[test]
fn without_an_output_the_image_is_named_after_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let field = data("meshes/dipole.vtk");
    let out = meshhaze_in(dir.path(), &[&field, "--rays", "2000", "--size", "16x16"]);
    let said = ok(&out);
    assert!(dir.path().join("dipole.png").is_file());
    assert!(said.contains("wrote dipole.png"), "{said}");
    let out = meshhaze_in(dir.path(), &[&field, "--print-scene", "--rays", "10"]);
    ok(&out);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "nothing more written"
    );
}

/// A ParaView camera file gives the same bytes as the same camera in flags; flags beside
/// it override it; --save-camera writes one that reads back to the same image; a parallel
/// camera is saved and read as parallel.
#[test]
fn camera_files_read_write_and_yield_to_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let camera = [
        "--camera-position",
        "0.5,-4,1.5",
        "--focal-point",
        "0,0.1,0",
        "--view-up",
        "0,0,1",
        "--view-angle",
        "28",
    ];
    ok(&meshhaze(
        &[
            &SMALL[..],
            &camera,
            &["-o", &path("flags.exr"), "--save-camera", &path("c.pvcc")],
        ]
        .concat(),
    ));
    let xml = std::fs::read_to_string(path("c.pvcc")).unwrap();
    assert!(
        xml.contains("<PVCameraConfiguration") && xml.contains("name=\"CameraViewAngle\""),
        "{xml}"
    );
    ok(&meshhaze(
        &[
            &SMALL[..],
            &["--camera", &path("c.pvcc"), "-o", &path("file.exr")],
        ]
        .concat(),
    ));
    assert_eq!(
        read(Path::new(&path("flags.exr"))),
        read(Path::new(&path("file.exr")))
    );
    // A flag beside the file wins: the same as the flags with that one changed.
    ok(&meshhaze(
        &[
            &SMALL[..],
            &[
                "--camera",
                &path("c.pvcc"),
                "--view-angle",
                "40",
                "-o",
                &path("wide.exr"),
            ],
        ]
        .concat(),
    ));
    let mut wide = camera.to_vec();
    wide[7] = "40";
    ok(&meshhaze(
        &[&SMALL[..], &wide, &["-o", &path("wide_flags.exr")]].concat(),
    ));
    assert_eq!(
        read(Path::new(&path("wide.exr"))),
        read(Path::new(&path("wide_flags.exr")))
    );
    assert_ne!(
        read(Path::new(&path("wide.exr"))),
        read(Path::new(&path("file.exr")))
    );
    // The same camera written by PyVista's Camera.to_paraview_pvcc (tools/pvcc_oracle.py):
    // the same image.
    ok(&meshhaze(
        &[
            &SMALL[..],
            &[
                "--camera",
                "tests/data/pyvista_camera.pvcc",
                "-o",
                &path("pyvista.exr"),
            ],
        ]
        .concat(),
    ));
    assert_eq!(
        read(Path::new(&path("flags.exr"))),
        read(Path::new(&path("pyvista.exr")))
    );
    // Parallel projection: a different image, saved and read back as parallel.
    ok(&meshhaze(
        &[
            &SMALL[..],
            &camera,
            &[
                "--parallel-scale",
                "1.2",
                "-o",
                &path("par.exr"),
                "--save-camera",
                &path("p.pvcc"),
            ],
        ]
        .concat(),
    ));
    assert_ne!(
        read(Path::new(&path("par.exr"))),
        read(Path::new(&path("flags.exr")))
    );
    let xml = std::fs::read_to_string(path("p.pvcc")).unwrap();
    assert!(xml.contains("<Property name=\"CameraParallelProjection\" id=\"1.CameraParallelProjection\" number_of_elements=\"1\">\n      <Element index=\"0\" value=\"1\"/>\n      <Domain name=\"bool\""), "{xml}");
    ok(&meshhaze(
        &[
            &SMALL[..],
            &["--camera", &path("p.pvcc"), "-o", &path("par_file.exr")],
        ]
        .concat(),
    ));
    assert_eq!(
        read(Path::new(&path("par.exr"))),
        read(Path::new(&path("par_file.exr")))
    );
    // A broken camera file: refused, naming it and the byte.
    std::fs::write(
        path("bad.pvcc"),
        xml.replace("value=\"1.2\"", "value=\"big\""),
    )
    .unwrap();
    let out = meshhaze(
        &[
            &SMALL[..],
            &["--camera", &path("bad.pvcc"), "-o", &path("x.exr")],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(3));
    assert!(
        text(&out.stderr).contains("bad.pvcc: byte "),
        "{}",
        text(&out.stderr)
    );
}

/// Orbit frames: numbered as ParaView names them, all distinct, the first the single view;
/// one pass 1 for all of them; the report lists every frame.
#[test]
fn an_orbit_renders_distinct_frames_from_one_pass_1() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    ok(&meshhaze(
        &[&SMALL[..], &["-o", &path("single.exr")]].concat(),
    ));
    let said = ok(&meshhaze(
        &[
            &SMALL[..],
            &[
                "--orbit",
                "4",
                "-o",
                &path("orbit.exr"),
                "--report",
                &path("r.json"),
            ],
        ]
        .concat(),
    ));
    assert!(said.contains("wrote 4 frames"), "{said}");
    let frames: Vec<Vec<u8>> = (0..4)
        .map(|i| read(&dir.path().join(format!("orbit.000{i}.exr"))))
        .collect();
    assert_eq!(
        frames[0],
        read(Path::new(&path("single.exr"))),
        "frame 0 is the single view"
    );
    for i in 0..4 {
        for j in i + 1..4 {
            assert_ne!(frames[i], frames[j], "frames {i} and {j}");
        }
    }
    let report: serde_json::Value =
        serde_json::from_slice(&read(Path::new(&path("r.json")))).unwrap();
    let listed = report["frames"].as_array().unwrap();
    assert_eq!(listed.len(), 4);
    assert!(listed[0]["illumination_seconds"].as_f64().unwrap() > 0.0);
    assert!(
        listed[1..].iter().all(|f| f["illumination_seconds"] == 0.0),
        "one pass 1"
    );
    assert!(
        report["timings"]["pass2"].as_f64().unwrap() > 0.0,
        "today's keys stay"
    );
    // Frames counted twice, or a frame rate without an animation: refused.
    for extra in [&["--frames", "3"][..], &["--fps", "10"][..]] {
        let out = meshhaze(&[&SMALL[..], &["--orbit", "4", "-o", &path("x.png")], extra].concat());
        assert_eq!(
            out.status.code(),
            Some(2),
            "{extra:?}: {}",
            text(&out.stderr)
        );
        assert!(!dir.path().join("x.0000.png").exists(), "{extra:?}");
    }
}

/// A camera path through two keys (one a camera file) sampled in 3 frames: the first and
/// last frames are the keys' single views; an animated PNG holds every frame.
#[test]
fn a_camera_path_interpolates_its_keys_and_an_apng_holds_the_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let first = ["--camera-position", "0,-4,1", "--focal-point", "0,0,0"];
    let last = ["--camera-position", "4,0,1", "--focal-point", "0,0,0"];
    ok(&meshhaze(
        &[
            &SMALL[..],
            &first,
            &[
                "-o",
                &path("first.exr"),
                "--save-camera",
                &path("first.pvcc"),
            ],
        ]
        .concat(),
    ));
    ok(&meshhaze(
        &[&SMALL[..], &last, &["-o", &path("last.exr")]].concat(),
    ));
    std::fs::write(
        path("path.toml"),
        "[[key]]\ncamera = \"first.pvcc\"\n\n[[key]]\ncamera_position = [4.0, 0.0, 1.0]\nfocal_point = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    ok(&meshhaze(
        &[
            &SMALL[..],
            &[
                "--camera-path",
                &path("path.toml"),
                "--frames",
                "3",
                "-o",
                &path("f.exr"),
            ],
        ]
        .concat(),
    ));
    assert_eq!(
        read(&dir.path().join("f.0000.exr")),
        read(Path::new(&path("first.exr")))
    );
    assert_eq!(
        read(&dir.path().join("f.0002.exr")),
        read(Path::new(&path("last.exr")))
    );
    assert_ne!(
        read(&dir.path().join("f.0001.exr")),
        read(Path::new(&path("last.exr")))
    );
    ok(&meshhaze(
        &[
            &SMALL[..],
            &[
                "--camera-path",
                &path("path.toml"),
                "--frames",
                "5",
                "--fps",
                "10",
                "-o",
                &path("a.apng"),
            ],
        ]
        .concat(),
    ));
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path("a.apng")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let control = reader.info().animation_control.expect("an animated PNG");
    assert_eq!((control.num_frames, control.num_plays), (5, 0));
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let mut decoded = Vec::new();
    while let Ok(frame) = reader.next_frame(&mut buffer) {
        let fc = reader
            .info()
            .frame_control
            .expect("a frame control per frame");
        assert_eq!((fc.delay_num, fc.delay_den), (1, 10));
        decoded.push(buffer[..frame.buffer_size()].to_vec());
    }
    assert_eq!(decoded.len(), 5);
    assert_ne!(decoded[0], decoded[4]);
    // A path file with an unknown key or no key: refused at its line.
    std::fs::write(path("bad.toml"), "[[key]]\nposition = [1.0, 2.0, 3.0]\n").unwrap();
    let out = meshhaze(
        &[
            &SMALL[..],
            &["--camera-path", &path("bad.toml"), "-o", &path("x.png")],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(3));
    assert!(
        text(&out.stderr).contains("bad.toml: line 2"),
        "{}",
        text(&out.stderr)
    );
}

/// A 3-step `.pvd`: --step all gives 3 frames with one window and one exposure, the mesh
/// and its index shared by the steps; --step 1:2 two; a glob of the same files the same
/// frames.
#[test]
fn a_series_renders_a_frame_per_step_on_one_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let base = ["--array", "lin", "--rays", "3000", "--size", "24x24", "-q"];
    let said = ok(&meshhaze(
        &[
            &["tests/data/vtu_more/series.pvd", "--step", "all"][..],
            &base,
            &["-o", &path("s.exr"), "--report", &path("r.json")],
        ]
        .concat(),
    ));
    assert!(said.contains("series: 3 steps"), "{said}");
    let frames: Vec<Vec<u8>> = (0..3)
        .map(|i| read(&dir.path().join(format!("s.000{i}.exr"))))
        .collect();
    assert_ne!(frames[0], frames[1]);
    assert_ne!(frames[1], frames[2]);
    let report: serde_json::Value =
        serde_json::from_slice(&read(Path::new(&path("r.json")))).unwrap();
    let listed = report["frames"].as_array().unwrap();
    assert_eq!(
        listed
            .iter()
            .map(|f| f["step"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        [0, 1, 2]
    );
    assert_eq!(listed[2]["time"], 1.25);
    assert_eq!(
        listed
            .iter()
            .map(|f| f["mesh_reused"].as_bool().unwrap())
            .collect::<Vec<_>>(),
        [false, true, true]
    );
    assert!(
        listed
            .iter()
            .all(|f| f["illumination_seconds"].as_f64().unwrap() > 0.0),
        "a pass 1 per step"
    );
    // Later steps scale the values by 2 and 3 over one window: brighter, not the same.
    let two = meshhaze(
        &[
            &["tests/data/vtu_more/series.pvd", "--step", "1:2"][..],
            &base,
            &["-o", &path("t.exr"), "--range", "0,1"],
        ]
        .concat(),
    );
    ok(&two);
    assert!(dir.path().join("t.0001.exr").is_file() && !dir.path().join("t.0002.exr").exists());
    let glob = data("tests/data/vtu_more/series_*.vtu");
    ok(&meshhaze(
        &[&["--series", &glob][..], &base, &["-o", &path("g.exr")]].concat(),
    ));
    for (i, frame) in frames.iter().enumerate() {
        assert_eq!(
            &read(&dir.path().join(format!("g.000{i}.exr"))),
            frame,
            "glob frame {i}"
        );
    }
    let out = meshhaze(
        &[
            &["tests/data/vtu_more/series.pvd", "--step", "0:7"][..],
            &base,
            &["-o", &path("x.png")],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("the series has 3 steps"),
        "{}",
        text(&out.stderr)
    );
}

/// A saved illumination supplies its pass-1 settings: a new view needs none of the flags
/// it was made with, and gives the bytes a run with all of them gives; a flag that
/// contradicts the file is refused naming both values; pass-2 flags are free.
#[test]
fn a_saved_illumination_supplies_its_pass_1_settings() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let pass1 = [
        "--rays",
        "6000",
        "--sigma",
        "2.5",
        "--optical",
        "9",
        "--phase",
        "hg:0.4",
    ];
    let view = ["meshes/dipole.vtk", "--array", "E_magnitude", "-q"];
    ok(&meshhaze(
        &[
            &view[..],
            &pass1,
            &[
                "--size",
                "32x24",
                "-o",
                &path("a.exr"),
                "--save-illumination",
                &path("p.illum"),
            ],
        ]
        .concat(),
    ));
    ok(&meshhaze(
        &[
            &view[..],
            &[
                "--size",
                "32x24",
                "--illumination",
                &path("p.illum"),
                "-o",
                &path("b.exr"),
            ],
        ]
        .concat(),
    ));
    assert_eq!(
        read(Path::new(&path("a.exr"))),
        read(Path::new(&path("b.exr")))
    );
    // A new camera, size and look: free.
    ok(&meshhaze(
        &[
            &view[..],
            &[
                "--illumination",
                &path("p.illum"),
                "--camera-position",
                "3,1,1",
                "--size",
                "20x20",
                "--kappa-render",
                "0",
                "--tonemap",
                "clip",
                "-o",
                &path("c.png"),
            ],
        ]
        .concat(),
    ));
    let out = meshhaze(
        &[
            &view[..],
            &[
                "--size",
                "8x8",
                "--illumination",
                &path("p.illum"),
                "--rays",
                "7000",
                "--sigma",
                "2.5",
                "-o",
                &path("x.exr"),
            ],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(2));
    let said = text(&out.stderr);
    assert!(
        said.contains("rays: 6000 (file) vs 7000 (this run)"),
        "{said}"
    );
    assert!(
        !said.contains("sigma"),
        "the same sigma is no contradiction: {said}"
    );
}

/// The decoded RGB bytes of a PNG.
fn png_pixels(path: &Path) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buffer).unwrap();
    buffer[..frame.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// The design's own command with nothing more (at a small size): the haze fills a large
/// share of the frame, hardly anything is clipped, nothing is pure black, the backdrop
/// shows around it.
#[test]
fn the_default_image_frames_and_exposes_the_haze() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    for (name, field, surfaces, min_haze) in [
        ("dipole", "meshes/dipole.vtk", Some("meshes/floor.obj"), 0.2),
        ("alone", "meshes/dipole.vtk", None, 0.2),
    ] {
        let mut args = vec![field];
        args.extend(surfaces);
        let (image, report) = (path(&format!("{name}.png")), path(&format!("{name}.json")));
        args.extend([
            "--rays", "40000", "--size", "96x96", "-q", "-o", &image, "--report", &report,
        ]);
        ok(&meshhaze(&args));
        let json: serde_json::Value = serde_json::from_slice(&read(Path::new(&report))).unwrap();
        let display = &json["display"];
        let share = |key: &str| display[key].as_f64().unwrap();
        assert!(
            share("haze") >= min_haze,
            "{name}: the haze covers only {}",
            share("haze")
        );
        assert!(
            share("clipped") <= 0.01,
            "{name}: {} of the pixels clipped",
            share("clipped")
        );
        assert!(
            share("background") >= 0.05,
            "{name}: no backdrop around the haze: {display}"
        );
        assert_eq!(display["curve"], "aces");
        let pixels = png_pixels(Path::new(&image));
        assert!(!pixels.contains(&[0, 0, 0]), "{name}: pure black pixels");
    }
}

/// Fields that fill their meshes (tools/make_realistic_fields.py: a bracket's von Mises
/// stress on quadratic tets, a combustor's pressure), never seen before: the first look shows
/// where they are high (red of Cool to Warm) and where low (blue), not a uniform fog.
#[test]
fn the_first_look_shows_where_a_field_is_high_and_low() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["bracket_von_mises", "combustor_pressure"] {
        let image = dir.path().join(format!("{name}.png"));
        let field = format!("tests/data/{name}.vtu");
        let image_path = image.to_string_lossy().into_owned();
        ok(&meshhaze(&[
            &field,
            "--rays",
            "40000",
            "--size",
            "96x96",
            "-q",
            "-o",
            &image_path,
        ]));
        let pixels = png_pixels(&image);
        let share = |f: &dyn Fn(&[u8; 3]) -> bool| {
            pixels.iter().filter(|p| f(p)).count() as f64 / pixels.len() as f64
        };
        let warm = share(&|p| i32::from(p[0]) > i32::from(p[2]) + 40);
        let cool = share(&|p| i32::from(p[2]) > i32::from(p[0]) + 40);
        assert!(
            warm >= 0.02 && cool >= 0.001,
            "{name}: {warm} warm, {cool} cool"
        );
        assert_eq!(share(&|p| *p == [0, 0, 0]), 0.0, "{name}: black pixels");
    }
}
