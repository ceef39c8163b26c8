//! Scenes: loaders (glTF 2.0) produce a [`description::SceneDescription`]; the
//! renderer-ready scene (acceleration structure, lights, camera) is built from it.

pub mod description;
pub mod error;
pub mod gltf;
pub mod texture;
