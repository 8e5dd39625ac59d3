//! The library's one error type.
//!
//! Every error that comes from user input names the file, the place in it (line or byte
//! offset, and the record where there is one) and what was expected, so that a user can open
//! the file and see the problem. [`Error::class`] sorts them into usage, bad input and I/O
//! failures, which the binary gives distinct exit codes.

use std::fmt;
use std::path::{Path, PathBuf};

/// A place in an input file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// 1-based line number of a text file.
    Line(usize),
    /// 0-based byte offset (binary data, or where line numbers mean nothing).
    Byte(usize),
    /// The whole file (e.g. it is empty).
    File,
    /// 0-based index into an array given in memory (by another program, not a file).
    Entry(usize),
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Line(line) => write!(f, "line {line}"),
            Place::Byte(offset) => write!(f, "byte {offset}"),
            Place::File => write!(f, "file"),
            Place::Entry(index) => write!(f, "entry {index}"),
        }
    }
}

/// Errors of the meshhaze library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is malformed at a known place.
    #[error("{}: {place}: {message}", path.display())]
    Parse {
        path: PathBuf,
        place: Place,
        message: String,
    },
    /// The file is well formed but holds something meshhaze does not handle (yet).
    #[error("{}: {message}", path.display())]
    Unsupported { path: PathBuf, message: String },
    /// A mesh that does not satisfy the invariants meshhaze relies on.
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// An option that does not fit the data (an array that does not exist, an empty window).
    #[error("{0}")]
    Usage(String),
    /// Work the caller cancelled through its progress display.
    #[error("{0}")]
    Stopped(String),
}

/// What kind of failure an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    /// An option that does not fit the data, or a request the library cannot make sense of.
    Usage,
    /// A file that is malformed, or holds what meshhaze does not handle.
    BadInput,
    /// A file that could not be opened, read or written.
    Io,
}

impl Error {
    pub fn class(&self) -> ErrorClass {
        match self {
            Error::Io { .. } => ErrorClass::Io,
            Error::Parse { .. } | Error::Unsupported { .. } | Error::InvalidMesh(_) => {
                ErrorClass::BadInput
            }
            Error::Usage(_) | Error::Stopped(_) => ErrorClass::Usage,
        }
    }

    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn parse(path: &Path, place: Place, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.to_path_buf(),
            place,
            message: message.into(),
        }
    }

    pub(crate) fn unsupported(path: &Path, message: impl Into<String>) -> Self {
        Error::Unsupported {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
