//! VTK XML ImageData (`.vti`): the reader and a writer.
//!
//! The reader takes every encoding [`super::vtk_xml`] decodes. One piece, whose extent is the
//! whole extent; the axes must not be rotated (`Direction` the identity). The writer writes
//! appended raw little-endian Float64 with a UInt64 header (VTK's own default layout,
//! without compression).

use std::path::Path;

use glam::DVec3;

use super::vtk_xml::{Section, numbers, parse_document, xml_escape};
use super::{Association, DataArray, Lattice, MeshData, read_file, write_atomically};
use crate::error::{Error, Place, Result};
use crate::field::grid::{Sampling, VoxelGrid};

pub fn read(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    parse(path, &bytes)
}

/// Parses the bytes of a `.vti` file (`path` names it in errors).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    let document = parse_document(path, bytes)?;
    if document.file_type != "ImageData" {
        return Err(Error::unsupported(
            path,
            format!(
                "VTKFile type '{}': this reader takes ImageData (.vti)",
                document.file_type
            ),
        ));
    }
    let image = document
        .dataset
        .as_ref()
        .ok_or_else(|| bad(0, "no ImageData element".into()))?;
    let at = image.at;
    let extent = image.get("WholeExtent").unwrap_or_default();
    let whole = numbers::<6>(extent)
        .ok_or_else(|| bad(at, format!("WholeExtent '{extent}': expected six integers")))?;
    let vector = |name: &str, default: DVec3| -> Result<DVec3> {
        match image.get(name) {
            None => Ok(default),
            Some(text) => numbers::<3>(text)
                .map(DVec3::from)
                .ok_or_else(|| bad(at, format!("{name} '{text}': expected three numbers"))),
        }
    };
    let origin = vector("Origin", DVec3::ZERO)?;
    let spacing = vector("Spacing", DVec3::ONE)?;
    if let Some(d) = image.get("Direction") {
        if numbers::<9>(d) != Some([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]) {
            return Err(Error::unsupported(
                path,
                format!(
                    "Direction '{d}' (byte {at}): meshhaze reads grids whose axes are x, y and z"
                ),
            ));
        }
    }
    match document.pieces.as_slice() {
        [piece] => {
            let extent = piece.get("Extent").unwrap_or_default();
            if numbers::<6>(extent) != Some(whole) {
                return Err(Error::unsupported(
                    path,
                    format!(
                        "Piece Extent '{extent}' (byte {}) is not the WholeExtent: meshhaze reads files of one whole piece",
                        piece.at
                    ),
                ));
            }
        }
        [] => return Err(bad(at, "no Piece".into())),
        [_, second, ..] => {
            return Err(Error::unsupported(
                path,
                format!(
                    "a second Piece (byte {}): meshhaze reads ImageData files of one piece",
                    second.at
                ),
            ));
        }
    }
    let mut dims = [0usize; 3];
    for k in 0..3 {
        let (a, b) = (whole[2 * k], whole[2 * k + 1]);
        if !(a.is_finite() && b.is_finite()) || a.fract() != 0.0 || b.fract() != 0.0 || b < a {
            return Err(bad(
                at,
                format!("WholeExtent {whole:?}: axis {k} is not an integer range"),
            ));
        }
        // At most 2^32 points along an axis (the product is checked below).
        let span = b - a;
        if span >= 4_294_967_296.0 {
            return Err(bad(
                at,
                format!("WholeExtent {whole:?}: axis {k} spans {span} cells: too many points"),
            ));
        }
        dims[k] = span as usize + 1;
    }
    let lattice = Lattice {
        dims,
        origin: origin + spacing * DVec3::new(whole[0], whole[2], whole[4]),
        spacing,
    };
    let too_large = || bad(at, format!("WholeExtent {whole:?}: too many points"));
    let points = dims
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n))
        .ok_or_else(too_large)?;
    let cells = dims
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n.saturating_sub(1).max(1)))
        .ok_or_else(too_large)?;
    let mut arrays = Vec::new();
    for entry in &document.arrays {
        let (association, tuples) = match entry.section {
            Section::PointData => (Association::Point, points),
            Section::CellData => (Association::Cell, cells),
            Section::Points | Section::Cells => continue,
        };
        let count = tuples.checked_mul(entry.components).ok_or_else(too_large)?;
        let (values, start) = document.values(path, entry, Some(count))?;
        let first_non_finite = values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| (i, Place::Byte(start + i * entry.scalar.width())));
        arrays.push(DataArray {
            name: entry.name.clone(),
            association,
            components: entry.components,
            values,
            first_non_finite,
        });
    }
    Ok(MeshData {
        lattice: Some(lattice),
        arrays,
        ..Default::default()
    })
}

/// Writes a grid as ImageData: appended raw little-endian Float64 with a UInt64 header.
pub fn write(path: &Path, grid: &VoxelGrid) -> Result<()> {
    let [nx, ny, nz] = grid.dims;
    let (o, s) = (grid.origin, grid.spacing);
    let section = match grid.sampling {
        Sampling::Points => "PointData",
        Sampling::Cells => "CellData",
    };
    let name = xml_escape(&grid.name);
    let extent = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <ImageData WholeExtent=\"{extent}\" Origin=\"{:e} {:e} {:e}\" Spacing=\"{:e} {:e} {:e}\">\n    <Piece Extent=\"{extent}\">\n      <{section} Scalars=\"{name}\">\n        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"1\" format=\"appended\" offset=\"0\"/>\n      </{section}>\n    </Piece>\n  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _",
        o.x, o.y, o.z, s.x, s.y, s.z
    );
    write_atomically(path, |out| {
        out.write_all(xml.as_bytes())?;
        out.write_all(&((grid.values().len() * 8) as u64).to_le_bytes())?;
        let mut data = Vec::with_capacity(grid.values().len() * 8);
        for v in grid.values() {
            data.extend_from_slice(&v.to_le_bytes());
        }
        out.write_all(&data)?;
        out.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}
