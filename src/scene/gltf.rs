//! glTF 2.0 loader (placeholder; the glTF helper replaces this file).
use std::path::Path;

use super::description::SceneDescription;
use super::error::SceneError;

/// Options for [`load_gltf`].
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadOptions {
    /// Allow buffer/image URIs outside the scene file's folder.
    pub allow_external_uris: bool,
}

/// Load a `.gltf` or `.glb` file into a [`SceneDescription`].
pub fn load_gltf(path: &Path, _options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    Err(SceneError::Invalid { path: path.to_path_buf(), message: "glTF loading not built yet".into() })
}
