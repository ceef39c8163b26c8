//! Scene loading errors (placeholder; the glTF helper extends this file).
use std::path::PathBuf;

/// A scene could not be loaded; names the file and the cause.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}
