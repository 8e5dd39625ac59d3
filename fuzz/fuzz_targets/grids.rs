#![no_main]
//! Fuzzes the regular-grid readers on the same bytes: meshhaze::io::vti::parse (VTK
//! ImageData) and meshhaze::io::nrrd::parse, then the grid built from what they accept, and
//! its medium (both interpolations) as rendering builds it.

use std::path::Path;
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use meshhaze::io::{ArraySpec, FieldFile, LoadOptions};
use meshhaze::optics::grid_medium::{GridInterpolation, GridMedium};

fuzz_target!(|bytes: &[u8]| {
    for (name, data) in [
        ("fuzz.vti", meshhaze::io::vti::parse(Path::new("fuzz.vti"), bytes)),
        ("fuzz.nrrd", meshhaze::io::nrrd::parse(Path::new("fuzz.nrrd"), bytes)),
    ] {
        let Ok(data) = data else { continue };
        let loaded = FieldFile::from_data(
            Path::new(name),
            data,
            &ArraySpec::default(),
            &LoadOptions::default(),
            Duration::ZERO,
        );
        if let Ok(FieldFile::Grid(file)) = loaded {
            let (lo, hi) = file.grid.range();
            if let Ok(transfer) = meshhaze::field::Transfer::new(
                lo,
                hi.max(lo + 1.0),
                meshhaze::field::Scale::Linear,
                meshhaze::field::Outside::Clamp,
            ) {
                for interpolation in [GridInterpolation::Trilinear, GridInterpolation::Nearest] {
                    let _ = GridMedium::new(&file.grid, interpolation, transfer);
                }
            }
        }
    }
});
