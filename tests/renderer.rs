//! The renderer's public entry points: one illumination serves many views exactly as separate
//! runs would render them, a saved illumination is refused for another field, medium or
//! surfaces through the API, and the path tracer needs no illumination.

mod common;

use std::sync::Arc;

use common::Lattice;
use glam::DVec3;
use meshhaze::io::{ArraySpec, LoadOptions, read_surfaces};
use meshhaze::renderer::{Field, Renderer, Silent, View};
use meshhaze::scene::{Scene, SceneSpec};
use meshhaze::surface::Surfaces;
use meshhaze::{Error, ErrorClass};

fn spec() -> SceneSpec {
    SceneSpec {
        sigma: Some(3.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        rays: Some(30_000),
        size: Some([24, 20]),
        ..SceneSpec::default()
    }
}

fn ball_field() -> Field {
    let loaded = Lattice::new(5, 0.2)
        .jitter(0.15, 2)
        .field(|p| (1.0 - 1.8 * (p - DVec3::splat(0.5)).length()).max(0.0));
    Field::mesh(loaded)
}

fn renderer(field: &Field, spec: SceneSpec) -> Renderer {
    let scene = Scene::resolve(spec, field, None).unwrap();
    Renderer::new(field.clone(), None, scene).unwrap()
}

/// A renderer of `field` at `spp` samples per pixel and `size`, with its pass 1 run.
fn illuminated(field: &Field, spp: u32, size: [usize; 2]) -> Renderer {
    let mut renderer = renderer(
        field,
        SceneSpec {
            spp: Some(spp),
            size: Some(size),
            ..spec()
        },
    );
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    renderer
}

fn bits(pixels: &[f32]) -> Vec<u32> {
    pixels.iter().map(|p| p.to_bits()).collect()
}

/// Two views from one illumination equal two separate runs (each its own load, pass 1 and
/// pass 2), bit for bit; the second view differs from the first.
#[test]
fn two_views_from_one_illumination_equal_two_separate_runs() {
    let field = ball_field();
    let mut shared = renderer(&field, spec());
    shared
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    let front = shared.default_view();
    let side = View {
        camera: meshhaze::camera::Camera {
            position: [2.5, 0.3, 0.8],
            ..front.camera
        },
        kappa_render: meshhaze::colour::Rgb::grey(0.25),
        spp: 4,
        ..front.clone()
    };
    let from_shared = [&front, &side].map(|view| shared.render(view, &Silent).unwrap().image);

    let side_spec = SceneSpec {
        camera_position: Some([2.5, 0.3, 0.8]),
        kappa_render: Some(meshhaze::colour::GreyOrColour::Grey(0.25)),
        spp: Some(4),
        ..spec()
    };
    for (spec, shared_image) in [(spec(), &from_shared[0]), (side_spec, &from_shared[1])] {
        // A field loaded anew, as a second run of the binary would.
        let mut alone = renderer(&ball_field(), spec);
        alone
            .illuminate(&Silent)
            .expect("pass 1 runs to its end without a cancel");
        let image = alone.render(&alone.default_view(), &Silent).unwrap().image;
        assert_eq!(bits(&image.pixels), bits(&shared_image.pixels));
    }
    assert_ne!(bits(&from_shared[0].pixels), bits(&from_shared[1].pixels));
    assert!(
        from_shared[0].pixels.iter().any(|&p| p > 0.0),
        "the haze is lit"
    );
}

/// Rendering before any illumination is refused as a usage error, and a view with a bad
/// camera or absorption is refused whatever the state.
#[test]
fn a_render_needs_an_illumination_and_a_valid_view() {
    let field = ball_field();
    let mut renderer = renderer(&field, spec());
    let view = renderer.default_view();
    let error = renderer.render(&view, &Silent).err().unwrap();
    assert_eq!(error.class(), ErrorClass::Usage, "{error}");
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    assert!(renderer.is_illuminated());
    let bad = View {
        kappa_render: meshhaze::colour::Rgb::grey(-1.0),
        ..view.clone()
    };
    assert!(renderer.render(&bad, &Silent).is_err());
    let flat = View {
        camera: meshhaze::camera::Camera {
            width: 0,
            ..view.camera
        },
        ..view
    };
    assert!(renderer.render(&flat, &Silent).is_err());
}

/// A saved illumination renders the same image as the run that saved it, and is refused,
/// saying what differs, for another mesh, another medium and other surfaces.
#[test]
fn a_saved_illumination_is_checked_against_the_scene_through_the_api() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lit.illum");
    let field = ball_field();
    let mut first = renderer(&field, spec());
    first
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    first.save_illumination(&path).unwrap();
    let image = first.render(&first.default_view(), &Silent).unwrap().image;

    let mut again = renderer(&field, spec());
    again.use_illumination(&path).unwrap();
    let read = again.render(&again.default_view(), &Silent).unwrap().image;
    assert_eq!(bits(&read.pixels), bits(&image.pixels));

    let refused = |mut renderer: Renderer, says: &str| {
        let error: Error = renderer.use_illumination(&path).err().unwrap();
        assert!(error.to_string().contains(says), "{error}");
        assert_eq!(error.class(), ErrorClass::Usage);
        assert!(!renderer.is_illuminated());
    };
    let other_mesh = Field::mesh(
        Lattice::new(5, 0.2)
            .jitter(0.15, 3)
            .field(|p| (1.0 - 1.8 * (p - DVec3::splat(0.5)).length()).max(0.0)),
    );
    refused(renderer(&other_mesh, spec()), "mesh, values and transfer");
    refused(
        renderer(
            &field,
            SceneSpec {
                sigma: Some(2.0),
                ..spec()
            },
        ),
        "sigma",
    );
    let surfaces = Arc::new(Surfaces::new(
        read_surfaces(&[std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/floor.obj")])
            .unwrap(),
    ));
    let scene = Scene::resolve(spec(), &field, Some(surfaces.bounds())).unwrap();
    refused(
        Renderer::new(field.clone(), Some(surfaces), scene).unwrap(),
        "surfaces",
    );
    // A file that is not an illumination: bad input.
    std::fs::write(&path, b"not an illumination").unwrap();
    let error = again.use_illumination(&path).err().unwrap();
    assert_eq!(error.class(), ErrorClass::BadInput, "{error}");
}

/// Where nothing scatters no pass 1 runs: the renderer says why, refuses to save, and still
/// renders (pure absorption).
#[test]
fn without_scattering_no_pass_1_runs_and_none_is_saved() {
    let dir = tempfile::tempdir().unwrap();
    let field = ball_field();
    let mut renderer = renderer(
        &field,
        SceneSpec {
            sigma: Some(0.0),
            background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            ..spec()
        },
    );
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    assert!(renderer.pass1_skipped().is_some());
    assert!(renderer.illumination().is_none());
    let error = renderer
        .save_illumination(&dir.path().join("x.illum"))
        .err()
        .unwrap();
    assert!(error.to_string().contains("no pass 1"), "{error}");
    let image = renderer
        .render(&renderer.default_view(), &Silent)
        .unwrap()
        .image;
    assert!(image.pixels.iter().all(|&p| p <= 1.0) && image.pixels.iter().any(|&p| p < 0.9));
}

/// The path tracer is a method of the same renderer: no illumination needed, its own report
/// (no pass 1), and the same image for the same scene rendered twice.
#[test]
fn the_path_tracer_runs_without_an_illumination() {
    let field = ball_field();
    let renderer = renderer(
        &field,
        SceneSpec {
            spp: Some(2),
            ..spec()
        },
    );
    let view = renderer.default_view();
    let a = renderer.path_trace(&view, &Silent).unwrap();
    let b = renderer.path_trace(&view, &Silent).unwrap();
    assert_eq!(bits(&a.image.pixels), bits(&b.image.pixels));
    assert!(a.report.pass1.is_none());
    assert_eq!(a.report.pass2.camera_rays, 24 * 20 * 2);
    assert!(
        a.report
            .left_out
            .iter()
            .any(|l| l.contains("the path tracer needs neither"))
    );
}

/// `Field::load` reads a file and says what it decided; the renderer reports the field.
#[test]
fn a_field_loads_from_a_file_with_its_load_report() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/dipole.vtk");
    let (field, report) =
        Field::load(&path, &ArraySpec::default(), &LoadOptions::default()).unwrap();
    assert_eq!(report.array, "E:magnitude");
    assert!(
        report
            .to_string()
            .contains("rendering 'E:magnitude' (the first point array"),
        "{report}"
    );
    assert!(field.as_mesh().is_some());
    assert_eq!(field.summary().cells, 67_607);
}

/// Cancels after `rows` rows: what the viewer's progress does when a newer view waits.
struct CancelAfter {
    rows: std::sync::atomic::AtomicU64,
    limit: u64,
}

impl meshhaze::renderer::Progress for CancelAfter {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {
        self.rows.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.rows.load(std::sync::atomic::Ordering::SeqCst) >= self.limit
    }
}

#[test]
fn a_cancelled_render_stops_early_and_says_so() {
    let field = ball_field();
    let mut renderer = renderer(&field, spec());
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    let mut view = renderer.default_view();
    view.camera.height = 400;
    // Pass 2, then the path tracer: each told to stop after 3 rows.
    for method in ["pass 2", "path tracer"] {
        let cancel = CancelAfter {
            rows: 0.into(),
            limit: 3,
        };
        let stopped = if method == "pass 2" {
            matches!(renderer.render(&view, &cancel), Err(Error::Stopped(_)))
        } else {
            matches!(renderer.path_trace(&view, &cancel), Err(Error::Stopped(_)))
        };
        assert!(stopped, "{method}: not stopped");
        let rows = cancel.rows.load(std::sync::atomic::Ordering::SeqCst);
        // Rows already begun on other threads finish; no row starts after the stop is seen.
        assert!(
            rows < 3 + 2 * rayon::current_num_threads() as u64,
            "{method}: {rows} of 400 rows"
        );
    }
    // Without a cancel, the same view renders whole.
    assert_eq!(renderer.render(&view, &Silent).unwrap().image.height, 400);
}

/// Pass 1 told to stop after its first chunks of photons stops at the end of the batch under
/// way: an error that says so, the earlier illumination kept, and a whole pass 1 after it.
#[test]
fn a_cancelled_pass_1_stops_after_its_batch_and_keeps_the_earlier_illumination() {
    let field = ball_field();
    let mut renderer = renderer(
        &field,
        SceneSpec {
            rays: Some(2_000_000),
            ..spec()
        },
    );
    let cancel = CancelAfter {
        rows: 0.into(),
        limit: 1,
    };
    assert!(matches!(
        renderer.illuminate(&cancel),
        Err(Error::Stopped(_))
    ));
    assert!(
        !renderer.is_illuminated(),
        "a stopped pass 1 leaves no illumination"
    );
    // 2,000,000 photons are 123 chunks of up to 16,384; a batch is 8 chunks a thread.
    let chunks = cancel.rows.load(std::sync::atomic::Ordering::SeqCst);
    assert!(
        chunks <= 8 * rayon::current_num_threads() as u64 + 1,
        "{chunks} of 123 chunks ran"
    );
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    let first = renderer.render(&renderer.default_view(), &Silent).unwrap();
    assert!(
        matches!(renderer.illuminate(&cancel), Err(Error::Stopped(_))),
        "stopped again"
    );
    assert!(
        renderer.is_illuminated(),
        "the earlier illumination is kept"
    );
    let again = renderer.render(&renderer.default_view(), &Silent).unwrap();
    assert_eq!(first.image.pixels, again.image.pixels);
}

/// Adaptive sampling at one sample per pixel, on an image whose sides are not multiples of
/// the lattice's spacing: every pixel is traced or interpolated and the report counts both;
/// with tol = 0 only equal centres are interpolated, so the image (radiance, haze and
/// see-through) is the full render's bit for bit with a fraction of its rays; with tol = 0.05
/// a pixel that differs from the full render was interpolated, and is within tol of it.
#[test]
fn adaptive_sampling_at_one_sample_interpolates_where_the_lattice_is_smooth() {
    let field = ball_field();
    let (w, h) = (101usize, 77usize);
    let renderer = illuminated(&field, 1, [w, h]);
    let full_view = renderer.default_view();
    let full = renderer.render(&full_view, &Silent).unwrap();
    assert_eq!(full.report.pass2.interpolated_pixels, None);
    let f = &full.image.pixels;
    let mean = f.iter().map(|v| f64::from(*v)).sum::<f64>() / f.len() as f64;
    for tol in [0.0, 0.05] {
        let view = View {
            adaptive: Some(tol),
            ..full_view.clone()
        };
        let adaptive = renderer.render(&view, &Silent).unwrap();
        let pass2 = &adaptive.report.pass2;
        let interpolated = pass2.interpolated_pixels.expect("adaptive stats");
        assert_eq!(pass2.camera_rays + interpolated, (w * h) as u64, "{tol}");
        assert_eq!(pass2.refined_pixels, Some(pass2.camera_rays), "{tol}");
        assert!(
            interpolated > (w * h) as u64 / 4,
            "{tol}: {interpolated} of {} interpolated",
            w * h
        );
        let a = &adaptive.image.pixels;
        if tol == 0.0 {
            assert_eq!(bits(a), bits(f));
            assert_eq!(bits(&adaptive.image.haze), bits(&full.image.haze));
            assert_eq!(
                bits(&adaptive.image.see_through),
                bits(&full.image.see_through)
            );
            continue;
        }
        let (mut differing, mut worst) = (0u64, 0.0f64);
        for i in 0..w * h {
            let (pa, pf) = (&a[3 * i..3 * i + 3], &f[3 * i..3 * i + 3]);
            if pa != pf {
                differing += 1;
                for k in 0..3 {
                    let scale = f64::from(pf[k]).max(0.01 * mean);
                    worst = worst.max((f64::from(pa[k]) - f64::from(pf[k])).abs() / scale);
                }
            }
        }
        assert!(differing <= interpolated, "{differing} > {interpolated}");
        assert!(
            worst < tol,
            "an interpolated pixel is {worst} off the full render"
        );
    }
}

/// Adaptive sampling: the pixels it refines are the full render's bits, the ones it keeps at
/// their centre sample are within its tolerance of the full render, the edges
/// of the haze are refined and the flat background is not, and it counts its rays.
#[test]
fn adaptive_sampling_refines_where_the_image_is_not_smooth() {
    let field = ball_field();
    let spp = 16;
    let renderer = illuminated(&field, spp, [96, 80]);
    let full_view = renderer.default_view();
    let full = renderer.render(&full_view, &Silent).unwrap();
    let tol = 0.05;
    let view = View {
        adaptive: Some(tol),
        ..full_view.clone()
    };
    let adaptive = renderer.render(&view, &Silent).unwrap();
    let (w, h) = (96usize, 80usize);
    let refined = adaptive
        .report
        .pass2
        .refined_pixels
        .expect("adaptive stats");
    assert_eq!(adaptive.report.pass2.interpolated_pixels, None);
    assert_eq!(
        adaptive.report.pass2.camera_rays,
        (w * h) as u64 + refined * u64::from(spp)
    );
    let (a, f) = (&adaptive.image.pixels, &full.image.pixels);
    let mean = f.iter().map(|v| f64::from(*v)).sum::<f64>() / f.len() as f64;
    let (mut same, mut kept, mut worst) = (0, 0, 0.0f64);
    for i in 0..w * h {
        let (pa, pf) = (&a[3 * i..3 * i + 3], &f[3 * i..3 * i + 3]);
        if pa == pf {
            same += 1;
        } else {
            kept += 1;
            for k in 0..3 {
                let scale = f64::from(pf[k]).max(0.01 * mean);
                worst = worst.max((f64::from(pa[k]) - f64::from(pf[k])).abs() / scale);
            }
        }
    }

    assert!(refined > 0 && kept > 0, "refined {refined}, kept {kept}");
    assert!(
        same as u64 >= refined,
        "a refined pixel differs from the full render"
    );
    assert!(
        worst < 4.0 * tol,
        "a kept pixel is {worst} off the full render"
    );
    // The corners see only the background: smooth. The ball's rim is not.
    assert_eq!(&a[..3], &f[..3]);
    let smooth = adaptive.report.pass2.refined_pixels.unwrap() < (w * h) as u64 / 2;
    assert!(smooth, "{refined} of {} pixels refined", w * h);
    // The path tracer refuses it, and a tolerance outside [0, 1].
    for spec in [
        SceneSpec {
            adaptive: Some(0.02),
            method: Some(meshhaze::scene::Method::PathTrace),
            ..spec()
        },
        SceneSpec {
            adaptive: Some(1.5),
            ..spec()
        },
    ] {
        assert!(Scene::resolve(spec, &field, None).is_err());
    }
}
