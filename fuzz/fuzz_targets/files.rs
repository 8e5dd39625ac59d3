//! Inputs for the readers that take a path (surfaces, collections): the bytes written to a
//! file of this process's own, under the system's temporary folder.

use std::path::PathBuf;

/// Writes `bytes` as `name` in this process's folder and returns its path.
pub fn written(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meshhaze-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("a temporary file");
    path
}
