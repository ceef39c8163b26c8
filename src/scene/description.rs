//! The renderer-independent scene description produced by the loaders.
//!
//! Metres, +Y up, as in glTF 2.0. A glTF mesh that one node uses is flattened
//! into the world-space [`SceneDescription::mesh`] (node transform applied),
//! with a material index per triangle; a mesh that several nodes use (or that
//! `EXT_mesh_gpu_instancing` repeats) is stored once, in its own object space,
//! in [`SceneDescription::meshes`], and placed by [`MeshInstance`]s.

use glam::{Affine3A, Vec2, Vec3, Vec4};

use crate::color::Rgb;

use super::texture::{Texture, TextureRef};

/// All triangles of the scene, flattened, in world space (SoA).
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions (world).
    pub positions: Vec<Vec3>,
    /// Unit shading normals per vertex (world), given or generated.
    pub normals: Vec<Vec3>,
    /// TEXCOORD_0 per vertex ((0, 0) when the primitive has none).
    pub uvs: Vec<Vec2>,
    /// Vertex indices per triangle, counter-clockwise = front face (glTF §3.7.2.1),
    /// already corrected for node transforms with negative determinant.
    pub indices: Vec<[u32; 3]>,
    /// Material index per triangle (into `SceneDescription::materials`).
    pub material: Vec<u32>,
    /// Tangents of each triangle's three corners (xyz, w = bitangent sign,
    /// glTF §3.7.2.1) where its material has a normal map: empty when no
    /// triangle of the mesh has one, else one entry per triangle (zero for
    /// the triangles without). Given by TANGENT or generated (MikkTSpace).
    pub tangents: Vec<[Vec4; 3]>,
    /// COLOR_0 (linear RGB) per vertex, multiplying the base colour: empty
    /// when no primitive of the mesh has one, else one per vertex (1 for the
    /// vertices of primitives without).
    pub colors: Vec<Vec3>,
}

/// glTF 2.0 metallic-roughness material with the extensions radcache reads.
/// Factors are already combined with their extensions (emissive × strength).
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// baseColorFactor (linear RGBA).
    pub base_color: Vec4,
    pub base_color_texture: Option<TextureRef>,
    pub metallic: f32,
    /// Perceptual roughness (GGX α = roughness²).
    pub roughness: f32,
    /// metallicRoughnessTexture: roughness in G, metallic in B (linear).
    pub metallic_roughness_texture: Option<TextureRef>,
    /// emissiveFactor × KHR_materials_emissive_strength (radiance, linear RGB).
    pub emissive: Rgb,
    pub emissive_texture: Option<TextureRef>,
    /// normalTexture (tangent space, linear RGB) and its `scale`.
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    /// Some primitive using the material has COLOR_0 (its BRDF then varies
    /// over the surface, as with a texture).
    pub vertex_colors: bool,
    /// KHR_materials_specular specularFactor (default 1).
    pub specular_factor: f32,
    /// KHR_materials_specular specularTexture (factor in A).
    pub specular_texture: Option<TextureRef>,
    /// KHR_materials_specular specularColorFactor (default 1, 1, 1).
    pub specular_color: Rgb,
    /// KHR_materials_specular specularColorTexture (sRGB, RGB).
    pub specular_color_texture: Option<TextureRef>,
    /// KHR_materials_ior (default 1.5).
    pub ior: f32,
    pub double_sided: bool,
    /// glTF material `extras` key `"radcache_brdf"`: a BRDF library entry name.
    pub brdf_override: Option<String>,
    /// BRDF library binding (glTF extras or a scene `.toml`): replaces the
    /// metallic-roughness BRDF everywhere on the material when set.
    pub bound_brdf: Option<crate::brdf::AnyBrdf>,
    /// Name of the bound library entry.
    pub bound_name: Option<String>,
    /// The bound entry's baked HSH table; `None` when not cacheable or not loaded.
    pub bound_table: Option<std::sync::Arc<crate::brdf::hsh_table::HshBrdfTable>>,
}

impl Default for Material {
    /// The glTF 2.0 default material (§3.9.6): white, metallic 1, roughness 1.
    fn default() -> Material {
        Material {
            name: "default".to_string(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            emissive: Rgb::ZERO,
            emissive_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            vertex_colors: false,
            specular_factor: 1.0,
            specular_texture: None,
            specular_color: Rgb::ONE,
            specular_color_texture: None,
            ior: 1.5,
            double_sided: false,
            brdf_override: None,
            bound_brdf: None,
            bound_name: None,
            bound_table: None,
        }
    }
}

/// KHR_lights_punctual light in world space. Units as the extension defines them:
/// point and spot `intensity` in candela (used as radiant intensity, W/sr per
/// unit colour), directional in lux (irradiance on a surface facing the light).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualLight {
    Point {
        position: Vec3,
        intensity: Rgb,
        /// KHR_lights_punctual `range` in metres (∞ when absent): the light
        /// fades to zero there ([`crate::scene::lights::range_window`]).
        range: f32,
    },
    /// `direction` is the unit direction the light shines toward (node −Z).
    Spot {
        position: Vec3,
        direction: Vec3,
        intensity: Rgb,
        cos_inner: f32,
        cos_outer: f32,
        /// As for [`PunctualLight::Point`].
        range: f32,
    },
    /// `direction` is the unit direction the light travels (node −Z).
    Directional { direction: Vec3, irradiance: Rgb },
}

/// A perspective camera: looks down its local −Z with +Y up (glTF §3.10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Camera-to-world transform (rigid part of the node's world matrix; scale removed).
    pub world_from_camera: Affine3A,
    /// Vertical field of view in radians.
    pub yfov: f32,
    /// glTF aspectRatio when given (informative; the image size decides).
    pub aspect_ratio: Option<f32>,
}

/// Counters from loading, reported in stats.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadStats {
    /// Mesh primitive instances loaded (a primitive counts once per node that uses its mesh).
    pub primitives: usize,
    /// Triangles in the scene, every instance counted (after strips and fans
    /// are expanded and degenerate triangles dropped).
    pub triangles: usize,
    /// Triangles stored: the world mesh's plus each shared mesh's once.
    pub unique_triangles: usize,
    /// Mesh placements by nodes that share a mesh, plus `EXT_mesh_gpu_instancing` copies.
    pub instances: usize,
    /// Zero-area or collapsed triangles dropped.
    pub degenerate_triangles_skipped: usize,
    /// Orthographic cameras ignored (radcache renders perspective cameras).
    pub orthographic_cameras_skipped: usize,
}

/// One placement of a shared object-space mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInstance {
    /// Index into [`SceneDescription::meshes`].
    pub mesh: u32,
    /// Object-to-world transform (the node's world matrix, times the
    /// `EXT_mesh_gpu_instancing` T·R·S when present).
    pub world_from_object: Affine3A,
}

/// What a loader returns: geometry, materials, textures, lights and cameras.
#[derive(Clone, Debug, Default)]
pub struct SceneDescription {
    /// World-space triangles (meshes used once, and extra lights).
    pub mesh: TriangleMesh,
    /// Shared meshes in their object space (indices and winding as in the
    /// file, no transform applied).
    pub meshes: Vec<TriangleMesh>,
    /// Placements of [`SceneDescription::meshes`], in scene-traversal order.
    pub instances: Vec<MeshInstance>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub lights: Vec<PunctualLight>,
    /// Perspective cameras in glTF scene-traversal order of their nodes.
    pub cameras: Vec<Camera>,
    pub stats: LoadStats,
    /// The file's node animations (glTF §3.11).
    pub animation: AnimationInfo,
    /// Features the file uses that radcache does not render as meant, one
    /// line each (`gltf_features`).
    pub unsupported: Vec<String>,
}

/// What a file's animations are (all of them, selected or not, except
/// `duration`: the largest key time of the selected ones).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnimationInfo {
    /// Animations in the file.
    pub count: usize,
    /// Largest key time of the selected animations, in seconds (0 when none).
    pub duration: f32,
    /// Names in index order (`""` when unnamed).
    pub names: Vec<String>,
    /// Channels targeting morph-target `weights`, skipped.
    pub skipped_morph_channels: usize,
}
