//! The error type of the measured/fitted BRDF readers: every variant names the
//! file and what is wrong with it.

use std::path::PathBuf;

/// A measured or fitted BRDF file could not be read or is malformed.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file ends before `what` is complete.
    #[error("{}: truncated: {what}", path.display())]
    Truncated { path: PathBuf, what: String },
    /// The file does not start with the expected magic bytes.
    #[error("{}: bad magic: not a {expected} file", path.display())]
    BadMagic {
        path: PathBuf,
        expected: &'static str,
    },
    /// The `tensor_file` version is not 1.0.
    #[error("{}: unsupported tensor_file version {major}.{minor} (expected 1.0)", path.display())]
    Version { path: PathBuf, major: u8, minor: u8 },
    /// A field has a dtype code outside 1..=11.
    #[error("{}: field `{field}` has unknown dtype code {code}", path.display())]
    UnknownDtype {
        path: PathBuf,
        field: String,
        code: u8,
    },
    /// A required field is absent.
    #[error("{}: missing field `{field}`", path.display())]
    MissingField { path: PathBuf, field: &'static str },
    /// A field has the wrong element type.
    #[error("{}: field `{field}` has dtype {found}, expected {expected}", path.display())]
    WrongDtype {
        path: PathBuf,
        field: &'static str,
        expected: &'static str,
        found: &'static str,
    },
    /// A field has the wrong number of dimensions or inconsistent extents.
    #[error("{}: field `{field}` has shape {found:?}, expected {expected}", path.display())]
    WrongShape {
        path: PathBuf,
        field: &'static str,
        expected: String,
        found: Vec<u64>,
    },
    /// The file tabulates an anisotropic BRDF (several φi slices), which this
    /// reader does not implement.
    #[error("{}: anisotropic BRDF ({count} phi_i slices) is not supported; only isotropic files (1 slice)", path.display())]
    Anisotropic { path: PathBuf, count: u64 },
    /// A MERL file whose three dimensions are not 90 × 90 × 180.
    #[error("{}: MERL dimensions {dims:?}, expected [90, 90, 180]", path.display())]
    MerlDimensions { path: PathBuf, dims: [i32; 3] },
    /// A malformed line of a fit table (CSV).
    #[error("{}:{line}: {message}", path.display())]
    Csv {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// No material of that name in a fit table.
    #[error("{}: no material named `{name}`", path.display())]
    UnknownMaterial { path: PathBuf, name: String },
}

impl MeasuredError {
    /// Wraps an I/O error with the file it came from.
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> MeasuredError {
        MeasuredError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
