//! The one error type of the core crate.
//!
//! Every message names the argument (or file) at fault and the reason, so the CLI and the
//! Python module can show it as it is.

use std::path::{Path, PathBuf};

/// Result with texmap's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, one variant per concern.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An argument is malformed or out of its valid range.
    #[error("{name}: {reason}")]
    InvalidArgument { name: String, reason: String },
    /// A matrix is singular, or has non-finite entries.
    #[error("{name}: {reason}")]
    Singular { name: String, reason: String },
    /// Geometry that defines no usable mapping (collinear corners, crossing edges, ...).
    #[error("{name}: degenerate: {reason}")]
    Degenerate { name: String, reason: String },
    /// A file could not be read or decoded.
    #[error("{}: cannot read: {reason}", path.display())]
    Read { path: PathBuf, reason: String },
    /// A file could not be encoded or written.
    #[error("{}: cannot write: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
    /// A file's format (extension or contents) is not one texmap handles.
    #[error("{}: unsupported format: {reason}", path.display())]
    UnsupportedFormat { path: PathBuf, reason: String },
}

impl Error {
    /// An [`Error::InvalidArgument`] naming `name`.
    pub fn invalid(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidArgument { name: name.into(), reason: reason.into() }
    }

    /// An [`Error::Singular`] naming `name`.
    pub fn singular(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Singular { name: name.into(), reason: reason.into() }
    }

    /// An [`Error::Degenerate`] naming `name`.
    pub fn degenerate(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Degenerate { name: name.into(), reason: reason.into() }
    }

    /// An [`Error::Read`] for `path`.
    pub fn read(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Read { path: path.to_path_buf(), reason: reason.to_string() }
    }

    /// An [`Error::Write`] for `path`.
    pub fn write(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Write { path: path.to_path_buf(), reason: reason.to_string() }
    }

    /// An [`Error::UnsupportedFormat`] for `path`.
    pub fn unsupported(path: &Path, reason: impl Into<String>) -> Self {
        Self::UnsupportedFormat { path: path.to_path_buf(), reason: reason.into() }
    }
}
