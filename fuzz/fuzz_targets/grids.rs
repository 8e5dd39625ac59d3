#![no_main]
//! Fuzzes the regular-grid readers on the same bytes: meshhaze::io::vti::parse (VTK
//! ImageData) and meshhaze::io::nrrd::parse.

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let _ = meshhaze::io::vti::parse(Path::new("fuzz.vti"), bytes);
    let _ = meshhaze::io::nrrd::parse(Path::new("fuzz.nrrd"), bytes);
});
