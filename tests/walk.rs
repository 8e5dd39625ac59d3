//! The ray walk: exact line integrals of linear fields, and robustness for rays through
//! vertices, along edges, in faces, from inside, missing, through holes and far from the
//! origin.

mod common;

use common::{
    Lattice, Linear, brute_length, clip_to_tet, random_point_in, random_unit, walk_checked,
    walk_integral,
};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, Ray};
use meshhaze::mesh::TetMesh;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn linear_for(mesh: &TetMesh) -> Linear {
    Linear {
        a: DVec3::new(2.0, -3.0, 0.5) / mesh.bounds().diagonal().length(),
        b: 1.0,
        origin: mesh.bounds().center(),
    }
}

/// Checks one ray against the convex box it should cover exactly: length and integral.
fn check_against_box(
    mesh: &TetMesh,
    index: &MeshIndex,
    linear: &Linear,
    ray: Ray,
    t_min: f64,
    t_max: f64,
) {
    let field = linear.field(mesh);
    let segments = walk_checked(mesh, &field, index, ray, t_min, t_max);
    let speed = ray.speed();
    let walked: f64 = segments.iter().map(|s| s.t_out - s.t_in).sum::<f64>() * speed;
    let scale = mesh.bounds().diagonal().length();
    // A ray lying exactly in the plane of a boundary face touches the mesh in a set of zero
    // volume: the tie-breaking translation puts it inside or outside (docs/walk.md).
    let bounds = mesh.bounds();
    let in_boundary_plane = (0..3).any(|axis| {
        ray.direction[axis] == 0.0
            && (ray.origin[axis] == bounds.min[axis] || ray.origin[axis] == bounds.max[axis])
    });
    if in_boundary_plane && walked == 0.0 {
        return;
    }
    match bounds.clip_ray(ray.origin, ray.direction) {
        Some((a, b)) if b.min(t_max) > a.max(t_min) => {
            let (a, b) = (a.max(t_min), b.min(t_max));
            let chord = (b - a) * speed;
            assert!(
                (walked - chord).abs() <= 1e-9 * scale,
                "{ray:?}: walked {walked}, chord {chord}"
            );
            for pair in segments.windows(2) {
                assert!(
                    (pair[1].t_in - pair[0].t_out).abs() <= 1e-12 * (b - a).abs().max(1.0),
                    "gap in a convex mesh: {pair:?}"
                );
            }
            let exact = linear.integral(&ray, a, b);
            let got = walk_integral(&segments, &ray);
            assert!(
                (got - exact).abs() <= 1e-9 * (scale * exact.abs().max(1.0)),
                "{ray:?}: integral {got} vs {exact}"
            );
        }
        _ => assert!(
            walked <= 1e-9 * scale,
            "{ray:?} misses the box but walked {walked}"
        ),
    }
}

#[test]
fn random_rays_through_an_irregular_mesh_integrate_a_linear_field_exactly() {
    let mesh = Lattice::new(8, 0.25).jitter(0.15, 7).mesh();
    let index = MeshIndex::build(&mesh);
    let linear = linear_for(&mesh);
    let field = linear.field(&mesh);
    let mut rng = StdRng::seed_from_u64(11);
    let b = mesh.bounds();
    for i in 0..3000 {
        let target = random_point_in(&mut rng, &b);
        let origin = b.center() + 3.0 * random_unit(&mut rng);
        let ray = Ray::new(origin, (target - origin) * rng.random_range(0.1..10.0));
        check_against_box(&mesh, &index, &linear, ray, 0.0, f64::INFINITY);
        if i % 10 == 0 {
            // Per tet: every tet the ray passes through with positive length appears once,
            // with that length.
            let segments = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
            for t in 0..mesh.tet_count() as u32 {
                let brute = clip_to_tet(&mesh, t, &ray).map_or(0.0, |(a, b)| b - a);
                let walked: f64 = segments
                    .iter()
                    .filter(|s| s.tet == t)
                    .map(|s| s.t_out - s.t_in)
                    .sum();
                assert!(
                    (brute - walked).abs() <= 1e-9 * (1.0 + brute),
                    "ray {i} tet {t}: brute {brute}, walked {walked}"
                );
            }
        }
    }
}

#[test]
fn optical_depth_through_the_transfer_is_exact_per_segment() {
    // Along a ray v is linear over the whole chord, so the exact optical depth is
    // chord * mean_density(v at entry, v at exit); the walk must reproduce it segment by
    // segment, across both window ends and for the log transfer.
    use meshhaze::field::{Outside, Scale, Transfer};
    let mesh = Lattice::new(8, 0.25).jitter(0.15, 5).mesh();
    let index = MeshIndex::build(&mesh);
    let linear = Linear {
        a: DVec3::new(3.0, -2.0, 1.0),
        b: 10.0,
        origin: mesh.bounds().center(),
    };
    let field = linear.field(&mesh);
    let transfers = [
        Transfer::new(8.0, 12.0, Scale::Linear, Outside::Clamp).unwrap(),
        Transfer::new(8.0, 12.0, Scale::Linear, Outside::Cut).unwrap(),
        Transfer::new(6.0, 13.0, Scale::Log, Outside::Clamp).unwrap(),
    ];
    let mut rng = StdRng::seed_from_u64(12);
    let b = mesh.bounds();
    for _ in 0..500 {
        let target = random_point_in(&mut rng, &b);
        let origin = b.center() + 3.0 * random_unit(&mut rng);
        let ray = Ray::new(origin, target - origin);
        let segments = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
        let (Some(first), Some(last)) = (segments.first(), segments.last()) else {
            continue;
        };
        let speed = ray.direction.length();
        for transfer in &transfers {
            let walked: f64 = segments
                .iter()
                .map(|s| (s.t_out - s.t_in) * speed * transfer.mean_density(s.v_in, s.v_out))
                .sum();
            let (v0, v1) = (
                linear.value(ray.at(first.t_in)),
                linear.value(ray.at(last.t_out)),
            );
            let exact = (last.t_out - first.t_in) * speed * transfer.mean_density(v0, v1);
            assert!(
                (walked - exact).abs() <= 1e-9 * exact.abs().max(1.0),
                "{transfer:?}: {walked} vs {exact}"
            );
        }
    }
}

/// The tet medium sums a ray's optical depth and records a flight straight from its walker,
/// without a visitor per segment: the bits of the sum over the segments its walk visits, and
/// those segments, for a linear field and one constant per tet, three transfers, rays from
/// outside and from inside (with the tet that holds the walk's first point, or none),
/// clipped spans and limits the walk stops at.
#[test]
fn the_tet_medium_s_optical_depth_and_flights_have_the_bits_of_its_walk() {
    use meshhaze::field::{NodalField, Outside, Scale, Transfer};
    use meshhaze::optics::medium::{
        Medium, TetMedium, optical_depth_by_walk, record_flight_by_walk,
    };
    let mesh = Lattice::new(7, 0.25).jitter(0.15, 8).mesh();
    let index = MeshIndex::build(&mesh);
    let linear = Linear {
        a: DVec3::new(-2.0, 3.0, 1.5),
        b: 10.0,
        origin: mesh.bounds().center(),
    };
    let field = linear.field(&mesh);
    let per_tet = (0..mesh.tet_count() as u32)
        .map(|t| {
            mesh.tet(t)
                .iter()
                .map(|&n| field.values()[n as usize])
                .sum::<f64>()
                / 4.0
        })
        .collect();
    let constant = NodalField::constant_per_tet("constant", field.values().to_vec(), per_tet);
    let b = mesh.bounds();
    let mut rng = StdRng::seed_from_u64(31);
    let (mut compared, mut stopped, mut recorded) = (0, 0, 0);
    for (field, (scale, outside)) in [&field, &constant].into_iter().flat_map(|f| {
        [
            (Scale::Linear, Outside::Clamp),
            (Scale::Linear, Outside::Cut),
            (Scale::Log, Outside::Clamp),
        ]
        .map(|transfer| (f, transfer))
    }) {
        let transfer = Transfer::new(8.0, 12.0, scale, outside).unwrap();
        let medium = TetMedium::new(&mesh, field, &index, transfer);
        for i in 0..400 {
            let target = random_point_in(&mut rng, &b);
            let inside = i % 2 == 1;
            let origin = if inside {
                random_point_in(&mut rng, &b)
            } else {
                b.center() + 3.0 * random_unit(&mut rng)
            };
            let ray = Ray::new(origin, target - origin);
            let span = match i % 3 {
                0 => (0.0, f64::INFINITY),
                1 => (0.0, 0.7),
                _ => (0.2, 1.3),
            };
            // The tet that holds the walk's first point, for walks that start inside.
            let hint_at = |t: f64| {
                inside
                    .then(|| index.locator.locate(&mesh, ray.at(t)))
                    .flatten()
            };
            let (hint, flight_hint) = (hint_at(span.0), hint_at(0.0));
            let sigma_t = 2.5;
            let whole = optical_depth_by_walk(&medium, sigma_t, ray, span, hint, f64::INFINITY);
            for limit in [f64::INFINITY, 0.5 * whole] {
                let direct = medium.optical_depth(sigma_t, ray, span, hint, limit);
                let by_walk = optical_depth_by_walk(&medium, sigma_t, ray, span, hint, limit);
                assert_eq!(
                    direct.to_bits(),
                    by_walk.to_bits(),
                    "ray {i} {scale:?} {outside:?} limit {limit}: {direct} vs {by_walk}"
                );
                compared += 1;
                stopped += usize::from(limit < whole && direct < whole);
            }
            // A flight starts at the ray's origin: from 0 to the span's end.
            let (mut direct, mut by_walk) = (vec![], vec![]);
            let tau_direct = medium.record_flight(sigma_t, ray, span.1, flight_hint, &mut direct);
            let tau_by_walk =
                record_flight_by_walk(&medium, sigma_t, ray, span.1, flight_hint, &mut by_walk);
            assert_eq!(tau_direct.to_bits(), tau_by_walk.to_bits(), "ray {i}");
            assert_eq!(direct, by_walk, "ray {i}");
            assert!(direct.iter().all(|s| s.corners.is_none()));
            recorded += direct.len();
        }
    }
    assert_eq!(compared, 4800);
    assert!(
        stopped > 1000,
        "only {stopped} walks stopped at their limit"
    );
    assert!(recorded > 20_000, "only {recorded} segments recorded");
}

#[test]
fn rays_starting_inside_and_clipped_t_ranges_are_exact() {
    let mesh = common::jittered_cube().mesh();
    let index = MeshIndex::build(&mesh);
    let linear = linear_for(&mesh);
    let mut rng = StdRng::seed_from_u64(5);
    let b = mesh.bounds();
    for _ in 0..1000 {
        let origin = random_point_in(&mut rng, &b);
        let ray = Ray::new(origin, random_unit(&mut rng));
        check_against_box(&mesh, &index, &linear, ray, 0.0, f64::INFINITY);
        let (t0, t1) = (rng.random_range(-1.0..0.5), rng.random_range(0.5..2.0));
        check_against_box(&mesh, &index, &linear, ray, t0, t1);
        check_against_box(&mesh, &index, &linear, ray, f64::NEG_INFINITY, t1);
    }
    // Starting exactly on nodes (on vertices, edges and faces of many tets at once).
    for &node in mesh.nodes().iter().step_by(7) {
        let ray = Ray::new(node, random_unit(&mut rng));
        check_against_box(&mesh, &index, &linear, ray, 0.0, f64::INFINITY);
    }
}

/// The unjittered lattice has dyadic coordinates: every constructed ray below passes exactly
/// through nodes, along edges or inside faces, the hardest cases for a walk.
fn degenerate_rays(mesh: &TetMesh, rng: &mut StdRng) -> Vec<Ray> {
    let nodes = mesh.nodes();
    let mut rays = Vec::new();
    for _ in 0..300 {
        // Through two nodes.
        let a = nodes[rng.random_range(0..nodes.len())];
        let b = nodes[rng.random_range(0..nodes.len())];
        if a != b {
            rays.push(Ray::new(a - 2.0 * (b - a), b - a));
        }
    }
    for t in (0..mesh.tet_count() as u32).step_by(5) {
        let p = mesh.tet_points(t);
        // Along each edge, from outside the mesh.
        for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
            let d = p[j] - p[i];
            rays.push(Ray::new(p[i] - 4.0 * d, d));
        }
        // Inside a face plane, through two edge midpoints; and through a face's edge to
        // the opposite vertex.
        let (m1, m2) = (0.5 * (p[0] + p[1]), 0.5 * (p[0] + p[2]));
        rays.push(Ray::new(m1 - 3.0 * (m2 - m1), m2 - m1));
        rays.push(Ray::new(m1 - 3.0 * (p[2] - m1), p[2] - m1));
        // Through a vertex in a random direction.
        rays.push(Ray::new(p[3] - 3.0 * random_unit(rng), random_unit(rng)));
    }
    // Along lattice lines and planes, and the cube diagonals the Kuhn tets share.
    let b = mesh.bounds();
    for k in 0..=4 {
        let c = b.min + b.diagonal() * (k as f64 / 4.0);
        for d in [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::ONE,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
        ] {
            rays.push(Ray::new(c - 5.0 * d, d));
        }
    }
    rays
}

#[test]
fn rays_through_vertices_along_edges_and_in_faces_neither_leak_nor_loop() {
    let mesh = Lattice::new(8, 0.125).mesh();
    let index = MeshIndex::build(&mesh);
    let linear = linear_for(&mesh);
    let mut rng = StdRng::seed_from_u64(2);
    let rays = degenerate_rays(&mesh, &mut rng);
    assert!(rays.len() > 1000);
    for ray in rays {
        check_against_box(
            &mesh,
            &index,
            &linear,
            ray,
            f64::NEG_INFINITY,
            f64::INFINITY,
        );
        check_against_box(&mesh, &index, &linear, ray, 0.0, f64::INFINITY);
    }
}

#[test]
fn the_same_results_far_from_the_origin() {
    let offset = DVec3::new(1e6, -1e6, 1e6);
    for (h, jitter) in [(0.125, 0.0), (0.125, 0.15), (1e-3, 0.15)] {
        let mesh = Lattice::new(8, h).jitter(jitter, 9).offset(offset).mesh();
        let index = MeshIndex::build(&mesh);
        let linear = linear_for(&mesh);
        let mut rng = StdRng::seed_from_u64(4);
        let b = mesh.bounds();
        for _ in 0..500 {
            let target = random_point_in(&mut rng, &b);
            let origin = b.center() + 3.0 * b.diagonal().length() * random_unit(&mut rng);
            check_against_box(
                &mesh,
                &index,
                &linear,
                Ray::new(origin, target - origin),
                0.0,
                f64::INFINITY,
            );
            let inside = random_point_in(&mut rng, &b);
            check_against_box(
                &mesh,
                &index,
                &linear,
                Ray::new(inside, random_unit(&mut rng)),
                0.0,
                f64::INFINITY,
            );
        }
        if jitter == 0.0 {
            for ray in degenerate_rays(&mesh, &mut rng) {
                check_against_box(
                    &mesh,
                    &index,
                    &linear,
                    ray,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                );
            }
        }
    }
}

/// A walk does not depend on the length of the ray's direction. Scaled by a power of two
/// from 2^-996 to 2^900 (where o + d rounds to o, |d|^2 underflows or overflows; beyond
/// 2^900 the parameters of crossings near a ray's origin turn subnormal), every
/// ray crosses the same tets with the same values, at parameters scaled by the inverse, and
/// the medium's optical depth along it is the same, all bit for bit; scaled by a power of
/// ten from 1e-300 to 1e300 (d rounds), the rays in general position do the same to
/// rounding. Through a mesh with a hole (left and entered again) at the origin and at 1e6,
/// from outside and inside, and through vertices and along edges of a regular lattice.
#[test]
fn the_walk_does_not_depend_on_the_length_of_the_direction() {
    use meshhaze::accel::Segment;
    use meshhaze::field::{Outside, Scale, Transfer};
    use meshhaze::optics::medium::{Medium, TetMedium};
    let exact = [-996, -515, -266, -66, 66, 266, 531, 900].map(|e| (2f64.powi(e), true));
    let rounded = [1e-300, 1e-155, 1e-80, 1e-20, 1e20, 1e80, 1e160, 1e300].map(|s| (s, false));
    let offset = DVec3::new(1e6, -1e6, 1e6);
    let lattices = [
        Lattice::new(9, 1.0 / 9.0).jitter(0.15, 21).hole(),
        Lattice::new(9, 1.0 / 9.0)
            .jitter(0.15, 21)
            .hole()
            .offset(offset),
        Lattice::new(6, 1.0 / 6.0),
    ];
    let mut rng = StdRng::seed_from_u64(41);
    let (mut bit_identical, mut close) = (0, 0);
    for lattice in lattices {
        let mesh = lattice.mesh();
        let index = MeshIndex::build(&mesh);
        let field = linear_for(&mesh).field(&mesh);
        let (lo, hi) = field.range();
        let transfer = Transfer::new(lo, hi, Scale::Linear, Outside::Clamp).unwrap();
        let medium = TetMedium::new(&mesh, &field, &index, transfer);
        let depth =
            |ray: Ray| medium.optical_depth(2.0, ray, (0.0, f64::INFINITY), None, f64::INFINITY);
        let b = mesh.bounds();
        let size = b.diagonal().length();
        let general = (0..100).flat_map(|_| {
            let target = random_point_in(&mut rng, &b);
            let outside = b.center() + 2.0 * size * random_unit(&mut rng);
            let inside = random_point_in(&mut rng, &b);
            [
                Ray::new(outside, target - outside),
                Ray::new(inside, random_unit(&mut rng)),
            ]
        });
        let mut rays: Vec<(Ray, bool)> = general.map(|ray| (ray, false)).collect();
        if lattice.jitter == 0.0 {
            let degenerate = degenerate_rays(&mesh, &mut rng);
            rays.extend(degenerate.into_iter().step_by(7).map(|ray| (ray, true)));
        }
        for (ray, degenerate) in rays {
            let unit = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
            let unit_depth = depth(ray);
            let chord: f64 = unit.iter().map(|s| s.t_out - s.t_in).sum();
            for (scale, exact) in exact.into_iter().chain(rounded) {
                if degenerate && !exact {
                    // Rounded, d no longer passes through the vertices it aimed at.
                    continue;
                }
                let scaled = Ray::new(ray.origin, ray.direction * scale);
                let segments = walk_checked(&mesh, &field, &index, scaled, 0.0, f64::INFINITY);
                let tets = |s: &[Segment]| s.iter().map(|s| s.tet).collect::<Vec<_>>();
                assert_eq!(tets(&segments), tets(&unit), "{ray:?} scaled by {scale:e}");
                let scaled_depth = depth(scaled);
                if exact {
                    let bits = |s: &Segment, scale: f64| {
                        [s.t_in * scale, s.t_out * scale, s.v_in, s.v_out].map(f64::to_bits)
                    };
                    for (s, u) in segments.iter().zip(&unit) {
                        assert_eq!(
                            bits(s, scale),
                            bits(u, 1.0),
                            "{ray:?} scaled by {scale:e}: {s:?} against {u:?}"
                        );
                    }
                    assert_eq!(
                        scaled_depth.to_bits(),
                        unit_depth.to_bits(),
                        "{ray:?} scaled by {scale:e}"
                    );
                    bit_identical += usize::from(!segments.is_empty());
                    continue;
                }
                for (s, u) in segments.iter().zip(&unit) {
                    for (t, expected) in [(s.t_in, u.t_in), (s.t_out, u.t_out)] {
                        assert!(
                            (t * scale - expected).abs() <= 1e-9 * (chord + expected.abs()),
                            "{ray:?} scaled by {scale:e}: t {t} against {expected}"
                        );
                    }
                    for (v, expected) in [(s.v_in, u.v_in), (s.v_out, u.v_out)] {
                        assert!(
                            (v - expected).abs() <= 1e-9 * (hi - lo),
                            "{ray:?} scaled by {scale:e}: value {v} against {expected}"
                        );
                    }
                }
                assert!(
                    (scaled_depth - unit_depth).abs() <= 1e-9 * unit_depth,
                    "{ray:?} scaled by {scale:e}: optical depth {scaled_depth} against {unit_depth}"
                );
                close += usize::from(!segments.is_empty());
            }
        }
    }
    assert!(
        bit_identical > 1_500 && close > 1_500,
        "only {bit_identical} and {close} scaled rays crossed the meshes"
    );
}

#[test]
fn a_walk_from_a_known_tet_equals_a_located_walk_and_survives_a_wrong_hint() {
    use meshhaze::accel::TetWalker;
    let mesh = Lattice::new(6, 1.0 / 6.0).jitter(0.15, 13).mesh();
    let index = MeshIndex::build(&mesh);
    let field = linear_for(&mesh).field(&mesh);
    let walker = TetWalker::new(&mesh, field.values(), &index);
    let mut rng = StdRng::seed_from_u64(6);
    for _ in 0..300 {
        let origin = random_point_in(&mut rng, &mesh.bounds());
        let ray = Ray::new(origin, random_unit(&mut rng));
        let located: Vec<_> = walker.walk(ray, 0.0, f64::INFINITY).collect();
        let tet = index.locate(&mesh, origin).unwrap();
        let hinted: Vec<_> = walker
            .walk_from(Some(tet), ray, 0.0, f64::INFINITY)
            .collect();
        assert_eq!(hinted, located);
        let wrong = (tet + 1) % mesh.tet_count() as u32;
        let corrected: Vec<_> = walker
            .walk_from(Some(wrong), ray, 0.0, f64::INFINITY)
            .collect();
        let total =
            |s: &[meshhaze::accel::Segment]| s.iter().map(|s| s.t_out - s.t_in).sum::<f64>();
        assert!((total(&corrected) - total(&located)).abs() < 1e-12);
    }
}

#[test]
fn rays_that_miss_give_no_segments() {
    let mesh = Lattice::new(4, 0.25).mesh();
    let index = MeshIndex::build(&mesh);
    let field = linear_for(&mesh).field(&mesh);
    for ray in [
        Ray::new(DVec3::new(-1.0, 2.0, 0.5), DVec3::X),
        Ray::new(DVec3::new(2.0, 2.0, 2.0), DVec3::ONE),
        Ray::new(DVec3::new(0.5, 0.5, -1.0), -DVec3::Z), // pointing away
        Ray::new(DVec3::new(-1.0, 1.0 + 1e-12, 0.5), DVec3::X), // grazing just outside
    ] {
        assert!(
            walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY).is_empty(),
            "{ray:?}"
        );
    }
    // An empty t-range, and a range that ends before the mesh.
    let ray = Ray::new(DVec3::new(-1.0, 0.5, 0.5), DVec3::X);
    assert!(walk_checked(&mesh, &field, &index, ray, 2.0, 1.0).is_empty());
    assert!(walk_checked(&mesh, &field, &index, ray, 0.0, 0.5).is_empty());
}

#[test]
fn a_mesh_with_a_hole_is_left_and_entered_again() {
    let lattice = Lattice::new(9, 1.0 / 9.0).jitter(0.15, 21).hole();
    let mesh = lattice.mesh();
    let index = MeshIndex::build(&mesh);
    let linear = linear_for(&mesh);
    let field = linear.field(&mesh);
    let mut rng = StdRng::seed_from_u64(8);
    let b = mesh.bounds();
    let mut re_entries = 0;
    for _ in 0..600 {
        let target = b.center() + 0.2 * random_unit(&mut rng);
        let origin = b.center() + 3.0 * random_unit(&mut rng);
        let ray = Ray::new(origin, target - origin);
        let segments = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
        let walked: f64 = segments.iter().map(|s| s.t_out - s.t_in).sum();
        let brute = brute_length(&mesh, &ray, 0.0, f64::INFINITY);
        assert!(
            (walked - brute).abs() <= 1e-9,
            "{ray:?}: walked {walked}, brute force {brute}"
        );
        // The integral over the covered intervals, segment by segment.
        let exact: f64 = segments
            .iter()
            .map(|s| linear.integral(&ray, s.t_in, s.t_out))
            .sum();
        assert!((walk_integral(&segments, &ray) - exact).abs() <= 1e-9 * exact.abs().max(1.0));
        re_entries += segments
            .windows(2)
            .filter(|w| w[1].t_in > w[0].t_out + 1e-9)
            .count();
    }
    assert!(
        re_entries > 300,
        "the rays should cross the hole: {re_entries} re-entries"
    );
}

#[test]
fn a_flat_tet_between_non_conforming_halves_is_walked_through() {
    // A square in z = 0 split along one diagonal above and the other below: the halves
    // share no face; the flat tet (a, b, c, d) of the square joins them.
    let nodes = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.5, 0.5, 1.0),
        DVec3::new(0.5, 0.5, -1.0),
    ];
    let tets = vec![
        [0, 1, 2, 4],
        [0, 2, 3, 4],
        [0, 1, 3, 5],
        [1, 2, 3, 5],
        [0, 1, 2, 3],
    ];
    let mesh = TetMesh::new(nodes, tets).unwrap();
    mesh.validate().unwrap();
    assert_eq!(mesh.degenerate_tets(), &[4]);
    assert_eq!(mesh.stats().boundary_faces, 8);
    let index = MeshIndex::build(&mesh);
    let linear = Linear {
        a: DVec3::new(1.0, 2.0, 3.0),
        b: 4.0,
        origin: DVec3::ZERO,
    };
    let field = linear.field(&mesh);
    let mut rng = StdRng::seed_from_u64(1);
    let rays: Vec<Ray> = (0..500)
        .map(|_| {
            let p = DVec3::new(rng.random_range(0.3..0.7), rng.random_range(0.3..0.7), 0.0);
            Ray::new(
                p + DVec3::new(0.0, 0.0, 2.0) + 0.1 * random_unit(&mut rng),
                -DVec3::Z,
            )
        })
        .collect();
    // Exactly through both diagonals of the square and its centre, where the ray lies in
    // faces shared by two tets (brute-force clipping would count it twice): the chord of the
    // bipyramid there is 2 (1 - 2 max(|x - 1/2|, |y - 1/2|)).
    let mut exact_rays = Vec::new();
    for p in [
        DVec3::new(0.25, 0.25, 0.0),
        DVec3::new(0.75, 0.25, 0.0),
        DVec3::new(0.5, 0.5, 0.0),
        DVec3::new(0.5, 0.2, 0.0),
    ] {
        let chord = 2.0 * (1.0 - 2.0 * (p.x - 0.5).abs().max((p.y - 0.5).abs()));
        exact_rays.push((Ray::new(p + 2.0 * DVec3::Z, -DVec3::Z), chord));
        exact_rays.push((Ray::new(p - 2.0 * DVec3::Z, DVec3::Z), chord));
    }
    let random_rays = rays.into_iter().map(|ray| {
        (
            ray,
            brute_length(&mesh, &ray, 0.0, f64::INFINITY) * ray.direction.length(),
        )
    });
    for (ray, chord) in random_rays.chain(exact_rays) {
        let segments = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
        let walked: f64 =
            segments.iter().map(|s| s.t_out - s.t_in).sum::<f64>() * ray.direction.length();
        assert!(
            (walked - chord).abs() <= 1e-12,
            "{ray:?}: walked {walked}, chord {chord}"
        );
        assert!(
            segments
                .windows(2)
                .all(|w| (w[1].t_in - w[0].t_out).abs() < 1e-12),
            "{segments:?}"
        );
        let exact: f64 = segments
            .iter()
            .map(|s| linear.integral(&ray, s.t_in, s.t_out))
            .sum();
        assert!((walk_integral(&segments, &ray) - exact).abs() <= 1e-12);
    }
}

/// A field constant per tet (`--cell-data constant`): every segment carries its tet's
/// value, and the line integral across a jump between two regions is exact.
#[test]
fn a_field_constant_per_tet_is_integrated_exactly_across_its_jumps() {
    let (nodes, tets) = Lattice::new(4, 0.25).build();
    let mesh = TetMesh::new(nodes, tets).unwrap();
    let index = MeshIndex::build(&mesh);
    // 1 where the tet's centroid has x < 1/2, else 3: a jump on the lattice plane x = 1/2.
    let per_tet: Vec<f64> = (0..mesh.tet_count() as u32)
        .map(|t| {
            let centroid = mesh.tet_points(t).iter().sum::<DVec3>() / 4.0;
            if centroid.x < 0.5 { 1.0 } else { 3.0 }
        })
        .collect();
    let node_values = vec![0.0; mesh.nodes().len()];
    let walker =
        meshhaze::accel::TetWalker::new(&mesh, &node_values, &index).constant_per_tet(&per_tet);
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..200 {
        let (y, z) = (rng.random_range(0.01..0.99), rng.random_range(0.01..0.99));
        let ray = Ray::new(DVec3::new(-1.0, y, z), DVec3::X);
        let mut integral = 0.0;
        for s in walker.walk(ray, 0.0, f64::INFINITY) {
            assert_eq!(
                (s.v_in, s.v_out),
                (per_tet[s.tet as usize], per_tet[s.tet as usize])
            );
            integral += (s.t_out - s.t_in) * s.v_in;
        }
        assert!((integral - 2.0).abs() < 1e-12, "{integral}");
    }
}

/// A ray in a boundary plane of a regular lattice along the diagonals of its squares, whose
/// direction is one ulp off them: the rounded cross product of a diagonal edge and the
/// direction vanishes though the exact one does not, so a tie-break taken from the rounded
/// one said "parallel" and the walk found no exit (it recovered 1,748 times).
#[test]
fn a_ray_one_ulp_off_the_lattice_diagonals_in_a_boundary_plane_walks_through() {
    let mesh = Lattice::new(6, 1.0 / 6.0).mesh();
    let index = MeshIndex::build(&mesh);
    let linear = linear_for(&mesh);
    let origin = DVec3::new(-0.3333333333333334, -0.5, 0.0);
    // The second is the first over 8: the line rescales both to the same q.
    for direction in [
        DVec3::new(1.3333333333333335, 1.3333333333333333, 0.0),
        DVec3::new(0.16666666666666669, 0.16666666666666666, 0.0),
    ] {
        let ray = Ray::new(origin, direction);
        check_against_box(&mesh, &index, &linear, ray, 0.0, f64::INFINITY);
        let field = linear.field(&mesh);
        let walked = walk_checked(&mesh, &field, &index, ray, 0.0, f64::INFINITY);
        // (check_against_box lets a walk in a boundary plane be empty: the tie-break may put
        // such a ray outside. This one it puts inside.)
        assert!(!walked.is_empty(), "{ray:?}");
    }
}
