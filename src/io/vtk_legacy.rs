//! Legacy VTK (`.vtk`) unstructured grids: reader and writer.
//!
//! Reads ASCII and BINARY files (binary is always big-endian), the classic cell layout
//! (`CELLS n size` with `npts id...` records, versions up to 4.2) and the 5.x layout
//! (`CELLS n_offsets n_conn` + `OFFSETS` + `CONNECTIVITY`, n_offsets = cells + 1), POINTS of
//! any numeric type, and every attribute of POINT_DATA and CELL_DATA: SCALARS (any
//! LOOKUP_TABLE, optional component count), VECTORS, NORMALS, TENSORS, TEXTURE_COORDINATES,
//! COLOR_SCALARS, GLOBAL_IDS, PEDIGREE_IDS, lookup-table definitions, FIELD arrays, and
//! VTK 9 METADATA blocks. `long`, `unsigned_long` and `vtkIdType` have a build-dependent
//! width; in binary files the width (8 or 4 bytes) is inferred from what follows the block.
//! Cells of dimension 0–2 are skipped and counted; hexahedra, voxels, wedges, pyramids,
//! their quadratic forms and polyhedra (whose record is their face stream) are split
//! ([`crate::mesh::split`]); other volume cells are refused with their types and counts.
//! POLYDATA files are read for their points and point data (scattered samples); their
//! VERTICES, LINES, POLYGONS and strips are counted.

use std::path::Path;

use glam::DVec3;

use super::cells::collect_tets;
use super::scanner::Scanner;
use super::{Association, DataArray, Lattice, MeshData, read_file};
use crate::error::{Error, Place, Result};
use crate::mesh::cell::CellKind;

/// Numeric types of legacy VTK data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
    /// `long`, `unsigned_long`, `vtkIdType`: 4 or 8 bytes depending on the writer's build.
    IntOfUnknownWidth {
        signed: bool,
    },
    Bit,
}

impl DataType {
    fn parse(name: &str) -> Option<DataType> {
        use DataType::*;
        Some(match name.to_ascii_lowercase().as_str() {
            "unsigned_char" | "vtktypeuint8" => U8,
            "char" | "signed_char" | "vtktypeint8" => I8,
            "unsigned_short" | "vtktypeuint16" => U16,
            "short" | "vtktypeint16" => I16,
            "unsigned_int" | "vtktypeuint32" => U32,
            "int" | "vtktypeint32" => I32,
            "vtktypeuint64" | "unsigned_long_long" => U64,
            "vtktypeint64" | "long_long" => I64,
            "float" | "vtktypefloat32" => F32,
            "double" | "vtktypefloat64" => F64,
            "long" | "vtkidtype" => IntOfUnknownWidth { signed: true },
            "unsigned_long" => IntOfUnknownWidth { signed: false },
            "bit" => Bit,
            _ => return None,
        })
    }

    /// Bytes per value; 0 for the types whose width is inferred or sub-byte.
    fn width(self) -> usize {
        use DataType::*;
        match self {
            U8 | I8 => 1,
            U16 | I16 => 2,
            U32 | I32 | F32 => 4,
            U64 | I64 | F64 => 8,
            IntOfUnknownWidth { .. } | Bit => 0,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, DataType::F32 | DataType::F64)
    }
}

/// Decodes one big-endian value of a fixed-width type.
fn decode(bytes: &[u8], ty: DataType) -> f64 {
    use DataType::*;
    match ty {
        U8 => f64::from(bytes[0]),
        I8 => f64::from(bytes[0] as i8),
        U16 => f64::from(u16::from_be_bytes([bytes[0], bytes[1]])),
        I16 => f64::from(i16::from_be_bytes([bytes[0], bytes[1]])),
        U32 => f64::from(u32::from_be_bytes(bytes[..4].try_into().unwrap())),
        I32 => f64::from(i32::from_be_bytes(bytes[..4].try_into().unwrap())),
        U64 => u64::from_be_bytes(bytes[..8].try_into().unwrap()) as f64,
        I64 => i64::from_be_bytes(bytes[..8].try_into().unwrap()) as f64,
        F32 => f64::from(f32::from_be_bytes(bytes[..4].try_into().unwrap())),
        F64 => f64::from_be_bytes(bytes[..8].try_into().unwrap()),
        IntOfUnknownWidth { .. } | Bit => unreachable!("resolved before decoding"),
    }
}

/// Values read from a block, with where each came from for error messages.
struct Block {
    values: Vec<f64>,
    /// Offset of the first byte of the block, and for ASCII the offset of every token.
    start: usize,
    token_offsets: Option<Vec<usize>>,
    width: usize,
}

impl Block {
    /// The file offset of value i; for an i past the block's end (an error about what is
    /// missing there) that of its last value, or its start if it has none.
    fn offset(&self, i: usize) -> usize {
        let last = self.values.len().saturating_sub(1);
        match &self.token_offsets {
            Some(offsets) => offsets
                .get(i)
                .or(offsets.last())
                .copied()
                .unwrap_or(self.start),
            None => self.start + i.min(last) * self.width,
        }
    }
}

struct Reader<'a> {
    s: Scanner<'a>,
    binary: bool,
}

impl<'a> Reader<'a> {
    fn error(&self, at: usize, message: impl Into<String>) -> Error {
        self.s.error_at(at, message)
    }

    fn data_type(&mut self) -> Result<DataType> {
        let (name, at) = self.s.expect_token("a data type")?;
        DataType::parse(name).ok_or_else(|| self.error(at, format!("unknown data type '{name}'")))
    }

    /// Reads `count` values of type `ty`: ASCII tokens or big-endian binary.
    fn values(&mut self, count: usize, ty: DataType, what: &str) -> Result<Block> {
        if self.binary {
            self.binary_values(count, ty, what)
        } else {
            self.ascii_values(count, what)
        }
    }

    fn ascii_values(&mut self, count: usize, what: &str) -> Result<Block> {
        self.s.check_room(count, 0, what)?;
        let mut values = Vec::with_capacity(count);
        let mut offsets = Vec::with_capacity(count);
        let start = self.s.pos();
        for i in 0..count {
            let (text, at) = self
                .s
                .expect_token(&format!("{what}: value {i} of {count}"))?;
            let value = parse_ascii_number(text).ok_or_else(|| {
                self.error(
                    at,
                    format!("{what}: value {i} of {count} is '{text}', not a number"),
                )
            })?;
            values.push(value);
            offsets.push(at);
        }
        Ok(Block {
            values,
            start,
            token_offsets: Some(offsets),
            width: 0,
        })
    }

    /// Passes over `count` values of type `ty` without keeping them (arrays meshhaze does
    /// not use), so that what they would take decoded is never allocated.
    fn skip_values(&mut self, count: usize, ty: DataType, what: &str) -> Result<()> {
        if !self.binary {
            self.s.check_room(count, 0, what)?;
            for i in 0..count {
                let (text, at) = self
                    .s
                    .expect_token(&format!("{what}: value {i} of {count}"))?;
                if parse_ascii_number(text).is_none() {
                    return Err(self.error(
                        at,
                        format!("{what}: value {i} of {count} is '{text}', not a number"),
                    ));
                }
            }
            return Ok(());
        }
        self.s.start_binary_block();
        let bytes = match ty {
            DataType::Bit => count.div_ceil(8),
            DataType::IntOfUnknownWidth { signed } => {
                let width = self.infer_width(count, signed, what)?.width();
                self.s.check_room(count, width, what)?;
                count * width
            }
            ty => {
                self.s.check_room(count, ty.width(), what)?;
                count * ty.width()
            }
        };
        self.s.bytes(bytes, what).map(|_| ())
    }

    fn binary_values(&mut self, count: usize, ty: DataType, what: &str) -> Result<Block> {
        self.s.start_binary_block();
        let ty = match ty {
            DataType::IntOfUnknownWidth { signed } => self.infer_width(count, signed, what)?,
            DataType::Bit => {
                let (bytes, start) = self.s.bytes(count.div_ceil(8), what)?;
                let values = (0..count)
                    .map(|i| f64::from((bytes[i / 8] >> (7 - i % 8)) & 1))
                    .collect();
                return Ok(Block {
                    values,
                    start,
                    token_offsets: None,
                    width: 0,
                });
            }
            ty => ty,
        };
        let width = ty.width();
        self.s.check_room(count, width, what)?;
        let (bytes, start) = self.s.bytes(count * width, what)?;
        let values = bytes.chunks_exact(width).map(|b| decode(b, ty)).collect();
        Ok(Block {
            values,
            start,
            token_offsets: None,
            width,
        })
    }

    /// `long` and `vtkIdType` blocks: 8 bytes per value if what follows 8-byte values is the
    /// end of the file or a keyword, else 4.
    fn infer_width(&self, count: usize, signed: bool, what: &str) -> Result<DataType> {
        let follows_cleanly = |width: usize| {
            count
                .checked_mul(width)
                .is_some_and(|n| n <= self.s.remaining())
                && {
                    let after = self.s.bytes_from(self.s.pos() + count * width);
                    let rest = after.iter().skip_while(|b| b.is_ascii_whitespace());
                    rest.clone().next().is_none_or(|b| b.is_ascii_alphabetic())
                }
        };
        let (wide, narrow) = if signed {
            (DataType::I64, DataType::I32)
        } else {
            (DataType::U64, DataType::U32)
        };
        if follows_cleanly(8) {
            Ok(wide)
        } else if follows_cleanly(4) {
            Ok(narrow)
        } else {
            Err(self.error(
                self.s.pos(),
                format!("{what}: {count} values of 4 or 8 bytes do not fit the bytes that follow"),
            ))
        }
    }

    /// Reads `count` non-negative integers that must fit in u32 (indices, offsets, types).
    fn indices(&mut self, count: usize, ty: DataType, what: &str) -> Result<(Vec<u64>, Block)> {
        if !ty.is_integer() {
            return Err(self.error(self.s.pos(), format!("{what} must be integers")));
        }
        let block = self.values(count, ty, what)?;
        let mut out = Vec::with_capacity(count);
        for (i, &v) in block.values.iter().enumerate() {
            if v < 0.0 || v.fract() != 0.0 {
                return Err(self.error(
                    block.offset(i),
                    format!("{what}: entry {i} is {v}, not a non-negative integer"),
                ));
            }
            out.push(v as u64);
        }
        Ok((out, block))
    }

    /// Skips a VTK 9 METADATA block: lines up to and including the first blank line.
    fn skip_metadata(&mut self) {
        while let Some((line, _)) = self.s.line() {
            if line.iter().all(|b| b.is_ascii_whitespace()) {
                break;
            }
        }
    }

    fn skip_metadata_if_present(&mut self) {
        if self
            .s
            .peek_token()
            .is_some_and(|t| t.eq_ignore_ascii_case(b"METADATA"))
        {
            let _ = self.s.token();
            self.s.skip_to_next_line();
            self.skip_metadata();
        }
    }
}

/// ASCII numbers as VTK writes them, including `nan`, `inf`, `-inf`, `1.#QNAN`.
fn parse_ascii_number(text: &str) -> Option<f64> {
    if let Ok(v) = text.parse::<f64>() {
        return Some(v);
    }
    let lower = text.to_ascii_lowercase();
    if lower.contains("nan") {
        Some(f64::NAN)
    } else if lower.contains("inf") {
        Some(if lower.starts_with('-') {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        })
    } else {
        None
    }
}

/// Names in legacy VTK cannot hold spaces; writers encode them as %20.
fn decode_name(name: String) -> String {
    name.replace("%20", " ")
}

/// Reads a legacy VTK unstructured grid.
pub fn read(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    parse(path, &bytes)
}

/// Parses the bytes of a legacy VTK unstructured grid (`path` names it in errors).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let mut s = Scanner::new(path, bytes);
    if bytes.is_empty() {
        return Err(Error::parse(path, Place::File, "the file is empty"));
    }
    let (first, _) = s.line().expect("non-empty");
    let first = String::from_utf8_lossy(first);
    first
        .trim()
        .strip_prefix("# vtk DataFile Version")
        .or_else(|| first.trim().strip_prefix("# vtk DataFile version"))
        .ok_or_else(|| {
            Error::parse(
                path,
                Place::Line(1),
                format!(
                    "expected '# vtk DataFile Version x.x', found '{}'",
                    first.trim()
                ),
            )
        })?;
    s.line().ok_or_else(|| {
        Error::parse(
            path,
            Place::Line(2),
            "unexpected end of file: expected a title line",
        )
    })?;
    let (format, at) = s.expect_token("ASCII or BINARY")?;
    let binary = if format.eq_ignore_ascii_case("BINARY") {
        true
    } else if format.eq_ignore_ascii_case("ASCII") {
        false
    } else {
        return Err(s.error_at(at, format!("expected ASCII or BINARY, found '{format}'")));
    };
    s.binary = binary;
    let mut r = Reader { s, binary };
    let mut data = MeshData::default();
    let mut cells: Option<CellList> = None;
    let mut types: Option<(Vec<u64>, usize)> = None;
    let mut dataset_seen = false;
    let mut polydata = false;

    while let Some((keyword, at)) = r.s.token() {
        let keyword = String::from_utf8_lossy(keyword).to_ascii_uppercase();
        match keyword.as_str() {
            "DATASET" => {
                let (kind, at) = r.s.expect_token("a dataset type")?;
                if kind.eq_ignore_ascii_case("STRUCTURED_POINTS") {
                    data.lattice = Some(Lattice::default());
                } else if kind.eq_ignore_ascii_case("POLYDATA") {
                    polydata = true;
                } else if !kind.eq_ignore_ascii_case("UNSTRUCTURED_GRID") {
                    return Err(Error::unsupported(
                        path,
                        format!(
                            "DATASET {kind} (at {}): meshhaze reads UNSTRUCTURED_GRID, STRUCTURED_POINTS and POLYDATA (as scattered samples) legacy files",
                            r.s.place(at)
                        ),
                    ));
                }
                dataset_seen = true;
            }
            "DIMENSIONS" | "ORIGIN" | "SPACING" | "ASPECT_RATIO" => {
                let Some(lattice) = data.lattice.as_mut() else {
                    return Err(r.error(
                        at,
                        format!("{keyword} belongs to STRUCTURED_POINTS, not to this dataset"),
                    ));
                };
                if keyword == "DIMENSIONS" {
                    for k in 0..3 {
                        lattice.dims[k] = r.s.expect_usize("a dimension")?;
                    }
                } else {
                    let mut xyz = [0.0; 3];
                    for x in &mut xyz {
                        let (text, at) = r.s.expect_token("a coordinate")?;
                        *x = parse_ascii_number(text)
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| {
                                r.error(at, format!("{keyword}: '{text}' is not a finite number"))
                            })?;
                    }
                    if keyword == "ORIGIN" {
                        lattice.origin = DVec3::from(xyz);
                    } else {
                        lattice.spacing = DVec3::from(xyz);
                    }
                }
            }
            "FIELD" => {
                // Dataset-level field data (TIME, CYCLE): read and dropped.
                read_field_arrays(&mut r, Association::Point, None)?;
            }
            "POINTS" => {
                let n = r.s.expect_usize("the number of points")?;
                let ty = r.data_type()?;
                let block = r.values(
                    n.checked_mul(3)
                        .ok_or_else(|| r.error(at, "point count overflows"))?,
                    ty,
                    "POINTS",
                )?;
                if let Some(i) = block.values.iter().position(|v| !v.is_finite()) {
                    return Err(r.error(
                        block.offset(i),
                        format!("point {} has a non-finite coordinate", i / 3),
                    ));
                }
                data.nodes = block
                    .values
                    .chunks_exact(3)
                    .map(|c| DVec3::new(c[0], c[1], c[2]))
                    .collect();
                r.skip_metadata_if_present();
            }
            "METADATA" => {
                r.s.skip_to_next_line();
                r.skip_metadata();
            }
            "CELLS" => cells = Some(read_cells(&mut r)?),
            "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" if polydata => {
                // POLYDATA's points are the samples; its cells carry no volume.
                let list = read_cells(&mut r)?;
                data.skipped_cells += list.offsets.len() - 1;
            }
            "CELL_TYPES" => {
                let n = r.s.expect_usize("the number of cell types")?;
                let (values, _) = r.indices(n, DataType::I32, "CELL_TYPES")?;
                types = Some((values, at));
            }
            "POINT_DATA" | "CELL_DATA" => {
                let association = if keyword == "POINT_DATA" {
                    Association::Point
                } else {
                    Association::Cell
                };
                let (n, n_at) = (r.s.expect_usize("the number of tuples")?, r.s.pos());
                // One tuple per point or cell, where the file has said how many: a larger
                // count must not make its arrays (BIT ones 64 times their bytes) allocate.
                let expected = match association {
                    Association::Point if !data.nodes.is_empty() => Some(data.nodes.len()),
                    Association::Cell => cells.as_ref().map(|c| c.offsets.len() - 1),
                    Association::Point => None,
                };
                if let Some(expected) = expected.filter(|&e| e != n) {
                    return Err(r.error(
                        n_at,
                        format!(
                            "{keyword} {n}: the file has {expected} {}",
                            if association == Association::Point {
                                "points"
                            } else {
                                "cells"
                            }
                        ),
                    ));
                }
                read_attributes(&mut r, association, n, &mut data.arrays)?;
            }
            other if other.parse::<f64>().is_ok() => {
                return Err(r.error(at, format!("found the number '{other}' where a keyword was expected: the section before holds more values than its header announces")));
            }
            other => {
                return Err(r.error(at, format!("unexpected keyword '{other}' (expected DATASET, POINTS, CELLS, CELL_TYPES, POINT_DATA or CELL_DATA)")));
            }
        }
    }
    if !dataset_seen {
        return Err(Error::parse(path, Place::File, "no DATASET line"));
    }
    if data.lattice.is_some() || polydata {
        return Ok(data);
    }
    let CellList {
        offsets,
        connectivity,
        records,
        classic,
    } = cells.ok_or_else(|| Error::parse(path, Place::File, "no CELLS section"))?;
    // The file offset of the k-th node of cell c (classic records also hold the counts).
    let node_at = |c: usize, k: usize| {
        let entry = offsets[c] as usize + k;
        records.offset(if classic { entry + c + 1 } else { entry })
    };
    let (types, types_at) =
        types.ok_or_else(|| Error::parse(path, Place::File, "no CELL_TYPES section"))?;
    let n_cells = offsets.len() - 1;
    if types.len() != n_cells {
        return Err(r.error(
            types_at,
            format!(
                "CELL_TYPES has {} entries but CELLS has {n_cells} cells",
                types.len()
            ),
        ));
    }
    collect_tets(
        path,
        &mut data,
        (&offsets, &connectivity, &types),
        &|c, k| r.s.place(node_at(c, k)),
        r.s.place(types_at),
    )?;
    Ok(data)
}

/// CELLS in either layout.
struct CellList {
    /// n + 1 offsets into `connectivity`, from 0.
    offsets: Vec<u64>,
    connectivity: Vec<u64>,
    /// Where the connectivity (5.x) or the records (classic) were read, for error places.
    records: Block,
    classic: bool,
}

fn read_cells(r: &mut Reader) -> Result<CellList> {
    let first = r.s.expect_usize("the number of cells")?;
    let second = r.s.expect_usize("the size of the cell list")?;
    let layout_5 =
        r.s.peek_token()
            .is_some_and(|t| t.eq_ignore_ascii_case(b"OFFSETS"));
    if layout_5 {
        // 5.x: first = cells + 1 offsets, second = connectivity length.
        let _ = r.s.token();
        let ty = r.data_type()?;
        let (offsets, block) = r.indices(first, ty, "OFFSETS")?;
        if first == 0 || offsets[0] != 0 {
            return Err(r.error(
                block.start,
                "OFFSETS must start with 0 and have one entry more than there are cells",
            ));
        }
        if let Some(i) = offsets.windows(2).position(|w| w[1] < w[0]) {
            return Err(r.error(
                block.offset(i + 1),
                format!("OFFSETS decrease at entry {}", i + 1),
            ));
        }
        if *offsets.last().unwrap() != second as u64 {
            return Err(r.error(
                block.offset(first - 1),
                format!(
                    "the last offset is {} but CELLS announced {second} connectivity entries",
                    offsets.last().unwrap()
                ),
            ));
        }
        r.skip_metadata_if_present();
        let (keyword, kat) = r.s.expect_token("CONNECTIVITY")?;
        if !keyword.eq_ignore_ascii_case("CONNECTIVITY") {
            return Err(r.error(kat, format!("expected CONNECTIVITY, found '{keyword}'")));
        }
        let ty = r.data_type()?;
        let (connectivity, records) = r.indices(second, ty, "CONNECTIVITY")?;
        r.skip_metadata_if_present();
        Ok(CellList {
            offsets,
            connectivity,
            records,
            classic: false,
        })
    } else {
        // Classic: `npts id...` records, int32 in binary.
        let (entries, block) = r.indices(second, DataType::I32, "CELLS")?;
        let mut offsets = Vec::with_capacity(first.min(second) + 1);
        let mut connectivity = Vec::with_capacity(second.saturating_sub(first));
        offsets.push(0);
        let mut i = 0;
        for c in 0..first {
            let Some(&npts) = entries.get(i) else {
                return Err(r.error(
                    block.start,
                    format!(
                        "CELLS announces {first} cells but its {second} entries end at cell {c}"
                    ),
                ));
            };
            let end = usize::try_from(npts)
                .ok()
                .and_then(|n| n.checked_add(i + 1))
                .unwrap_or(usize::MAX);
            if end > entries.len() {
                return Err(r.error(
                    block.offset(i),
                    format!(
                        "cell {c} has {npts} points, more than the {second} entries of CELLS hold"
                    ),
                ));
            }
            connectivity.extend_from_slice(&entries[i + 1..end]);
            offsets.push(connectivity.len() as u64);
            i = end;
        }
        if i != entries.len() {
            return Err(r.error(
                block.start,
                format!("CELLS announces size {second} but its {first} cells use {i} entries"),
            ));
        }
        r.skip_metadata_if_present();
        Ok(CellList {
            offsets,
            connectivity,
            records: block,
            classic: true,
        })
    }
}

/// The attributes of one POINT_DATA or CELL_DATA section, up to the next section keyword.
fn read_attributes(
    r: &mut Reader,
    association: Association,
    n: usize,
    arrays: &mut Vec<DataArray>,
) -> Result<()> {
    loop {
        let Some(keyword) = r.s.peek_token() else {
            return Ok(());
        };
        let keyword = String::from_utf8_lossy(keyword).to_ascii_uppercase();
        const ATTRIBUTES: [&str; 12] = [
            "SCALARS",
            "VECTORS",
            "NORMALS",
            "TENSORS",
            "TENSORS6",
            "TEXTURE_COORDINATES",
            "GLOBAL_IDS",
            "PEDIGREE_IDS",
            "COLOR_SCALARS",
            "LOOKUP_TABLE",
            "FIELD",
            "METADATA",
        ];
        if keyword == "POINT_DATA" || keyword == "CELL_DATA" {
            return Ok(());
        }
        if !ATTRIBUTES.contains(&keyword.as_str()) {
            let at = r.s.pos();
            r.s.skip_whitespace();
            return Err(r.error(
                at.max(r.s.pos()),
                format!("unexpected keyword '{keyword}' in {association:?} data"),
            ));
        }
        let (_, at) = r.s.token().expect("peeked");
        match keyword.as_str() {
            "SCALARS" => {
                let (name, _) = r.s.expect_name("an array name")?;
                let name = decode_name(name);
                let ty = r.data_type()?;
                // An optional component count ends the line; a LOOKUP_TABLE line may follow.
                let rest =
                    r.s.line()
                        .map(|(l, _)| String::from_utf8_lossy(l).into_owned())
                        .unwrap_or_default();
                let components = match rest.split_whitespace().next() {
                    None => 1,
                    Some(k) => match k.parse::<usize>() {
                        Ok(k) if (1..=4).contains(&k) => k,
                        _ => {
                            return Err(r.error(
                                at,
                                format!("SCALARS '{name}': component count '{k}' is not 1 to 4"),
                            ));
                        }
                    },
                };
                if r.s
                    .peek_token()
                    .is_some_and(|t| t.eq_ignore_ascii_case(b"LOOKUP_TABLE"))
                {
                    let _ = r.s.token();
                    r.s.expect_token("a lookup table name")?;
                }
                push_array(r, arrays, name, association, components, n, ty)?;
            }
            "VECTORS" | "NORMALS" | "TENSORS" | "TENSORS6" | "GLOBAL_IDS" | "PEDIGREE_IDS" => {
                let (name, _) = r.s.expect_name("an array name")?;
                let name = decode_name(name);
                let ty = r.data_type()?;
                let components = match keyword.as_str() {
                    "TENSORS" => 9,
                    "TENSORS6" => 6,
                    "GLOBAL_IDS" | "PEDIGREE_IDS" => 1,
                    _ => 3,
                };
                push_array(r, arrays, name, association, components, n, ty)?;
            }
            "TEXTURE_COORDINATES" => {
                let (name, _) = r.s.expect_name("an array name")?;
                let name = decode_name(name);
                let dim = r.s.expect_usize("the texture dimension")?;
                if !(1..=3).contains(&dim) {
                    return Err(r.error(
                        at,
                        format!("TEXTURE_COORDINATES '{name}' has dimension {dim}"),
                    ));
                }
                let ty = r.data_type()?;
                push_array(r, arrays, name, association, dim, n, ty)?;
            }
            "COLOR_SCALARS" => {
                let (name, _) = r.s.expect_name("an array name")?;
                let name = decode_name(name);
                let k = r.s.expect_usize("the number of colour components")?;
                let ty = if r.binary {
                    DataType::U8
                } else {
                    DataType::F32
                };
                push_array(r, arrays, name, association, k.max(1), n, ty)?;
            }
            "LOOKUP_TABLE" => {
                // A table definition: `LOOKUP_TABLE name size`, size RGBA entries.
                r.s.expect_name("a lookup table name")?;
                let size = r.s.expect_usize("the lookup table size")?;
                let count = size
                    .checked_mul(4)
                    .ok_or_else(|| r.error(at, "lookup table size overflows"))?;
                let ty = if r.binary {
                    DataType::U8
                } else {
                    DataType::F32
                };
                r.skip_values(count, ty, "LOOKUP_TABLE")?;
            }
            "FIELD" => read_field_arrays(r, association, Some((n, arrays)))?,
            "METADATA" => {
                r.s.skip_to_next_line();
                r.skip_metadata();
            }
            _ => unreachable!("filtered above"),
        }
    }
}

/// Reads `n` tuples of `components` values into a new array.
fn push_array(
    r: &mut Reader,
    arrays: &mut Vec<DataArray>,
    name: String,
    association: Association,
    components: usize,
    n: usize,
    ty: DataType,
) -> Result<()> {
    let count = n
        .checked_mul(components)
        .ok_or_else(|| r.error(r.s.pos(), "array size overflows"))?;
    let block = r.values(count, ty, &format!("array '{name}'"))?;
    let first_non_finite = block
        .values
        .iter()
        .position(|v| !v.is_finite())
        .map(|i| (i, r.s.place(block.offset(i))));
    arrays.push(DataArray {
        name,
        association,
        components,
        values: block.values,
        first_non_finite,
    });
    r.skip_metadata_if_present();
    Ok(())
}

/// `FIELD name k` and its k arrays `name components tuples type`. With `target`, arrays of
/// `n` tuples are kept; dataset-level field data (no target) is read and dropped.
fn read_field_arrays(
    r: &mut Reader,
    association: Association,
    mut target: Option<(usize, &mut Vec<DataArray>)>,
) -> Result<()> {
    r.s.expect_name("a field name")?;
    let k = r.s.expect_usize("the number of field arrays")?;
    for _ in 0..k {
        let (name, at) = r.s.expect_name("a field array name")?;
        if name.eq_ignore_ascii_case("NULL_ARRAY") {
            continue;
        }
        let name = decode_name(name);
        let components = r.s.expect_usize("the number of components")?;
        let tuples = r.s.expect_usize("the number of tuples")?;
        let ty = r.data_type()?;
        let count = components
            .checked_mul(tuples)
            .ok_or_else(|| r.error(at, "field array size overflows"))?;
        match &mut target {
            Some((n, arrays)) => {
                if tuples != *n {
                    // Not one value per point or cell: passed over.
                    r.skip_values(count, ty, &format!("field array '{name}'"))?;
                    r.skip_metadata_if_present();
                } else {
                    push_array(r, arrays, name, association, components.max(1), tuples, ty)?;
                }
            }
            None => {
                r.skip_values(count, ty, &format!("field array '{name}'"))?;
                r.skip_metadata_if_present();
            }
        }
    }
    Ok(())
}

/// Writes a legacy VTK 5.1 BINARY unstructured grid of tets with point arrays
/// (`OFFSETS`/`CONNECTIVITY` as vtktypeint64, points and arrays as double), atomically.
pub fn write(
    path: &Path,
    nodes: &[DVec3],
    tets: &[[u32; 4]],
    arrays: &[(&str, &[f64])],
) -> Result<()> {
    super::write_atomically(path, |out| {
        writeln!(out, "# vtk DataFile Version 5.1")?;
        writeln!(out, "written by meshhaze")?;
        writeln!(out, "BINARY")?;
        writeln!(out, "DATASET UNSTRUCTURED_GRID")?;
        writeln!(out, "POINTS {} double", nodes.len())?;
        for p in nodes {
            for c in p.to_array() {
                out.write_all(&c.to_be_bytes())?;
            }
        }
        writeln!(out)?;
        writeln!(out, "CELLS {} {}", tets.len() + 1, 4 * tets.len())?;
        writeln!(out, "OFFSETS vtktypeint64")?;
        for i in 0..=tets.len() as u64 {
            out.write_all(&(4 * i).to_be_bytes())?;
        }
        writeln!(out)?;
        writeln!(out, "CONNECTIVITY vtktypeint64")?;
        for tet in tets {
            for &n in tet {
                out.write_all(&u64::from(n).to_be_bytes())?;
            }
        }
        writeln!(out)?;
        writeln!(out, "CELL_TYPES {}", tets.len())?;
        for _ in tets {
            out.write_all(&i32::from(CellKind::Tetra.vtk_code()).to_be_bytes())?;
        }
        writeln!(out)?;
        if !arrays.is_empty() {
            writeln!(out, "POINT_DATA {}", nodes.len())?;
        }
        for (name, values) in arrays {
            writeln!(out, "SCALARS {} double 1", name.replace(' ', "%20"))?;
            writeln!(out, "LOOKUP_TABLE default")?;
            for v in values.iter() {
                out.write_all(&v.to_be_bytes())?;
            }
            writeln!(out)?;
        }
        Ok(())
    })
}
