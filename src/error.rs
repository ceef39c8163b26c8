//! The crate's top-level error: what `main` prints (one line naming the file
//! and the cause) before exiting non-zero.

use std::path::PathBuf;

use crate::image_io::ImageError;
use crate::scene::error::SceneError;

/// Any failure of a radcache command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Image(#[from] ImageError),
    #[error(transparent)]
    Cache(#[from] crate::cache::file::CacheFileError),
    /// A bad option value or combination.
    #[error("{0}")]
    Usage(String),
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
}

impl Error {
    /// A failure comparing two named images.
    pub fn compare(
        test: &std::path::Path,
        reference: &std::path::Path,
        e: crate::compare::CompareError,
    ) -> Error {
        Error::Usage(format!(
            "{} vs {}: {e}",
            test.display(),
            reference.display()
        ))
    }
}
