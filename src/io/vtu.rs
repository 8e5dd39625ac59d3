//! VTK XML UnstructuredGrid (`.vtu`): points (Float32 or Float64), cells (connectivity,
//! offsets and types of any integer type), point and cell arrays, in every encoding that
//! [`super::vtk_xml`] decodes. Pieces are appended one after the other (their node numbers
//! shifted; nodes shared between pieces are not welded). Cells are classified as in the
//! legacy reader: tets kept, cells of dimension 0 to 2 skipped and counted, other volume
//! cells refused with their types and counts.

use std::path::Path;

use glam::DVec3;

use super::vtk_legacy::collect_tets;
use super::vtk_xml::{Section, parse_document};
use super::{Association, DataArray, MeshData, read_file};
use crate::error::{Error, Place, Result};

pub fn read(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    parse(path, &bytes)
}

/// Parses the bytes of a `.vtu` file (`path` names it in errors).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let document = parse_document(path, bytes)?;
    if document.file_type != "UnstructuredGrid" {
        return Err(Error::unsupported(
            path,
            format!(
                "VTKFile type '{}': this reader takes UnstructuredGrid (.vtu)",
                document.file_type
            ),
        ));
    }
    if document.pieces.is_empty() {
        return Err(Error::parse(path, Place::File, "no Piece"));
    }
    let mut data = MeshData::default();
    let (mut offsets, mut connectivity, mut types) = (vec![0u64], Vec::new(), Vec::new());
    // Where each cell's connectivity was read, for error places.
    let mut cell_places: Vec<(usize, usize)> = Vec::new();
    let mut types_place = Place::File;
    for (p, piece) in document.pieces.iter().enumerate() {
        let count = |name: &str| -> Result<usize> {
            piece
                .get(name)
                .and_then(|v| v.trim().parse().ok())
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        Place::Byte(piece.at),
                        format!("Piece {p}: {name} is missing or not a count"),
                    )
                })
        };
        let (n_points, n_cells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
        let in_piece = |section: Section| {
            document
                .arrays
                .iter()
                .filter(move |a| a.piece == p && a.section == section)
        };
        let base = data.nodes.len() as u64;
        let points = in_piece(Section::Points).next().ok_or_else(|| {
            Error::parse(
                path,
                Place::Byte(piece.at),
                format!("Piece {p} has no Points"),
            )
        })?;
        if points.components != 3 {
            return Err(Error::parse(
                path,
                Place::Byte(points.at),
                format!("Points have {} components, expected 3", points.components),
            ));
        }
        let overflow = || {
            Error::parse(
                path,
                Place::Byte(piece.at),
                format!("Piece {p}: {n_points} points or {n_cells} cells overflow"),
            )
        };
        let (xyz, start) = document.values(
            path,
            points,
            Some(n_points.checked_mul(3).ok_or_else(overflow)?),
        )?;
        if let Some(i) = xyz.iter().position(|v| !v.is_finite()) {
            return Err(Error::parse(
                path,
                Place::Byte(start + i * points.scalar.width()),
                format!("point {} has a non-finite coordinate", i / 3),
            ));
        }
        data.nodes
            .extend(xyz.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])));
        let cell_array = |name: &str| {
            in_piece(Section::Cells)
                .find(|a| a.name == name)
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        Place::Byte(piece.at),
                        format!("Piece {p}: Cells has no '{name}' array"),
                    )
                })
        };
        if in_piece(Section::Cells).any(|a| a.name == "faces") {
            return Err(Error::unsupported(
                path,
                format!("Piece {p}: polyhedron cells (faces) are not supported yet"),
            ));
        }
        let integers = |name: &str, count: Option<usize>| -> Result<(Vec<u64>, usize, usize)> {
            let entry = cell_array(name)?;
            let (values, start) = document.values(path, entry, count)?;
            let width = entry.scalar.width();
            let list = values
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    if v >= 0.0 && v.fract() == 0.0 && v < 2f64.powi(53) {
                        Ok(v as u64)
                    } else {
                        Err(Error::parse(
                            path,
                            Place::Byte(start + i * width),
                            format!("{name} entry {i} is {v}, not an index"),
                        ))
                    }
                })
                .collect::<Result<Vec<u64>>>()?;
            Ok((list, start, width))
        };
        let (ends, ends_at, _) = integers("offsets", Some(n_cells))?;
        let (cell_types, types_at, _) = integers("types", Some(n_cells))?;
        let (nodes, nodes_at, node_width) = integers("connectivity", None)?;
        types_place = Place::Byte(types_at);
        let mut previous = 0;
        for (c, &end) in ends.iter().enumerate() {
            if end < previous || end as usize > nodes.len() {
                return Err(Error::parse(
                    path,
                    Place::Byte(ends_at),
                    format!(
                        "Piece {p}: cell {c} ends at {end}, outside 0..={} or before the cell before it",
                        nodes.len()
                    ),
                ));
            }
            previous = end;
        }
        if let Some(i) = nodes.iter().position(|&n| n >= n_points as u64) {
            return Err(Error::parse(
                path,
                Place::Byte(nodes_at + i * node_width),
                format!(
                    "Piece {p}: connectivity entry {i} references point {} but the piece has {n_points} points",
                    nodes[i]
                ),
            ));
        }
        let shift = connectivity.len() as u64;
        let mut start_of_cell = 0;
        for &end in &ends {
            offsets.push(shift + end);
            cell_places.push((nodes_at + start_of_cell as usize * node_width, node_width));
            start_of_cell = end;
        }
        connectivity.extend(nodes.iter().map(|&n| n + base));
        types.extend(cell_types);
        for (section, association, tuples) in [
            (Section::PointData, Association::Point, n_points),
            (Section::CellData, Association::Cell, n_cells),
        ] {
            for entry in in_piece(section) {
                let count = tuples.checked_mul(entry.components).ok_or_else(overflow)?;
                let (values, start) = document.values(path, entry, Some(count))?;
                let first_non_finite = values
                    .iter()
                    .position(|v| !v.is_finite())
                    .map(|i| (i, Place::Byte(start + i * entry.scalar.width())));
                match data
                    .arrays
                    .iter_mut()
                    .find(|a| a.name == entry.name && a.association == association)
                {
                    Some(array) if p > 0 => {
                        let offset = array.values.len();
                        array.values.extend(values);
                        if array.first_non_finite.is_none() {
                            array.first_non_finite =
                                first_non_finite.map(|(i, place)| (offset + i, place));
                        }
                    }
                    _ => data.arrays.push(DataArray {
                        name: entry.name.clone(),
                        association,
                        components: entry.components,
                        values,
                        first_non_finite,
                    }),
                }
            }
        }
    }
    collect_tets(
        path,
        &mut data,
        (&offsets, &connectivity, &types),
        &|c, k| {
            let (at, width) = cell_places[c];
            Place::Byte(at + k * width)
        },
        types_place,
    )?;
    Ok(data)
}

/// Writes tets with point arrays as an UnstructuredGrid: appended raw little-endian data
/// with a UInt64 header, Float64 points and values, Int64 connectivity and offsets. The
/// blocks are streamed to the file, never held in memory.
pub fn write(
    path: &Path,
    nodes: &[DVec3],
    tets: &[[u32; 4]],
    point_arrays: &[(&str, &[f64])],
) -> Result<()> {
    use super::vtk_xml::xml_escape;
    // (type, name, components, bytes) of each block, in file order.
    let mut blocks: Vec<(&str, String, usize, usize)> = point_arrays
        .iter()
        .map(|(name, values)| ("Float64", xml_escape(name), 1, 8 * values.len()))
        .collect();
    blocks.push(("Float64", "Points".into(), 3, 24 * nodes.len()));
    blocks.push(("Int64", "connectivity".into(), 1, 32 * tets.len()));
    blocks.push(("Int64", "offsets".into(), 1, 8 * tets.len()));
    blocks.push(("UInt8", "types".into(), 1, tets.len()));
    let mut offset = 0;
    let mut elements = Vec::new();
    for (ty, name, components, bytes) in &blocks {
        elements.push(format!(
            "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{offset}\"/>\n"
        ));
        offset += 8 + bytes;
    }
    let k = point_arrays.len();
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n      <PointData>\n{}      </PointData>\n      <Points>\n{}      </Points>\n      <Cells>\n{}      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _",
        nodes.len(),
        tets.len(),
        elements[..k].concat(),
        elements[k],
        elements[k + 1..].concat()
    );
    super::write_atomically(path, |out| {
        out.write_all(xml.as_bytes())?;
        let header = |out: &mut dyn std::io::Write, block: usize| {
            out.write_all(&(blocks[block].3 as u64).to_le_bytes())
        };
        for (i, (_, values)) in point_arrays.iter().enumerate() {
            header(out, i)?;
            for v in *values {
                out.write_all(&v.to_le_bytes())?;
            }
        }
        header(out, k)?;
        for c in nodes.iter().flat_map(|p| p.to_array()) {
            out.write_all(&c.to_le_bytes())?;
        }
        header(out, k + 1)?;
        for &n in tets.iter().flatten() {
            out.write_all(&i64::from(n).to_le_bytes())?;
        }
        header(out, k + 2)?;
        for c in 1..=tets.len() as i64 {
            out.write_all(&(4 * c).to_le_bytes())?;
        }
        header(out, k + 3)?;
        out.write_all(&vec![10u8; tets.len()])?;
        out.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}
