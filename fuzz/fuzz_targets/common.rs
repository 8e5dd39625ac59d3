//! What every reader target does with what a reader accepts: build the field and its mesh
//! as loading does (field selection, cells from samples, parent cells, renumbering,
//! adjacency), under each NaN policy that goes on and each cell-data mode. Errors are fine;
//! a panic, an abort or a hang is a finding.

use std::path::Path;

use std::time::Duration;

use meshhaze::io::{ArraySpec, CellData, FieldFile, LoadOptions, MeshData, NanPolicy};

pub fn build(path: &Path, data: meshhaze::Result<MeshData>) {
    let Ok(data) = data else {
        return;
    };
    for nan in [NanPolicy::Zero, NanPolicy::SkipCells] {
        for cell_data in [CellData::Nodal, CellData::Constant] {
            let options = LoadOptions {
                nan,
                cell_data,
                ..LoadOptions::default()
            };
            let _ = FieldFile::from_data(
                path,
                data.clone(),
                &ArraySpec::default(),
                &options,
                Duration::ZERO,
            );
        }
    }
}
