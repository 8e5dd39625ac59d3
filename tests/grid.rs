//! The voxel-grid medium: its walk (exactness, rays along grid planes and through grid
//! points), its interpolation error bound, the resampling of a mesh field, the .vti and .vol
//! writers, and renders of grid versions of a mesh field against the mesh.

mod common;

use std::ops::ControlFlow;

use common::{Lattice, Linear};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, Ray, Segment};
use meshhaze::field::grid::{Sampling, VoxelGrid};
use meshhaze::field::resample::resample;
use meshhaze::field::{Outside, Scale, Transfer};
use meshhaze::image::metrics::image_error;
use meshhaze::io::{GridFile, LoadTimes};
use meshhaze::optics::grid_medium::{GridInterpolation, GridMedium};
use meshhaze::optics::medium::Medium;
use meshhaze::renderer::{Field, Renderer, Silent};
use meshhaze::scene::{Scene, SceneSpec};

fn linear() -> Linear {
    Linear {
        a: DVec3::new(1.5, -2.0, 0.25),
        b: 3.0,
        origin: DVec3::ZERO,
    }
}

/// A grid of n^3 points over [0, 1]^3 (plus `offset`) holding `value` at the points.
fn grid_of(n: usize, offset: DVec3, value: impl Fn(DVec3) -> f64) -> VoxelGrid {
    let h = 1.0 / (n - 1) as f64;
    let mut values = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                values.push(value(offset + h * DVec3::new(i as f64, j as f64, k as f64)));
            }
        }
    }
    VoxelGrid::new(
        "v",
        [n; 3],
        offset,
        DVec3::splat(h),
        Sampling::Points,
        values,
    )
    .unwrap()
}

fn wide_transfer() -> Transfer {
    Transfer::new(-100.0, 100.0, Scale::Linear, Outside::Clamp).unwrap()
}

/// The segments of a walk, checked to be contiguous in t (and in value, unless nearest).
fn segments(medium: &GridMedium, ray: Ray) -> Vec<Segment> {
    let continuous = medium.interpolation() == GridInterpolation::Trilinear;
    let mut out: Vec<Segment> = Vec::new();
    medium.walk(ray, 0.0, f64::INFINITY, None, &mut |s| {
        assert!(s.t_out > s.t_in, "empty segment {s:?}");
        if let Some(last) = out.last() {
            assert_eq!(last.t_out, s.t_in, "gap between segments");
            assert!(
                !continuous || (last.v_out - s.v_in).abs() < 1e-12,
                "value jumps: {last:?} {s:?}"
            );
        }
        out.push(*s);
        ControlFlow::Continue(())
    });
    out
}

/// int v ds along the walk (v linear on each segment).
fn integral(segments: &[Segment], ray: &Ray) -> f64 {
    let speed = ray.direction.length();
    segments
        .iter()
        .map(|s| (s.t_out - s.t_in) * speed * 0.5 * (s.v_in + s.v_out))
        .sum()
}

#[test]
fn trilinear_walks_a_linear_field_exactly_also_along_planes_and_through_points() {
    let f = linear();
    let grid = grid_of(5, DVec3::ZERO, |p| f.value(p));
    let medium = GridMedium::new(&grid, GridInterpolation::Trilinear, wide_transfer()).unwrap();
    let rays = [
        // Along x inside the plane y = 0.25 and the plane z = 0.5: on a grid edge line.
        Ray::new(DVec3::new(-1.0, 0.25, 0.5), DVec3::X),
        // Along a face of the box.
        Ray::new(DVec3::new(0.3, -1.0, 0.0), DVec3::Y),
        Ray::new(DVec3::new(1.0, 0.7, -2.0), DVec3::Z),
        // The main diagonal through every grid point on it.
        Ray::new(DVec3::splat(-0.5), DVec3::ONE),
        // Through grid points of a face diagonal, backwards, starting inside.
        Ray::new(DVec3::new(0.75, 0.75, 0.25), DVec3::new(-1.0, -1.0, 0.0)),
        // A generic ray.
        Ray::new(DVec3::new(-0.2, 0.1, 0.3), DVec3::new(1.0, 0.37, 0.21)),
    ];
    for ray in rays {
        let walked = segments(&medium, ray);
        let (t0, t1) = grid
            .bounds()
            .clip_ray(ray.origin, ray.direction)
            .expect("every ray meets the box");
        let t0 = t0.max(0.0);
        let expected = f.integral(&ray, t0, t1);
        let got = integral(&walked, &ray);
        assert!(
            (got - expected).abs() < 1e-12 * (1.0 + expected.abs()),
            "{ray:?}: {got} vs {expected}"
        );
        // A linear field needs one piece per cell.
        assert!(
            walked.len() <= 3 * 4 + 1,
            "{ray:?}: {} pieces",
            walked.len()
        );
    }
}

/// The grid walk does not depend on the length of the ray's direction, as the tet walk
/// does not (tests/walk.rs): scaled by a power of two from 2^-996 to 2^900, the same rays
/// (along grid lines and planes, through grid points, generic) give the same segments at
/// parameters scaled by the inverse and the same optical depth, bit for bit; scaled by a
/// power of ten from 1e-300 to 1e300, the same depth to 1e-12, trilinear and nearest.
#[test]
fn the_grid_walk_does_not_depend_on_the_length_of_the_direction() {
    let f = linear();
    let grid = grid_of(5, DVec3::ZERO, |p| f.value(p));
    let rays = [
        Ray::new(DVec3::new(-1.0, 0.25, 0.5), DVec3::X),
        Ray::new(DVec3::new(0.3, -1.0, 0.0), DVec3::Y),
        Ray::new(DVec3::splat(-0.5), DVec3::ONE),
        Ray::new(DVec3::new(0.75, 0.75, 0.25), DVec3::new(-1.0, -1.0, 0.0)),
        Ray::new(DVec3::new(-0.2, 0.1, 0.3), DVec3::new(1.0, 0.37, 0.21)),
        Ray::new(DVec3::new(0.4, 0.6, 0.5), DVec3::new(-0.3, 0.8, -0.52)),
    ];
    let exact = [-996, -515, -66, 66, 515, 900].map(|e| 2f64.powi(e));
    let rounded = [1e-300, 1e-155, 1e-20, 1e20, 1e160, 1e300];
    for interpolation in [GridInterpolation::Trilinear, GridInterpolation::Nearest] {
        let medium = GridMedium::new(&grid, interpolation, wide_transfer()).unwrap();
        let depth =
            |ray: Ray| medium.optical_depth(1.5, ray, (0.0, f64::INFINITY), None, f64::INFINITY);
        for ray in rays {
            let unit = segments(&medium, ray);
            let unit_depth = depth(ray);
            assert!(unit_depth > 0.0, "{ray:?} misses the grid");
            for scale in exact {
                let scaled = Ray::new(ray.origin, ray.direction * scale);
                let bits = |s: &Segment, scale: f64| {
                    [s.t_in * scale, s.t_out * scale, s.v_in, s.v_out].map(f64::to_bits)
                };
                let walked = segments(&medium, scaled);
                assert_eq!(walked.len(), unit.len(), "{ray:?} scaled by {scale:e}");
                assert!(
                    walked
                        .iter()
                        .zip(&unit)
                        .all(|(s, u)| bits(s, scale) == bits(u, 1.0)),
                    "{ray:?} scaled by {scale:e}: other segments"
                );
                assert_eq!(
                    depth(scaled).to_bits(),
                    unit_depth.to_bits(),
                    "{ray:?} {scale:e}"
                );
            }
            for scale in rounded {
                let scaled = Ray::new(ray.origin, ray.direction * scale);
                let scaled_depth = depth(scaled);
                assert!(
                    (scaled_depth - unit_depth).abs() <= 1e-12 * unit_depth,
                    "{ray:?} scaled by {scale:e}: optical depth {scaled_depth} against {unit_depth}"
                );
            }
        }
    }
}

#[test]
fn the_grid_walk_survives_coordinates_near_a_million_with_millimetre_cells() {
    let f = linear();
    let origin = DVec3::new(1e6, -1e6, 2e6);
    let n = 9;
    let h = 1e-3;
    let mut values = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                values.push(f.value(h * DVec3::new(i as f64, j as f64, k as f64) * 100.0));
            }
        }
    }
    let grid = VoxelGrid::new(
        "v",
        [n; 3],
        origin,
        DVec3::splat(h),
        Sampling::Points,
        values,
    )
    .unwrap();
    let medium = GridMedium::new(&grid, GridInterpolation::Trilinear, wide_transfer()).unwrap();
    // Along a grid line, 4 mm above the first plane: 8 mm of path.
    let ray = Ray::new(origin + DVec3::new(-0.01, 4e-3, 4e-3), DVec3::X);
    let walked = segments(&medium, ray);
    assert_eq!(walked.len(), 8);
    let length: f64 = walked.iter().map(|s| s.t_out - s.t_in).sum();
    // Coordinates of 1e6 carry 1e-10 of rounding; a skipped cell would be 1e-3.
    assert!((length - 8e-3).abs() < 1e-9, "{length}");
}

#[test]
fn nearest_is_constant_per_sample_box_and_exact() {
    // Values i + 10 j + 100 k at the points; a ray along x at y = 0.3 (in sample j = 1's box,
    // [1/8, 3/8]) and z = 0.9 (k = 4's half box [7/8, 1]).
    let grid = grid_of(5, DVec3::ZERO, |p| {
        let idx = (p * 4.0).round();
        idx.x + 10.0 * idx.y + 100.0 * idx.z
    });
    let medium = GridMedium::new(&grid, GridInterpolation::Nearest, wide_transfer()).unwrap();
    let ray = Ray::new(DVec3::new(-1.0, 0.3, 0.9), DVec3::X);
    let walked = segments(&medium, ray);
    let lengths: Vec<f64> = walked.iter().map(|s| s.t_out - s.t_in).collect();
    let values: Vec<f64> = walked.iter().map(|s| s.v_in).collect();
    assert_eq!(values, vec![410.0, 411.0, 412.0, 413.0, 414.0]);
    for (got, want) in lengths.iter().zip([0.125, 0.25, 0.25, 0.25, 0.125]) {
        assert!((got - want).abs() < 1e-12, "{lengths:?}");
    }
    assert!(walked.iter().all(|s| s.v_in == s.v_out));
}

#[test]
fn trilinear_pieces_stay_within_the_stated_error_of_a_nonlinear_field() {
    // v = 20 x y z: trilinear is exact at the points, cubic along a ray.
    let grid = grid_of(3, DVec3::ZERO, |p| 20.0 * p.x * p.y * p.z);
    let transfer = Transfer::new(0.0, 20.0, Scale::Linear, Outside::Clamp).unwrap();
    let medium = GridMedium::new(&grid, GridInterpolation::Trilinear, transfer).unwrap();
    let ray = Ray::new(DVec3::new(-0.1, 0.05, 0.02), DVec3::new(1.0, 0.93, 0.97));
    let walked = segments(&medium, ray);
    // x y z is trilinear, so the grid reproduces it exactly and the walked pieces can be
    // checked against it everywhere.
    for s in &walked {
        for u in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let t = s.t_in + u * (s.t_out - s.t_in);
            let p = ray.at(t);
            let exact = 20.0 * p.x * p.y * p.z;
            let linear = s.v_in + u * (s.v_out - s.v_in);
            // 1e-4 of the window (20), as the module states.
            assert!(
                (linear - exact).abs() <= 1e-4 * 20.0 + 1e-12,
                "at {p}: {linear} vs {exact}"
            );
        }
    }
    assert!(walked.len() > 2, "the cubic is cut into pieces");
}

#[test]
fn resampling_reproduces_a_linear_mesh_field_at_every_point() {
    let f = linear();
    let loaded = Lattice::new(4, 0.25).jitter(0.2, 5).field(|p| f.value(p));
    let index = MeshIndex::build(&loaded.mesh);
    let bounds = loaded.mesh.bounds();
    let grid = resample(
        &loaded.mesh,
        &loaded.field,
        &index,
        bounds,
        [7, 5, 6],
        &|_| {},
    )
    .unwrap();
    assert_eq!(
        grid.missing(),
        0,
        "a box mesh covers every point of its bounds"
    );
    for k in 0..6 {
        for j in 0..5 {
            for i in 0..7 {
                let p = grid.sample_position([i, j, k]);
                let v = grid.values()[grid.sample_index([i, j, k])];
                assert!((v - f.value(p)).abs() < 1e-12, "({i}, {j}, {k}) at {p}");
            }
        }
    }
    // Points in a hole of the mesh have no data.
    let holed = Lattice::new(4, 0.25).hole().field(|p| f.value(p));
    let index = MeshIndex::build(&holed.mesh);
    let grid = resample(
        &holed.mesh,
        &holed.field,
        &index,
        holed.mesh.bounds(),
        [9; 3],
        &|_| {},
    )
    .unwrap();
    assert!(grid.missing() > 0);
}

#[test]
fn vti_and_vol_written_by_meshhaze_read_back_identically() {
    let dir = tempfile::tempdir().unwrap();
    for sampling in [Sampling::Points, Sampling::Cells] {
        let count = match sampling {
            Sampling::Points => 4 * 3 * 5,
            Sampling::Cells => 3 * 2 * 4,
        };
        let values: Vec<f64> = (0..count)
            .map(|i| {
                if i == 7 {
                    f64::NAN
                } else {
                    (i as f64).sin() * 1e3
                }
            })
            .collect();
        let grid = VoxelGrid::new(
            "a name & <more>",
            [4, 3, 5],
            DVec3::new(-1.5, 1e6, 0.25),
            DVec3::new(0.1, 0.2, 1.0 / 3.0),
            sampling,
            values,
        )
        .unwrap();
        let path = dir.path().join("g.vti");
        meshhaze::io::vti::write(&path, &grid).unwrap();
        let back = GridFile::load(&path, &Default::default()).unwrap().grid;
        assert_eq!(back.name, grid.name);
        assert_eq!(back.dims, grid.dims);
        assert_eq!(back.origin, grid.origin);
        assert_eq!(back.spacing, grid.spacing);
        assert_eq!(back.sampling, grid.sampling);
        for (a, b) in back.values().iter().zip(grid.values()) {
            assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
        }
        let transfer = Transfer::new(-500.0, 500.0, Scale::Linear, Outside::Clamp).unwrap();
        let vol = dir.path().join("g.vol");
        meshhaze::io::vol::write(&vol, &grid, &transfer).unwrap();
        let back = meshhaze::io::vol::read(&vol).unwrap();
        let (res, min, max) = (back.resolution, back.min, back.max);
        assert_eq!(res, grid.samples());
        for (r, v) in back.values.iter().zip(grid.values()) {
            let expected = if v.is_nan() {
                0.0
            } else {
                transfer.density(*v)
            };
            assert_eq!(*r, expected as f32);
        }
        // Mitsuba centres sample i in voxel i of the box.
        let first = grid.sample_position([0; 3]);
        let voxel = (max[0] - min[0]) / res[0] as f32;
        assert!((min[0] + 0.5 * voxel - first.x as f32).abs() < 1e-6);
    }
}

/// The two-pass render of `loaded` resampled on a grid of `n` points, trilinear.
fn render_grid_version(
    loaded: &meshhaze::io::FieldMesh,
    index: &MeshIndex,
    scene: &Scene,
    n: [usize; 3],
) -> meshhaze::image::Image {
    let grid = resample(
        &loaded.mesh,
        &loaded.field,
        index,
        loaded.mesh.bounds(),
        n,
        &|_| {},
    )
    .unwrap();
    let file = GridFile {
        path: loaded.path.clone(),
        grid,
        arrays: Vec::new(),
        times: LoadTimes::default(),
    };
    let scene = Scene {
        grid_interpolation: GridInterpolation::Trilinear,
        ..scene.clone()
    };
    let mut renderer = Renderer::new(Field::grid(file), None, scene).unwrap();
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    renderer
        .render(&renderer.default_view(), &Silent)
        .unwrap()
        .image
}

/// A field that is not linear: the grid versions differ from the mesh, less as N grows.
/// Emission-absorption converges to the mesh at second order; with scattering (no photons:
/// pass 2's direct single scattering, no noise) the difference falls toward what the node
/// shadows' interpolation on the mesh itself leaves.
#[test]
fn the_mesh_versus_grid_difference_falls_as_the_grid_grows() {
    let loaded = Lattice::new(8, 1.0 / 8.0)
        .jitter(0.2, 3)
        .field(|p| (1.0 - 2.2 * (p - DVec3::splat(0.5)).length()).max(0.0));
    let index = MeshIndex::build(&loaded.mesh);
    for (sigma, background) in [(0.0, 1.0), (4.0, 0.0)] {
        let spec = SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(sigma),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            rays: Some(0),
            background: Some(meshhaze::colour::GreyOrColour::Grey(background)),
            size: Some([32, 32]),
            ..Default::default()
        };
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let mesh = common::two_pass(&loaded, &scene, None).image;
        let mut errors = Vec::new();
        for n in [5, 9, 17, 33] {
            let image = render_grid_version(&loaded, &index, &scene, [n; 3]);
            errors.push(image_error(&image.pixels, &mesh.pixels, 0.0).rmse);
        }
        eprintln!("sigma {sigma}: RMSE of grids 5, 9, 17, 33 against the mesh: {errors:?}");
        let factor = if sigma == 0.0 { 0.5 } else { 0.9 };
        for pair in errors.windows(2) {
            assert!(pair[1] < factor * pair[0], "sigma {sigma}: {errors:?}");
        }
    }
}

#[test]
fn a_linear_field_on_a_grid_renders_pure_absorption_exactly_like_the_mesh() {
    let f = Linear {
        a: DVec3::new(2.0, -1.0, 0.5),
        b: 0.5,
        origin: DVec3::ZERO,
    };
    let loaded = Lattice::new(6, 1.0 / 6.0)
        .jitter(0.15, 3)
        .field(|p| f.value(p));
    let index = MeshIndex::build(&loaded.mesh);
    let spec = SceneSpec {
        range: Some([0.2, 1.2]),
        sigma: Some(0.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(3.0)),
        background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        size: Some([24, 24]),
        camera_position: Some([0.5, -2.5, 0.6]),
        focal_point: Some([0.5, 0.5, 0.45]),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let mesh = common::two_pass(&loaded, &scene, None).image;
    let image = render_grid_version(&loaded, &index, &scene, [4, 5, 3]);
    let mut seen = 0;
    for (i, (a, b)) in image.pixels.iter().zip(&mesh.pixels).enumerate() {
        assert!((a - b).abs() < 1e-6, "pixel {i}: grid {a} vs mesh {b}");
        seen += usize::from(*b < 0.99);
    }
    assert!(seen > 100, "the box is in view: {seen} attenuated pixels");
}

/// Grids written by VTK 9.7.2 itself (tools/gen_test_grids.py) in every encoding: ascii,
/// inline base64 (header and data in one stream), inline zlib (header encoded on its own),
/// appended raw and base64, zlib with UInt64 headers, big-endian, an extent that does not
/// start at 0, and legacy STRUCTURED_POINTS in ASCII and BINARY.
#[test]
fn grids_written_by_vtk_load_with_every_array_in_every_encoding() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let expected = common::read_json(dir.join("expected.json"));
    let list = |key: &str| -> Vec<f64> {
        expected[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (lin, vec, cid) = (list("lin"), list("vec"), list("cid"));
    for name in [
        "ascii.vti",
        "binary.vti",
        "binary_zlib.vti",
        "appended_raw.vti",
        "appended_base64.vti",
        "appended_zlib_uint64.vti",
        "big_endian.vti",
        "extent_offset.vti",
        "legacy_ascii.vtk",
        "legacy_binary.vtk",
    ] {
        let file = GridFile::load(&dir.join(name), &"lin".parse().unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let grid = &file.grid;
        assert_eq!(grid.dims, [5, 4, 3], "{name}");
        assert_eq!(grid.spacing, DVec3::new(0.5, 0.25, 1.0), "{name}");
        let first = if name == "extent_offset.vti" {
            DVec3::new(0.0, 0.5, 3.0)
        } else {
            DVec3::new(-1.0, 0.5, 2.0)
        };
        assert!(
            (grid.origin - first).length() < 1e-12,
            "{name}: {}",
            grid.origin
        );
        assert_eq!(grid.values(), lin.as_slice(), "{name}: lin");
        let array = |n: &str| {
            file.arrays
                .iter()
                .find(|a| a.name == n)
                .unwrap_or_else(|| panic!("{name}: no array {n}"))
        };
        assert_eq!(array("vec").components, 3, "{name}");
        assert_eq!(array("vec").values, vec, "{name}: vec");
        assert_eq!(array("cid").values, cid, "{name}: cid");
        // The cell array renders too, at the cell centres.
        let cells = GridFile::load(&dir.join(name), &"cid".parse().unwrap()).unwrap();
        assert_eq!(cells.grid.sampling, Sampling::Cells, "{name}");
        assert_eq!(cells.grid.samples(), [4, 3, 2], "{name}");
    }
}

#[test]
fn damaged_grid_files_name_the_place_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let source = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    type Damage = Box<dyn Fn(Vec<u8>) -> Vec<u8>>;
    let cases: Vec<(&str, Damage, &str)> = vec![
        (
            "appended_raw.vti",
            Box::new(|b: Vec<u8>| b[..b.len() - 700].to_vec()),
            "remain",
        ),
        (
            "appended_zlib_uint64.vti",
            Box::new(|mut b: Vec<u8>| {
                // Damage the first compressed block's bytes.
                let at = b.windows(2).position(|w| w == b"_\x08").unwrap() + 100;
                for x in &mut b[at..at + 8] {
                    *x ^= 0x5a;
                }
                b
            }),
            "zlib block",
        ),
        (
            "ascii.vti",
            Box::new(|b: Vec<u8>| {
                String::from_utf8(b)
                    .unwrap()
                    .replacen("WholeExtent=\"0 4", "WholeExtent=\"0 x", 1)
                    .into_bytes()
            }),
            "WholeExtent",
        ),
        (
            "ascii.vti",
            Box::new(|b: Vec<u8>| {
                String::from_utf8(b)
                    .unwrap()
                    .replacen("type=\"Float64\"", "type=\"Float65\"", 1)
                    .into_bytes()
            }),
            "Float65",
        ),
        (
            "ascii.vti",
            Box::new(|b: Vec<u8>| {
                String::from_utf8(b)
                    .unwrap()
                    .replace("Extent=\"0 4 0 3 0 2\"", "Extent=\"0 4e15 0 3e15 0 2e15\"")
                    .into_bytes()
            }),
            "too many points",
        ),
    ];
    for (name, damage, message) in cases {
        let bytes = damage(std::fs::read(source.join(name)).unwrap());
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let error = match GridFile::load(&path, &"lin".parse().unwrap()) {
            Ok(_) => panic!("{name}: damaged file accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            error.contains(message) && error.contains(name) && error.contains("byte"),
            "{name}: {error}"
        );
    }
}

/// NRRD volumes written by pynrrd (tools/gen_test_nrrd.py): attached raw float64, a detached
/// header with big-endian float32 and space directions, gzip, and cell-centred values.
#[test]
fn nrrd_volumes_written_by_pynrrd_load_at_their_places() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let f = |p: DVec3| 1.5 * p.x - 2.0 * p.y + 0.25 * p.z + 3.0;
    for (name, sampling, tolerance) in [
        ("attached.nrrd", Sampling::Points, 0.0),
        ("detached.nhdr", Sampling::Points, 1e-6),
        ("gzip.nrrd", Sampling::Points, 0.0),
        ("cells.nrrd", Sampling::Cells, 0.0),
    ] {
        let grid = GridFile::load(&dir.join(name), &Default::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .grid;
        assert_eq!(grid.sampling, sampling, "{name}");
        assert_eq!(grid.spacing, DVec3::new(0.5, 0.25, 1.0), "{name}");
        let samples = grid.samples();
        let expected = match sampling {
            Sampling::Points => [5, 4, 3],
            Sampling::Cells => [4, 3, 2],
        };
        assert_eq!(samples, expected, "{name}");
        for k in 0..samples[2] {
            for j in 0..samples[1] {
                for i in 0..samples[0] {
                    let p = grid.sample_position([i, j, k]);
                    // attached.nrrd and gzip.nrrd carry no origin: their first point is 0.
                    let shift = if name == "attached.nrrd" || name == "gzip.nrrd" {
                        DVec3::new(-1.0, 0.5, 2.0)
                    } else {
                        DVec3::ZERO
                    };
                    let v = grid.values()[grid.sample_index([i, j, k])];
                    assert!(
                        (v - f(p + shift)).abs() <= tolerance * 10.0,
                        "{name} ({i}, {j}, {k}): {v} vs {}",
                        f(p + shift)
                    );
                }
            }
        }
    }
}
