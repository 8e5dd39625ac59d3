//! Gmsh meshes (`.msh`): format 4.1 and 2.2, ASCII and binary (either byte order).
//!
//! - Node tags may be sparse and in any order; nodes are numbered in the order they are
//!   stored, and elements refer to them by tag.
//! - Elements are classified through their VTK cell types (so that counts, skipped cells and
//!   refusals read as for VTK files): tetrahedra are kept, hexahedra, prisms, pyramids and
//!   their quadratic forms split ([`crate::mesh::split`]), points, lines and surfaces
//!   skipped and counted, other volume elements refused with their types and counts.
//! - `$NodeData` and `$ElementData` views become point and cell arrays named by the view's
//!   first string tag. A view repeated at later time steps is named `NAME#STEP` (its integer
//!   tag); the partitions of one step are one array; entities a view leaves out are NaN
//!   (refused with the view's place if rendered).
//! - Other sections (`$PhysicalNames`, `$Entities`, `$Periodic`, ...) are skipped.
//! - Binary data follows the layout of the Gmsh reference manual: in 4.1, counts and tags of
//!   nodes and elements are `size_t` (the header's data size, 8), entity tags `int`; in 2.2
//!   everything is `int`; view data is `int` tag + `double` values in both.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::cells::collect_tets;
use super::scanner::Scanner;
use super::{Association, DataArray, MeshData, read_file};
use crate::error::{Error, Place, Result};
use crate::mesh::cell::CellKind;

/// For a Gmsh element type: its number of nodes and the VTK cell type it corresponds to.
fn element_kind(gmsh_type: i64) -> Option<(usize, u8)> {
    Some(match gmsh_type {
        1 => (2, 3),
        2 => (3, 5),
        3 => (4, 9),
        4 => (4, 10),
        5 => (8, 12),
        6 => (6, 13),
        7 => (5, 14),
        8 => (3, 21),
        9 => (6, 22),
        10 => (9, 28),
        11 => (10, 24),
        12 => (27, 29),
        13 => (18, 32),
        14 => (14, 74),
        15 => (1, 1),
        16 => (8, 23),
        17 => (20, 25),
        18 => (15, 26),
        19 => (13, 27),
        // Higher-order triangles (2D), lines (1D), tets and hexahedra (3D): Lagrange cells.
        20 => (9, 69),
        21 => (10, 69),
        22 => (12, 69),
        23 => (15, 69),
        24 => (15, 69),
        25 => (21, 69),
        26 => (4, 68),
        27 => (5, 68),
        28 => (6, 68),
        29 => (20, 71),
        30 => (35, 71),
        31 => (56, 71),
        92 => (64, 72),
        93 => (125, 72),
        _ => return None,
    })
}

/// Reading numbers in the file's encoding.
struct Reader<'a> {
    s: Scanner<'a>,
    binary: bool,
    little_endian: bool,
    /// Width of `size_t` in a 4.1 binary file.
    size_width: usize,
}

impl<'a> Reader<'a> {
    fn error(&self, at: usize, message: impl Into<String>) -> Error {
        self.s.error_at(at, message)
    }

    fn fixed<const N: usize>(&mut self, what: &str) -> Result<([u8; N], usize)> {
        let (bytes, at) = self.s.bytes(N, what)?;
        let mut raw: [u8; N] = bytes.try_into().expect("N bytes");
        if !self.little_endian {
            raw.reverse();
        }
        Ok((raw, at))
    }

    /// An integer: a token in ASCII, `width` bytes (4 or 8, signed) in binary.
    fn integer(&mut self, width: usize, what: &str) -> Result<(i64, usize)> {
        if self.binary {
            if width == 8 {
                let (raw, at) = self.fixed::<8>(what)?;
                Ok((i64::from_le_bytes(raw), at))
            } else {
                let (raw, at) = self.fixed::<4>(what)?;
                Ok((i64::from(i32::from_le_bytes(raw)), at))
            }
        } else {
            let (text, at) = self.s.expect_token(what)?;
            let value = text
                .parse::<i64>()
                .map_err(|_| self.error(at, format!("expected {what}, found '{text}'")))?;
            Ok((value, at))
        }
    }

    fn int(&mut self, what: &str) -> Result<(i64, usize)> {
        self.integer(4, what)
    }

    fn size(&mut self, what: &str) -> Result<(i64, usize)> {
        self.integer(self.size_width, what)
    }

    /// A non-negative count (`size_t` in 4.1 binary, else `int` or text) of items that take
    /// at least `tokens` numbers in ASCII or `bytes` bytes in binary, checked against what
    /// remains of the file.
    fn count(&mut self, what: &str, tokens: usize, bytes: usize) -> Result<usize> {
        let (n, at) = self.size(what)?;
        let n = usize::try_from(n)
            .map_err(|_| self.error(at, format!("{what} is {n}, not a count")))?;
        if self.binary {
            self.s.check_room(n, bytes, what)?;
        } else {
            self.s.check_room(n.saturating_mul(tokens), 0, what)?;
        }
        Ok(n)
    }

    /// A count written as text even in binary files (2.2's `$Nodes` and `$Elements`).
    fn text_count(&mut self, what: &str, tokens: usize, bytes: usize) -> Result<usize> {
        let binary = self.binary;
        self.binary = false;
        let n = self.count(what, 0, 0);
        self.binary = binary;
        let n = n?;
        if binary {
            self.s.start_binary_block();
            self.s.check_room(n, bytes, what)?;
        } else {
            self.s.check_room(n.saturating_mul(tokens), 0, what)?;
        }
        Ok(n)
    }

    fn double(&mut self, what: &str) -> Result<(f64, usize)> {
        if self.binary {
            let (raw, at) = self.fixed::<8>(what)?;
            Ok((f64::from_le_bytes(raw), at))
        } else {
            let (text, at) = self.s.expect_token(what)?;
            let value = text
                .parse::<f64>()
                .map_err(|_| self.error(at, format!("expected {what}, found '{text}'")))?;
            Ok((value, at))
        }
    }

    /// The `$EndNAME` line closing a section.
    fn end(&mut self, section: &str) -> Result<()> {
        let at = self.s.pos();
        match self.s.token() {
            Some((t, _)) if t == format!("$End{section}").as_bytes() => Ok(()),
            Some((t, at)) => Err(self.error(
                at,
                format!(
                    "expected $End{section}, found '{}' (the section holds more or fewer records than it announces)",
                    String::from_utf8_lossy(t)
                ),
            )),
            None => Err(self.error(at, format!("unexpected end of file: expected $End{section}"))),
        }
    }

    /// Skips a section's content up to and including its `$EndNAME` line.
    fn skip_section(&mut self, section: &str, at: usize) -> Result<()> {
        let end = format!("\n$End{section}");
        let rest = self.s.bytes_from(self.s.pos());
        let offset = rest
            .windows(end.len())
            .position(|w| w == end.as_bytes())
            .ok_or_else(|| self.error(at, format!("${section} has no $End{section}")))?;
        self.s.bytes(offset + end.len(), section)?;
        Ok(())
    }
}

/// Nodes by tag: a dense table over the tag range when it is not much wider than the
/// number of nodes, else a hash map.
#[derive(Default)]
struct NodeTable {
    /// (tag, where) of each node in storage order, until [`NodeTable::finish`].
    read: Vec<(i64, usize)>,
    dense: Option<(i64, Vec<u32>)>,
    sparse: HashMap<i64, u32>,
}

impl NodeTable {
    fn push(&mut self, tag: i64, at: usize) {
        self.read.push((tag, at));
    }

    /// Builds the lookup; refuses a tag given twice.
    fn finish(&mut self, r: &Reader) -> Result<()> {
        let (min, max) = self
            .read
            .iter()
            .fold((i64::MAX, i64::MIN), |(lo, hi), &(t, _)| {
                (lo.min(t), hi.max(t))
            });
        let n = self.read.len();
        let twice = |tag: i64, at: usize| r.error(at, format!("node tag {tag} appears twice"));
        if n > 0 && max.abs_diff(min) <= 4 * n as u64 + 1024 {
            let mut table = vec![u32::MAX; (max - min + 1) as usize];
            for (i, &(tag, at)) in self.read.iter().enumerate() {
                let slot = &mut table[(tag - min) as usize];
                if *slot != u32::MAX {
                    return Err(twice(tag, at));
                }
                *slot = i as u32;
            }
            self.dense = Some((min, table));
        } else {
            for (i, &(tag, at)) in self.read.iter().enumerate() {
                if self.sparse.insert(tag, i as u32).is_some() {
                    return Err(twice(tag, at));
                }
            }
        }
        self.read = Vec::new();
        Ok(())
    }

    fn index(&self, tag: i64) -> Option<u32> {
        match &self.dense {
            Some((min, table)) => tag
                .checked_sub(*min)
                .and_then(|k| usize::try_from(k).ok())
                .and_then(|k| table.get(k))
                .copied()
                .filter(|&i| i != u32::MAX),
            None => self.sparse.get(&tag).copied(),
        }
    }

    /// Every (tag, storage index) of the table.
    fn entries(&self) -> Box<dyn Iterator<Item = (i64, u32)> + '_> {
        match &self.dense {
            Some((min, table)) => Box::new(
                table
                    .iter()
                    .enumerate()
                    .filter(|&(_, &i)| i != u32::MAX)
                    .map(move |(k, &i)| (min + k as i64, i)),
            ),
            None => Box::new(self.sparse.iter().map(|(&tag, &i)| (tag, i))),
        }
    }

    /// Whether `other`, with node positions `other_positions`, holds exactly the nodes of
    /// this table at `positions`: the same tags at the same places (tags are unique in
    /// both, so equal counts and every tag found make a bijection).
    fn same_nodes(
        &self,
        positions: &[DVec3],
        other: &NodeTable,
        other_positions: &[DVec3],
    ) -> bool {
        positions.len() == other_positions.len()
            && other.entries().all(|(tag, i)| {
                self.index(tag)
                    .is_some_and(|j| positions[j as usize] == other_positions[i as usize])
            })
    }

    fn get(&self, r: &Reader, tag: i64, at: usize, element: i64) -> Result<u64> {
        self.index(tag).map(u64::from).ok_or_else(|| {
            r.error(
                at,
                format!(
                    "element {element} references node tag {tag}, which no $Nodes block defines"
                ),
            )
        })
    }
}

/// Elements as VTK-style lists: node indices, offsets, VTK types, element tags and where
/// each was read.
#[derive(Default)]
struct Elements {
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<u64>,
    tags: Vec<i64>,
    places: Vec<usize>,
}

pub fn read(path: &Path) -> Result<MeshData> {
    parse(path, &read_file(path)?)
}

/// Parses the bytes of a `.msh` file (`path` names it in errors).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let mut r = Reader {
        s: Scanner::new(path, bytes),
        binary: false,
        little_endian: true,
        size_width: 4,
    };
    let (first, at) = r.s.expect_token("$MeshFormat")?;
    if first != "$MeshFormat" {
        return Err(r.error(at, format!("expected $MeshFormat, found '{first}'")));
    }
    let (version, at) = r.s.expect_token("the format version")?;
    let version_4 = match version {
        "4.1" => true,
        "2.2" | "2.1" | "2.0" => false,
        other => {
            return Err(Error::unsupported(
                path,
                format!(
                    "MSH format {other} (at {}): meshhaze reads 4.1 and 2.2",
                    r.s.place(at)
                ),
            ));
        }
    };
    let (file_type, at) = r.s.expect_token("the file type (0 ASCII, 1 binary)")?;
    r.binary = match file_type {
        "0" => false,
        "1" => true,
        other => return Err(r.error(at, format!("file type '{other}' (0 or 1 expected)"))),
    };
    let (data_size, at) = r.s.expect_token("the data size")?;
    if data_size != "8" {
        return Err(r.error(
            at,
            format!("data size {data_size}: 8 (double, size_t) expected"),
        ));
    }
    if r.binary {
        r.s.binary = true;
        r.s.start_binary_block();
        let (raw, at) = r.s.bytes(4, "the endianness check")?;
        r.little_endian = match raw {
            [1, 0, 0, 0] => true,
            [0, 0, 0, 1] => false,
            _ => return Err(r.error(at, "the binary check integer is not 1 in either byte order")),
        };
        r.size_width = if version_4 { 8 } else { 4 };
    }
    r.end("MeshFormat")?;

    let mut data = MeshData::default();
    let mut nodes = NodeTable::default();
    let mut elements = Elements::default();
    let mut views: Vec<(View, usize)> = Vec::new();
    let (mut seen_nodes, mut seen_elements) = (false, false);
    while let Some((token, at)) = r.s.token() {
        let name = String::from_utf8_lossy(token).into_owned();
        let Some(section) = name.strip_prefix('$') else {
            return Err(r.error(at, format!("expected a $Section, found '{name}'")));
        };
        if r.binary && version_4 && matches!(section, "Nodes" | "Elements") {
            // 4.1 binary: everything after the section's line is binary.
            r.s.start_binary_block();
        }
        // gmsh writes the mesh again before the views it saves with PostProcessing.SaveMesh
        // 1 (its default): a repeated section must hold the same nodes or elements.
        let repeated = match section {
            "Nodes" => std::mem::replace(&mut seen_nodes, true),
            "Elements" => std::mem::replace(&mut seen_elements, true),
            _ => false,
        };
        match section {
            "Nodes" if repeated => {
                let (mut again, mut table) = (MeshData::default(), NodeTable::default());
                if version_4 {
                    read_nodes_41(&mut r, &mut again, &mut table)?;
                } else {
                    read_nodes_22(&mut r, &mut again, &mut table)?;
                }
                if !nodes.same_nodes(&data.nodes, &table, &again.nodes) {
                    return Err(r.error(
                        at,
                        "a second $Nodes section with other nodes: meshhaze reads one mesh per file",
                    ));
                }
            }
            "Elements" if repeated => {
                let mut again = Elements::default();
                if version_4 {
                    read_elements_41(&mut r, &nodes, &mut again)?;
                } else {
                    read_elements_22(&mut r, &nodes, &mut again)?;
                }
                let same = again.types == elements.types
                    && again.connectivity == elements.connectivity
                    && again.tags == elements.tags;
                if !same {
                    return Err(r.error(
                        at,
                        "a second $Elements section with other elements: meshhaze reads one mesh per file",
                    ));
                }
            }
            "Nodes" if version_4 => read_nodes_41(&mut r, &mut data, &mut nodes)?,
            "Nodes" => read_nodes_22(&mut r, &mut data, &mut nodes)?,
            "Elements" if version_4 => read_elements_41(&mut r, &nodes, &mut elements)?,
            "Elements" => read_elements_22(&mut r, &nodes, &mut elements)?,
            "NodeData" | "ElementData" => {
                views.push((read_view(&mut r, section)?, at));
            }
            other => {
                let other = other.to_string();
                r.skip_section(&other, at)?;
                continue;
            }
        }
        r.end(section)?;
    }
    if data.nodes.is_empty() {
        return Err(Error::parse(path, Place::File, "no $Nodes section"));
    }
    elements.offsets.push(elements.connectivity.len() as u64);
    // Element tags are looked up only for element views.
    let element_index: HashMap<i64, usize> = if views
        .iter()
        .any(|(v, _)| v.association == Association::Cell)
    {
        elements
            .tags
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, i))
            .collect()
    } else {
        HashMap::new()
    };
    let counts = (data.nodes.len(), elements.tags.len());
    data.arrays = views_to_arrays(&r, views, &nodes, &element_index, counts, bytes.len())?;
    // Gmsh numbers the mid-edge nodes of quadratic cells its own way: put them in VTK's
    // order (a 10-node tet's last two are swapped).
    for (c, &cell_type) in elements.types.iter().enumerate() {
        let Ok(code) = u8::try_from(cell_type) else {
            continue;
        };
        let order: &[usize] = match CellKind::from_vtk(code) {
            CellKind::QuadraticTetra => &GMSH_TETRA10_AS_VTK,
            CellKind::QuadraticHexahedron => &GMSH_HEXAHEDRON20_AS_VTK,
            CellKind::QuadraticWedge => &GMSH_WEDGE15_AS_VTK,
            CellKind::QuadraticPyramid => &GMSH_PYRAMID13_AS_VTK,
            _ => continue,
        };
        let first = elements.offsets[c] as usize;
        let cell = &mut elements.connectivity[first..first + order.len()];
        let mut gmsh = [0u64; 20];
        gmsh[..cell.len()].copy_from_slice(cell);
        for (slot, &k) in cell.iter_mut().zip(order) {
            *slot = gmsh[k];
        }
    }
    let places = &elements.places;
    collect_tets(
        path,
        &mut data,
        (&elements.offsets, &elements.connectivity, &elements.types),
        &|c, _| r.s.place(places[c]),
        Place::File,
    )?;
    Ok(data)
}

/// VTK's node k of a quadratic cell is Gmsh's node `..._AS_VTK[k]`: a 10-node tet's edges
/// (1,3) and (2,3) are Gmsh's 9 and 8; a 20-node hexahedron's edges (VTK: the bottom ring,
/// the top ring, the verticals) are Gmsh's (0,1) (0,3) (0,4) (1,2) (1,5) (2,3) (2,6) (3,7)
/// (4,5) (4,7) (5,6) (6,7); a 15-node wedge's (VTK: (0,1) (1,2) (2,0) (3,4) (4,5) (5,3) (0,3)
/// (1,4) (2,5)) are Gmsh's (0,1) (0,2) (0,3) (1,2) (1,4) (2,5) (3,4) (3,5) (4,5); a 13-node
/// pyramid's (VTK: the base's ring (0,1) (1,2) (2,3) (3,0), then (0,4) (1,4) (2,4) (3,4)) are
/// Gmsh's (0,1) (0,3) (0,4) (1,2) (1,4) (2,3) (2,4) (3,4).
const GMSH_TETRA10_AS_VTK: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];
const GMSH_HEXAHEDRON20_AS_VTK: [usize; 20] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
];
const GMSH_WEDGE15_AS_VTK: [usize; 15] = [0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11];
const GMSH_PYRAMID13_AS_VTK: [usize; 13] = [0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12];

fn read_nodes_41(r: &mut Reader, data: &mut MeshData, table: &mut NodeTable) -> Result<()> {
    let blocks = r.count("the number of node blocks", 4, 20)?;
    let total = r.count("the number of nodes", 4, 32)?;
    r.size("the smallest node tag")?;
    r.size("the largest node tag")?;
    data.nodes.reserve(total);
    for _ in 0..blocks {
        let (dim, _) = r.int("the entity dimension")?;
        r.int("the entity tag")?;
        let (parametric, at) = r.int("the parametric flag")?;
        let n = r.count("the number of nodes in the block", 4, 32)?;
        let extra = match (parametric, dim) {
            (0, _) => 0,
            (1, 0..=3) => dim as usize,
            _ => {
                return Err(r.error(
                    at,
                    format!("parametric flag {parametric} on an entity of dimension {dim}"),
                ));
            }
        };
        let mut tags = Vec::with_capacity(n);
        for _ in 0..n {
            tags.push(r.size("a node tag")?);
        }
        for (tag, at) in tags {
            let mut xyz = [0.0; 3];
            for c in &mut xyz {
                *c = r.double("a coordinate")?.0;
            }
            for _ in 0..extra {
                r.double("a parametric coordinate")?;
            }
            if !xyz.iter().all(|c| c.is_finite()) {
                return Err(r.error(at, format!("node {tag} has a non-finite coordinate")));
            }
            table.push(tag, at);
            data.nodes.push(DVec3::from(xyz));
        }
    }
    table.finish(r)?;
    if data.nodes.len() != total {
        return Err(r.error(
            r.s.pos(),
            format!(
                "the blocks hold {} nodes but the header announces {total}",
                data.nodes.len()
            ),
        ));
    }
    Ok(())
}

fn read_nodes_22(r: &mut Reader, data: &mut MeshData, table: &mut NodeTable) -> Result<()> {
    let n = r.text_count("the number of nodes", 4, 28)?;
    data.nodes.reserve(n);
    for _ in 0..n {
        let (tag, at) = r.int("a node tag")?;
        let mut xyz = [0.0; 3];
        for c in &mut xyz {
            *c = r.double("a coordinate")?.0;
        }
        if !xyz.iter().all(|c| c.is_finite()) {
            return Err(r.error(at, format!("node {tag} has a non-finite coordinate")));
        }
        table.push(tag, at);
        data.nodes.push(DVec3::from(xyz));
    }
    table.finish(r)
}

/// The node count and VTK type of a Gmsh element type, or an error naming it.
fn kind_of(r: &Reader, gmsh_type: i64, at: usize) -> Result<(usize, u8)> {
    element_kind(gmsh_type).ok_or_else(|| {
        r.error(
            at,
            format!("element type {gmsh_type} is not a Gmsh type meshhaze knows"),
        )
    })
}

fn read_elements_41(r: &mut Reader, nodes: &NodeTable, out: &mut Elements) -> Result<()> {
    let blocks = r.count("the number of element blocks", 4, 20)?;
    let total = r.count("the number of elements", 2, 16)?;
    r.size("the smallest element tag")?;
    r.size("the largest element tag")?;
    for _ in 0..blocks {
        r.int("the entity dimension")?;
        r.int("the entity tag")?;
        let (gmsh_type, at) = r.int("the element type")?;
        let (per, vtk) = kind_of(r, gmsh_type, at)?;
        let n = r.count(
            "the number of elements in the block",
            per + 1,
            8 * (per + 1),
        )?;
        for _ in 0..n {
            let (tag, at) = r.size("an element tag")?;
            out.offsets.push(out.connectivity.len() as u64);
            out.types.push(u64::from(vtk));
            out.tags.push(tag);
            out.places.push(at);
            for _ in 0..per {
                let (node, at) = r.size("a node tag")?;
                out.connectivity.push(nodes.get(r, node, at, tag)?);
            }
        }
    }
    if out.tags.len() != total {
        return Err(r.error(
            r.s.pos(),
            format!(
                "the blocks hold {} elements but the header announces {total}",
                out.tags.len()
            ),
        ));
    }
    Ok(())
}

fn read_elements_22(r: &mut Reader, nodes: &NodeTable, out: &mut Elements) -> Result<()> {
    let total = r.text_count("the number of elements", 4, 8)?;
    if r.binary {
        // Blocks: type, count, number of tags; then per element tag, tags, nodes.
        while out.tags.len() < total {
            let (gmsh_type, at) = r.int("the element type")?;
            let (per, vtk) = kind_of(r, gmsh_type, at)?;
            let n = r.count(
                "the number of elements in the block",
                per + 1,
                4 * (per + 1),
            )?;
            let (tag_count, at) = r.int("the number of element tags")?;
            let tag_count = usize::try_from(tag_count)
                .map_err(|_| r.error(at, format!("{tag_count} element tags")))?;
            if out.tags.len() + n > total {
                return Err(r.error(
                    at,
                    format!("the blocks hold more than the {total} elements announced"),
                ));
            }
            for _ in 0..n {
                let (tag, at) = r.int("an element tag")?;
                for _ in 0..tag_count {
                    r.int("an element tag value")?;
                }
                push_element(r, nodes, out, (tag, at), (per, vtk))?;
            }
        }
    } else {
        for _ in 0..total {
            let (tag, at) = r.int("an element tag")?;
            let (gmsh_type, type_at) = r.int("the element type")?;
            let kind = kind_of(r, gmsh_type, type_at)?;
            let (tag_count, _) = r.int("the number of element tags")?;
            for _ in 0..tag_count.max(0) {
                r.int("an element tag value")?;
            }
            push_element(r, nodes, out, (tag, at), kind)?;
        }
    }
    Ok(())
}

fn push_element(
    r: &mut Reader,
    nodes: &NodeTable,
    out: &mut Elements,
    (tag, at): (i64, usize),
    (per, vtk): (usize, u8),
) -> Result<()> {
    out.offsets.push(out.connectivity.len() as u64);
    out.types.push(u64::from(vtk));
    out.tags.push(tag);
    out.places.push(at);
    for _ in 0..per {
        let (node, at) = r.int("a node tag")?;
        out.connectivity.push(nodes.get(r, node, at, tag)?);
    }
    Ok(())
}

/// A `$NodeData` or `$ElementData` block, its entries flat.
struct View {
    name: String,
    association: Association,
    step: i64,
    components: usize,
    /// Per entry: the entity's tag and where the entry is in the file.
    entries: Vec<(i64, usize)>,
    /// `components` values per entry.
    values: Vec<f64>,
}

fn read_view(r: &mut Reader, section: &str) -> Result<View> {
    let association = if section == "NodeData" {
        Association::Point
    } else {
        Association::Cell
    };
    // The tags are text even in binary files.
    let binary = r.binary;
    r.binary = false;
    let string_count = r.s.expect_usize("the number of string tags")?;
    r.s.check_room(string_count, 0, "string tags")?;
    let mut name = String::new();
    for i in 0..string_count {
        r.s.skip_whitespace();
        let at = r.s.pos();
        let (line, _) = r.s.line().ok_or_else(|| {
            r.error(
                at,
                format!("unexpected end of file: expected string tag {i} of {section}"),
            )
        })?;
        if i == 0 {
            name = String::from_utf8_lossy(line)
                .trim()
                .trim_matches('"')
                .to_string();
        }
    }
    let real_count = r.s.expect_usize("the number of real tags")?;
    r.s.check_room(real_count, 0, "real tags")?;
    for _ in 0..real_count {
        r.double("a real tag")?;
    }
    let integer_count = r.s.expect_usize("the number of integer tags")?;
    r.s.check_room(integer_count, 0, "integer tags")?;
    let mut integers = Vec::new();
    for _ in 0..integer_count {
        integers.push(r.int("an integer tag")?);
    }
    let at = r.s.pos();
    let (step, components, entities) = match integers.as_slice() {
        [(step, _), (components, _), (entities, _), ..] => (*step, *components, *entities),
        _ => return Err(r.error(
            at,
            format!(
                "{section} '{name}': fewer than 3 integer tags (time step, components, entities)"
            ),
        )),
    };
    let (Ok(components @ 1..=9), Ok(entities)) =
        (usize::try_from(components), usize::try_from(entities))
    else {
        return Err(r.error(
            at,
            format!("{section} '{name}': {components} components, {entities} entities"),
        ));
    };
    r.binary = binary;
    if binary {
        r.s.start_binary_block();
    }
    r.s.check_room(
        entities.saturating_mul(components + 1),
        if binary { 4 } else { 0 },
        section,
    )?;
    let mut entries = Vec::with_capacity(entities);
    let mut values = Vec::with_capacity(entities * components);
    for _ in 0..entities {
        entries.push(r.int("an entity tag")?);
        for _ in 0..components {
            values.push(r.double("a value")?.0);
        }
    }
    Ok(View {
        name,
        association,
        step,
        components,
        entries,
        values,
    })
}

/// Arrays from the views, entities by tag; a repeated name gets `#STEP`. The partitions of
/// one view (same name, step, association and components) are one array, found in one pass;
/// a view without entries carries no values and makes no array (so a file of many empty
/// views allocates nothing for them), though it still takes its name (a later step of it is
/// `NAME#STEP` as before).
fn views_to_arrays(
    r: &Reader,
    views: Vec<(View, usize)>,
    nodes: &NodeTable,
    elements: &HashMap<i64, usize>,
    (node_count, element_count): (usize, usize),
    file_bytes: usize,
) -> Result<Vec<DataArray>> {
    let mut merged: Vec<(View, usize)> = Vec::new();
    let mut index_of: HashMap<(String, i64, bool, usize), usize> = HashMap::new();
    for (view, at) in views {
        let key = (
            view.name.clone(),
            view.step,
            view.association == Association::Point,
            view.components,
        );
        match index_of.get(&key) {
            Some(&i) => {
                let m = &mut merged[i].0;
                m.entries.extend(view.entries);
                m.values.extend(view.values);
            }
            None => {
                index_of.insert(key, merged.len());
                merged.push((view, at));
            }
        }
    }
    // Each view becomes a dense array of its entity count; views that leave most entities
    // out would take more than any file of their entries needs: refused, not allocated.
    let dense_bytes = merged
        .iter()
        .filter(|(v, _)| !v.entries.is_empty())
        .map(|(v, _)| {
            let size = match v.association {
                Association::Point => node_count,
                Association::Cell => element_count,
            };
            size.saturating_mul(v.components).saturating_mul(8)
        })
        .fold(0usize, usize::saturating_add);
    let budget = file_bytes.saturating_mul(64).saturating_add(64 << 20);
    if dense_bytes > budget {
        return Err(Error::unsupported(
            r.s.path(),
            format!(
                "{} views would take {dense_bytes} bytes as arrays over every node or element, more than 64 times the file's {file_bytes} bytes: their entries cover few of the mesh's nodes and elements",
                merged.len()
            ),
        ));
    }
    let mut arrays: Vec<DataArray> = Vec::new();
    let mut named: std::collections::HashSet<(String, Association)> = Default::default();
    for (view, at) in merged {
        if view.entries.is_empty() {
            named.insert((view.name, view.association));
            continue;
        }
        let (size, index): (usize, Box<dyn Fn(i64) -> Option<usize>>) = match view.association {
            Association::Point => (node_count, Box::new(|t| nodes.index(t).map(|i| i as usize))),
            Association::Cell => (element_count, Box::new(|t| elements.get(&t).copied())),
        };
        let c = view.components;
        let mut values = vec![f64::NAN; size * c];
        let mut first_non_finite = None;
        for (&(tag, place), v) in view.entries.iter().zip(view.values.chunks_exact(c)) {
            if let Some(i) = index(tag) {
                values[i * c..(i + 1) * c].copy_from_slice(v);
                if v.iter().any(|x| !x.is_finite()) && first_non_finite.is_none() {
                    first_non_finite = Some((i * c, r.s.place(place)));
                }
            }
        }
        if first_non_finite.is_none() {
            if let Some(i) = values.iter().position(|v| v.is_nan()) {
                first_non_finite = Some((i, r.s.place(at)));
            }
        }
        let first_of_its_name = named.insert((view.name.clone(), view.association));
        let name = if first_of_its_name {
            view.name
        } else {
            format!("{}#{}", view.name, view.step)
        };
        arrays.push(DataArray {
            name,
            association: view.association,
            components: c,
            values,
            first_non_finite,
        });
    }
    Ok(arrays)
}
