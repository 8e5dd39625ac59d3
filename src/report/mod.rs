//! Run statistics: what a run did and what it held.

pub mod info;
mod run;

pub use run::{
    FieldSummary, FrameReport, Memory, Optical, RankReport, RunReport, SurfaceReport, Timings,
};

/// The peak resident memory of this process in bytes (VmHWM on Linux), if the platform
/// tells it.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Bytes as a short human-readable figure (MiB with one decimal, or KiB, or B).
pub fn format_bytes(bytes: u64) -> String {
    const KIB: f64 = 1024.0;
    let b = bytes as f64;
    if b >= KIB * KIB {
        format!("{:.1} MiB", b / (KIB * KIB))
    } else if b >= KIB {
        format!("{:.1} KiB", b / KIB)
    } else {
        format!("{bytes} B")
    }
}
