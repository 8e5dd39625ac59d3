#![no_main]
//! Fuzzes the surface readers on the same bytes: OBJ (through tobj and meshhaze's checks),
//! glTF (JSON) and GLB (binary) through the gltf crate and meshhaze's checks.

#[path = "files.rs"]
mod files;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    for name in ["fuzz.obj", "fuzz.gltf", "fuzz.glb"] {
        let _ = meshhaze::io::read_surfaces(&[files::written(name, bytes)]);
    }
});
