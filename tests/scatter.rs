//! Scattered samples: the 3D Delaunay tetrahedralisation (empty spheres, agreement with
//! Qhull, the hull, degenerate sets, huge coordinates), layers and slabs (exact for linear
//! fields, conforming), and the readers and writers around them.

mod common;

use common::Linear;
use glam::DVec3;
use meshhaze::geometry::{insphere, orient3d};
use meshhaze::io::{ArraySpec, FieldFile, FieldMesh, read_mesh_data};
use meshhaze::mesh::{FaceRef, TetMesh};
use meshhaze::scatter::delaunay::{DelaunayError, tetrahedralize};
use meshhaze::scatter::{self, Arrangement, Interpolation, ScatterOptions};
use meshhaze::scene::{Scene, SceneSpec};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn random_points(n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect()
}

fn volume(points: &[DVec3], tet: [u32; 4]) -> f64 {
    let [a, b, c, d] = tet.map(|i| points[i as usize]);
    orient3d(a, b, c, d) / 6.0
}

/// A valid mesh ([`check_conforming`]) with no flat tet whose closed boundary has every
/// point on its inner side (so the tets fill the convex hull), and that is locally Delaunay
/// across every face: the far vertex of each neighbour is not strictly inside the
/// circumsphere (for a triangulation of a convex hull, that is the Delaunay property).
/// Returns the mesh.
fn check_triangulation(points: &[DVec3], tets: &[[u32; 4]], distinct: usize) -> TetMesh {
    let mesh = check_conforming(points, tets, distinct);
    // Every point on the inner side of every boundary face (all points for small sets, a
    // stride through them for large ones).
    let stride = (points.len() / 5000).max(1);
    for &face in mesh.boundary_faces() {
        let [a, b, c] = mesh.face_nodes(face).map(|n| points[n as usize]);
        for p in points.iter().step_by(stride) {
            // The face's nodes run counter-clockwise seen from outside: inside is negative.
            assert!(
                orient3d(a, b, c, *p) <= 0.0,
                "{p} is outside the boundary face {face:?}"
            );
        }
    }
    assert_eq!(mesh.stats().inverted_fixed, 0);
    assert_eq!(mesh.stats().degenerate, 0);
    for t in 0..mesh.tet_count() as u32 {
        let [a, b, c, d] = mesh.tet_points(t);
        for face in 0..4u8 {
            if let Some(n) = mesh.neighbour(FaceRef { tet: t, face }) {
                let far = mesh.nodes()[mesh.tet(n.tet)[n.face as usize] as usize];
                assert!(
                    insphere(a, b, c, d, far) <= 0.0,
                    "tet {t}: the far vertex across face {face} is inside its circumsphere"
                );
            }
        }
    }
    mesh
}

#[test]
fn insphere_is_positive_inside_the_circumsphere_of_a_positive_tet() {
    let [a, b, c, d] = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    assert!(orient3d(a, b, c, d) > 0.0);
    assert!(insphere(a, b, c, d, DVec3::splat(0.25)) > 0.0);
    assert!(insphere(a, b, c, d, DVec3::splat(2.0)) < 0.0);
    assert_eq!(
        insphere(a, b, c, d, DVec3::ONE),
        0.0,
        "(1,1,1) is on the sphere"
    );
}

/// The empty-sphere property checked against every point, on many small random sets of
/// different shapes.
#[test]
fn every_circumsphere_is_empty_exhaustively_on_small_sets() {
    let mut rng = StdRng::seed_from_u64(11);
    for set in 0..60 {
        let n = 5 + set * 2;
        let stretch = DVec3::new(1.0, 1.0 + (set % 5) as f64 * 3.0, 0.01 + (set % 3) as f64);
        let points: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * stretch)
            .collect();
        let dt = tetrahedralize(&points).unwrap();
        check_triangulation(&points, &dt.tets, n);
        for &tet in &dt.tets {
            let [a, b, c, d] = tet.map(|i| points[i as usize]);
            for (i, &p) in points.iter().enumerate() {
                assert!(
                    insphere(a, b, c, d, p) <= 0.0,
                    "set {set}: point {i} inside the circumsphere of {tet:?}"
                );
            }
        }
    }
}

/// 100,000 random points: locally Delaunay across all ~1.3M faces, plus 200,000 random
/// (tet, point) pairs checked for the global empty-sphere property.
#[test]
fn a_large_random_set_is_delaunay() {
    let points = random_points(100_000, 5);
    let dt = tetrahedralize(&points).unwrap();
    let mesh = check_triangulation(&points, &dt.tets, points.len());
    let hull: f64 = dt.tets.iter().map(|&t| volume(&points, t)).sum();
    assert!(
        (hull - 1.0).abs() < 0.01,
        "hull of 100k points in a unit cube: {hull}"
    );
    let mut rng = StdRng::seed_from_u64(6);
    for _ in 0..200_000 {
        let t = rng.random_range(0..mesh.tet_count() as u32);
        let p = points[rng.random_range(0..points.len())];
        let [a, b, c, d] = mesh.tet_points(t);
        assert!(insphere(a, b, c, d, p) <= 0.0);
    }
}

fn oracle(name: &str) -> serde_json::Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/delaunay")
        .join(format!("{name}.json"));
    common::read_json(path)
}

/// Point sets in general position have one Delaunay tetrahedralisation: meshhaze's must be
/// Qhull's (scipy, tools/gen_test_delaunay.py) tet for tet, and its hull Qhull's hull.
#[test]
fn the_tets_are_those_of_qhull() {
    for name in ["uniform_400", "clusters_600", "flat_500", "uniform_5000"] {
        let record = oracle(name);
        let points = common::json_points(&record["points"]);
        let dt = tetrahedralize(&points).unwrap();
        check_triangulation(&points, &dt.tets, points.len());
        assert_eq!(
            dt.tets.len() as u64,
            record["tet_count"].as_u64().unwrap(),
            "{name}: tet count"
        );
        assert_eq!(
            dt.hull_faces as u64,
            record["hull_faces"].as_u64().unwrap(),
            "{name}: hull faces"
        );
        let hull: f64 = dt.tets.iter().map(|&t| volume(&points, t)).sum();
        let expected = record["hull_volume"].as_f64().unwrap();
        assert!(
            (hull - expected).abs() <= 1e-9 * expected,
            "{name}: the tets fill {hull}, the hull is {expected}"
        );
        if record.get("tets").is_some() {
            let mut theirs: Vec<[u32; 4]> = common::json_tets(&record["tets"])
                .into_iter()
                .map(|t| t.map(|i| i as u32))
                .collect();
            theirs.sort_unstable();
            let mut ours: Vec<[u32; 4]> = dt
                .tets
                .iter()
                .map(|t| {
                    let mut s = *t;
                    s.sort_unstable();
                    s
                })
                .collect();
            ours.sort_unstable();
            assert_eq!(ours, theirs, "{name}: the tets differ from Qhull's");
        }
    }
}

/// A lattice is full of cospherical and coplanar ties: the result must still be a valid
/// Delaunay mesh of the box with every point, also shifted to 1e6 with mm spacing.
#[test]
fn lattices_full_of_ties_give_valid_delaunay_meshes() {
    for (n, origin, h) in [
        (2usize, DVec3::ZERO, 1.0),
        (6, DVec3::ZERO, 1.0),
        (10, DVec3::ZERO, 0.1),
        (8, DVec3::splat(1e6), 1e-3),
    ] {
        let points: Vec<DVec3> = (0..n * n * n)
            .map(|i| {
                origin + h * DVec3::new((i % n) as f64, (i / n % n) as f64, (i / n / n) as f64)
            })
            .collect();
        let dt = tetrahedralize(&points).unwrap();
        check_triangulation(&points, &dt.tets, points.len());
        // The box as the f64 points span it (1e6 + 7e-3 is not exact).
        let side = points[n - 1].x - points[0].x;
        let filled: f64 = dt.tets.iter().map(|&t| volume(&points, t)).sum();
        assert!(
            (filled - side.powi(3)).abs() < 1e-9 * side.powi(3),
            "{n}^3 lattice at {origin}: {filled} vs {}",
            side.powi(3)
        );
    }
}

/// All points on one sphere (integer points with x^2 + y^2 + z^2 = 25, every five of them
/// cospherical), with and without the centre.
#[test]
fn cospherical_points_give_a_valid_mesh() {
    let mut points = Vec::new();
    for x in -5i32..=5 {
        for y in -5i32..=5 {
            for z in -5i32..=5 {
                if x * x + y * y + z * z == 25 {
                    points.push(DVec3::new(x.into(), y.into(), z.into()));
                }
            }
        }
    }
    assert!(points.len() > 20);
    let dt = tetrahedralize(&points).unwrap();
    check_triangulation(&points, &dt.tets, points.len());
    points.push(DVec3::ZERO);
    let dt = tetrahedralize(&points).unwrap();
    check_triangulation(&points, &dt.tets, points.len());
}

#[test]
fn degenerate_sets_give_a_clear_error_or_a_mesh() {
    let err = |points: &[DVec3]| tetrahedralize(points).unwrap_err();
    assert_eq!(err(&[]), DelaunayError::TooFewPoints(0));
    assert_eq!(err(&[DVec3::ONE; 7]), DelaunayError::TooFewPoints(1));
    assert_eq!(
        err(&[DVec3::ZERO, DVec3::X, DVec3::Y]),
        DelaunayError::TooFewPoints(3)
    );
    let line: Vec<DVec3> = (0..10).map(|i| DVec3::splat(f64::from(i))).collect();
    assert_eq!(err(&line), DelaunayError::Collinear(10));
    let plane: Vec<DVec3> = random_points(50, 1)
        .into_iter()
        .map(|p| DVec3::new(p.x, p.y, p.x))
        .collect();
    assert_eq!(err(&plane), DelaunayError::Coplanar(50));
    assert!(matches!(
        err(&[
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(0.0, 0.0, f64::NAN)
        ]),
        DelaunayError::NonFinite { index: 3, .. }
    ));
    let four = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    assert_eq!(tetrahedralize(&four).unwrap().tets.len(), 1);
    // Duplicates are merged and counted; the mesh is that of the distinct points.
    let mut doubled = random_points(200, 2);
    doubled.extend_from_slice(&doubled.clone()[..50]);
    let dt = tetrahedralize(&doubled).unwrap();
    assert_eq!(dt.duplicates, 50);
    for i in 0..50 {
        // One of each equal pair stands for both.
        let (a, b) = (dt.representative[i], dt.representative[200 + i]);
        assert_eq!(a, b);
        assert!(a as usize == i || a as usize == 200 + i);
    }
    check_triangulation(&doubled, &dt.tets, 200);
}

#[test]
fn duplicate_samples_are_merged_with_the_mean_value() {
    let mut points = random_points(100, 3);
    let mut values: Vec<f64> = (0..100).map(f64::from).collect();
    points.push(points[7]);
    values.push(100.0);
    let field = scatter::build(&points, &values, &ScatterOptions::default()).unwrap();
    assert_eq!(field.report.duplicates, 1);
    assert_eq!(field.nodes.len(), 100);
    let at = field.nodes.iter().position(|&p| p == points[7]).unwrap();
    assert_eq!(field.values[at], 0.5 * (7.0 + 100.0));
}

/// Samples on 4 layers (each with its own plan positions, all sharing the corners) with a
/// linear field: both interpolations reproduce it exactly at every node, the prisms are
/// conforming (a valid closed mesh of the box) and fill the box.
fn layered_samples(seed: u64) -> (Vec<DVec3>, Linear) {
    let linear = Linear {
        a: DVec3::new(2.0, -1.0, 0.5),
        b: 0.5,
        origin: DVec3::ZERO,
    };
    let mut rng = StdRng::seed_from_u64(seed);
    let mut points = Vec::new();
    for z in [0.0, 0.3, 0.55, 0.9] {
        for corner in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
            points.push(DVec3::new(corner[0], corner[1], z));
        }
        for _ in 0..40 {
            points.push(DVec3::new(rng.random(), rng.random(), z));
        }
    }
    (points, linear)
}

#[test]
fn layers_reproduce_a_linear_field_and_are_conforming() {
    let (points, linear) = layered_samples(4);
    let values: Vec<f64> = points.iter().map(|&p| linear.value(p)).collect();
    for interpolation in [Interpolation::Natural, Interpolation::Barycentric] {
        let options = ScatterOptions {
            interpolation,
            ..ScatterOptions::default()
        };
        let field = scatter::build(&points, &values, &options).unwrap();
        assert_eq!(field.report.arrangement, Arrangement::Layers);
        assert_eq!(field.report.layers, 4);
        for (p, v) in field.nodes.iter().zip(&field.values) {
            assert!(
                (v - linear.value(*p)).abs() < 1e-12,
                "{interpolation:?} at {p}: {v} vs {}",
                linear.value(*p)
            );
        }
        let distinct = field.nodes.len();
        let mesh = check_conforming(&field.nodes, &field.tets, distinct);
        assert!((field.report.hull_volume - 0.9).abs() < 1e-12);
        assert_eq!(mesh.tet_count(), field.tets.len());
    }
}

/// Positive tets, faces shared in pairs, every distinct point a vertex and a closed
/// boundary: a valid mesh, nothing asked of its shape.
fn check_conforming(points: &[DVec3], tets: &[[u32; 4]], distinct: usize) -> TetMesh {
    for &tet in tets {
        assert!(volume(points, tet) > 0.0);
    }
    let mesh = TetMesh::new(points.to_vec(), tets.to_vec()).unwrap();
    mesh.validate().unwrap();
    assert_eq!(mesh.stats().non_manifold_faces, 0);
    let mut used: Vec<u32> = tets.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    assert_eq!(used.len(), distinct);
    // A closed boundary: every boundary edge is shared by exactly two boundary faces.
    let mut edges: Vec<(u32, u32)> = mesh
        .boundary_faces()
        .iter()
        .flat_map(|&f| {
            let v = mesh.face_nodes(f);
            [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])].map(|(a, b)| (a.min(b), a.max(b)))
        })
        .collect();
    edges.sort_unstable();
    for run in edges.chunk_by(|a, b| a == b) {
        assert_eq!(
            run.len(),
            2,
            "boundary edge {:?} is in {} boundary faces",
            run[0],
            run.len()
        );
    }
    mesh
}

/// Layers with hulls of their own (the middle one smaller, one z written as -0.0 and 0.0
/// in turn): the prisms over common vertices outside a layer's hull are left out and the
/// rest still reproduces the linear field and is conforming.
#[test]
fn layers_with_different_hulls_leave_out_the_prisms_outside() {
    let linear = Linear {
        a: DVec3::new(1.0, 2.0, -1.0),
        b: 0.0,
        origin: DVec3::ZERO,
    };
    let mut rng = StdRng::seed_from_u64(21);
    let mut points = Vec::new();
    for (k, z) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let (lo, hi) = if k == 1 { (0.2, 0.8) } else { (0.0, 1.0) };
        for corner in [[lo, lo], [hi, lo], [lo, hi], [hi, hi]] {
            points.push(DVec3::new(corner[0], corner[1], z));
        }
        for i in 0..60 {
            let sign = if k == 0 && i % 2 == 1 { -1.0 } else { 1.0 };
            points.push(DVec3::new(
                lo + (hi - lo) * rng.random::<f64>(),
                lo + (hi - lo) * rng.random::<f64>(),
                sign * z,
            ));
        }
    }
    let values: Vec<f64> = points.iter().map(|&p| linear.value(p)).collect();
    let options = ScatterOptions {
        arrangement: Arrangement::Layers,
        ..ScatterOptions::default()
    };
    let field = scatter::build(&points, &values, &options).unwrap();
    assert_eq!(field.report.layers, 3, "-0.0 and 0.0 are one level");
    assert!(
        field.report.undefined_layer_nodes > 50,
        "{:?}",
        field.report
    );
    for (p, v) in field.nodes.iter().zip(&field.values) {
        assert!((v - linear.value(*p)).abs() < 1e-12, "{p}: {v}");
        // No node used by a tet lies outside the middle layer's square on the middle layer.
        if p.z == 0.5 {
            assert!(
                (0.2..=0.8).contains(&p.x) && (0.2..=0.8).contains(&p.y),
                "{p}"
            );
        }
    }
    check_conforming(&field.nodes, &field.tets, field.nodes.len());
    // The stack is at most the middle square's prism column, and more than half of it.
    assert!(field.report.hull_volume <= 0.36 + 1e-12 && field.report.hull_volume > 0.18);
    // Auto does not take layers whose hulls differ this much: most of the bottom and top
    // layers' nodes would be undefined on a common triangulation with the 2-3 square.
    let shifted: Vec<DVec3> = points
        .iter()
        .map(|&p| {
            if p.z == 0.5 {
                p + DVec3::new(2.0, 2.0, 0.0)
            } else {
                p
            }
        })
        .collect();
    let auto = scatter::build(&shifted, &values, &ScatterOptions::default()).unwrap();
    assert_eq!(
        auto.report.arrangement,
        Arrangement::Volume,
        "{}",
        auto.report.reason
    );
    assert!(
        auto.report.reason.contains("outside their layer's hull"),
        "{}",
        auto.report.reason
    );
}

/// Points on a slanted line (not exactly collinear in f64) are refused as a line, not
/// turned into a sliver slab or a mesh of flat tets.
#[test]
fn nearly_collinear_samples_are_refused_as_a_line() {
    let points: Vec<DVec3> = (0..50)
        .map(|i| f64::from(i) * DVec3::new(0.1, 0.3, 0.7))
        .collect();
    let values = vec![1.0; points.len()];
    for arrangement in [Arrangement::Auto, Arrangement::Volume] {
        let options = ScatterOptions {
            arrangement,
            ..ScatterOptions::default()
        };
        match scatter::build(&points, &values, &options) {
            Ok(field) => panic!("{arrangement:?}: {} tets from a line", field.tets.len()),
            Err(e) => assert!(e.to_string().contains("on one line"), "{e}"),
        }
    }
}

/// Layered samples of a linear field render pure absorption exactly: the walk through the
/// prisms' tets loses nothing and the field is linear in each.
#[test]
fn layered_samples_render_pure_absorption_exactly() {
    let (points, linear) = layered_samples(9);
    let values: Vec<f64> = points.iter().map(|&p| linear.value(p)).collect();
    let field = scatter::build(&points, &values, &ScatterOptions::default()).unwrap();
    let loaded = common::field_on(TetMesh::new(field.nodes, field.tets).unwrap(), |p| {
        linear.value(p)
    });
    let kappa = 3.0;
    let size = 32;
    let spec = SceneSpec {
        range: Some([0.2, 1.2]),
        sigma: Some(0.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
        background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        size: Some([size, size]),
        camera_position: Some([0.5, -2.5, 0.6]),
        focal_point: Some([0.5, 0.5, 0.45]),
        view_angle: Some(40.0),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let image = common::two_pass(&loaded, &scene, None).image;
    let bounds = loaded.mesh.bounds();
    let mut attenuated = 0;
    for y in 0..size {
        for x in 0..size {
            let expected = match common::pure_absorption(&linear, &scene, &bounds, kappa, (x, y)) {
                Some(transmittance) => {
                    attenuated += 1;
                    transmittance
                }
                None => 1.0,
            };
            let got = f64::from(image.pixel(x, y)[0]);
            assert!(
                (got - expected).abs() < 1e-4,
                "pixel ({x}, {y}): {got} vs {expected}"
            );
        }
    }
    assert!(attenuated > 200, "the box is in view: {attenuated} pixels");
}

/// Points on one tilted plane become a slab: its volume is area x thickness and its
/// values those of the samples through the thickness.
#[test]
fn samples_on_a_plane_become_a_slab() {
    let points: Vec<DVec3> = random_points(300, 8)
        .into_iter()
        .map(|p| DVec3::new(p.x, p.y, 0.5 * p.x + 0.25 * p.y))
        .chain(
            [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
                .map(|[x, y]| DVec3::new(x, y, 0.5 * x + 0.25 * y)),
        )
        .collect();
    let values: Vec<f64> = points.iter().map(|p| p.x).collect();
    let options = ScatterOptions {
        slab_thickness: Some(0.02),
        ..ScatterOptions::default()
    };
    let field = scatter::build(&points, &values, &options).unwrap();
    assert_eq!(field.report.arrangement, Arrangement::Slab);
    // The plane's unit square has area |(1, 0, 0.5) x (0, 1, 0.25)| = sqrt(1 + 0.25 + 0.0625).
    let area = (1.0f64 + 0.25 + 0.0625).sqrt();
    assert!((field.report.hull_volume - 0.02 * area).abs() < 1e-12 * area);
    for (p, v) in field.nodes.iter().zip(&field.values) {
        // Offsets along the normal change x by at most half the thickness.
        assert!((p.x - v).abs() <= 0.011, "{p}: {v}");
    }
    check_conforming(&field.nodes, &field.tets, field.nodes.len());
    // Forcing 3D Delaunay on a plane names the problem.
    let volume = ScatterOptions {
        arrangement: Arrangement::Volume,
        ..ScatterOptions::default()
    };
    match scatter::build(&points, &values, &volume) {
        Ok(field) => panic!("a 3D mesh of {} tets from plane samples", field.tets.len()),
        Err(e) => assert!(e.to_string().contains("lie in one plane"), "{e}"),
    }
}

/// Tables, POLYDATA and a `.node` file alone load as samples and render; the tetrahedralised
/// mesh written as .vtu reads back to the same nodes, tets and values.
#[test]
fn sample_files_load_and_the_written_mesh_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let points = random_points(500, 12);
    let value = |p: DVec3| p.x + 10.0 * p.z;
    let mut csv = String::from("x,y,z,T\n");
    let mut vtk = format!(
        "# vtk DataFile Version 3.0\nsamples\nASCII\nDATASET POLYDATA\nPOINTS {} double\n",
        points.len()
    );
    let mut node = format!("{} 3 1 0\n", points.len());
    for (i, p) in points.iter().enumerate() {
        csv.push_str(&format!("{:?},{:?},{:?},{:?}\n", p.x, p.y, p.z, value(*p)));
        vtk.push_str(&format!("{:?} {:?} {:?}\n", p.x, p.y, p.z));
        node.push_str(&format!(
            "{i} {:?} {:?} {:?} {:?}\n",
            p.x,
            p.y,
            p.z,
            value(*p)
        ));
    }
    vtk.push_str(&format!("VERTICES {} {}\n", points.len(), 2 * points.len()));
    for i in 0..points.len() {
        vtk.push_str(&format!("1 {i}\n"));
    }
    vtk.push_str(&format!(
        "POINT_DATA {}\nSCALARS T double 1\nLOOKUP_TABLE default\n",
        points.len()
    ));
    for p in &points {
        vtk.push_str(&format!("{:?}\n", value(*p)));
    }
    let files = [("s.csv", csv), ("s.vtk", vtk), ("s.node", node)];
    let mut tet_counts = Vec::new();
    for (name, text) in &files {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let loaded = match FieldFile::load(&path, &ArraySpec::default(), &Default::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
        {
            FieldFile::Mesh(m) => m,
            FieldFile::Grid(_) => panic!("{name}: samples are not a grid"),
        };
        let report = loaded.scatter.as_ref().expect("built from samples");
        assert_eq!(report.arrangement, Arrangement::Volume, "{name}");
        assert_eq!(report.samples, 500);
        for (p, &v) in loaded.mesh.nodes().iter().zip(loaded.field.values()) {
            assert_eq!(v, value(*p), "{name}");
        }
        tet_counts.push(loaded.mesh.tet_count());
        let written = dir.path().join(format!("{name}.vtu"));
        let tets: Vec<[u32; 4]> = loaded.mesh.tets().collect();
        meshhaze::io::vtu::write(
            &written,
            loaded.mesh.nodes(),
            &tets,
            &[("T", loaded.field.values())],
        )
        .unwrap();
        let back = read_mesh_data(&written).unwrap();
        assert_eq!(back.nodes, loaded.mesh.nodes());
        assert_eq!(back.tets, tets);
        assert_eq!(back.arrays[0].values, loaded.field.values());
        let again = FieldMesh::load(&written, &ArraySpec::default()).unwrap();
        assert!(again.scatter.is_none(), "a mesh with tets is not samples");
    }
    assert!(
        tet_counts.iter().all(|&c| c == tet_counts[0]),
        "{tet_counts:?}"
    );
}
