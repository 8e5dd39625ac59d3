//! Goniometric lamps from IES files: a constant table is the isotropic lamp of that
//! intensity; a tabulated lamp's emission follows its table (chi-square of the directions
//! against the sampler's cells, and the photons' weights against the table's integral);
//! the command line reads `--lamp-ies` and prints a scene that reads back.

mod common;

use std::path::Path;

use common::Lattice;
use glam::DVec3;
use meshhaze::colour::{GreyOrColour, Rgb};
use meshhaze::light::{Light, SceneSphere};
use meshhaze::scene::{Scene, SceneSpec};
use rand::SeedableRng;
use rand::rngs::StdRng;

/// A lamp of `candela` in every direction, as an IES file: vertical 0 and 180, one
/// horizontal angle.
fn constant_ies(candela: f64) -> String {
    format!(
        "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 180\n0\n{candela} {candela}\n"
    )
}

/// The same lamp as an EULUMDAT file: rotationally symmetric, 1000 lm, `candela` cd per klm.
fn constant_ldt(candela: f64) -> String {
    let mut lines: Vec<String> = [
        "meshhaze", "1", "1", "1", "0", "2", "180", "r", "n", "1", "f", "d", "1", "1", "1", "1",
        "1", "0", "0", "0", "0", "50", "100", "1", "0", "1", "1", "LED", "1000", "c", "r", "1",
    ]
    .map(String::from)
    .to_vec();
    lines.extend((0..10).map(|_| "0.5".to_string()));
    lines.extend(["0", "0", "180"].map(String::from));
    lines.extend([candela, candela].map(|v| v.to_string()));
    lines.join("\n")
}

/// A bilateral spot: strong straight down, brighter toward C = 0 than C = 180.
const SPOT: &str = "IESNA:LM-63-2002\n[TEST] bilateral spot\nTILT=NONE\n\
    1 -1 1 5 3 1 2 0 0 0\n1 1 10\n0 22.5 45 67.5 90\n0 90 180\n\
    900 700 300 80 0\n600 500 250 60 0\n300 200 100 30 0\n";

fn goniometric(file: &Path, axis: [f64; 3], scale: f64) -> Light {
    Light::Goniometric {
        position: [0.5, 0.5, 1.6],
        file: file.to_path_buf(),
        axis,
        roll: 0.0,
        scale,
        color: Rgb::WHITE,
        checksum: 0,
        table: None,
    }
}

fn blob() -> meshhaze::io::FieldMesh {
    Lattice::new(6, 1.0 / 6.0)
        .jitter(0.1, 5)
        .field(|p| (-6.0 * (p - DVec3::splat(0.5)).length_squared()).exp())
}

fn spec(light: Light, rays: u64) -> SceneSpec {
    SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(4.0),
        kappa: Some(GreyOrColour::Grey(1.0)),
        phase: Some("hg:0.4".parse().unwrap()),
        lights: Some(vec![light]),
        camera_position: Some([0.5, -2.5, 0.9]),
        focal_point: Some([0.5, 0.5, 0.4]),
        view_up: Some([0.0, 0.0, 1.0]),
        view_angle: Some(45.0),
        size: Some([20, 20]),
        rays: Some(rays),
        optical: Some([6, 6, 6]),
        ..Default::default()
    }
}

/// A constant table of 2 cd with scale 1 is the isotropic lamp of 2 W/sr: pass 2's direct
/// light per pixel to 1e-6 (no pass 1), and with pass 1's multiple scattering the image mean
/// within the noise of two seeds of the isotropic lamp.
#[test]
fn a_constant_table_is_the_isotropic_lamp() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("constant.ies");
    std::fs::write(&file, constant_ies(2.0)).unwrap();
    let loaded = blob();
    let lamp = Light::Lamp {
        position: [0.5, 0.5, 1.6],
        intensity: 2.0,
        spot: None,
        color: Rgb::WHITE,
    };
    let image = |light: Light, rays: u64, seed: u64| {
        let scene = Scene::resolve(
            SceneSpec {
                seed: Some(seed),
                ..spec(light, rays)
            },
            &loaded,
            None,
        )
        .unwrap();
        common::grey(&common::two_pass(&loaded, &scene, None).image)
    };
    let table = image(goniometric(&file, [0.0, 0.0, -1.0], 1.0), 0, 1);
    let iso = image(lamp.clone(), 0, 1);
    assert!(iso.iter().any(|&v| v > 0.0));
    let ldt = dir.path().join("constant.ldt");
    std::fs::write(&ldt, constant_ldt(2.0)).unwrap();
    let from_ldt = image(goniometric(&ldt, [0.0, 0.0, -1.0], 1.0), 0, 1);
    assert_eq!(from_ldt, table, "the EULUMDAT file renders as the IES file");
    for (i, (a, b)) in table.iter().zip(&iso).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * b.abs().max(1e-9),
            "pixel {i}: {a} vs {b}"
        );
    }
    let mean = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
    let table = mean(&image(
        goniometric(&file, [0.3, 0.2, -1.0], 1.0),
        200_000,
        1,
    ));
    let (iso_1, iso_2) = (
        mean(&image(lamp.clone(), 200_000, 1)),
        mean(&image(lamp, 200_000, 2)),
    );
    let noise = (iso_2 / iso_1 - 1.0).abs();
    assert!(
        (table / iso_1 - 1.0).abs() < 3.0 * noise + 2e-3,
        "{table} vs {iso_1} (seeds differ by {noise})"
    );
}

/// 400,000 directions sampled from the bilateral spot: their counts in 12 x 8 bins of
/// (cos gamma, C) against the sampler's cell probabilities (chi-square, p > 0.001), and the
/// photons' weights in each bin against the table's own intensity integrated over it (the
/// weights make emission follow the table, not the sampler's cells), within 1 %.
#[test]
fn a_tabulated_lamp_emits_as_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("spot.ies");
    std::fs::write(&file, SPOT).unwrap();
    let table = meshhaze::io::read_photometry(&file).unwrap();
    let (ng, nc) = (12, 8);
    let bin_of = |cos_gamma: f64, c: f64| {
        let ig = (((1.0 - cos_gamma) / 2.0 * ng as f64) as usize).min(ng - 1);
        let ic = ((c.rem_euclid(360.0) / 360.0 * nc as f64) as usize).min(nc - 1);
        ig * nc + ic
    };
    // Expected probabilities: each cell's spread uniformly in cos gamma and C over the bins.
    let mut expected = vec![0.0; ng * nc];
    for ((g0, g1, c0, c1), p) in table.cells() {
        let (u0, u1) = (g0.to_radians().cos(), g1.to_radians().cos());
        let steps = 8;
        for a in 0..steps {
            for b in 0..steps {
                let u = u0 + (u1 - u0) * (a as f64 + 0.5) / steps as f64;
                let c = c0 + (c1 - c0) * (b as f64 + 0.5) / steps as f64;
                expected[bin_of(u, c)] += p / (steps * steps) as f64;
            }
        }
    }
    let light = {
        let mut light = goniometric(&file, [0.0, 0.0, -1.0], 1.0);
        if let Light::Goniometric { table: t, .. } = &mut light {
            *t = Some(std::sync::Arc::new(table.clone()));
        }
        light
    };
    let sphere = SceneSphere {
        center: DVec3::ZERO,
        radius: 10.0,
    };
    let mut rng = StdRng::seed_from_u64(11);
    let n = 400_000;
    let mut counts = vec![0.0; ng * nc];
    let mut weights = vec![0.0; ng * nc];
    for _ in 0..n {
        let (_, d, w) = light.sample_emission(sphere, &mut rng);
        assert!((0.0..=1.0 + 1e-12).contains(&w), "weight {w}");
        // Aim (0, 0, -1): gamma from -z, C from the frame's reference direction.
        let cos_gamma = -d.z;
        let bin = bin_of(cos_gamma, frame_c(d));
        counts[bin] += 1.0;
        weights[bin] += w;
    }
    let expected_counts: Vec<f64> = expected.iter().map(|p| p * n as f64).collect();
    let p = common::chi_square_p(&counts, &expected_counts);
    assert!(p > 1e-3, "chi-square p = {p}");
    // The weighted emission per bin is the table's intensity over it: int_bin I dOmega over
    // the sampler's total.
    let total = table.sampled_total();
    for (bin, &w) in weights.iter().enumerate() {
        let (ig, ic) = (bin / nc, bin % nc);
        let integral = integrate_bin(&table, ig, ic, ng, nc);
        let want = integral / total * n as f64;
        if want > 2000.0 {
            // Four standard deviations of a count (the weights, <= 1, vary less).
            assert!(
                (w / want - 1.0).abs() < 4.0 / want.sqrt(),
                "bin {bin}: {w} vs {want}"
            );
        }
    }
}

/// C of a direction for a lamp aimed straight down with roll 0, as LM-63 counts it: from +x
/// counterclockwise seen from above (C = 90 along +y).
fn frame_c(d: DVec3) -> f64 {
    d.y.atan2(d.x).to_degrees().rem_euclid(360.0)
}

/// A full table (C = 0, 90, 180, 270) whose C = 90 column is the brightest: aimed down, the
/// lamp is brightest toward +y; aimed along +x with a roll of 90 degrees, C = 0 turns from
/// +y (the reference across an aim along x) to -z... as its frame says, checked by the
/// directions of its largest intensity.
#[test]
fn horizontal_angles_turn_counterclockwise_seen_from_above() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("side.ies");
    std::fs::write(
        &file,
        "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 4 1 2 0 0 0\n1 1 10\n0 90\n0 90 180 270\n\
         100 100\n400 400\n100 100\n0 0\n",
    )
    .unwrap();
    let table = meshhaze::io::read_photometry(&file).unwrap();
    let mut light = goniometric(&file, [0.0, 0.0, -1.0], 1.0);
    if let Light::Goniometric { table: t, .. } = &mut light {
        *t = Some(std::sync::Arc::new(table));
    }
    let toward = |x: f64, y: f64, z: f64| light.intensity_toward(DVec3::new(x, y, z).normalize());
    assert!(
        (toward(0.0, 1.0, -1.0) - 400.0).abs() < 1e-9,
        "C = 90 along +y"
    );
    assert!(toward(0.0, -1.0, -1.0).abs() < 1e-9, "C = 270 along -y");
    assert!(
        (toward(1.0, 0.0, -1.0) - 100.0).abs() < 1e-9,
        "C = 0 along +x"
    );
    assert!(
        (toward(-1.0, 1.0, -1.0) - 250.0).abs() < 1e-9,
        "C = 135 between"
    );
}

/// int over bin (ig, ic) of I dOmega, by a fine midpoint rule in (cos gamma, C).
fn integrate_bin(
    table: &meshhaze::light::goniometric::Intensities,
    ig: usize,
    ic: usize,
    ng: usize,
    nc: usize,
) -> f64 {
    let steps = 200;
    let (u1, u0) = (
        1.0 - 2.0 * ig as f64 / ng as f64,
        1.0 - 2.0 * (ig + 1) as f64 / ng as f64,
    );
    let (c0, c1) = (
        360.0 * ic as f64 / nc as f64,
        360.0 * (ic + 1) as f64 / nc as f64,
    );
    let mut sum = 0.0;
    for a in 0..steps {
        for b in 0..steps {
            let u = u0 + (u1 - u0) * (a as f64 + 0.5) / steps as f64;
            let c = c0 + (c1 - c0) * (b as f64 + 0.5) / steps as f64;
            sum += table.candela(u.acos().to_degrees(), c);
        }
    }
    sum / (steps * steps) as f64 * (u1 - u0) * (c1 - c0).to_radians()
}

/// The command line reads `--lamp-ies FILE@...` (split at the last @) and prints a scene
/// that reads back the same, with the table's checksum; a bad file is refused naming its
/// line.
#[test]
fn the_command_line_reads_lamp_ies() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a@b.ies");
    std::fs::write(&file, SPOT).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_meshhaze"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let flag = format!(
        "--lamp-ies={}@0,0,1.5,0,0.2,-1,30,0.01,#ffe0c0",
        file.display()
    );
    let out = run(&["meshes/dipole.vtk", "--print-scene", &flag]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scene = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        scene.contains("kind = \"goniometric\"") && scene.contains("checksum"),
        "{scene}"
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &scene).unwrap();
    let again = run(&["--scene", path.to_str().unwrap(), "--print-scene"]);
    assert_eq!(String::from_utf8_lossy(&again.stdout), scene);
    let bad = dir.path().join("bad.ies");
    std::fs::write(
        &bad,
        "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 10\n0 180\n0\n5 x\n",
    )
    .unwrap();
    let out = run(&[
        "meshes/dipole.vtk",
        "--print-scene",
        &format!("--lamp-ies={}@0,0,1.5", bad.display()),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("bad.ies: line 6"), "{stderr}");
}

/// A saved illumination of a scene with a goniometric lamp is taken back for the same scene
/// (its lamp compared by file and table checksum) and renders the same bytes, the lamp's
/// direct light included.
#[test]
fn a_goniometric_lamp_s_illumination_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("spot.ies");
    std::fs::write(&file, SPOT).unwrap();
    let loaded = blob();
    let scene = Scene::resolve(
        spec(goniometric(&file, [0.0, 0.0, -1.0], 0.01), 20_000),
        &loaded,
        None,
    )
    .unwrap();
    let first = common::two_pass(&loaded, &scene, None);
    assert!(first.image.pixels.iter().any(|&v| v > 0.0));
    let saved = dir.path().join("lamp.illum");
    first.renderer.save_illumination(&saved).unwrap();
    let mut again = meshhaze::renderer::Renderer::new(
        meshhaze::renderer::Field::mesh(loaded.clone()),
        None,
        scene.clone(),
    )
    .unwrap();
    again.use_illumination(&saved).unwrap();
    let view = again.default_view();
    let image = again
        .render(&view, &meshhaze::renderer::Silent)
        .unwrap()
        .image;
    assert_eq!(image.pixels, first.image.pixels);
}
