//! VTK XML UnstructuredGrid (`.vtu`): points (Float32 or Float64), cells (connectivity,
//! offsets and types of any integer type), point and cell arrays, in every encoding that
//! [`super::vtk_xml`] decodes. Pieces are appended one after the other (their node numbers
//! shifted; nodes shared between pieces are not welded). Polyhedra's faces are read from
//! either layout (VTK 9.0–9.3's `faces` and `faceoffsets`, VTK 9.4's `face_connectivity`,
//! `face_offsets`, `polyhedron_to_faces` and `polyhedron_offsets`) into the legacy face
//! stream. Cells are then classified as in the legacy reader: tets kept, the cells of
//! [`crate::mesh::split`] split, cells of dimension 0 to 2 skipped and counted, other volume
//! cells refused with their types and counts.

use std::path::Path;

use glam::DVec3;

use super::cells::collect_tets;
use super::vtk_xml::{Section, parse_document};
use super::{Association, DataArray, MeshData, read_file};
use crate::error::{Error, Place, Result};
use crate::mesh::cell::CellKind;
use crate::mesh::split;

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
        let has = |name: &str| in_piece(Section::Cells).any(|a| a.name == name);
        // Integers of a Cells array; `signed` admits -1 (the old layout's "no faces").
        let read_integers =
            |name: &str, count: Option<usize>, signed: bool| -> Result<(Vec<i64>, usize, usize)> {
                let entry = cell_array(name)?;
                let (values, start) = document.values(path, entry, count)?;
                let width = entry.scalar.width();
                let lowest = if signed { -1.0 } else { 0.0 };
                let list = values
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        if v >= lowest && v.fract() == 0.0 && v < 2f64.powi(53) {
                            Ok(v as i64)
                        } else {
                            Err(Error::parse(
                                path,
                                Place::Byte(start + i * width),
                                format!("{name} entry {i} is {v}, not an index"),
                            ))
                        }
                    })
                    .collect::<Result<Vec<i64>>>()?;
                Ok((list, start, width))
            };
        let integers = |name: &str, count: Option<usize>| -> Result<(Vec<u64>, usize, usize)> {
            let (list, start, width) = read_integers(name, count, false)?;
            Ok((list.into_iter().map(|v| v as u64).collect(), start, width))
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
        let faces = if cell_types.contains(&u64::from(CellKind::Polyhedron.vtk_code())) {
            let shape = (n_points, n_cells, base);
            let faces = if has("faces") {
                let (streams, at, width) = integers("faces", None)?;
                let (ends, ends_at, ends_width) =
                    read_integers("faceoffsets", Some(n_cells), true)?;
                PieceFaces::old_layout(
                    path,
                    p,
                    shape,
                    (streams, Place::Byte(at), width),
                    (ends, Place::Byte(ends_at), ends_width),
                )?
            } else if has("face_connectivity") {
                let array = |name: &str| -> Result<(Vec<u64>, Place, usize)> {
                    let (list, at, width) = integers(name, None)?;
                    Ok((list, Place::Byte(at), width))
                };
                PieceFaces::new_layout(
                    path,
                    p,
                    shape,
                    [
                        array("face_connectivity")?,
                        array("face_offsets")?,
                        array("polyhedron_to_faces")?,
                        array("polyhedron_offsets")?,
                    ],
                )?
            } else {
                return Err(Error::parse(
                    path,
                    Place::Byte(piece.at),
                    format!(
                        "Piece {p} has polyhedron cells but its Cells give no faces ('faces' and 'faceoffsets', or 'face_connectivity', 'face_offsets', 'polyhedron_to_faces' and 'polyhedron_offsets')"
                    ),
                ));
            };
            Some(faces)
        } else {
            None
        };
        let mut start_of_cell = 0;
        for (c, &end) in ends.iter().enumerate() {
            // A polyhedron's connectivity becomes its face stream, as in legacy files.
            match faces
                .as_ref()
                .filter(|_| cell_types[c] == u64::from(CellKind::Polyhedron.vtk_code()))
            {
                Some(faces) => {
                    let (stream, place) = faces.stream(c).ok_or_else(|| {
                        Error::parse(
                            path,
                            types_place,
                            format!("Piece {p}: cell {c} is a polyhedron but has no faces"),
                        )
                    })?;
                    connectivity.extend_from_slice(stream);
                    cell_places.push(place);
                }
                None => {
                    let cell = &nodes[start_of_cell as usize..end as usize];
                    connectivity.extend(cell.iter().map(|&n| n + base));
                    cell_places.push((nodes_at + start_of_cell as usize * node_width, node_width));
                }
            }
            offsets.push(connectivity.len() as u64);
            start_of_cell = end;
        }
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

/// The faces of a piece's polyhedra, from either of VTK's layouts, as face streams (the
/// legacy layout: the number of faces, then each face's number of points and their
/// indices), indices shifted by the nodes of the pieces before.
struct PieceFaces {
    streams: Vec<u64>,
    /// Per cell: its stream's range (empty: no faces) and where it was read, as the byte of
    /// its first entry and the width of one (0 where entries are not laid out in order).
    cells: Vec<((usize, usize), (usize, usize))>,
}

impl PieceFaces {
    /// Cell c's face stream and where it was read, None if it has no faces.
    fn stream(&self, c: usize) -> Option<(&[u64], (usize, usize))> {
        let ((a, b), place) = self.cells[c];
        (b > a).then(|| (&self.streams[a..b], place))
    }

    /// VTK 9.0–9.3's layout: `faces`, every polyhedron's face stream one after the other, and
    /// `faceoffsets`, per cell the end of its stream or -1.
    fn old_layout(
        path: &Path,
        p: usize,
        (n_points, n_cells, base): (usize, usize, u64),
        (faces, faces_at, width): (Vec<u64>, Place, usize),
        (ends, ends_at, ends_width): (Vec<i64>, Place, usize),
    ) -> Result<PieceFaces> {
        let mut out = PieceFaces {
            streams: Vec::with_capacity(faces.len()),
            cells: Vec::with_capacity(n_cells),
        };
        let mut start = 0usize;
        for (c, &end) in ends.iter().enumerate() {
            if end < 0 {
                out.cells.push(((0, 0), (0, 0)));
                continue;
            }
            let end = end as usize;
            if end < start || end > faces.len() {
                return Err(Error::parse(
                    path,
                    entry_place(ends_at, ends_width, c),
                    format!(
                        "Piece {p}: faceoffsets entry {c} is {end}, outside {start}..={}",
                        faces.len()
                    ),
                ));
            }
            let cell_faces =
                split::polyhedron_faces(&faces[start..end], n_points).map_err(|(k, what)| {
                    Error::parse(
                        path,
                        entry_place(faces_at, width, start + k),
                        format!("Piece {p}: cell {c} (a polyhedron): {what}"),
                    )
                })?;
            let at = match entry_place(faces_at, width, start) {
                Place::Byte(at) => at,
                _ => 0,
            };
            out.push(&cell_faces, base, (at, width));
            start = end;
        }
        Ok(out)
    }

    /// A cell's face stream from its `faces`, the point indices shifted by `base`; `place`
    /// where it was read.
    fn push(&mut self, faces: &[&[u64]], base: u64, place: (usize, usize)) {
        let first = self.streams.len();
        self.streams.push(faces.len() as u64);
        for face in faces {
            self.streams.push(face.len() as u64);
            self.streams.extend(face.iter().map(|&n| n + base));
        }
        self.cells.push(((first, self.streams.len()), place));
    }

    /// VTK 9.4's layout: `face_connectivity` with `face_offsets` (each face's end), and
    /// `polyhedron_to_faces` with `polyhedron_offsets` (each cell's end among them).
    fn new_layout(
        path: &Path,
        p: usize,
        (n_points, n_cells, base): (usize, usize, u64),
        [points, face_ends, to_faces, cell_ends]: [(Vec<u64>, Place, usize); 4],
    ) -> Result<PieceFaces> {
        let byte =
            |(_, place, width): &(Vec<u64>, Place, usize), i: usize| entry_place(*place, *width, i);
        let ends_within = |name: &str, array: &(Vec<u64>, Place, usize), limit: usize| {
            let mut previous = 0;
            for (i, &end) in array.0.iter().enumerate() {
                if end < previous || end as usize > limit {
                    return Err(Error::parse(
                        path,
                        byte(array, i),
                        format!(
                            "Piece {p}: {name} entry {i} is {end}, outside {previous}..={limit}"
                        ),
                    ));
                }
                previous = end;
            }
            Ok(())
        };
        ends_within("face_offsets", &face_ends, points.0.len())?;
        ends_within("polyhedron_offsets", &cell_ends, to_faces.0.len())?;
        if cell_ends.0.len() != n_cells {
            return Err(Error::parse(
                path,
                cell_ends.1,
                format!(
                    "Piece {p}: polyhedron_offsets has {} entries for {n_cells} cells",
                    cell_ends.0.len()
                ),
            ));
        }
        if let Some(i) = points.0.iter().position(|&n| n >= n_points as u64) {
            return Err(Error::parse(
                path,
                byte(&points, i),
                format!(
                    "Piece {p}: face_connectivity entry {i} references point {} but the piece has {n_points} points",
                    points.0[i]
                ),
            ));
        }
        let n_faces = face_ends.0.len();
        let face = |f: usize| {
            let start = if f == 0 {
                0
            } else {
                face_ends.0[f - 1] as usize
            };
            &points.0[start..face_ends.0[f] as usize]
        };
        let mut out = PieceFaces {
            streams: Vec::new(),
            cells: Vec::with_capacity(n_cells),
        };
        // How many polyhedra use each face: at most two, which bounds the streams by the
        // arrays' own sizes.
        let mut uses = vec![0u8; n_faces];
        let mut start = 0;
        for &end in &cell_ends.0 {
            let (a, end) = (start, end as usize);
            start = end;
            let mut cell_faces = Vec::with_capacity(end - a);
            for i in a..end {
                let f = to_faces.0[i] as usize;
                if f >= n_faces {
                    return Err(Error::parse(
                        path,
                        byte(&to_faces, i),
                        format!(
                            "Piece {p}: polyhedron_to_faces entry {i} is face {f} but there are {n_faces}"
                        ),
                    ));
                }
                uses[f] += 1;
                if uses[f] > 2 {
                    return Err(Error::parse(
                        path,
                        byte(&to_faces, i),
                        format!(
                            "Piece {p}: polyhedron_to_faces entry {i} uses face {f} a third time (a face bounds at most two cells)"
                        ),
                    ));
                }
                cell_faces.push(face(f));
            }
            if cell_faces.is_empty() {
                out.cells.push(((0, 0), (0, 0)));
                continue;
            }
            let at = match byte(&to_faces, a) {
                Place::Byte(at) => at,
                _ => 0,
            };
            out.push(&cell_faces, base, (at, 0));
        }
        Ok(out)
    }
}

/// The place of entry i of an array read at `place` with entries of `width` bytes.
fn entry_place(place: Place, width: usize, i: usize) -> Place {
    match place {
        Place::Byte(at) => Place::Byte(at + i * width),
        other => other,
    }
}
