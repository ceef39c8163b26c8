//! What a glTF file uses that radcache does not render as the file means it:
//! one warning line per feature (with how many materials, primitives or
//! objects use it and what radcache does instead), so an asset never renders
//! differently in silence. Read from the parsed JSON only (no accessor is
//! touched), after validation.
//!
//! Not warned: occlusion textures (ambient occlusion is baked lighting a
//! global-illumination renderer computes itself) and extensions radcache
//! reads (`SUPPORTED_EXTENSIONS`). Files that *require* an unsupported
//! extension never get here: the parser refuses them.

use gltf::json::material::AlphaMode;
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

/// Extensions the loader reads (`gltf.rs` module doc).
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_specular",
    "KHR_materials_ior",
    "KHR_texture_transform",
    "EXT_mesh_gpu_instancing",
];

/// The warnings for `document`, one line each, in a fixed order.
pub fn unsupported(document: &gltf::Document) -> Vec<String> {
    let json = document.as_json();
    let materials = &json.materials;
    let material_count =
        |f: &dyn Fn(&gltf::json::Material) -> bool| materials.iter().filter(|m| f(m)).count();
    let primitives: Vec<_> = json.meshes.iter().flat_map(|m| &m.primitives).collect();
    let primitive_count = |f: &dyn Fn(&gltf::json::mesh::Primitive) -> bool| {
        primitives.iter().filter(|p| f(p)).count()
    };
    // (how many, one, many, what radcache does)
    let features = [
        (
            primitive_count(&|p| {
                let mapped = p
                    .material
                    .and_then(|m| materials.get(m.value()))
                    .is_some_and(|m| m.normal_texture.is_some());
                let uv = p
                    .attributes
                    .keys()
                    .any(|k| matches!(k, Checked::Valid(Semantic::TexCoords(0))));
                mapped && !uv
            }),
            "normal-mapped primitive without TEXCOORD_0",
            "normal-mapped primitives without TEXCOORD_0",
            "shaded with the vertex normals",
        ),
        (
            material_count(&|m| !matches!(m.alpha_mode, Checked::Valid(AlphaMode::Opaque))),
            "material with alpha mode MASK/BLEND",
            "materials with alpha mode MASK/BLEND",
            "rendered opaque",
        ),
        (
            material_count(&|m| {
                let pbr = &m.pbr_metallic_roughness;
                [
                    pbr.base_color_texture.as_ref(),
                    pbr.metallic_roughness_texture.as_ref(),
                    m.emissive_texture.as_ref(),
                ]
                .into_iter()
                .flatten()
                .any(|t| t.tex_coord > 0)
            }),
            "material with textures on TEXCOORD_1 or higher",
            "materials with textures on TEXCOORD_1 or higher",
            "read with TEXCOORD_0",
        ),
        (
            primitive_count(&|p| {
                p.attributes
                    .keys()
                    .any(|k| matches!(k, Checked::Valid(Semantic::Colors(n)) if *n > 0))
            }),
            "primitive with a second vertex colour set (COLOR_1 or higher)",
            "primitives with second vertex colour sets (COLOR_1 or higher)",
            "ignored (COLOR_0 is used)",
        ),
        (
            primitive_count(&|p| p.targets.as_ref().is_some_and(|t| !t.is_empty())),
            "primitive with morph targets",
            "primitives with morph targets",
            "the base geometry is rendered",
        ),
        (
            json.skins.len(),
            "skin",
            "skins",
            "meshes are rendered in their bind pose",
        ),
        (
            json.cameras
                .iter()
                .filter(|c| c.orthographic.is_some())
                .count(),
            "orthographic camera",
            "orthographic cameras",
            "skipped (radcache renders perspective cameras)",
        ),
    ];
    let mut out: Vec<String> = features
        .into_iter()
        .filter(|f| f.0 > 0)
        .map(|(n, one, many, consequence)| {
            format!("{n} {}: {consequence}", if n == 1 { one } else { many })
        })
        .collect();
    for e in &json.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) {
            out.push(format!("extension {e}: not supported, ignored"));
        }
    }
    out
}
