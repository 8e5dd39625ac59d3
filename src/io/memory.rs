//! Meshes handed over in memory by another program (the Python package), checked as a reader
//! checks a file: a VTK-style cell list (n + 1 offsets into a connectivity, a VTK type per
//! cell) or a lattice, with named point and cell arrays. Cells go through the readers' one
//! collector ([`super::cells::collect_tets`]), so a mesh given in memory becomes the same
//! tets, parents and arrays as the file it was read from. Errors name the mesh (`name`,
//! where a reader names its file), the array and the entry.

use std::path::Path;

use glam::DVec3;

use super::cells::collect_tets;
use super::{Association, DataArray, Lattice, MeshData};
use crate::error::{Error, Place, Result};

/// The most points, cells or connectivity entries a mesh in memory may have (as a file's
/// counts are bounded by its size, these are bounded by what indices into them can hold).
const MAX_ENTRIES: usize = u32::MAX as usize;

/// An array as it is handed over: its values, `components` per tuple.
pub struct ArrayIn {
    pub name: String,
    pub association: Association,
    pub components: usize,
    pub values: Vec<f64>,
}

/// A mesh of cells: `points` (x, y, z each), `offsets` (one more than the cells, starting at
/// 0, never decreasing, the last the connectivity's length), `connectivity` (point indices;
/// a polyhedron's is its face stream, as in a `.vtu`), `types` (VTK cell types), and the
/// arrays (a point array's tuples are the points, a cell array's the cells). A mesh without
/// volume cells is scattered samples, as a file of them is.
pub fn from_cells(
    name: &Path,
    points: &[[f64; 3]],
    (offsets, connectivity, types): (&[u64], &[u64], &[u64]),
    arrays: Vec<ArrayIn>,
) -> Result<MeshData> {
    let bad = |place: Place, message: String| Error::parse(name, place, message);
    for (what, count) in [
        ("points", points.len()),
        ("cells", types.len()),
        ("connectivity entries", connectivity.len()),
    ] {
        if count > MAX_ENTRIES {
            return Err(bad(
                Place::File,
                format!("{count} {what}: at most {MAX_ENTRIES}"),
            ));
        }
    }
    if offsets.len() != types.len() + 1 {
        return Err(bad(
            Place::File,
            format!(
                "{} offsets for {} cells: give one more offset than cells (the first 0, the last the connectivity's length {})",
                offsets.len(),
                types.len(),
                connectivity.len()
            ),
        ));
    }
    if offsets[0] != 0 {
        return Err(bad(
            Place::Entry(0),
            format!("offsets start at {}, not 0", offsets[0]),
        ));
    }
    if let Some(c) = offsets.windows(2).position(|w| w[1] < w[0]) {
        return Err(bad(
            Place::Entry(c + 1),
            format!(
                "offsets decrease at cell {c}: {} after {}",
                offsets[c + 1],
                offsets[c]
            ),
        ));
    }
    let last = offsets[types.len()];
    if last != connectivity.len() as u64 {
        return Err(bad(
            Place::Entry(types.len()),
            format!(
                "the last offset is {last} but the connectivity has {} entries",
                connectivity.len()
            ),
        ));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(bad(
            Place::Entry(i),
            format!("point {i} is {:?}: coordinates must be finite", points[i]),
        ));
    }
    let mut data = MeshData {
        nodes: points.iter().map(|&p| DVec3::from(p)).collect(),
        arrays: checked_arrays(name, arrays, points.len(), types.len())?,
        ..MeshData::default()
    };
    collect_tets(
        name,
        &mut data,
        (offsets, connectivity, types),
        &|c, k| Place::Entry(offsets[c] as usize + k),
        Place::File,
    )?;
    Ok(data)
}

/// A regular grid: `dims` points per axis from `origin`, `spacing` apart, with its arrays
/// (point arrays over the points, x fastest; cell arrays over the cells).
pub fn from_lattice(name: &Path, lattice: Lattice, arrays: Vec<ArrayIn>) -> Result<MeshData> {
    let bad = |message: String| Error::parse(name, Place::File, message);
    if lattice.dims.contains(&0) {
        return Err(bad(format!(
            "dimensions {:?}: at least one point per axis",
            lattice.dims
        )));
    }
    if !(lattice.origin.is_finite() && lattice.spacing.is_finite()) {
        return Err(bad(format!(
            "origin {} and spacing {} must be finite",
            lattice.origin, lattice.spacing
        )));
    }
    let points = lattice
        .dims
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .filter(|&n| n <= MAX_ENTRIES)
        .ok_or_else(|| bad(format!("dimensions {:?}: too many points", lattice.dims)))?;
    let cells = lattice.dims.iter().map(|&d| (d - 1).max(1)).product();
    Ok(MeshData {
        arrays: checked_arrays(name, arrays, points, cells)?,
        lattice: Some(lattice),
        ..MeshData::default()
    })
}

/// The arrays as a reader gives them: each of the length its association asks for, named
/// once per association, with its first value that is not finite.
fn checked_arrays(
    name: &Path,
    arrays: Vec<ArrayIn>,
    points: usize,
    cells: usize,
) -> Result<Vec<DataArray>> {
    let mut out: Vec<DataArray> = Vec::with_capacity(arrays.len());
    for array in arrays {
        let (tuples, what) = match array.association {
            Association::Point => (points, "points"),
            Association::Cell => (cells, "cells"),
        };
        let bad = |message: String| Error::parse(name, Place::File, message);
        if array.components == 0 {
            return Err(bad(format!("array '{}' has 0 components", array.name)));
        }
        if Some(array.values.len()) != tuples.checked_mul(array.components) {
            return Err(bad(format!(
                "array '{}' has {} values: {} {what} of {} components need {}",
                array.name,
                array.values.len(),
                tuples,
                array.components,
                tuples.saturating_mul(array.components)
            )));
        }
        if out
            .iter()
            .any(|a| a.name == array.name && a.association == array.association)
        {
            return Err(bad(format!("array '{}' is given twice", array.name)));
        }
        let first_non_finite = array
            .values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| (i, Place::Entry(i)));
        out.push(DataArray {
            name: array.name,
            association: array.association,
            components: array.components,
            values: array.values,
            first_non_finite,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_tet(offsets: &[u64], connectivity: &[u64], arrays: Vec<ArrayIn>) -> Result<MeshData> {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let types = vec![10; offsets.len().saturating_sub(1)];
        from_cells(
            Path::new("mesh in memory"),
            &points,
            (offsets, connectivity, &types),
            arrays,
        )
    }

    fn values(name: &str, association: Association, n: usize) -> ArrayIn {
        ArrayIn {
            name: name.into(),
            association,
            components: 1,
            values: (0..n).map(|i| i as f64).collect(),
        }
    }

    #[test]
    fn a_cell_list_becomes_tets_and_arrays() {
        let data = one_tet(
            &[0, 4],
            &[0, 1, 2, 3],
            vec![values("v", Association::Point, 4)],
        )
        .unwrap();
        assert_eq!(data.tets, vec![[0, 1, 2, 3]]);
        assert_eq!(data.arrays[0].values, vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(data.cell_counts.get(&10), Some(&1));
    }

    #[test]
    fn bad_lists_are_refused_naming_the_entry() {
        let message = |r: Result<MeshData>| r.unwrap_err().to_string();
        for (offsets, connectivity, arrays, expected) in [
            (
                &[0u64, 4][..],
                &[0u64, 1, 2, 9][..],
                vec![],
                "entry 3: cell 0 references point 9",
            ),
            (
                &[1, 4],
                &[0, 1, 2, 3],
                vec![],
                "entry 0: offsets start at 1",
            ),
            (
                &[0, 4, 3],
                &[0, 1, 2, 3],
                vec![],
                "entry 2: offsets decrease at cell 1",
            ),
            (
                &[0, 3],
                &[0, 1, 2, 3],
                vec![],
                "the last offset is 3 but the connectivity has 4",
            ),
            (
                &[0, 4],
                &[0, 1, 2, 3],
                vec![values("v", Association::Point, 3)],
                "array 'v' has 3 values: 4 points",
            ),
            (
                &[0, 4],
                &[0, 1, 2, 3],
                vec![values("c", Association::Cell, 2)],
                "array 'c' has 2 values: 1 cells",
            ),
            (
                &[0, 4],
                &[0, 1, 2, 3],
                vec![
                    values("v", Association::Point, 4),
                    values("v", Association::Point, 4),
                ],
                "array 'v' is given twice",
            ),
        ] {
            let text = message(one_tet(offsets, connectivity, arrays));
            assert!(text.starts_with("mesh in memory: "), "{text}");
            assert!(text.contains(expected), "{text} should say {expected}");
        }
        let points = [[0.0, f64::NAN, 0.0]];
        let text = message(from_cells(
            Path::new("m"),
            &points,
            (&[0], &[], &[]),
            vec![],
        ));
        assert!(text.contains("entry 0: point 0"), "{text}");
    }

    #[test]
    fn a_lattice_checks_its_arrays_against_its_points_and_cells() {
        let lattice = |dims| Lattice {
            dims,
            ..Lattice::default()
        };
        let data = from_lattice(
            Path::new("grid"),
            lattice([3, 2, 2]),
            vec![
                values("p", Association::Point, 12),
                values("c", Association::Cell, 2),
            ],
        )
        .unwrap();
        assert_eq!(data.lattice.unwrap().dims, [3, 2, 2]);
        let wrong = from_lattice(
            Path::new("grid"),
            lattice([3, 2, 2]),
            vec![values("p", Association::Point, 11)],
        );
        assert!(wrong.unwrap_err().to_string().contains("12 points"));
        assert!(from_lattice(Path::new("grid"), lattice([0, 2, 2]), vec![]).is_err());
    }
}
