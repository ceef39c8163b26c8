//! Scene loading errors.
//!
//! Every variant's message is one line that starts with the scene file and
//! names the cause, with the glTF object it is about (`mesh 3 "Sphere"
//! primitive 0`, `buffer 1`, `image 2 "Arrow"`, `material 4 "gold"`, ...) so
//! that `main` can print it as is. Names from the file are printed with
//! `{:?}` (quoted, newlines escaped) so a message always stays on one line.
//! Causes from other crates are kept as text in the message (not as
//! `Error::source`), so printing the error chain does not repeat them.

use std::path::PathBuf;

/// A scene could not be loaded; names the file and the cause.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file itself cannot be read.
    #[error("{path}: cannot read the file: {cause}")]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },

    /// Not a glTF 2.0 file radcache can parse: GLB container, JSON syntax,
    /// schema or index validation, or a required extension radcache lacks.
    #[error("{path}: not a valid glTF 2.0 file: {cause}")]
    Parse { path: PathBuf, cause: String },

    /// A buffer or image URI refused before any file is opened (outside the
    /// scene folder, unsupported scheme, bad percent-encoding).
    #[error("{path}: {resource} URI {uri:?} refused: {reason}")]
    Uri {
        path: PathBuf,
        resource: String,
        uri: String,
        reason: String,
    },

    /// A file that a buffer or image URI names cannot be read.
    #[error("{path}: {resource} file {file} cannot be read: {cause}")]
    ExternalFile {
        path: PathBuf,
        resource: String,
        file: PathBuf,
        cause: std::io::Error,
    },

    /// Binary data that is missing, shorter than declared or out of bounds
    /// (`resource` is e.g. `buffer 0` or `buffer view 3`).
    #[error("{path}: {resource}: {message}")]
    Data {
        path: PathBuf,
        resource: String,
        message: String,
    },

    /// An image that cannot be decoded or converted to a texture.
    #[error("{path}: {resource}: {message}")]
    Image {
        path: PathBuf,
        resource: String,
        message: String,
    },

    /// Bad geometry in a mesh primitive: accessor out of bounds or of the
    /// wrong type, NaN/Inf values, index out of range.
    #[error("{path}: mesh {mesh}{} primitive {primitive}: {message}", quoted(.mesh_name))]
    Primitive {
        path: PathBuf,
        mesh: usize,
        mesh_name: Option<String>,
        primitive: usize,
        message: String,
    },

    /// A primitive mode radcache does not render (POINTS, LINES, LINE_LOOP, LINE_STRIP).
    #[error(
        "{path}: mesh {mesh}{} primitive {primitive}: unsupported primitive mode {mode} \
         (radcache renders TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN)",
        quoted(.mesh_name)
    )]
    UnsupportedMode {
        path: PathBuf,
        mesh: usize,
        mesh_name: Option<String>,
        primitive: usize,
        mode: &'static str,
    },

    /// A material property radcache cannot use.
    #[error("{path}: material {material}{}: {message}", quoted(.material_name))]
    Material {
        path: PathBuf,
        material: usize,
        material_name: Option<String>,
        message: String,
    },

    /// A node of the hierarchy radcache cannot use (cycle, non-finite or
    /// singular transform, bad camera).
    #[error("{path}: node {node}{}: {message}", quoted(.node_name))]
    Node {
        path: PathBuf,
        node: usize,
        node_name: Option<String>,
        message: String,
    },

    /// Any other problem with a scene file.
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// ` "name"` (quoted and escaped) or nothing.
fn quoted(name: &Option<String>) -> String {
    match name {
        Some(name) => format!(" {name:?}"),
        None => String::new(),
    }
}
