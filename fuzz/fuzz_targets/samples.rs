#![no_main]
//! Fuzzes meshhaze::io::samples::parse, then the field and mesh built from what it accepts.

#[path = "common.rs"]
mod common;

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let path = Path::new("fuzz.csv");
    common::build(path, meshhaze::io::samples::parse(path, bytes));
});
