#![no_main]
//! Fuzzes meshhaze::io::tetgen::parse: the input is cut at its first NUL byte into a
//! `.node` and an `.ele` file (no NUL: a `.node` file alone, scattered samples).

#[path = "common.rs"]
mod common;

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let (node_path, ele_path) = (Path::new("fuzz.node"), Path::new("fuzz.ele"));
    let data = match bytes.iter().position(|&b| b == 0) {
        Some(cut) => meshhaze::io::tetgen::parse(
            node_path,
            &bytes[..cut],
            Some((ele_path, &bytes[cut + 1..])),
        ),
        None => meshhaze::io::tetgen::parse(node_path, bytes, None),
    };
    common::build(node_path, data);
});
