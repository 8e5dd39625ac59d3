//! What loading a field file decided, as data: which array and time step were read, how a
//! cell array became the field, which split cells keep their own function, what was done
//! with non-finite values, and how scattered samples became cells. [`LoadReport`]'s
//! `Display` gives one line per decision, for a program to print.

use std::fmt;
use std::path::{Path, PathBuf};

use super::collection::timesteps;
use super::{
    ArraySpec, Association, CellData, FieldFile, LoadOptions, NanPolicy, NonFinite, ParentReport,
};
use crate::scatter::ScatterReport;

/// Which step of a `.pvd` collection was read.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeStep {
    pub index: usize,
    pub count: usize,
    pub time: f64,
    pub parts: usize,
}

/// How the rendered array was chosen where none was named.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefaultArray {
    /// The first point array.
    FirstPoint,
    /// The first cell array, there being no point array.
    FirstCell,
    /// A grid's first array.
    FirstOfGrid,
}

/// How the field's values came to the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldOrigin {
    /// A point array, at the nodes as the file has it.
    Points,
    /// A point array although `--cell-data constant` was asked for (it applies to cell
    /// arrays only).
    PointsNotCells,
    /// A cell array averaged to the nodes, weighted by the tets' volumes.
    CellsAveraged,
    /// A cell array, each cell's value constant over its tets.
    CellsConstant,
    /// A grid's samples.
    Grid,
}

/// What loading a field file decided.
#[derive(Debug, Clone)]
pub struct LoadReport {
    pub path: PathBuf,
    /// The array rendered.
    pub array: String,
    /// Set where no array was named.
    pub default_array: Option<DefaultArray>,
    pub time_step: Option<TimeStep>,
    pub origin: FieldOrigin,
    /// Split cells that keep their own function (mesh fields only).
    pub parents: Option<ParentReport>,
    /// Non-finite values and what was done with them (mesh fields only).
    pub non_finite: Option<NonFinite>,
    /// How scattered samples became cells.
    pub scatter: Option<ScatterReport>,
}

impl LoadReport {
    /// The report of `file`, read from `path` with `array` and `options`.
    pub fn of(
        path: &Path,
        file: &FieldFile,
        array: &ArraySpec,
        options: &LoadOptions,
    ) -> LoadReport {
        let (name, default_array, origin) = match file {
            FieldFile::Mesh(m) => {
                let origin = match (m.source, m.field.cell_values().is_some()) {
                    (Association::Cell, true) => FieldOrigin::CellsConstant,
                    (Association::Cell, false) => FieldOrigin::CellsAveraged,
                    (Association::Point, _) if options.cell_data == CellData::Constant => {
                        FieldOrigin::PointsNotCells
                    }
                    (Association::Point, _) => FieldOrigin::Points,
                };
                let default = match m.source {
                    Association::Cell => DefaultArray::FirstCell,
                    Association::Point => DefaultArray::FirstPoint,
                };
                (m.field.name.clone(), default, origin)
            }
            FieldFile::Grid(g) => (
                g.grid.name.clone(),
                DefaultArray::FirstOfGrid,
                FieldOrigin::Grid,
            ),
        };
        let mesh = match file {
            FieldFile::Mesh(m) => Some(m),
            FieldFile::Grid(_) => None,
        };
        LoadReport {
            path: path.to_path_buf(),
            array: name,
            default_array: array.name.is_none().then_some(default_array),
            time_step: time_step(path, options),
            origin,
            parents: mesh.and_then(|m| m.parents.clone()),
            non_finite: mesh.map(|m| m.non_finite).filter(|n| n.values > 0),
            scatter: mesh.and_then(|m| m.scatter.as_deref().cloned()),
        }
    }

    /// The line on split cells' own functions, where there are any.
    pub fn parent_note(&self) -> Option<String> {
        self.parents.as_ref().map(parent_note)
    }
}

/// For a `.pvd` collection: the step `options` chose (None for other files).
fn time_step(path: &Path, options: &LoadOptions) -> Option<TimeStep> {
    let is_pvd = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pvd"));
    let steps = is_pvd.then(|| timesteps(path).ok()).flatten()?;
    let times: Vec<f64> = steps.iter().map(|(t, _)| *t).collect();
    let index = options.time.index(&times)?;
    Some(TimeStep {
        index,
        count: times.len(),
        time: times[index],
        parts: steps[index].1.len(),
    })
}

/// Which split cells keep their own function, and how closely rays follow it.
pub fn parent_note(p: &ParentReport) -> String {
    let cells: Vec<String> = p
        .cells
        .iter()
        .map(|(shape, n)| format!("{n} {}", shape.name()))
        .collect();
    let estimate = if p.estimated > 0 {
        format!(
            "; for {} of them (distorted, curved, pyramids, 20-node hexahedra) it is an estimate (curved quadratic cells are walked straight, through their corners)",
            p.estimated
        )
    } else {
        String::new()
    };
    format!(
        "split cells keep their own function inside their tets: {}; rays follow it in linear pieces within {:e} of the transfer window (or of the data range, if wider){estimate}",
        cells.join(", "),
        crate::optics::VALUE_TOLERANCE
    )
}

impl fmt::Display for LoadReport {
    /// One line per decision, separated by newlines (none after the last).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut lines: Vec<String> = Vec::new();
        if let Some(step) = &self.time_step {
            lines.push(format!(
                "{}: step {} of {} (time {}, {} part{}); choose with --time or --step",
                self.path.display(),
                step.index,
                step.count,
                step.time,
                step.parts,
                if step.parts == 1 { "" } else { "s" }
            ));
        }
        if let Some(default) = self.default_array {
            let which = match default {
                DefaultArray::FirstCell => "the first array, there being no point array",
                DefaultArray::FirstPoint => "the first point array",
                DefaultArray::FirstOfGrid => "the first array",
            };
            lines.push(format!(
                "rendering '{}' ({which}; choose another with --array)",
                self.array
            ));
        }
        match self.origin {
            FieldOrigin::CellsConstant => lines.push(format!(
                "'{}' is cell data: each cell's value, constant over its tets (--cell-data constant)",
                self.array
            )),
            FieldOrigin::CellsAveraged => lines.push(format!(
                "'{}' is cell data: averaged to the nodes, weighted by the tets' volumes (--cell-data nodal, the default; --cell-data constant keeps each cell's value)",
                self.array
            )),
            FieldOrigin::PointsNotCells => lines.push(format!(
                "'{}' is point data: --cell-data constant applies to cell arrays only",
                self.array
            )),
            FieldOrigin::Points | FieldOrigin::Grid => {}
        }
        if let Some(note) = self.parent_note() {
            lines.push(note);
        }
        if let Some(n) = self.non_finite {
            let what = match (n.policy, self.scatter.is_some()) {
                (NanPolicy::SkipCells, true) => "those samples left out (--nan skip-cells)".into(),
                (NanPolicy::SkipCells, false) => format!(
                    "{} tets that touch them left out (--nan skip-cells)",
                    n.tets_left_out
                ),
                _ => "taken as 0 (--nan zero)".to_string(),
            };
            lines.push(format!(
                "'{}' has {} non-finite values: {what}",
                self.array, n.values
            ));
        }
        write!(f, "{}", lines.join("\n"))
    }
}
