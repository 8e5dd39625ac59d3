//! Pass 1 in parts: parts 1 to N of one pass (`--part K/N`), run apart and merged, are the
//! bytes of the whole run's illumination, for any N and any order of the parts; the merge
//! refuses what is not one pass's parts, naming the files.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

use common::Lattice;
use glam::DVec3;
use meshhaze::colour::GreyOrColour;
use meshhaze::io::read_surfaces;
use meshhaze::pass::energize::chunk_count;
use meshhaze::pass::parts::merge;
use meshhaze::pass::share::Part;
use meshhaze::renderer::{Field, Renderer, Silent};
use meshhaze::scene::{Scene, SceneSpec};
use meshhaze::surface::Surfaces;

/// A ball of haze in the unit box over the floor, in colour (a colour map and absorption
/// per channel: three channels, every account of the energy per channel).
fn renderer(rays: u64) -> Renderer {
    let field = Field::mesh(
        Lattice::new(6, 1.0 / 6.0)
            .jitter(0.15, 5)
            .field(|p| (1.0 - 2.2 * (p - DVec3::splat(0.5)).length()).max(0.0)),
    );
    let floor = Arc::new(Surfaces::new(
        read_surfaces(&[Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/floor.obj")]).unwrap(),
    ));
    let spec = SceneSpec {
        sigma: Some(4.0),
        kappa: Some(GreyOrColour::Colour(meshhaze::colour::Rgb([0.5, 1.0, 2.0]))),
        colormap: Some("viridis".into()),
        rays: Some(rays),
        size: Some([12, 10]),
        ..SceneSpec::default()
    };
    let scene = Scene::resolve(spec, &field, Some(floor.bounds())).unwrap();
    Renderer::new(field, Some(floor), scene).unwrap()
}

/// Part `part` of the pass, saved as a part file at `path`.
fn save_part(renderer: &mut Renderer, part: Part, path: &Path) {
    renderer.illuminate_part(part, &Silent).unwrap();
    renderer.save_illumination(path).unwrap();
}

#[test]
fn parts_merged_in_any_order_are_the_whole_runs_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let rays = 61_000;
    // 2,048 photons a chunk: 30 chunks, the last one short.
    assert_eq!(chunk_count(rays), 30);
    let mut renderer = renderer(rays);
    renderer.illuminate(&Silent).unwrap();
    let whole = dir.path().join("whole.mhi");
    renderer.save_illumination(&whole).unwrap();
    let whole_image = renderer
        .render(&renderer.default_view(), &Silent)
        .unwrap()
        .image;
    let whole_bytes = std::fs::read(&whole).unwrap();
    // Part 1 of 1 is the whole pass: its file is the whole illumination.
    let one = dir.path().join("one.mhi");
    save_part(&mut renderer, Part { index: 0, count: 1 }, &one);
    assert!(std::fs::read(&one).unwrap() == whole_bytes);
    for count in [2, 3, 7, 30] {
        let mut paths: Vec<PathBuf> = (0..count)
            .map(|index| {
                let path = dir.path().join(format!("part_{index}_of_{count}.mhi"));
                save_part(&mut renderer, Part { index, count }, &path);
                path
            })
            .collect();
        // Merged backwards and rotated: the order of the files is free.
        paths.reverse();
        paths.rotate_left(count as usize / 2);
        let merged = dir.path().join(format!("merged_{count}.mhi"));
        let sums = merge(&paths, &merged).unwrap().sums;
        assert_eq!(sums.photons, rays, "{count} parts");
        assert!(
            std::fs::read(&merged).unwrap() == whole_bytes,
            "{count} parts merged differ from the whole run's file"
        );
    }
    // A view from the merged file is the whole run's view, bit for bit.
    renderer
        .use_illumination(&dir.path().join("merged_7.mhi"))
        .unwrap();
    let image = renderer
        .render(&renderer.default_view(), &Silent)
        .unwrap()
        .image;
    assert!(image.pixels == whole_image.pixels);
}

#[test]
fn a_part_alone_holds_its_share_of_the_light() {
    let mut renderer = renderer(20_480);
    renderer.illuminate(&Silent).unwrap();
    let emitted = renderer.illumination_run_report().unwrap().energy.emitted;
    let whole = renderer.illumination().unwrap().power.iter().sum::<f64>();
    let mut shares = Vec::new();
    for index in 0..4 {
        renderer
            .illuminate_part(Part { index, count: 4 }, &Silent)
            .unwrap();
        let report = renderer.illumination_run_report().unwrap();
        // 10 chunks in 4 parts: 2, 3, 2, 3.
        let photons = report.pass1.as_ref().unwrap().photons;
        assert_eq!(photons, [4096, 6144, 4096, 6144][index as usize]);
        // The photons carry the whole pass's weight, so the part emits its share.
        let share = report.energy.emitted.0[0] / emitted.0[0];
        assert!((share - photons as f64 / 20_480.0).abs() < 1e-12, "{share}");
        assert!(
            report
                .left_out
                .iter()
                .any(|l| l.contains(&format!("part {} of 4 alone", index + 1))),
            "{:?}",
            report.left_out
        );
        shares.push(renderer.illumination().unwrap().power.iter().sum::<f64>() / whole);
    }
    // What the parts scattered adds up to the whole's.
    let total: f64 = shares.iter().sum();
    assert!((total - 1.0).abs() < 1e-12, "{shares:?}");
}

fn meshhaze(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshhaze"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn the_command_line_runs_parts_and_refuses_what_is_not_one_pass() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let common = [
        "meshes/dipole.vtk",
        "--rays",
        "12288",
        "--size",
        "16x12",
        "-q",
    ];
    let run = |extra: &[&str]| meshhaze(&[&common[..], extra].concat());
    let out = run(&[
        "-o",
        &at("whole.exr"),
        "--save-illumination",
        &at("whole.mhi"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for k in 1..=3 {
        let part = format!("{k}/3");
        let out = run(&[
            "--part",
            &part,
            "--save-illumination",
            &at(&format!("p{k}.mhi")),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(stderr(&out).contains("a part file for `meshhaze merge`"));
    }
    // No image was asked for, so none was written.
    let mut files: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        ["p1.mhi", "p2.mhi", "p3.mhi", "whole.exr", "whole.mhi"]
    );
    let merged = meshhaze(&[
        "merge",
        &at("p3.mhi"),
        &at("p1.mhi"),
        &at("p2.mhi"),
        "-o",
        &at("all.mhi"),
    ]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    assert!(
        stderr(&merged).contains("merged 3 parts: 12288 photons"),
        "{}",
        stderr(&merged)
    );
    assert!(std::fs::read(at("all.mhi")).unwrap() == std::fs::read(at("whole.mhi")).unwrap());
    let out = run(&["-o", &at("merged.exr"), "--illumination", &at("all.mhi")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read(at("merged.exr")).unwrap() == std::fs::read(at("whole.exr")).unwrap());

    // Each refusal names what is wrong (usage errors: exit code 2; a bad file: 3).
    let refused = |args: &[&str], code: i32, expected: &str| {
        let out = meshhaze(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(expected),
            "{args:?}: {}",
            stderr(&out)
        );
    };
    let out_path = at("x.mhi");
    refused(
        &["merge", &at("p1.mhi"), &at("p3.mhi"), "-o", &out_path],
        2,
        "1 of the 3 parts missing: part 2",
    );
    refused(
        &[
            "merge",
            &at("p1.mhi"),
            &at("p2.mhi"),
            &at("p1.mhi"),
            &at("p3.mhi"),
            "-o",
            &out_path,
        ],
        2,
        "part 1 of 3 is given twice",
    );
    refused(
        &["merge", &at("p1.mhi"), &at("whole.mhi"), "-o", &out_path],
        3,
        "a whole illumination, not a part of one",
    );
    // A part of another scene (another seed).
    let out = run(&[
        "--part",
        "2/3",
        "--seed",
        "9",
        "--save-illumination",
        &at("other.mhi"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    refused(
        &[
            "merge",
            &at("p1.mhi"),
            &at("other.mhi"),
            &at("p3.mhi"),
            "-o",
            &out_path,
        ],
        2,
        "p1.mhi: seed: 1 (p1.mhi) vs 9 (other.mhi)",
    );
    // A damaged part.
    let mut bytes = std::fs::read(at("p2.mhi")).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 1;
    std::fs::write(at("damaged.mhi"), &bytes).unwrap();
    refused(
        &[
            "merge",
            &at("p1.mhi"),
            &at("damaged.mhi"),
            &at("p3.mhi"),
            "-o",
            &out_path,
        ],
        3,
        "checksum mismatch",
    );
    assert!(
        !dir.path().join("x.mhi").exists(),
        "nothing written on a refusal"
    );
    // Flags that do not fit a part.
    refused(
        &[&common[..], &["--part", "1/3"]].concat(),
        2,
        "--save-illumination",
    );
    refused(
        &[
            &common[..],
            &["--part", "1/7", "--save-illumination", &out_path],
        ]
        .concat(),
        2,
        "run as 6 chunks, so at most 6 parts",
    );
    refused(
        &[&common[..], &["--part", "4/3"]].concat(),
        2,
        "expected K/N",
    );
    refused(
        &[
            &common[..],
            &[
                "--part",
                "1/2",
                "--illumination",
                &at("all.mhi"),
                "--save-illumination",
                &out_path,
            ],
        ]
        .concat(),
        2,
        "--illumination reads one instead",
    );
}
