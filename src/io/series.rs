//! The files of a time series named by a glob (`step*.vtu`, `out/t_*/field.vtk`), in
//! natural order: runs of digits compare as numbers, so step2 comes before step10.

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The most files a series may hold.
pub const MAX_FILES: usize = 100_000;

/// The files matching `pattern`, in natural order of their paths; refused if none match.
pub fn files(pattern: &str) -> Result<Vec<PathBuf>> {
    let entries =
        glob::glob(pattern).map_err(|e| Error::Usage(format!("series '{pattern}': {e}")))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(e.path(), std::io::Error::other(e.to_string())))?;
        if path.is_file() {
            files.push(path);
        }
        if files.len() > MAX_FILES {
            return Err(Error::Usage(format!(
                "series '{pattern}': more than {MAX_FILES} files"
            )));
        }
    }
    if files.is_empty() {
        return Err(Error::Usage(format!(
            "series '{pattern}': no file matches (quote the pattern so the shell leaves it to meshhaze)"
        )));
    }
    files.sort_by(|a, b| natural(a, b));
    Ok(files)
}

/// Natural order of two paths' text.
pub fn natural(a: &Path, b: &Path) -> Ordering {
    let (a, b) = (a.to_string_lossy(), b.to_string_lossy());
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let digits = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
                let (na, nb) = (digits(a), digits(b));
                let trim = |s: &[u8]| {
                    let zeros = s.iter().take_while(|&&c| c == b'0').count();
                    s[zeros.min(s.len() - 1)..].to_vec()
                };
                let (da, db) = (trim(&a[..na]), trim(&b[..nb]));
                let order = da
                    .len()
                    .cmp(&db.len())
                    .then_with(|| da.cmp(&db))
                    .then(na.cmp(&nb));
                if order != Ordering::Equal {
                    return order;
                }
                (a, b) = (&a[na..], &b[nb..]);
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                (a, b) = (&a[1..], &b[1..]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_names_sort_as_numbers() {
        let mut names: Vec<PathBuf> = [
            "s10.vtu", "s2.vtu", "s1.vtu", "s02.vtu", "t1.vtu", "s1b.vtu",
        ]
        .iter()
        .map(PathBuf::from)
        .collect();
        names.sort_by(|a, b| natural(a, b));
        let sorted: Vec<_> = names
            .iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            sorted,
            [
                "s1.vtu", "s1b.vtu", "s2.vtu", "s02.vtu", "s10.vtu", "t1.vtu"
            ]
        );
    }

    #[test]
    fn a_pattern_lists_its_files_or_says_none_match() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["f10.vtk", "f9.vtk", "g.vtk"] {
            std::fs::write(dir.path().join(name), "").unwrap();
        }
        let pattern = format!("{}/f*.vtk", dir.path().display());
        let found = files(&pattern).unwrap();
        assert_eq!(
            found,
            [dir.path().join("f9.vtk"), dir.path().join("f10.vtk")]
        );
        let none = files(&format!("{}/h*.vtk", dir.path().display())).unwrap_err();
        assert!(none.to_string().contains("no file matches"), "{none}");
        assert!(files("[").is_err());
    }
}
