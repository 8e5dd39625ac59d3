//! Face adjacency by sorting: every tet face gets the key (sorted node triple, face link)
//! packed into one u128; after a sort, the two faces of a shared triangle are neighbours in
//! the list. O(n log n), deterministic (keys are unique), parallel through rayon.

use rayon::prelude::*;

use super::{FACE_VERTICES, FaceLink, FaceRef};

pub(super) struct Adjacency {
    pub neighbours: Vec<[FaceLink; 4]>,
    pub boundary: Vec<FaceRef>,
    pub non_manifold_faces: usize,
}

fn face_key(tet: &[u32; 4], t: u32, f: u8) -> u128 {
    let mut n = FACE_VERTICES[f as usize].map(|i| tet[i]);
    n.sort_unstable();
    let link = FaceLink::new(FaceRef { tet: t, face: f }).0;
    (u128::from(n[0]) << 96)
        | (u128::from(n[1]) << 64)
        | (u128::from(n[2]) << 32)
        | u128::from(link)
}

fn link_of(key: u128) -> FaceRef {
    FaceLink(key as u32)
        .get()
        .expect("face keys hold real links")
}

pub(super) fn build(tets: &[[u32; 4]]) -> Adjacency {
    let mut keys: Vec<u128> = tets
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tet)| (0..4u8).map(move |f| face_key(tet, t as u32, f)))
        .collect();
    keys.par_sort_unstable();

    let mut neighbours = vec![[FaceLink::NONE; 4]; tets.len()];
    let mut boundary = Vec::new();
    let mut non_manifold_faces = 0;
    let mut start = 0;
    while start < keys.len() {
        let triangle = keys[start] >> 32;
        let end = start
            + keys[start..]
                .iter()
                .take_while(|&&k| k >> 32 == triangle)
                .count();
        if end - start == 2 {
            let (a, b) = (link_of(keys[start]), link_of(keys[start + 1]));
            neighbours[a.tet as usize][a.face as usize] = FaceLink::new(b);
            neighbours[b.tet as usize][b.face as usize] = FaceLink::new(a);
        } else {
            if end - start > 2 {
                non_manifold_faces += 1;
            }
            boundary.extend(keys[start..end].iter().map(|&k| link_of(k)));
        }
        start = end;
    }
    boundary.sort_unstable();
    Adjacency {
        neighbours,
        boundary,
        non_manifold_faces,
    }
}
