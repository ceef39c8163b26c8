//! Fingerprints (SHA-256, hex) of what decides a scene's radiance and of a
//! camera view: a cache file records both, and is refused by a scene whose
//! fingerprint differs (`cache::file`).
//!
//! The scene's covers the triangles (positions, normals, UVs, indices,
//! material ids, as raw little-endian bytes), every material with all its
//! parameters, bound BRDFs (measured tables included) and attached HSH
//! tables, the textures' texels, the lights and the environment. Structured
//! values are hashed through their `Debug` form, streamed into the hasher:
//! `f32`'s `Debug` prints the shortest string that reads back to the same
//! bits, so equal values hash equally and any changed bit changes the hash.
//! The camera is not part of it: another view of the same scene may extend
//! the same cache.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use super::camera::PerspectiveCamera;
use super::description::TriangleMesh;
use super::Scene;

/// A SHA-256 that `Debug` output can be streamed into.
struct Hasher(Sha256);

impl std::fmt::Write for Hasher {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.update(s.as_bytes());
        Ok(())
    }
}

impl Hasher {
    fn new(domain: &str) -> Hasher {
        let mut h = Hasher(Sha256::new());
        h.0.update(domain.as_bytes());
        h
    }

    /// Length-prefixed little-endian bytes of fixed-size groups of words.
    fn words<const N: usize>(&mut self, items: impl ExactSizeIterator<Item = [u32; N]>) {
        self.0.update((items.len() as u64).to_le_bytes());
        let mut buffer = Vec::with_capacity(4096);
        for group in items {
            for w in group {
                buffer.extend_from_slice(&w.to_le_bytes());
            }
            if buffer.len() >= 4000 {
                self.0.update(&buffer);
                buffer.clear();
            }
        }
        self.0.update(&buffer);
    }

    fn debug(&mut self, label: &str, value: &impl std::fmt::Debug) {
        // Writing into a hasher cannot fail.
        let _ = write!(self, "\n{label}:{value:?}");
    }

    fn finish(self) -> String {
        crate::brdf::library::hex(&self.0.finalize())
    }
}

/// Fingerprint of everything in `scene` that decides the radiance at a point
/// (module doc); the camera is left out.
pub fn scene_hash(scene: &Scene) -> String {
    hash(scene, "radcache scene v1", true)
}

/// [`scene_hash`] without the vertex positions and normals: equal for two
/// frames of an animation whose geometry moved but whose topology,
/// materials, textures and lights did not (a temporal cache then refreshes
/// rather than starts afresh, `cache/temporal.rs`).
pub fn appearance_hash(scene: &Scene) -> String {
    hash(scene, "radcache appearance v1", false)
}

fn hash(scene: &Scene, domain: &str, geometry: bool) -> String {
    let mut h = Hasher::new(domain);
    let mut mesh = |m: &TriangleMesh| {
        if geometry {
            h.words(m.positions.iter().map(|p| p.to_array().map(f32::to_bits)));
            h.words(m.normals.iter().map(|n| n.to_array().map(f32::to_bits)));
        }
        h.words(m.uvs.iter().map(|uv| uv.to_array().map(f32::to_bits)));
        h.words(m.indices.iter().copied());
        h.words(m.material.iter().map(|&i| [i]));
        // Hashed only where present, so other scenes keep their fingerprints.
        if !m.tangents.is_empty() {
            h.words(m.tangents.iter().map(|corners| {
                let mut w = [0u32; 12];
                for (k, v) in corners.iter().enumerate() {
                    w[4 * k..4 * k + 4].copy_from_slice(&v.to_array().map(f32::to_bits));
                }
                w
            }));
        }
        if !m.colors.is_empty() {
            h.words(m.colors.iter().map(|c| c.to_array().map(f32::to_bits)));
        }
    };
    mesh(&scene.mesh);
    // Shared meshes and placements (absent, and so not hashed, in scenes
    // without instancing: their fingerprints are those of before).
    scene.meshes.iter().for_each(&mut mesh);
    for i in &scene.instances {
        if geometry {
            h.words(std::iter::once(
                i.world_from_object.to_cols_array().map(f32::to_bits),
            ));
        }
        h.words(std::iter::once([i.mesh]));
    }
    for material in &scene.materials {
        h.debug("material", material);
    }
    for t in &scene.textures {
        h.debug(
            "texture",
            &(t.width, t.height, t.wrap_s, t.wrap_t, t.nearest),
        );
        h.words(t.texels.iter().map(|v| v.to_array().map(f32::to_bits)));
    }
    h.debug("lights", &scene.lights.lights);
    h.debug("environment", &scene.lights.environment);
    h.finish()
}

/// Fingerprint of a camera view: its placement, field of view and image size.
pub fn camera_hash(camera: &PerspectiveCamera) -> String {
    let mut h = Hasher::new("radcache camera v1");
    h.debug("camera", camera);
    h.finish()
}
