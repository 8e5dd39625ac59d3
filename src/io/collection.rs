//! VTK XML datasets spread over several files: `.pvtu` (the pieces of one mesh) and `.pvd`
//! (a collection of time steps, each of one or more parts).
//!
//! - Pieces and parts are read as `.vtu` files (a `.pvd` part may also be a `.pvtu`; paths
//!   relative to the listing file) and merged: nodes of different parts with exactly equal
//!   coordinates are welded into one (VTK duplicates the nodes on piece interfaces; equal
//!   nodes within one part stay apart), point arrays keep the first part's value of a
//!   welded node, cell arrays follow their cells, an array missing from a part is NaN there,
//!   and cells VTK marks as ghosts (`vtkGhostType` bit 1) are left out.
//! - A `.pvd` step is chosen by its time (`--time T`, which must be one of the listed
//!   times) or its index among the distinct times in increasing order (`--step N`); the
//!   default is the first. The `DataSet` elements may be listed in any order.

use std::path::{Path, PathBuf};

use super::vtk_xml::parse_document;
use super::{Association, DataArray, MeshData, read_file, vtu};
use crate::error::{Error, Place, Result};
use crate::field::parent::NO_PARENT;

/// Which time step of a `.pvd` collection to read.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TimeChoice {
    /// The earliest.
    #[default]
    First,
    /// The step at exactly this time.
    Time(f64),
    /// The N-th distinct time, from 0, in increasing order.
    Step(usize),
}

impl TimeChoice {
    /// From `--time T` (which wins) and `--step N`.
    pub fn from_flags(time: Option<f64>, step: Option<usize>) -> TimeChoice {
        match (time, step) {
            (Some(t), _) => TimeChoice::Time(t),
            (None, Some(n)) => TimeChoice::Step(n),
            (None, None) => TimeChoice::First,
        }
    }

    /// The index of the chosen step among `times` (increasing), if there is one.
    pub fn index(self, times: &[f64]) -> Option<usize> {
        match self {
            TimeChoice::First => (!times.is_empty()).then_some(0),
            TimeChoice::Time(t) => times.iter().position(|&s| s == t),
            TimeChoice::Step(n) => (n < times.len()).then_some(n),
        }
    }
}

/// The listing's directory, for the relative paths in it.
fn base_dir(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new("."))
}

/// Reads a `.pvtu`: its pieces, merged.
pub fn read_pvtu(path: &Path) -> Result<MeshData> {
    read_pvtu_within(path, &mut Listings::default())
}

/// The listings being read, outermost first, and the parts read so far in this load.
#[derive(Default)]
struct Listings {
    chain: Vec<PathBuf>,
    parts: usize,
}

/// The most parts one load reads (listings that name listings that name the same parts
/// again and again would otherwise read them without end).
const MAX_PARTS: usize = 4096;

/// Listings (`.pvtu` inside `.pvtu`, or inside a `.pvd`) nest at most this deep.
const MAX_NESTING: usize = 8;

/// A path as the listings being read are compared: canonical where it exists.
fn identity(path: &Path) -> PathBuf {
    path.canonicalize().unwrap_or_else(|_| path.to_path_buf())
}

/// Reads a `.pvtu` while the listings `open` (outermost first) are being read: a piece that
/// is one of them, or nesting deeper than [`MAX_NESTING`], is refused at the piece.
fn read_pvtu_within(path: &Path, open: &mut Listings) -> Result<MeshData> {
    open.chain.push(identity(path));
    let result = read_listed_pieces(path, open);
    open.chain.pop();
    result
}

fn read_listed_pieces(path: &Path, open: &mut Listings) -> Result<MeshData> {
    let bytes = read_file(path)?;
    let document = parse_document(path, &bytes)?;
    if document.file_type != "PUnstructuredGrid" {
        return Err(Error::unsupported(
            path,
            format!(
                "VTKFile type '{}': a .pvtu lists the pieces of a PUnstructuredGrid",
                document.file_type
            ),
        ));
    }
    let mut sources = Vec::new();
    for piece in &document.pieces {
        let source = piece.get("Source").ok_or_else(|| {
            Error::parse(path, Place::Byte(piece.at), "a Piece without a Source file")
        })?;
        let source = base_dir(path).join(source);
        check_not_open(path, Place::Byte(piece.at), &source, &open.chain)?;
        sources.push(source);
    }
    if sources.is_empty() {
        return Err(Error::parse(path, Place::File, "no Piece"));
    }
    merge(path, &sources, open)
}

/// Refuses a part of `listing` (at `place`) that is a listing being read already, or one
/// that would nest deeper than [`MAX_NESTING`].
fn check_not_open(listing: &Path, place: Place, part: &Path, open: &[PathBuf]) -> Result<()> {
    let chain = |last: &Path| {
        open.iter()
            .map(|p| p.display().to_string())
            .chain([last.display().to_string()])
            .collect::<Vec<_>>()
            .join(" -> ")
    };
    let id = identity(part);
    if open.contains(&id) {
        return Err(Error::parse(
            listing,
            place,
            format!(
                "{} is a listing already being read, a cycle: {}",
                part.display(),
                chain(&id)
            ),
        ));
    }
    let is_listing = part
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pvtu"));
    if is_listing && open.len() >= MAX_NESTING {
        return Err(Error::parse(
            listing,
            place,
            format!(
                "{}: listings nest more than {MAX_NESTING} deep: {}",
                part.display(),
                chain(&id)
            ),
        ));
    }
    Ok(())
}

/// The distinct times of a `.pvd`, increasing, each with the files of its parts.
pub fn timesteps(path: &Path) -> Result<Vec<(f64, Vec<PathBuf>)>> {
    let bytes = read_file(path)?;
    let document = parse_document(path, &bytes)?;
    if document.file_type != "Collection" {
        return Err(Error::unsupported(
            path,
            format!(
                "VTKFile type '{}': a .pvd is a Collection",
                document.file_type
            ),
        ));
    }
    let mut steps: Vec<(f64, Vec<PathBuf>)> = Vec::new();
    for dataset in &document.datasets {
        let bad = |message: String| Error::parse(path, Place::Byte(dataset.at), message);
        let file = dataset
            .get("file")
            .ok_or_else(|| bad("a DataSet without a file".into()))?;
        let time = match dataset.get("timestep") {
            None | Some("") => 0.0,
            Some(text) => text
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite())
                .ok_or_else(|| bad(format!("timestep '{text}' is not a number")))?,
        };
        let file = base_dir(path).join(file);
        match steps.iter_mut().find(|(t, _)| *t == time) {
            Some((_, files)) => files.push(file),
            None => steps.push((time, vec![file])),
        }
    }
    if steps.is_empty() {
        return Err(Error::parse(path, Place::File, "no DataSet"));
    }
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(steps)
}

/// Reads the chosen step of a `.pvd`, its parts merged; returns it with the step's index
/// and time.
pub fn read_pvd(path: &Path, choice: TimeChoice) -> Result<(MeshData, usize, f64)> {
    let steps = timesteps(path)?;
    let listed = || {
        let times: Vec<String> = steps.iter().map(|(t, _)| t.to_string()).collect();
        format!("its {} times are {}", steps.len(), times.join(", "))
    };
    let times: Vec<f64> = steps.iter().map(|(t, _)| *t).collect();
    let index = choice.index(&times).ok_or_else(|| {
        let asked = match choice {
            TimeChoice::Time(t) => format!("no step at time {t}"),
            _ => "no such step (steps count from 0)".to_string(),
        };
        Error::Usage(format!("{}: {asked}; {}", path.display(), listed()))
    })?;
    let (time, files) = &steps[index];
    for file in files {
        let readable = file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("vtu") || e.eq_ignore_ascii_case("pvtu"));
        if !readable {
            return Err(Error::unsupported(
                path,
                format!(
                    "{}: collections of .vtu and .pvtu files only",
                    file.display()
                ),
            ));
        }
    }
    let mut open = Listings {
        chain: vec![identity(path)],
        parts: 0,
    };
    for file in files {
        check_not_open(path, Place::File, file, &open.chain)?;
    }
    Ok((merge(path, files, &mut open)?, index, *time))
}

/// A part's file read as `.vtu` (or `.pvtu`, while the listings `open` are read), without
/// the cells VTK marks as ghosts
/// (`vtkGhostType` bit 1: a duplicate of a cell another piece owns).
fn read_part(file: &Path, open: &mut Listings) -> Result<MeshData> {
    open.parts += 1;
    if open.parts > MAX_PARTS {
        return Err(Error::unsupported(
            file,
            format!(
                "more than {MAX_PARTS} parts in one load, through: {}",
                open.chain
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" -> ")
            ),
        ));
    }
    let is_pvtu = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pvtu"));
    let mut part = if is_pvtu {
        read_pvtu_within(file, open)?
    } else {
        vtu::read(file)?
    };
    let ghost = part
        .arrays
        .iter()
        .find(|a| a.name == "vtkGhostType" && a.association == Association::Cell)
        .map(|a| a.values.clone());
    if let Some(ghost) = ghost {
        let duplicate = |c: u32| ghost.get(c as usize).is_some_and(|&g| (g as u64) & 1 == 1);
        part.retain_tets(|_, cell, _| !duplicate(cell));
    }
    Ok(part)
}

/// The files merged into one mesh (read while the listings `open` are), nodes of different parts with equal coordinates welded
/// (equal nodes within one part stay apart: they may be a crack on purpose). One file is
/// read as it is.
fn merge(listing: &Path, files: &[PathBuf], open: &mut Listings) -> Result<MeshData> {
    let parts: Vec<MeshData> = files
        .iter()
        .map(|f| read_part(f, open))
        .collect::<Result<_>>()?;
    if parts.len() == 1 {
        return Ok(parts.into_iter().next().expect("one part"));
    }
    let mut merged = MeshData::default();
    // Every node of every part, then the welded index of each.
    let all: Vec<glam::DVec3> = parts.iter().flat_map(|p| p.nodes.iter().copied()).collect();
    if u32::try_from(all.len()).is_err() {
        return Err(Error::unsupported(
            listing,
            "the parts hold more than 2^32 nodes",
        ));
    }
    let starts: Vec<usize> = parts
        .iter()
        .scan(0, |at, p| {
            let start = *at;
            *at += p.nodes.len();
            Some(start)
        })
        .collect();
    let part_of = |i: usize| starts.partition_point(|&s| s <= i) - 1;
    let key = |p: glam::DVec3| (p + glam::DVec3::ZERO).to_array().map(f64::to_bits);
    let mut order: Vec<u32> = (0..all.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(all[i as usize]), i));
    let mut welded = vec![0u32; all.len()];
    for run in order.chunk_by(|&a, &b| key(all[a as usize]) == key(all[b as usize])) {
        // In index order: each node joins the first kept node no node of its part has
        // joined yet, or is kept itself.
        let mut kept: Vec<(u32, Vec<usize>)> = Vec::new();
        for &i in run {
            let part = part_of(i as usize);
            match kept.iter_mut().find(|(_, parts)| !parts.contains(&part)) {
                Some((rep, parts)) => {
                    welded[i as usize] = *rep;
                    parts.push(part);
                }
                None => {
                    welded[i as usize] = i;
                    kept.push((i, vec![part]));
                }
            }
        }
    }
    // Kept nodes renumbered in their first appearance.
    let mut index = vec![u32::MAX; all.len()];
    for (i, &w) in welded.iter().enumerate() {
        if w as usize == i {
            index[i] = merged.nodes.len() as u32;
            merged.nodes.push(all[i]);
        }
    }
    let node_of = |global: usize| index[welded[global] as usize];
    let mut node_base = 0;
    let mut cell_base = 0u32;
    let total_cells: usize = parts
        .iter()
        .map(|p| p.cell_counts.values().sum::<usize>())
        .sum();
    if u32::try_from(total_cells).is_err() {
        return Err(Error::unsupported(
            listing,
            "the parts hold more than 2^32 cells",
        ));
    }
    for part in &parts {
        for tet in &part.tets {
            merged
                .tets
                .push(tet.map(|n| node_of(node_base + n as usize)));
        }
        merged
            .tet_cells
            .extend(part.tet_cells.iter().map(|&c| cell_base + c));
        let parent_base = merged.parents.len() as u32;
        if part.tet_parents.is_empty() {
            merged
                .tet_parents
                .extend(std::iter::repeat_n(NO_PARENT, part.tets.len()));
        } else {
            merged
                .tet_parents
                .extend(part.tet_parents.iter().map(|&p| match p {
                    NO_PARENT => NO_PARENT,
                    p => parent_base + p,
                }));
        }
        merged.parents.extend(
            part.parents
                .iter()
                .map(|cell| cell.with_nodes_renamed(|n| node_of(node_base + n as usize))),
        );
        for (&t, &n) in &part.cell_counts {
            *merged.cell_counts.entry(t).or_default() += n;
        }
        for (&t, &n) in &part.split_cells {
            *merged.split_cells.entry(t).or_default() += n;
        }
        merged.skipped_cells += part.skipped_cells;
        merged.polyhedron_tets += part.polyhedron_tets;
        node_base += part.nodes.len();
        cell_base += part.cell_counts.values().sum::<usize>() as u32;
    }
    merged.arrays = merge_arrays(listing, &parts, &welded, &index)?;
    Ok(merged)
}

/// Arrays by name (and association) across parts: point values at the kept nodes, cell
/// values one after the other; NaN where a part lacks the array.
fn merge_arrays(
    listing: &Path,
    parts: &[MeshData],
    welded: &[u32],
    index: &[u32],
) -> Result<Vec<DataArray>> {
    let mut names: Vec<(String, Association, usize)> = Vec::new();
    for part in parts {
        for a in &part.arrays {
            match names
                .iter()
                .find(|(n, s, _)| *n == a.name && *s == a.association)
            {
                Some(&(_, _, c)) if c != a.components => {
                    return Err(Error::unsupported(
                        listing,
                        format!(
                            "array '{}' has {c} components in one piece and {} in another",
                            a.name, a.components
                        ),
                    ));
                }
                Some(_) => {}
                None => names.push((a.name.clone(), a.association, a.components)),
            }
        }
    }
    let nodes = index.iter().filter(|&&i| i != u32::MAX).count();
    let cells: usize = parts
        .iter()
        .map(|p| p.cell_counts.values().sum::<usize>())
        .sum();
    let mut arrays = Vec::new();
    for (name, association, c) in names {
        let size = match association {
            Association::Point => nodes,
            Association::Cell => cells,
        };
        let mut values = vec![f64::NAN; size * c];
        let mut written = vec![false; size];
        let (mut node_base, mut cell_base) = (0, 0);
        for part in parts {
            let found = part
                .arrays
                .iter()
                .find(|a| a.name == name && a.association == association);
            let count = match association {
                Association::Point => part.nodes.len(),
                Association::Cell => part.cell_counts.values().sum(),
            };
            if let Some(a) = found {
                for i in 0..count.min(a.tuples()) {
                    let target = match association {
                        Association::Point => index[welded[node_base + i] as usize] as usize,
                        Association::Cell => cell_base + i,
                    };
                    if !written[target] {
                        written[target] = true;
                        values[target * c..(target + 1) * c]
                            .copy_from_slice(&a.values[i * c..(i + 1) * c]);
                    }
                }
            }
            node_base += part.nodes.len();
            cell_base += match association {
                Association::Point => 0,
                Association::Cell => count,
            };
        }
        let first_non_finite = values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| (i, Place::File));
        arrays.push(DataArray {
            name,
            association,
            components: c,
            values,
            first_non_finite,
        });
    }
    Ok(arrays)
}
