#![no_main]
//! Fuzzes meshhaze::io::gmsh::parse, then the field and mesh built from what it accepts.

#[path = "common.rs"]
mod common;

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let path = Path::new("fuzz.msh");
    common::build(path, meshhaze::io::gmsh::parse(path, bytes));
});
