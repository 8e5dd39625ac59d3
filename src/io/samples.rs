//! Tables of scattered samples (`.csv`, `.tsv`, `.txt`, `.xyz`): a header line naming the
//! columns, then one sample per line.
//!
//! - The separator is taken from the header: `,`, then `;`, then tab, else runs of
//!   whitespace. Quotes around a name are dropped, and so is a unit in brackets after it
//!   (`"x [m]"` is `x`).
//! - The coordinates are the columns named `x`, `y`, `z` (any case), or `Points:0..2`,
//!   `coordinates:0..2` (ParaView's spreadsheet export).
//! - Every other column is a point array. Columns `NAME:0`, `NAME:1`, ... in a row form one
//!   vector array `NAME`.
//! - Lines starting with `#` and blank lines are skipped. Numbers may be NaN or infinite in
//!   value columns (refused later, with their line, if that array is rendered), never in
//!   coordinates.

use std::path::Path;

use glam::DVec3;

use super::{Association, DataArray, MeshData, read_file};
use crate::error::{Error, Place, Result};

/// How the fields of a line are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Separator {
    Char(char),
    Whitespace,
}

impl Separator {
    fn of_header(header: &str) -> Separator {
        [',', ';', '\t']
            .into_iter()
            .find(|&c| header.contains(c))
            .map_or(Separator::Whitespace, Separator::Char)
    }

    fn split<'a>(self, line: &'a str) -> Box<dyn Iterator<Item = &'a str> + 'a> {
        match self {
            Separator::Char(c) => Box::new(line.split(c).map(str::trim)),
            Separator::Whitespace => Box::new(line.split_whitespace()),
        }
    }
}

/// A column name without quotes and without a bracketed unit.
fn clean_name(raw: &str) -> String {
    let name = raw.trim().trim_matches('"').trim_matches('\'').trim();
    let name = match name.find(['[', '(']) {
        Some(i) if i > 0 && (name.ends_with(']') || name.ends_with(')')) => name[..i].trim(),
        _ => name,
    };
    name.to_string()
}

/// The axis (0..3) a coordinate column holds, if it is one.
fn coordinate_axis(name: &str) -> Option<usize> {
    let lower = name.to_ascii_lowercase();
    if let Some(axis) = ["x", "y", "z"].iter().position(|&a| lower == a) {
        return Some(axis);
    }
    let (stem, k) = lower.rsplit_once(':')?;
    let k: usize = k.parse().ok()?;
    (["points", "coordinates", "coords"].contains(&stem) && k < 3).then_some(k)
}

/// Splits `NAME:K` into the name and component.
fn component_of(name: &str) -> Option<(&str, usize)> {
    let (stem, k) = name.rsplit_once(':')?;
    Some((stem, k.parse().ok()?)).filter(|(stem, _)| !stem.is_empty())
}

pub fn read(path: &Path) -> Result<MeshData> {
    parse(path, &read_file(path)?)
}

pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let mut lines = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .filter_map(|(i, raw)| {
            let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
            Some((i + 1, raw)).filter(|(_, r)| {
                let t = r.trim_ascii();
                !t.is_empty() && !t.starts_with(b"#")
            })
        });
    let text = |line: usize, raw: &[u8]| -> Result<String> {
        String::from_utf8(raw.to_vec()).map_err(|e| {
            Error::parse(
                path,
                Place::Line(line),
                format!(
                    "not UTF-8 text (byte {} of the line)",
                    e.utf8_error().valid_up_to()
                ),
            )
        })
    };
    let Some((header_line, raw)) = lines.next() else {
        return Err(Error::parse(
            path,
            Place::File,
            "no header line: a table starts with the column names, e.g. x,y,z,value",
        ));
    };
    let header = text(header_line, raw)?;
    let separator = Separator::of_header(&header);
    let names: Vec<String> = separator.split(&header).map(clean_name).collect();
    let mut axes = [None; 3];
    for (column, name) in names.iter().enumerate() {
        if let Some(axis) = coordinate_axis(name) {
            if axes[axis].is_some() {
                return Err(Error::parse(
                    path,
                    Place::Line(header_line),
                    format!("two columns give coordinate {}", ["x", "y", "z"][axis]),
                ));
            }
            axes[axis] = Some(column);
        }
    }
    let [Some(cx), Some(cy), Some(cz)] = axes else {
        let missing: Vec<&str> = (0..3)
            .filter(|&a| axes[a].is_none())
            .map(|a| ["x", "y", "z"][a])
            .collect();
        return Err(Error::parse(
            path,
            Place::Line(header_line),
            format!(
                "no column for {} among {:?} (coordinates are columns x, y, z or Points:0..2)",
                missing.join(", "),
                names
            ),
        ));
    };
    let value_columns: Vec<usize> = (0..names.len())
        .filter(|c| ![cx, cy, cz].contains(c))
        .collect();
    let mut nodes = Vec::new();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut first_non_finite: Vec<Option<(usize, Place)>> = vec![None; names.len()];
    for (line, raw) in lines {
        let row = text(line, raw)?;
        let mut count = 0;
        let mut xyz = [0.0; 3];
        for (column, field) in separator.split(&row).enumerate() {
            count += 1;
            if column >= names.len() {
                continue;
            }
            let value: f64 = field.parse().map_err(|_| {
                Error::parse(
                    path,
                    Place::Line(line),
                    format!("column '{}': '{field}' is not a number", names[column]),
                )
            })?;
            if let Some(axis) = [cx, cy, cz].iter().position(|&c| c == column) {
                if !value.is_finite() {
                    return Err(Error::parse(
                        path,
                        Place::Line(line),
                        format!("coordinate '{}' is {value}", names[column]),
                    ));
                }
                xyz[axis] = value;
            } else {
                if !value.is_finite() && first_non_finite[column].is_none() {
                    first_non_finite[column] = Some((columns[column].len(), Place::Line(line)));
                }
                columns[column].push(value);
            }
        }
        if count != names.len() {
            return Err(Error::parse(
                path,
                Place::Line(line),
                format!("{count} fields where the header names {}", names.len()),
            ));
        }
        nodes.push(DVec3::from(xyz));
    }
    if nodes.is_empty() {
        return Err(Error::parse(
            path,
            Place::Line(header_line),
            "a header but no samples",
        ));
    }
    let arrays = group_columns(&names, &value_columns, columns, first_non_finite);
    Ok(MeshData {
        nodes,
        arrays,
        ..MeshData::default()
    })
}

/// Point arrays from value columns: `NAME:0`, `NAME:1`, ... next to each other become one
/// vector array, every other column a scalar array.
fn group_columns(
    names: &[String],
    value_columns: &[usize],
    mut columns: Vec<Vec<f64>>,
    first_non_finite: Vec<Option<(usize, Place)>>,
) -> Vec<DataArray> {
    let mut arrays = Vec::new();
    let mut i = 0;
    while i < value_columns.len() {
        let first = value_columns[i];
        let mut width = 1;
        if let Some((stem, 0)) = component_of(&names[first]) {
            while i + width < value_columns.len()
                && value_columns[i + width] == first + width
                && component_of(&names[first + width]) == Some((stem, width))
            {
                width += 1;
            }
        }
        let group = &value_columns[i..i + width];
        let name = if width > 1 {
            component_of(&names[first]).map_or(&names[first][..], |(stem, _)| stem)
        } else {
            &names[first][..]
        };
        let rows = columns[first].len();
        let values: Vec<f64> = (0..rows)
            .flat_map(|row| group.iter().map(|&c| columns[c][row]).collect::<Vec<_>>())
            .collect();
        let mut non_finite = None;
        for (k, &c) in group.iter().enumerate() {
            if let Some((row, place)) = first_non_finite[c] {
                let index = row * width + k;
                if non_finite.is_none_or(|(i, _)| index < i) {
                    non_finite = Some((index, place));
                }
            }
            columns[c] = Vec::new();
        }
        arrays.push(DataArray {
            name: name.to_string(),
            association: Association::Point,
            components: width,
            values,
            first_non_finite: non_finite,
        });
        i += width;
    }
    arrays
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_text(text: &str) -> Result<MeshData> {
        parse(Path::new("t.csv"), text.as_bytes())
    }

    #[test]
    fn reads_comma_semicolon_tab_and_whitespace_tables() {
        for text in [
            "x,y,z,T\n0,0,0,1\n1,0,0,2\n",
            "\"X [m]\";\"Y [m]\";\"Z [m]\";T\n0;0;0;1\n1;0;0;2\n",
            "# comment\nx\ty\tz\tT\n\n0\t0\t0\t1\r\n1\t0\t0\t2\n",
            "T x y z\n1 0 0 0\n  2   1 0 0\n",
        ] {
            let data = parse_text(text).unwrap();
            assert_eq!(data.nodes, [DVec3::ZERO, DVec3::X], "{text}");
            assert_eq!(data.arrays.len(), 1);
            assert_eq!(data.arrays[0].name, "T");
            assert_eq!(data.arrays[0].values, [1.0, 2.0]);
        }
    }

    #[test]
    fn paraview_export_groups_vector_components() {
        let text =
            "\"v:0\",\"v:1\",\"v:2\",\"p\",\"Points:0\",\"Points:1\",\"Points:2\"\n3,4,0,7,1,2,3\n";
        let data = parse_text(text).unwrap();
        assert_eq!(data.nodes, [DVec3::new(1.0, 2.0, 3.0)]);
        assert_eq!(data.arrays[0].name, "v");
        assert_eq!(data.arrays[0].components, 3);
        assert_eq!(data.arrays[0].scalar(0, None), 5.0);
        assert_eq!(data.arrays[1].name, "p");
    }

    #[test]
    fn errors_name_the_line_and_the_column() {
        let cases = [
            (
                "x,y,z,T\n0,0,0,1\n0,0,zero,1\n",
                "line 3",
                "column 'z': 'zero'",
            ),
            (
                "x,y,z,T\n0,0,0\n",
                "line 2",
                "3 fields where the header names 4",
            ),
            ("x,y,T\n0,0,1\n", "line 1", "no column for z"),
            ("x,y,z,T\n0,nan,0,1\n", "line 2", "coordinate 'y' is NaN"),
            ("x,y,z\n", "line 1", "no samples"),
            ("", "file", "no header line"),
        ];
        for (text, place, what) in cases {
            let message = parse_text(text).unwrap_err().to_string();
            assert!(
                message.contains(place) && message.contains(what),
                "{text:?}: {message}"
            );
        }
        let message = parse(Path::new("t.csv"), b"x,y,z\n0,0,\xff\n")
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("line 2") && message.contains("UTF-8"),
            "{message}"
        );
    }

    #[test]
    fn a_nan_value_is_kept_with_its_line() {
        let data = parse_text("x,y,z,T\n0,0,0,1\n1,0,0,NaN\n").unwrap();
        let (index, place) = data.arrays[0].first_non_finite.unwrap();
        assert_eq!((index, place), (1, Place::Line(3)));
    }
}
