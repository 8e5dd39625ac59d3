//! Point location against brute force: random points, points exactly on faces, edges and
//! vertices, points outside, and the same far from the origin.

mod common;

use common::{Lattice, random_point_in};
use glam::DVec3;
use meshhaze::accel::MeshIndex;
use meshhaze::accel::locate::tet_contains;
use meshhaze::mesh::TetMesh;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn brute_contains(mesh: &TetMesh, p: DVec3) -> bool {
    (0..mesh.tet_count() as u32).any(|t| mesh.volume(t) > 0.0 && tet_contains(mesh, t, p))
}

fn check(mesh: &TetMesh, index: &MeshIndex, p: DVec3) {
    let found = index.locate(mesh, p);
    if let Some(t) = found {
        assert!(tet_contains(mesh, t, p), "tet {t} does not contain {p}");
    }
    assert_eq!(found.is_some(), brute_contains(mesh, p), "at {p}");
}

fn special_points(mesh: &TetMesh) -> Vec<DVec3> {
    let mut points = Vec::new();
    for t in 0..mesh.tet_count() as u32 {
        let p = mesh.tet_points(t);
        points.extend(p);
        points.push(0.5 * (p[0] + p[1])); // on an edge
        points.push(0.5 * (p[2] + p[3]));
        points.push(0.25 * (p[0] + p[1]) + 0.5 * p[2]); // in a face
    }
    points
}

#[test]
fn location_agrees_with_brute_force() {
    for offset in [DVec3::ZERO, DVec3::new(1e6, -1e6, 1e6)] {
        for (jitter, hole) in [(0.0, false), (0.15, false), (0.15, true)] {
            let mut lattice = Lattice::new(6, 1.0 / 8.0).jitter(jitter, 17).offset(offset);
            if hole {
                lattice = lattice.hole();
            }
            let mesh = lattice.mesh();
            let index = MeshIndex::build(&mesh);
            let mut rng = StdRng::seed_from_u64(3);
            let b = mesh.bounds();
            let grown = meshhaze::geometry::Bounds {
                min: b.min - 0.1,
                max: b.max + 0.1,
            };
            for _ in 0..3000 {
                check(&mesh, &index, random_point_in(&mut rng, &grown));
            }
            // Points on vertices, edges and faces inside the mesh are always found. With
            // jitter, a point computed on a boundary face may round to just outside: there
            // brute force decides.
            for p in special_points(&mesh) {
                if jitter == 0.0 {
                    let found = index.locate(&mesh, p);
                    assert!(
                        found.is_some_and(|t| tet_contains(&mesh, t, p)),
                        "{p} not found (offset {offset})"
                    );
                } else {
                    check(&mesh, &index, p);
                }
            }
            // Just outside the box faces: never found.
            for _ in 0..500 {
                let mut p = random_point_in(&mut rng, &b);
                let axis = rng.random_range(0..3);
                p[axis] = if rng.random() {
                    b.max[axis] + 1e-9 * b.diagonal().length()
                } else {
                    b.min[axis] - 1e-9 * b.diagonal().length()
                };
                assert_eq!(index.locate(&mesh, p), None, "{p} is outside");
            }
        }
    }
}

#[test]
fn locate_all_returns_every_tet_around_a_vertex() {
    let mesh = Lattice::new(4, 0.25).mesh();
    let index = MeshIndex::build(&mesh);
    let centre = DVec3::splat(0.5); // a lattice node: 24 Kuhn tets share the centre of 8 cubes
    let mut found = Vec::new();
    index.locator.locate_all(&mesh, centre, &mut found);
    found.sort_unstable();
    let brute: Vec<u32> = (0..mesh.tet_count() as u32)
        .filter(|&t| tet_contains(&mesh, t, centre))
        .collect();
    assert_eq!(found, brute);
    assert_eq!(found.len(), 24);
}

/// Two jittered lattices, one whole at the origin and one with a hole near 1e6, each with its
/// index and its bounds grown by 0.1 (for points just outside).
fn lattices(seed: u64) -> Vec<(TetMesh, MeshIndex, meshhaze::geometry::Bounds)> {
    [(DVec3::ZERO, false), (DVec3::new(1e6, -1e6, 1e6), true)]
        .into_iter()
        .map(|(offset, hole)| {
            let mut lattice = Lattice::new(6, 1.0 / 8.0).jitter(0.15, seed).offset(offset);
            if hole {
                lattice = lattice.hole();
            }
            let mesh = lattice.mesh();
            let index = MeshIndex::build(&mesh);
            let b = mesh.bounds();
            let grown = meshhaze::geometry::Bounds {
                min: b.min - 0.1,
                max: b.max + 0.1,
            };
            (mesh, index, grown)
        })
        .collect()
}

/// A walk from a hint ends where a located one does: from the previous point's tet (nearby
/// queries), from a tet far away, and for points outside or in a hole (a walk from the hint
/// that cannot reach p starts again from the seed), far from the origin too.
#[test]
fn location_from_a_hint_agrees_with_brute_force() {
    for (mesh, index, grown) in lattices(19) {
        let mut rng = StdRng::seed_from_u64(4);
        let mut previous = None;
        for i in 0..4000 {
            let p = random_point_in(&mut rng, &grown);
            let near = if i % 2 == 0 {
                previous
            } else {
                Some(rng.random_range(0..mesh.tet_count() as u32))
            };
            let t = index.locate_near(&mesh, p, near);
            if let Some(t) = t {
                assert!(tet_contains(&mesh, t, p), "tet {t} does not contain {p}");
            }
            assert_eq!(t.is_some(), brute_contains(&mesh, p), "at {p}");
            previous = t.or(previous);
        }
    }
}

/// The interleaved batch finds, point by point, the same tet as one query at a time (the
/// same walks from the same seeds), with holes, far from the origin, outside and on the
/// mesh's vertices, edges and faces.
#[test]
fn interleaved_location_finds_what_single_queries_find() {
    for (mesh, index, grown) in lattices(23) {
        let mut rng = StdRng::seed_from_u64(5);
        let mut points: Vec<DVec3> = (0..3000)
            .map(|_| random_point_in(&mut rng, &grown))
            .collect();
        points.extend(special_points(&mesh));
        let found = index.locate_many(&mesh, &points);
        assert!(found.iter().any(|t| t.is_none()) && found.iter().any(|t| t.is_some()));
        for (&p, &t) in points.iter().zip(&found) {
            assert_eq!(t, index.locate(&mesh, p), "at {p}");
        }
    }
}

/// A deferred index (the tet BVH left for the first query that needs it) finds what the
/// eager one finds. A point outside the bounds of the nodes that tets use is refused
/// without the BVH, even inside the bounds of all nodes (a sub-mesh keeps its mesh's
/// nodes); a point in the hole, where the walk meets the boundary, builds it; so do many
/// threads asking at once, each getting the eager answer.
#[test]
fn a_deferred_bvh_is_built_by_the_first_query_that_needs_it() {
    use rayon::prelude::*;
    let (mut nodes, tets) = Lattice::new(6, 1.0 / 6.0).jitter(0.15, 5).hole().build();
    nodes.push(DVec3::splat(3.0)); // a node no tet uses
    let mesh = TetMesh::new(nodes, tets).unwrap();
    let eager = MeshIndex::build(&mesh);
    assert!(eager.locator.bvh_built());
    let deferred = MeshIndex::build_deferred(&mesh);
    assert!(!deferred.locator.bvh_built());
    assert!(deferred.memory_bytes() < eager.memory_bytes());
    for p in [
        DVec3::splat(2.0),
        DVec3::new(0.5, 0.5, 1.5),
        DVec3::splat(-0.01),
    ] {
        assert_eq!(deferred.locate(&mesh, p), None, "{p}");
    }
    assert!(
        !deferred.locator.bvh_built(),
        "refusals outside needed the BVH"
    );
    // The hole is the lattice's middle 2 x 2 x 2 cubes: its centre is inside the bounds.
    let hole = DVec3::splat(0.5);
    assert_eq!(eager.locate(&mesh, hole), None);
    assert_eq!(deferred.locate(&mesh, hole), None);
    assert!(
        deferred.locator.bvh_built(),
        "the walk met the hole's boundary"
    );
    assert_eq!(deferred.memory_bytes(), eager.memory_bytes());

    let mut rng = StdRng::seed_from_u64(8);
    let grown = meshhaze::geometry::Bounds {
        min: DVec3::splat(-0.1),
        max: DVec3::splat(1.1),
    };
    let points: Vec<DVec3> = (0..20_000)
        .map(|_| random_point_in(&mut rng, &grown))
        .collect();
    let concurrent = MeshIndex::build_deferred(&mesh);
    let found: Vec<Option<u32>> = points
        .par_iter()
        .map(|&p| concurrent.locate(&mesh, p))
        .collect();
    let expected: Vec<Option<u32>> = points.iter().map(|&p| eager.locate(&mesh, p)).collect();
    assert_eq!(found, expected);
    assert!(found.iter().any(Option::is_none) && found.iter().any(Option::is_some));
}
