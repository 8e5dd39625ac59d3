//! What every reader target does with what a reader accepts: choose the field and build
//! the mesh, as loading does. Errors are fine; a panic, an abort or a hang is a finding.

use std::path::Path;

use meshhaze::io::{ArraySpec, CellData, MeshData, NanPolicy, select_field};
use meshhaze::mesh::TetMesh;

pub fn build(path: &Path, data: meshhaze::Result<MeshData>) {
    let Ok(mut data) = data else {
        return;
    };
    for cell_data in [CellData::Nodal, CellData::Constant] {
        let mut copy = data.clone();
        let _ = select_field(
            path,
            &mut copy,
            &ArraySpec::default(),
            NanPolicy::SkipCells,
            cell_data,
        );
    }
    if select_field(
        path,
        &mut data,
        &ArraySpec::default(),
        NanPolicy::Zero,
        CellData::Nodal,
    )
    .is_ok()
        && !data.tets.is_empty()
    {
        let _ = TetMesh::new(data.nodes, data.tets);
    }
}
