#![no_main]
//! Fuzzes the listings: the bytes as a `.pvtu` and as a `.pvd`, beside a valid piece
//! (`piece.vtu`, a tet) that they may name, read whole (pieces merged, the mesh built).

#[path = "files.rs"]
mod files;

use libfuzzer_sys::fuzz_target;

const PIECE: &str = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<PointData><DataArray type="Float64" Name="v" format="ascii">0 1 2 3</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
<Cells><DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
</Piece></UnstructuredGrid></VTKFile>
"#;

fuzz_target!(|bytes: &[u8]| {
    files::written("piece.vtu", PIECE.as_bytes());
    for name in ["fuzz.pvtu", "fuzz.pvd"] {
        let path = files::written(name, bytes);
        let _ = meshhaze::io::FieldFile::load(
            &path,
            &meshhaze::io::ArraySpec::default(),
            &meshhaze::io::LoadOptions::default(),
        );
    }
});
