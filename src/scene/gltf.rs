//! glTF 2.0 loader: `.gltf` (external files or `data:` URIs) and `.glb` into a
//! world-space [`SceneDescription`].
//!
//! # References
//! - Khronos, *glTF 2.0 Specification* (2021): §3.5 nodes and hierarchy
//!   (§3.5.2 transforms: a matrix or T·R·S; §3.5.3 strict trees), §3.6 buffers,
//!   buffer views and accessors (§3.6.2.4 bounds; §3.6.1.1 `data:` URIs),
//!   §3.7.2.1 primitive modes, winding (counter-clockwise = front) and the
//!   rule that a primitive without NORMAL gets flat normals, §3.8 textures and
//!   samplers, §3.9 materials (§3.9.2 metallic-roughness, sRGB baseColor and
//!   emissive; §3.9.6 default material), §3.10 cameras, §3.11 animations
//!   (see [`super::animation`]).
//! - Khronos extensions: `KHR_lights_punctual`, `KHR_materials_emissive_strength`,
//!   `KHR_materials_specular`, `KHR_materials_ior`, `KHR_texture_transform`
//!   (<https://github.com/KhronosGroup/glTF/tree/main/extensions/2.0/Khronos>);
//!   vendor extension `EXT_mesh_gpu_instancing`
//!   (<https://github.com/KhronosGroup/glTF/tree/main/extensions/2.0/Vendor/EXT_mesh_gpu_instancing>).
//!
//! # Conventions
//! - A mesh that one node uses is flattened into the world-space
//!   [`TriangleMesh`]: positions by the node's world matrix, normals by its
//!   inverse transpose (then normalised). Counter-clockwise is the front face;
//!   when a world matrix has a negative determinant the winding is reversed so
//!   that it stays so.
//! - A mesh that several nodes use, or that a node repeats through
//!   `EXT_mesh_gpu_instancing` (TRANSLATION, ROTATION, SCALE attributes; float,
//!   or normalised byte/short rotations; each copy's T·R·S applied before the
//!   node's world matrix), is read once into its object space
//!   (`SceneDescription::meshes`, degenerate triangles judged there) and placed
//!   by one `MeshInstance` per node and copy; `extensionsRequired` may name the
//!   extension. Whether placements stay shared is the scene's choice
//!   ([`super::Instancing`]).
//! - Scene: the `scene` property, else scene 0, else every root node. Nodes are
//!   visited depth first in the order of the file; cameras keep that order.
//! - Strips and fans become lists with the spec's winding (§3.7.2.1):
//!   strip triangle i = (vᵢ, vᵢ₊₁₊ᵢ﹪₂, vᵢ₊₂₋ᵢ﹪₂), fan triangle i = (vᵢ₊₁, vᵢ₊₂, v₀).
//! - A triangle is dropped as degenerate (counted in
//!   `LoadStats::degenerate_triangles_skipped`) when two of its indices are
//!   equal, or when its world-space edges from vertex 0 satisfy
//!   ‖e₁×e₂‖² ≤ 10⁻¹⁴‖e₁‖²‖e₂‖² (sine of the angle ≤ 10⁻⁷: zero area at f32
//!   precision, independent of the scene's scale).
//! - Textures are decoded to linear RGBA f32: baseColor, emissive and
//!   specularColor from sRGB (alpha stays linear), metallicRoughness and
//!   specular as stored. One [`Texture`] per (glTF texture, colour space) that a
//!   material uses; grey images give R = G = B. Float images are taken as linear.
//! - Every texture reference goes through KHR_texture_transform (offset,
//!   rotation, scale, texCoord override) into [`TextureRef::with_transform`].
//! - Lights: colour × intensity; position = node origin, direction = node −Z
//!   (rotation part only). Spot cones: cos of innerConeAngle (default 0) and
//!   outerConeAngle (default π/4). `range` (point and spot) windows the
//!   inverse square with the extension's recommended
//!   max(min(1 − (d/range)⁴, 1), 0) (`lights::range_window`); absent, the
//!   falloff is the inverse square alone.
//! - Animations: nodes that a selected channel targets take their animated
//!   T·R·S at [`LoadOptions::time`] (unanimated paths keep the node's own
//!   values); meshes, cameras and lights follow their nodes. Other nodes keep
//!   their static transform exactly.
//! - Cameras: perspective cameras with the rigid part of the node's world
//!   matrix (scale and shear removed; −Z, the view direction, kept exactly, +Y
//!   orthonormalised against it). Orthographic cameras are skipped and counted.
//! - Safety on user data: every URI is checked before any file is opened
//!   (`data:` URIs, or relative paths that stay inside the scene file's folder
//!   after lexical normalisation, unless [`LoadOptions::allow_external_uris`]);
//!   every buffer view and accessor is bounds-checked before the `gltf` crate's
//!   reader touches it, so short or malformed files give a [`SceneError`],
//!   never a panic or a silently truncated mesh.
//!
//! - Normal maps: `normalTexture` (linear, its `scale` and KHR_texture_transform)
//!   with corner tangents per triangle (`TriangleMesh::tangents`): TANGENT when
//!   given with NORMAL, else MikkTSpace (`bevy_mikktspace`) over the normals
//!   (flat ones without NORMAL, whose TANGENT the spec says to ignore) and
//!   TEXCOORD_0, in the primitive's own space, then transformed like the
//!   geometry (w flips under a mirror). The hit's frame: [`super::normal_map`].
//!
//! # Not supported
//! Occlusion (read, ignored: baked lighting) and clearcoat maps; TEXCOORD sets ≥ 1 (a [`TextureRef`]
//! keeps the set number but the mesh stores TEXCOORD_0 only); COLOR_n for n ≥ 1
//! (COLOR_0 multiplies the base colour, `TriangleMesh::colors`);
//! morph targets (the base geometry is loaded; `weights` animation channels
//! are skipped and counted) and skins (meshes are placed by
//! their node transform, in bind pose); alpha modes (MASK/BLEND are loaded as
//! opaque); KHR_materials_transmission, volume, clearcoat, sheen and the other
//! material extensions; mesh compression and quantisation extensions (files
//! that *require* an extension radcache lacks are refused); POINTS and LINES
//! primitives (an error, by the product's bad-input rule); orthographic cameras.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use glam::{Affine3A, Mat3, Mat4, Quat, Vec2, Vec3, Vec3A, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use crate::color::srgb_to_linear;

use super::animation::{AnimationSelection, Animations};
use super::description::{
    AnimationInfo, Camera, Material, MeshInstance, PunctualLight, SceneDescription, TriangleMesh,
};
use super::error::SceneError;
use super::texture::{Texture, TextureRef, Wrap};

/// Options for [`load_gltf`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Allow buffer/image URIs outside the scene file's folder (absolute
    /// paths, `file:` URIs, relative paths that climb out with `..`).
    pub allow_external_uris: bool,
    /// Time in seconds at which node animations are evaluated (§3.11).
    pub time: f32,
    /// Which animations apply.
    pub animation: AnimationSelection,
}

/// The one extension read from raw JSON (the gltf crate does not know it).
const GPU_INSTANCING: &str = "EXT_mesh_gpu_instancing";

/// Squared sine of the smallest angle between two triangle edges that still
/// counts as a triangle (see the module doc: 10⁻⁷, the f32 precision of the
/// cross product).
const DEGENERATE_SINE_SQUARED: f32 = 1e-14;

/// Load a `.gltf` or `.glb` file into a [`SceneDescription`].
///
/// Errors name the file and the cause (see [`SceneError`]); the loader never
/// panics on malformed input.
pub fn load_gltf(path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    // Read and parse; the GLB container is checked first so a truncated file says so.
    let bytes = crate::limits::read_bounded(path, crate::limits::MAX_SCENE_FILE_BYTES).map_err(
        |cause| SceneError::Read {
            path: path.to_path_buf(),
            cause,
        },
    )?;
    check_glb_container(path, &bytes)?;
    check_primitive_accessors(path, &bytes)?;
    let gltf::Gltf { document, blob } = parse_contained(path, &bytes)?;
    drop(bytes);
    let folder = path.parent().unwrap_or_else(|| Path::new("")).to_path_buf();

    // Check every URI before any referenced file is opened.
    let buffer_locations = document
        .buffers()
        .map(|buffer| match buffer.source() {
            gltf::buffer::Source::Bin => Ok(None),
            gltf::buffer::Source::Uri(uri) => resolve_uri(
                path,
                &folder,
                &label("buffer", buffer.index(), buffer.name()),
                uri,
                options,
            )
            .map(Some),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let image_locations = document
        .as_json()
        .images
        .iter()
        .enumerate()
        .map(|(index, image)| match &image.uri {
            Some(uri) => resolve_uri(
                path,
                &folder,
                &label("image", index, image.name.as_deref()),
                uri,
                options,
            )
            .map(Some),
            None => Ok(None),
        })
        .collect::<Result<Vec<_>, _>>()?;

    // Load the buffers and check every buffer view against its buffer.
    let buffers = load_buffers(path, &document, blob, &buffer_locations)?;
    check_buffer_views(path, &document, &buffers)?;
    // The gltf crate's animation accessors unwrap indices and enum values its
    // parser leaves unchecked (found by the fuzz harness): a panic there is an
    // error naming the file (limits.rs).
    let animations = crate::limits::contain_panic(|| {
        Animations::read(path, &document, &buffers, &options.animation)
    })
    .map_err(|message| SceneError::Invalid {
        path: path.to_path_buf(),
        message: format!("animations: the gltf crate panicked: {message}"),
    })??;

    let mut loader = Loader {
        path,
        document: &document,
        buffers: &buffers,
        image_locations,
        images: vec![None; document.images().len()],
        texture_ids: HashMap::new(),
        default_material: None,
        scene: SceneDescription::default(),
        mesh_uses: mesh_uses(&document),
        shared: HashMap::new(),
        animations: &animations,
        time: options.time,
    };
    loader.scene.animation = AnimationInfo {
        count: animations.count(),
        duration: animations.duration(),
        names: animations.names(),
        skipped_morph_channels: animations.skipped_morph_channels(),
    };
    // Materials (and the textures they use), in glTF index order.
    for material in document.materials() {
        let material = loader.convert_material(&material)?;
        loader.scene.materials.push(material);
    }
    // Meshes, lights and cameras of the scene's node hierarchy.
    loader.load_hierarchy()?;
    let scene = &mut loader.scene;
    let world = scene.mesh.indices.len();
    scene.stats.unique_triangles =
        world + scene.meshes.iter().map(|m| m.indices.len()).sum::<usize>();
    scene.stats.triangles = world
        + scene
            .instances
            .iter()
            .map(|i| scene.meshes[i.mesh as usize].indices.len())
            .sum::<usize>();
    scene.stats.instances = scene.instances.len();
    scene.unsupported = super::gltf_features::unsupported(&document);
    Ok(loader.scene)
}

/// Where a URI points: embedded (`data:`) or a file.
#[derive(Clone, Debug)]
enum Location {
    Embedded,
    File(PathBuf),
}

/// Everything the loading stages share.
struct Loader<'a> {
    path: &'a Path,
    document: &'a gltf::Document,
    buffers: &'a [gltf::buffer::Data],
    /// Per image: its URI's location, `None` for buffer-view images.
    image_locations: Vec<Option<Location>>,
    /// Decoded images, by glTF image index, filled on first use.
    images: Vec<Option<image::DynamicImage>>,
    /// (glTF texture index, sRGB?) → index into `scene.textures`.
    texture_ids: HashMap<(usize, bool), u32>,
    /// Index of the appended default material, once a primitive needs it.
    default_material: Option<u32>,
    scene: SceneDescription,
    /// Per glTF mesh: how many nodes use it (more than one: stored once).
    mesh_uses: Vec<usize>,
    /// glTF mesh index → index in `scene.meshes`.
    shared: HashMap<usize, u32>,
    /// Selected node animations, evaluated at `time`.
    animations: &'a Animations,
    time: f32,
}

/// `kind index "name"`: how errors name a glTF object.
pub(super) fn label(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind} {index} {name:?}"),
        None => format!("{kind} {index}"),
    }
}

/// A gltf crate error as a one-line cause.
fn parse_error(path: &Path, error: gltf::Error) -> SceneError {
    let cause = match error {
        gltf::Error::Binary(error) => format!("malformed GLB container: {error}"),
        gltf::Error::Deserialize(error) => format!("malformed JSON: {error}"),
        error => error.to_string(),
    };
    SceneError::Parse {
        path: path.to_path_buf(),
        cause: cause.replace('\n', " "),
    }
}

/// `gltf::Gltf::from_slice`, with a panic inside the gltf crate's validation
/// turned into an error naming the file (its validation indexes some arrays
/// directly; [`check_primitive_accessors`] catches the known case first, with
/// the field's name, and this is the backstop for the rest).
///
/// `EXT_mesh_gpu_instancing`, which radcache reads but the gltf crate does not
/// know, is taken out of `extensionsRequired` before validation.
fn parse_contained(path: &Path, bytes: &[u8]) -> Result<gltf::Gltf, SceneError> {
    // Ok(Err(name)): the file requires an extension radcache does not read.
    let parse = || -> Result<Result<gltf::Gltf, String>, gltf::Error> {
        let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(bytes)?;
        let mut json = document.into_json();
        if let Some(e) = json
            .extensions_required
            .iter()
            .find(|e| !super::gltf_features::SUPPORTED_EXTENSIONS.contains(&e.as_str()))
        {
            return Ok(Err(e.clone()));
        }
        json.extensions_required.retain(|e| e != GPU_INSTANCING);
        Ok(Ok(gltf::Gltf {
            document: gltf::Document::from_json(json)?,
            blob,
        }))
    };
    match crate::limits::contain_panic(parse) {
        Ok(Ok(Ok(parsed))) => Ok(parsed),
        Ok(Ok(Err(extension))) => Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "requires the extension {extension} (extensionsRequired), which radcache does not support"
            ),
        }),
        Ok(Err(error)) => Err(parse_error(path, error)),
        Err(message) => Err(SceneError::Parse {
            path: path.to_path_buf(),
            cause: format!("invalid glTF (the gltf crate's validation failed: {message})"),
        }),
    }
}

/// Every accessor index of a mesh primitive (attributes, indices, morph
/// targets) must name an accessor (glTF 2.0 §3.7.2.1): the gltf crate's
/// validation reads them unchecked and panics otherwise. Reads the JSON
/// without validating it; malformed JSON is left to the parser's own error.
fn check_primitive_accessors(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    let json: std::borrow::Cow<[u8]> = if bytes.starts_with(b"glTF") {
        match gltf::Glb::from_slice(bytes) {
            Ok(glb) => glb.json,
            Err(_) => return Ok(()),
        }
    } else {
        std::borrow::Cow::Borrowed(bytes)
    };
    let Ok(root) = serde_json::from_slice::<serde_json::Value>(&json) else {
        return Ok(());
    };
    let count = root["accessors"].as_array().map_or(0, Vec::len);
    let check = |field: String, value: &serde_json::Value| match value.as_u64() {
        Some(index) if index as usize >= count => Err(SceneError::Parse {
            path: path.to_path_buf(),
            cause: format!("{field}: accessor {index} does not exist (the file has {count})"),
        }),
        _ => Ok(()),
    };
    let empty = Vec::new();
    for (m, mesh) in root["meshes"]
        .as_array()
        .unwrap_or(&empty)
        .iter()
        .enumerate()
    {
        let primitives = mesh["primitives"].as_array().unwrap_or(&empty);
        for (p, primitive) in primitives.iter().enumerate() {
            let at = format!("meshes[{m}].primitives[{p}]");
            check(format!("{at}.indices"), &primitive["indices"])?;
            let targets = primitive["targets"].as_array().unwrap_or(&empty);
            let maps = std::iter::once((format!("{at}.attributes"), &primitive["attributes"]))
                .chain(
                    targets
                        .iter()
                        .enumerate()
                        .map(|(t, target)| (format!("{at}.targets[{t}]"), target)),
                );
            for (prefix, map) in maps {
                if let Some(map) = map.as_object() {
                    for (name, value) in map {
                        check(format!("{prefix}.{name}"), value)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Check the 12-byte GLB header (magic, version, total length) against the file size.
fn check_glb_container(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let parse = |cause: String| SceneError::Parse {
        path: path.to_path_buf(),
        cause,
    };
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(parse(format!(
            "truncated GLB: {} bytes, less than the 12-byte header",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(parse(format!(
            "GLB version {version}, radcache reads version 2"
        )));
    }
    if (length as usize) < 12 {
        return Err(parse(format!(
            "malformed GLB container: header declares {length} bytes, less than the header"
        )));
    }
    if length as usize > bytes.len() {
        return Err(parse(format!(
            "truncated GLB: header declares {length} bytes but the file has {}",
            bytes.len()
        )));
    }
    Ok(())
}

/// Decode `%XX` escapes exactly as the `gltf` crate does (urlencoding 2);
/// `None` when the result is not UTF-8 (where the crate would panic).
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let hex = |b: u8| (b as char).to_digit(16).map(|d| d as u8);
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        let escaped = match (
            b,
            bytes.get(i + 1).copied().and_then(hex),
            bytes.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(high), Some(low)) => Some((high << 4) | low),
            _ => None,
        };
        match escaped {
            Some(value) => {
                out.push(value);
                i += 3;
            }
            None => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

/// Check one buffer or image URI and say where it points.
fn resolve_uri(
    path: &Path,
    folder: &Path,
    resource: &str,
    uri: &str,
    options: &LoadOptions,
) -> Result<Location, SceneError> {
    let refuse = |reason: &str| SceneError::Uri {
        path: path.to_path_buf(),
        resource: resource.to_string(),
        uri: uri.to_string(),
        reason: reason.to_string(),
    };
    const HINT: &str = "(LoadOptions::allow_external_uris allows it)";
    if uri.starts_with("data:") {
        return Ok(Location::Embedded);
    }
    if uri.is_empty() {
        return Err(refuse("empty URI"));
    }
    // The gltf crate treats any URI with a ':' as having a scheme.
    if uri.contains(':') {
        let Some(file) = uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"))
        else {
            return Err(refuse(
                "unsupported URI scheme (radcache reads data: URIs and relative paths)",
            ));
        };
        if !options.allow_external_uris {
            return Err(refuse(&format!(
                "file: URIs may point outside the scene folder {HINT}"
            )));
        }
        return Ok(Location::File(PathBuf::from(file)));
    }
    let decoded =
        percent_decode(uri).ok_or_else(|| refuse("percent-encoding does not decode to UTF-8"))?;
    let relative = Path::new(&decoded);
    // Lexical normalisation: `.` vanishes, `..` climbs; escaping the folder or
    // starting at a root leaves it.
    let mut depth = 0usize;
    let mut outside = None;
    for component in relative.components() {
        match component {
            Component::Prefix(_) | Component::RootDir => outside = Some("absolute path"),
            Component::CurDir => {}
            Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None => outside = outside.or(Some("path escapes the scene folder")),
            },
            Component::Normal(_) => depth += 1,
        }
    }
    if let Some(reason) = outside {
        if !options.allow_external_uris {
            return Err(refuse(&format!("{reason} {HINT}")));
        }
    }
    Ok(Location::File(folder.join(relative)))
}

/// Read every buffer's bytes and check them against its byteLength.
fn load_buffers(
    path: &Path,
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    locations: &[Option<Location>],
) -> Result<Vec<gltf::buffer::Data>, SceneError> {
    let mut buffers = Vec::with_capacity(locations.len());
    for (buffer, location) in document.buffers().zip(locations) {
        let resource = label("buffer", buffer.index(), buffer.name());
        let data_error = |message: String| SceneError::Data {
            path: path.to_path_buf(),
            resource: resource.clone(),
            message,
        };
        let data = match location {
            None => blob.take().ok_or_else(|| {
                data_error("refers to the GLB binary chunk, but the file has none".to_string())
            })?,
            Some(Location::Embedded) => {
                gltf::buffer::Data::from_source(buffer.source(), None)
                    .map_err(|error| data_error(format!("cannot decode its data: URI: {error}")))?
                    .0
            }
            Some(Location::File(file)) => {
                // Its first byteLength bytes: a longer file is never read whole.
                let wanted = (buffer.length() as u64).min(crate::limits::MAX_SCENE_FILE_BYTES);
                crate::limits::read_prefix(file, wanted).map_err(|cause| {
                    SceneError::ExternalFile {
                        path: path.to_path_buf(),
                        resource: resource.clone(),
                        file: file.clone(),
                        cause,
                    }
                })?
            }
        };
        if data.len() < buffer.length() {
            return Err(data_error(format!(
                "has {} bytes, but its byteLength is {}",
                data.len(),
                buffer.length()
            )));
        }
        buffers.push(gltf::buffer::Data(data));
    }
    Ok(buffers)
}

/// Every buffer view must lie inside its buffer's declared byteLength
/// (§3.6.2.4; the data is at least that long, `load_buffers`).
fn check_buffer_views(
    path: &Path,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<(), SceneError> {
    for view in document.views() {
        let data_len = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
        let buffer_len = view.buffer().length().min(data_len);
        let end = view.offset().checked_add(view.length());
        if end.is_none_or(|end| end > buffer_len) {
            return Err(SceneError::Data {
                path: path.to_path_buf(),
                resource: label("buffer view", view.index(), view.name()),
                message: format!(
                    "bytes {}..{} lie outside buffer {} (byteLength {buffer_len})",
                    view.offset(),
                    view.offset().saturating_add(view.length()),
                    view.buffer().index()
                ),
            });
        }
    }
    Ok(())
}

/// Check that the gltf crate's reader can read `accessor` completely and
/// safely: component type and dimensions as expected, count ≥ 1, stride ≥
/// element size, all elements (and sparse parts) inside their buffer views.
pub(super) fn check_accessor(
    accessor: &gltf::Accessor,
    semantic: &str,
    types: &[DataType],
    dimensions: Dimensions,
) -> Result<(), String> {
    let what = format!("{semantic} accessor {}", accessor.index());
    if !types.contains(&accessor.data_type()) || accessor.dimensions() != dimensions {
        return Err(format!(
            "{what} is {:?} {:?}, radcache reads {dimensions:?} of {types:?}",
            accessor.dimensions(),
            accessor.data_type()
        ));
    }
    let integer = !matches!(accessor.data_type(), DataType::F32);
    if semantic.starts_with("TEXCOORD") && integer && !accessor.normalized() {
        return Err(format!(
            "{what} holds unnormalized integers (KHR_mesh_quantization is not supported)"
        ));
    }
    let count = accessor.count();
    let span = |what: &str, view: gltf::buffer::View, offset: usize, count: usize, size: usize| {
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(format!(
                "{what}: byteStride {stride} is smaller than its {size}-byte elements"
            ));
        }
        let end = count
            .checked_sub(1)
            .and_then(|last| stride.checked_mul(last))
            .and_then(|bytes| bytes.checked_add(offset))
            .and_then(|bytes| bytes.checked_add(size));
        match end {
            None => Err(format!("{what}: count {count} is invalid")),
            Some(end) if end > view.length() => Err(format!(
                "{what} needs bytes {offset}..{end} of buffer view {}, which has {} bytes (out of bounds)",
                view.index(),
                view.length()
            )),
            Some(_) => Ok(()),
        }
    };
    match accessor.view() {
        Some(view) => span(&what, view, accessor.offset(), count, accessor.size())?,
        None if accessor.sparse().is_none() => return Err(format!("{what} has no bufferView")),
        None if count == 0 => return Err(format!("{what}: count 0 is invalid")),
        None => {}
    }
    if let Some(sparse) = accessor.sparse() {
        let indices = sparse.indices();
        span(
            &format!("{what} sparse indices"),
            indices.view(),
            indices.offset(),
            sparse.count(),
            indices.index_type().size(),
        )?;
        let values = sparse.values();
        span(
            &format!("{what} sparse values"),
            values.view(),
            values.offset(),
            sparse.count(),
            accessor.size(),
        )?;
    }
    Ok(())
}

use super::normal_matrix;

/// The rigid part of a world matrix: translation plus the rotation whose −Z
/// is the matrix's −Z and whose +Y is the matrix's +Y orthonormalised
/// against it. `None` for singular matrices.
fn rigid_part(world: &Affine3A) -> Option<Affine3A> {
    let z = world.matrix3.z_axis.normalize_or_zero();
    let x = world.matrix3.y_axis.cross(z).normalize_or_zero();
    if z == Vec3A::ZERO || x == Vec3A::ZERO {
        return None;
    }
    let y = z.cross(x);
    Some(Affine3A::from_cols(x, y, z, world.translation))
}

/// Whether the world-space triangle has zero area at f32 precision (module doc).
#[inline]
fn is_degenerate(p0: Vec3, p1: Vec3, p2: Vec3) -> bool {
    let (e1, e2) = (p1 - p0, p2 - p0);
    let area2 = e1.cross(e2).length_squared();
    let threshold = DEGENERATE_SINE_SQUARED * e1.length_squared() * e2.length_squared();
    // NaN (overflowing edges) counts as degenerate too.
    area2.is_nan() || threshold.is_nan() || area2 <= threshold
}

/// Triangle list (as index triples) from a TRIANGLES / STRIP / FAN index list (§3.7.2.1).
fn assemble_triangles(mode: Mode, indices: &[u32]) -> Result<Vec<[u32; 3]>, String> {
    match mode {
        Mode::Triangles => {
            if indices.len() % 3 != 0 {
                return Err(format!(
                    "TRIANGLES with {} indices, not a multiple of 3",
                    indices.len()
                ));
            }
            Ok(indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect())
        }
        Mode::TriangleStrip => Ok(indices
            .windows(3)
            .enumerate()
            .map(|(i, w)| {
                if i % 2 == 0 {
                    [w[0], w[1], w[2]]
                } else {
                    [w[0], w[2], w[1]]
                }
            })
            .collect()),
        Mode::TriangleFan => Ok(match indices.split_first() {
            Some((&first, rest)) => rest.windows(2).map(|w| [w[0], w[1], first]).collect(),
            None => Vec::new(),
        }),
        _ => Ok(Vec::new()),
    }
}

/// The glTF name of an unsupported primitive mode, `None` for triangle modes.
fn unsupported_mode_name(mode: Mode) -> Option<&'static str> {
    match mode {
        Mode::Points => Some("POINTS"),
        Mode::Lines => Some("LINES"),
        Mode::LineLoop => Some("LINE_LOOP"),
        Mode::LineStrip => Some("LINE_STRIP"),
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => None,
    }
}

/// The first non-finite entry of `values`, as (vertex index, value text).
fn first_non_finite<T: Copy + std::fmt::Debug>(
    values: &[T],
    finite: impl Fn(T) -> bool,
) -> Option<(usize, String)> {
    values
        .iter()
        .position(|&v| !finite(v))
        .map(|i| (i, format!("{:?}", values[i])))
}

impl Loader<'_> {
    // ---------------------------------------------------------------- materials

    /// A glTF material with its extensions, textures decoded on first use.
    fn convert_material(&mut self, material: &gltf::Material) -> Result<Material, SceneError> {
        let index = material.index().unwrap_or(0);
        let what = label("material", index, material.name());
        let pbr = material.pbr_metallic_roughness();
        let mut out = Material {
            name: material
                .name()
                .map_or_else(|| format!("material {index}"), str::to_string),
            base_color: Vec4::from(pbr.base_color_factor()),
            base_color_texture: None,
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            metallic_roughness_texture: None,
            emissive: Vec3::from(material.emissive_factor())
                * material.emissive_strength().unwrap_or(1.0),
            emissive_texture: None,
            ior: material.ior().unwrap_or(1.5),
            double_sided: material.double_sided(),
            brdf_override: self.brdf_override(material, index)?,
            ..Material::default()
        };
        out.base_color_texture = self.texture_ref(pbr.base_color_texture(), true, &what)?;
        out.metallic_roughness_texture =
            self.texture_ref(pbr.metallic_roughness_texture(), false, &what)?;
        out.emissive_texture = self.texture_ref(material.emissive_texture(), true, &what)?;
        (out.normal_texture, out.normal_scale) =
            self.normal_texture_ref(material.normal_texture(), &what)?;
        if let Some(specular) = material.specular() {
            out.specular_factor = specular.specular_factor();
            out.specular_texture = self.texture_ref(specular.specular_texture(), false, &what)?;
            out.specular_color = Vec3::from(specular.specular_color_factor());
            out.specular_color_texture =
                self.texture_ref(specular.specular_color_texture(), true, &what)?;
        }
        Ok(out)
    }

    /// The material `extras` key `"radcache_brdf"`, which must be a string.
    fn brdf_override(
        &self,
        material: &gltf::Material,
        index: usize,
    ) -> Result<Option<String>, SceneError> {
        let Some(raw) = material.extras() else {
            return Ok(None);
        };
        let error = |message: String| SceneError::Material {
            path: self.path.to_path_buf(),
            material: index,
            material_name: material.name().map(str::to_string),
            message,
        };
        let extras: serde_json::Value = serde_json::from_str(raw.get())
            .map_err(|e| error(format!("extras are not valid JSON: {e}")))?;
        match extras.get("radcache_brdf") {
            None => Ok(None),
            Some(serde_json::Value::String(name)) => Ok(Some(name.clone())),
            Some(other) => Err(error(format!(
                "extras.radcache_brdf must be a string naming a BRDF, not {other}"
            ))),
        }
    }

    /// A texture reference with its KHR_texture_transform; decodes the texture
    /// (in the given colour space) the first time it is used.
    fn texture_ref(
        &mut self,
        info: Option<gltf::texture::Info>,
        srgb: bool,
        material: &str,
    ) -> Result<Option<TextureRef>, SceneError> {
        let Some(info) = info else { return Ok(None) };
        let id = self.texture(&info.texture(), srgb, material)?;
        let mut texcoord = info.tex_coord();
        let (offset, rotation, scale) = match info.texture_transform() {
            Some(transform) => {
                texcoord = transform.tex_coord().unwrap_or(texcoord);
                (transform.offset(), transform.rotation(), transform.scale())
            }
            None => ([0.0; 2], 0.0, [1.0; 2]),
        };
        Ok(Some(TextureRef::with_transform(
            id,
            texcoord,
            Vec2::from(offset),
            rotation,
            Vec2::from(scale),
        )))
    }

    /// The normalTexture reference (linear) and its `scale`; its
    /// KHR_texture_transform read from the JSON (the gltf crate exposes
    /// none for normal textures).
    fn normal_texture_ref(
        &mut self,
        normal: Option<gltf::material::NormalTexture>,
        material: &str,
    ) -> Result<(Option<TextureRef>, f32), SceneError> {
        let Some(normal) = normal else {
            return Ok((None, 1.0));
        };
        let id = self.texture(&normal.texture(), false, material)?;
        let transform = normal.extension_value("KHR_texture_transform");
        let pair = |key: &str, default: [f32; 2]| {
            transform
                .and_then(|t| t.get(key))
                .and_then(|v| serde_json::from_value::<[f32; 2]>(v.clone()).ok())
                .unwrap_or(default)
        };
        let rotation = transform
            .and_then(|t| t.get("rotation"))
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(0.0) as f32;
        let texcoord = transform
            .and_then(|t| t.get("texCoord"))
            .and_then(serde_json::Value::as_u64)
            .map_or(normal.tex_coord(), |t| t.min(u32::MAX as u64) as u32);
        let reference = TextureRef::with_transform(
            id,
            texcoord,
            Vec2::from(pair("offset", [0.0; 2])),
            rotation,
            Vec2::from(pair("scale", [1.0; 2])),
        );
        Ok((Some(reference), normal.scale()))
    }

    /// Index into `scene.textures` of (glTF texture, colour space), decoding it if new.
    fn texture(
        &mut self,
        texture: &gltf::Texture,
        srgb: bool,
        material: &str,
    ) -> Result<u32, SceneError> {
        if let Some(&id) = self.texture_ids.get(&(texture.index(), srgb)) {
            return Ok(id);
        }
        let path = self.path;
        let image = texture.source();
        let resource = format!(
            "{} (texture {}, used by {material})",
            label("image", image.index(), image.name()),
            texture.index()
        );
        let image_error = |message: String| SceneError::Image {
            path: path.to_path_buf(),
            resource: resource.clone(),
            message,
        };
        let decoded = self.decoded_image(&image, &resource)?;
        let (width, height) = (decoded.width() as usize, decoded.height() as usize);
        let texels = convert_texels(decoded, srgb).map_err(image_error)?;
        let sampler = texture.sampler();
        let wrap = |mode| match mode {
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        };
        let out = Texture {
            width,
            height,
            texels,
            wrap_s: wrap(sampler.wrap_s()),
            wrap_t: wrap(sampler.wrap_t()),
            nearest: sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest),
        };
        let id = u32::try_from(self.scene.textures.len())
            .map_err(|_| image_error("too many textures".into()))?;
        self.scene.textures.push(out);
        self.texture_ids.insert((texture.index(), srgb), id);
        Ok(id)
    }

    /// The decoded pixels of a glTF image (decoded once, on first use).
    fn decoded_image(
        &mut self,
        image: &gltf::Image,
        resource: &str,
    ) -> Result<&image::DynamicImage, SceneError> {
        let (index, path) = (image.index(), self.path);
        let image_error = |message: String| SceneError::Image {
            path: path.to_path_buf(),
            resource: resource.to_string(),
            message,
        };
        if self.images.get(index).is_some_and(Option::is_none) {
            // `gltf::Image::source` unwraps these two; check them first.
            let json = self.document.as_json().images.get(index);
            match json.map(|j| {
                (
                    j.buffer_view.is_some(),
                    j.uri.is_some(),
                    j.mime_type.is_some(),
                )
            }) {
                Some((true, _, false)) => {
                    return Err(image_error("bufferView image without mimeType".into()))
                }
                Some((false, false, _)) => {
                    return Err(image_error("image has neither uri nor bufferView".into()))
                }
                Some(_) => {}
                None => return Err(image_error("image index out of range".into())),
            }
            let location = self.image_locations.get(index).cloned().flatten();
            let json = &self.document.as_json().images[index];
            let encoded: std::borrow::Cow<[u8]> = match (&json.buffer_view, location) {
                (Some(view), _) => {
                    let view = self
                        .document
                        .views()
                        .nth(view.value())
                        .ok_or_else(|| image_error("bufferView index out of range".into()))?;
                    // Views lie inside their buffers (`check_buffer_views`).
                    let bytes = self
                        .buffers
                        .get(view.buffer().index())
                        .and_then(|b| b.0.get(view.offset()..view.offset() + view.length()))
                        .ok_or_else(|| image_error("bufferView outside its buffer".into()))?;
                    std::borrow::Cow::Borrowed(bytes)
                }
                (None, Some(Location::File(file))) => {
                    let external = |cause| SceneError::ExternalFile {
                        path: path.to_path_buf(),
                        resource: resource.to_string(),
                        file: file.clone(),
                        cause,
                    };
                    std::borrow::Cow::Owned(
                        crate::limits::read_bounded(&file, MAX_IMAGE_FILE_BYTES)
                            .map_err(external)?,
                    )
                }
                (None, _) => {
                    let uri = json.uri.as_deref().unwrap_or("");
                    let source = gltf::buffer::Source::Uri(uri);
                    std::borrow::Cow::Owned(
                        gltf::buffer::Data::from_source(source, None)
                            .map_err(|e| image_error(format!("cannot decode its data: URI: {e}")))?
                            .0,
                    )
                }
            };
            let mime = json.mime_type.as_ref().map(|m| m.0.as_str());
            let data = decode_image(&encoded, mime).map_err(image_error)?;
            if let Some(slot) = self.images.get_mut(index) {
                *slot = Some(data);
            }
        }
        self.images
            .get(index)
            .and_then(Option::as_ref)
            .ok_or_else(|| image_error("image index out of range".into()))
    }

    // ---------------------------------------------------------------- hierarchy

    /// Visit the chosen scene's nodes depth first, composing world transforms.
    fn load_hierarchy(&mut self) -> Result<(), SceneError> {
        let (document, path) = (self.document, self.path);
        // The `scene` property, else scene 0, else every node that is no node's child.
        let roots: Vec<gltf::Node> = match document
            .default_scene()
            .or_else(|| document.scenes().next())
        {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut is_child = vec![false; document.nodes().len()];
                for child in document.nodes().flat_map(|node| node.children()) {
                    if let Some(flag) = is_child.get_mut(child.index()) {
                        *flag = true;
                    }
                }
                document
                    .nodes()
                    .filter(|node| !is_child.get(node.index()).copied().unwrap_or(false))
                    .collect()
            }
        };
        let mut visited = vec![false; document.nodes().len()];
        let mut stack: Vec<(gltf::Node, Affine3A)> = roots
            .into_iter()
            .rev()
            .map(|node| (node, Affine3A::IDENTITY))
            .collect();
        while let Some((node, parent)) = stack.pop() {
            let node_error = |message: String| SceneError::Node {
                path: path.to_path_buf(),
                node: node.index(),
                node_name: node.name().map(str::to_string),
                message,
            };
            match visited.get_mut(node.index()) {
                Some(seen) if !*seen => *seen = true,
                _ => {
                    return Err(node_error(
                        "reached twice in the hierarchy (a cycle or a node with two parents; glTF §3.5.3)".into(),
                    ))
                }
            }
            let local = if self.animations.is_animated(node.index()) {
                animated_transform(&node, self.animations, self.time)
            } else {
                local_transform(&node)
            };
            let world = parent * local.map_err(node_error)?;
            if let Some(mesh) = node.mesh() {
                let copies =
                    gpu_instances(&node, self.document, self.buffers).map_err(node_error)?;
                let shared =
                    copies.is_some() || self.mesh_uses.get(mesh.index()).copied().unwrap_or(0) > 1;
                if shared {
                    let index = self.shared_mesh(&mesh)?;
                    for copy in copies.unwrap_or_else(|| vec![Affine3A::IDENTITY]) {
                        let world_from_object = world * copy;
                        if !world_from_object.is_finite() {
                            return Err(node_error("instance transform is not finite".into()));
                        }
                        self.scene.stats.primitives += mesh.primitives().len();
                        self.scene.instances.push(MeshInstance {
                            mesh: index,
                            world_from_object,
                        });
                    }
                } else {
                    self.add_mesh(&mesh, &world)?;
                }
            }
            if let Some(camera) = node.camera() {
                self.add_camera(&camera, &world).map_err(node_error)?;
            }
            if let Some(light) = node.light() {
                self.add_light(&light, &world).map_err(node_error)?;
            }
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|child| (child, world)));
        }
        Ok(())
    }

    /// A perspective camera with the rigid part of its node's transform.
    fn add_camera(&mut self, camera: &gltf::Camera, world: &Affine3A) -> Result<(), String> {
        match camera.projection() {
            gltf::camera::Projection::Orthographic(_) => {
                self.scene.stats.orthographic_cameras_skipped += 1
            }
            gltf::camera::Projection::Perspective(perspective) => {
                let yfov = perspective.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(format!(
                        "camera {}: yfov {yfov} is not in (0, π)",
                        camera.index()
                    ));
                }
                let world_from_camera = rigid_part(world)
                    .ok_or_else(|| format!("camera {}: singular node transform", camera.index()))?;
                self.scene.cameras.push(Camera {
                    world_from_camera,
                    yfov,
                    aspect_ratio: perspective.aspect_ratio(),
                });
            }
        }
        Ok(())
    }

    /// A KHR_lights_punctual light at the node's origin, shining down its −Z.
    fn add_light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light,
        world: &Affine3A,
    ) -> Result<(), String> {
        let rigid = rigid_part(world)
            .ok_or_else(|| format!("light {}: singular node transform", light.index()))?;
        let position = Vec3::from(rigid.translation);
        let direction = Vec3::from(-rigid.matrix3.z_axis);
        let intensity = Vec3::from(light.color()) * light.intensity();
        if !intensity.is_finite() {
            return Err(format!(
                "light {}: colour × intensity is not finite",
                light.index()
            ));
        }
        // `range` must be > 0 (the extension's schema); absent means unbounded.
        let range = match light.range() {
            None => f32::INFINITY,
            Some(r) if r > 0.0 && r.is_finite() => r,
            Some(r) => {
                return Err(format!(
                    "light {}: range {r} is not a positive number",
                    light.index()
                ))
            }
        };
        self.scene.lights.push(match light.kind() {
            gltf::khr_lights_punctual::Kind::Point => PunctualLight::Point {
                position,
                intensity,
                range,
            },
            gltf::khr_lights_punctual::Kind::Directional => PunctualLight::Directional {
                direction,
                irradiance: intensity,
            },
            gltf::khr_lights_punctual::Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => PunctualLight::Spot {
                position,
                direction,
                intensity,
                cos_inner: inner_cone_angle.cos(),
                cos_outer: outer_cone_angle.cos(),
                range,
            },
        });
        Ok(())
    }

    // ---------------------------------------------------------------- meshes

    /// Every primitive of a mesh used once, in world space.
    fn add_mesh(&mut self, mesh: &gltf::Mesh, world: &Affine3A) -> Result<(), SceneError> {
        for primitive in mesh.primitives() {
            self.scene.stats.primitives += 1;
            self.add_primitive(mesh, &primitive, world, None)?;
        }
        Ok(())
    }

    /// The index in `scene.meshes` of a shared mesh, read into its object
    /// space on first use.
    fn shared_mesh(&mut self, mesh: &gltf::Mesh) -> Result<u32, SceneError> {
        if let Some(&index) = self.shared.get(&mesh.index()) {
            return Ok(index);
        }
        let index = self.scene.meshes.len();
        self.scene.meshes.push(TriangleMesh::default());
        for primitive in mesh.primitives() {
            self.add_primitive(mesh, &primitive, &Affine3A::IDENTITY, Some(index))?;
        }
        self.shared.insert(mesh.index(), index as u32);
        Ok(index as u32)
    }

    /// The material index a primitive's triangles get (appending the default
    /// material once if the primitive has none).
    fn material_index(&mut self, primitive: &gltf::Primitive) -> u32 {
        if let Some(index) = primitive.material().index() {
            return index as u32;
        }
        *self.default_material.get_or_insert_with(|| {
            self.scene.materials.push(Material::default());
            (self.scene.materials.len() - 1) as u32
        })
    }

    /// One primitive: read and check its attributes, build triangles, append
    /// to the world mesh (`shared` = `None`) or to shared mesh `shared`.
    fn add_primitive(
        &mut self,
        mesh: &gltf::Mesh,
        primitive: &gltf::Primitive,
        world: &Affine3A,
        shared: Option<usize>,
    ) -> Result<(), SceneError> {
        let path = self.path;
        let error = |message: String| SceneError::Primitive {
            path: path.to_path_buf(),
            mesh: mesh.index(),
            mesh_name: mesh.name().map(str::to_string),
            primitive: primitive.index(),
            message,
        };
        if let Some(mode) = unsupported_mode_name(primitive.mode()) {
            return Err(SceneError::UnsupportedMode {
                path: path.to_path_buf(),
                mesh: mesh.index(),
                mesh_name: mesh.name().map(str::to_string),
                primitive: primitive.index(),
                mode,
            });
        }

        // Read the attributes, each bounds-checked before the reader runs.
        let material = self.material_index(primitive);
        let normal_mapped = self.scene.materials[material as usize]
            .normal_texture
            .is_some();
        let mut attributes =
            read_attributes(primitive, self.buffers, normal_mapped).map_err(error)?;
        // All-white COLOR_0 (exporters write it by default) changes nothing:
        // dropped, so the material stays untextured for the radiance cache.
        if attributes
            .colors
            .as_ref()
            .is_some_and(|c| c.iter().all(|&v| v == Vec3::ONE))
        {
            attributes.colors = None;
        }
        if attributes.colors.is_some() {
            self.scene.materials[material as usize].vertex_colors = true;
        }
        // Triangle list from the indices (checked) and the mode.
        let vertex_count = attributes.positions.len();
        let indices = match attributes.indices.take() {
            Some(indices) => indices,
            None => (0..vertex_count as u32).collect(),
        };
        if let Some((at, &index)) = indices
            .iter()
            .enumerate()
            .find(|&(_, &i)| i as usize >= vertex_count)
        {
            return Err(error(format!(
                "index {index} at position {at} is out of range ({vertex_count} vertices)"
            )));
        }
        let triangles = assemble_triangles(primitive.mode(), &indices).map_err(error)?;
        // Tangent frames of a normal-mapped primitive, in its own space.
        let tangents = if normal_mapped {
            corner_tangents(&attributes, &triangles).map_err(error)?
        } else {
            None
        };
        // World space, degenerate triangles dropped, counter-clockwise kept.
        let geometry =
            WorldPrimitive::new(attributes, &triangles, tangents, world).map_err(error)?;
        self.scene.stats.degenerate_triangles_skipped += triangles.len() - geometry.triangles.len();
        // Append to the scene mesh.
        let target = match shared {
            None => &mut self.scene.mesh,
            Some(i) => &mut self.scene.meshes[i],
        };
        geometry.append_to(target, material).map_err(error)?;
        Ok(())
    }
}

/// Corner tangents of a normal-mapped primitive's `triangles`, in the
/// primitive's space: TANGENT when the file gives it with NORMAL, else
/// MikkTSpace (glTF 2.0 §3.7.2.1: a primitive without NORMAL gets flat
/// normals and its TANGENT is ignored) over the vertex normals (or the flat
/// ones) and TEXCOORD_0. `None` without TEXCOORD_0 (nothing to map).
fn corner_tangents(
    attributes: &Attributes,
    triangles: &[[u32; 3]],
) -> Result<Option<Vec<[Vec4; 3]>>, String> {
    let Some(uvs) = &attributes.uvs else {
        return Ok(None);
    };
    if let (Some(_), Some(t)) = (&attributes.normals, &attributes.tangents) {
        return Ok(Some(
            triangles
                .iter()
                .map(|idx| idx.map(|i| t[i as usize]))
                .collect(),
        ));
    }
    struct Faces<'a> {
        positions: &'a [Vec3],
        normals: Option<&'a [Vec3]>,
        uvs: &'a [Vec2],
        triangles: &'a [[u32; 3]],
        out: Vec<[Vec4; 3]>,
    }
    impl bevy_mikktspace::Geometry for Faces<'_> {
        fn num_faces(&self) -> usize {
            self.triangles.len()
        }
        fn num_vertices_of_face(&self, _: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.positions[self.triangles[face][vert] as usize].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            match self.normals {
                Some(n) => n[self.triangles[face][vert] as usize].to_array(),
                None => face_normal(self.positions, self.triangles[face]).to_array(),
            }
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            self.uvs[self.triangles[face][vert] as usize].to_array()
        }
        fn set_tangent(
            &mut self,
            tangent: Option<bevy_mikktspace::TangentSpace>,
            face: usize,
            vert: usize,
        ) {
            // No frame (a degenerate face alone): zero, shaded unmapped.
            // w negated: MikkTSpace's bitangent follows +v, but glTF's v runs
            // down the image while a normal map's green runs up it (the sign
            // Blender's exporter writes into TANGENT, and three.js's
            // `negateSign` for glTF); checked against NormalTangentMirrorTest's
            // own TANGENTs in tests/normal_maps.rs.
            self.out[face][vert] = tangent.map_or(Vec4::ZERO, |t| {
                let [x, y, z, w] = t.tangent_encoded();
                Vec4::new(x, y, z, -w)
            });
        }
    }
    let mut faces = Faces {
        positions: &attributes.positions,
        normals: attributes.normals.as_deref(),
        uvs,
        triangles,
        out: vec![[Vec4::ZERO; 3]; triangles.len()],
    };
    // The crate's algorithm indexes its own arrays: a panic is an error here.
    crate::limits::contain_panic(|| bevy_mikktspace::generate_tangents(&mut faces))
        .map_err(|panic| format!("MikkTSpace tangent generation panicked: {panic}"))?
        .map_err(|e| format!("MikkTSpace tangent generation failed: {e}"))?;
    Ok(Some(faces.out))
}

/// Unit normal of a stored triangle from its counter-clockwise winding.
fn face_normal(positions: &[Vec3], [a, b, c]: [u32; 3]) -> Vec3 {
    let p = |i: u32| positions.get(i as usize).copied().unwrap_or(Vec3::ZERO);
    (p(b) - p(a)).cross(p(c) - p(a)).normalize_or_zero()
}

/// A primitive's geometry in world space, with its kept triangles.
struct WorldPrimitive {
    positions: Vec<Vec3>,
    /// Unit normals (zero where the file's normal was zero), `None` without NORMAL.
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    colors: Option<Vec<Vec3>>,
    /// Non-degenerate triangles, counter-clockwise in world space.
    triangles: Vec<[u32; 3]>,
    /// Corner tangents of `triangles` (world), for a normal-mapped primitive.
    tangents: Option<Vec<[Vec4; 3]>>,
}

impl WorldPrimitive {
    /// Transform `attributes` by `world` (normals by the inverse transpose),
    /// reverse the winding if `world` mirrors, and drop degenerate triangles.
    /// The indices of `triangles` must be in range.
    fn new(
        attributes: Attributes,
        triangles: &[[u32; 3]],
        tangents: Option<Vec<[Vec4; 3]>>,
        world: &Affine3A,
    ) -> Result<WorldPrimitive, String> {
        let positions: Vec<Vec3> = attributes
            .positions
            .iter()
            .map(|&p| world.transform_point3(p))
            .collect();
        if let Some((vertex, value)) = first_non_finite(&positions, Vec3::is_finite) {
            return Err(format!(
                "POSITION of vertex {vertex} is not finite after the node transform ({value})"
            ));
        }
        let linear = Mat3::from(world.matrix3);
        let flip = linear.determinant() < 0.0;
        let normal_matrix = normal_matrix(linear);
        let normals = attributes.normals.map(|normals| {
            normals
                .iter()
                .map(|&n| (normal_matrix * n).normalize_or_zero())
                .collect()
        });
        let corner = |i: u32| positions.get(i as usize).copied();
        let mut kept = Vec::with_capacity(triangles.len());
        let mut kept_tangents = tangents.as_ref().map(|_| Vec::new());
        // A tangent is a surface direction: it maps by the linear part; a
        // mirroring transform reverses the frame's handedness, so w flips too.
        let to_world = |t: Vec4| {
            let xyz = (linear * t.truncate()).normalize_or_zero();
            xyz.extend(if flip { -t.w } else { t.w })
        };
        for (k, &[a, b, c]) in triangles.iter().enumerate() {
            let [a, b, c] = if flip { [a, c, b] } else { [a, b, c] };
            let (Some(pa), Some(pb), Some(pc)) = (corner(a), corner(b), corner(c)) else {
                return Err("index out of range".into());
            };
            if a != b && b != c && a != c && !is_degenerate(pa, pb, pc) {
                kept.push([a, b, c]);
                if let (Some(out), Some(t)) = (kept_tangents.as_mut(), tangents.as_ref()) {
                    let [ta, tb, tc] = t[k];
                    let corners = if flip { [ta, tc, tb] } else { [ta, tb, tc] };
                    out.push(corners.map(to_world));
                }
            }
        }
        Ok(WorldPrimitive {
            positions,
            normals,
            uvs: attributes.uvs,
            colors: attributes.colors,
            triangles: kept,
            tangents: kept_tangents,
        })
    }

    /// Append to `mesh`: shared vertices when the file has normals, else flat
    /// normals with three vertices of its own per triangle (§3.7.2.1).
    fn append_to(&self, mesh: &mut TriangleMesh, material: u32) -> Result<(), String> {
        let uv = |i: u32| {
            self.uvs
                .as_ref()
                .and_then(|uvs| uvs.get(i as usize).copied())
                .unwrap_or(Vec2::ZERO)
        };
        let new_vertices = match self.normals {
            Some(_) => self.positions.len(),
            None => 3 * self.triangles.len(),
        };
        let base = mesh.positions.len();
        if base
            .checked_add(new_vertices)
            .is_none_or(|n| n > u32::MAX as usize)
        {
            return Err("the scene has more than 2³² vertices".into());
        }
        let base = base as u32;
        let color = |i: u32| {
            self.colors
                .as_ref()
                .and_then(|c| c.get(i as usize).copied())
                .unwrap_or(Vec3::ONE)
        };
        // Colours stay one per vertex once any vertex has one.
        if self.colors.is_some() {
            mesh.colors.resize(base as usize, Vec3::ONE);
        }
        let colored = self.colors.is_some() || !mesh.colors.is_empty();
        match &self.normals {
            Some(normals) => {
                if colored {
                    mesh.colors
                        .extend((0..self.positions.len() as u32).map(color));
                }
                mesh.positions.extend_from_slice(&self.positions);
                mesh.normals.extend_from_slice(normals);
                mesh.uvs.extend((0..self.positions.len() as u32).map(uv));
                for &[a, b, c] in &self.triangles {
                    let triangle = [base + a, base + b, base + c];
                    mesh.indices.push(triangle);
                    mesh.material.push(material);
                    // A zero normal (valid in no spec, written by some exporters)
                    // takes the face normal of its first triangle.
                    let face = face_normal(&mesh.positions, triangle);
                    for vertex in triangle {
                        if let Some(n) = mesh.normals.get_mut(vertex as usize) {
                            if *n == Vec3::ZERO {
                                *n = face;
                            }
                        }
                    }
                }
            }
            None => {
                for (t, &[a, b, c]) in self.triangles.iter().enumerate() {
                    let first = base + 3 * t as u32;
                    let corners = [a, b, c].map(|i| {
                        self.positions
                            .get(i as usize)
                            .copied()
                            .unwrap_or(Vec3::ZERO)
                    });
                    mesh.positions.extend_from_slice(&corners);
                    let face = face_normal(&mesh.positions, [first, first + 1, first + 2]);
                    mesh.normals.extend_from_slice(&[face; 3]);
                    mesh.uvs.extend([a, b, c].map(uv));
                    if colored {
                        mesh.colors.extend([a, b, c].map(color));
                    }
                    mesh.indices.push([first, first + 1, first + 2]);
                    mesh.material.push(material);
                }
            }
        }
        // Tangents stay one entry per triangle once any triangle has them.
        let before = mesh.indices.len() - self.triangles.len();
        match &self.tangents {
            Some(t) => {
                mesh.tangents.resize(before, [Vec4::ZERO; 3]);
                mesh.tangents.extend_from_slice(t);
            }
            None if !mesh.tangents.is_empty() => {
                mesh.tangents.resize(mesh.indices.len(), [Vec4::ZERO; 3]);
            }
            None => {}
        }
        Ok(())
    }
}

/// Per glTF mesh, the number of nodes that use it.
fn mesh_uses(document: &gltf::Document) -> Vec<usize> {
    let mut uses = vec![0; document.meshes().len()];
    for node in document.nodes() {
        if let Some(count) = node.mesh().and_then(|m| uses.get_mut(m.index())) {
            *count += 1;
        }
    }
    uses
}

/// The `EXT_mesh_gpu_instancing` copies of a node, as transforms relative to
/// the node (T·R·S of each instance; absent attributes are the identity),
/// or `None` when the node has no such extension.
fn gpu_instances(
    node: &gltf::Node,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<Vec<Affine3A>>, String> {
    let Some(extension) = node.extension_value(GPU_INSTANCING) else {
        return Ok(None);
    };
    let document_accessor = |name: &str| -> Result<Option<gltf::Accessor>, String> {
        match extension.get("attributes").and_then(|a| a.get(name)) {
            None => Ok(None),
            Some(value) => {
                let index = value
                    .as_u64()
                    .ok_or_else(|| format!("{GPU_INSTANCING}: {name} is not an accessor index"))?;
                document
                    .accessors()
                    .nth(index as usize)
                    .map(Some)
                    .ok_or_else(|| {
                        format!("{GPU_INSTANCING}: {name} accessor {index} does not exist")
                    })
            }
        }
    };
    let data = |buffer: gltf::Buffer| buffers.get(buffer.index()).map(|d| &d.0[..]);
    let mut count = None;
    let mut same_count = |name: &str, accessor: &gltf::Accessor| match count {
        Some(n) if n != accessor.count() => Err(format!(
            "{GPU_INSTANCING}: {name} has {} elements, another attribute {n}",
            accessor.count()
        )),
        _ => {
            count = Some(accessor.count());
            Ok(())
        }
    };
    let read3 = |name: &str, accessor: &gltf::Accessor| -> Result<Vec<Vec3>, String> {
        check_accessor(accessor, name, &[DataType::F32], Dimensions::Vec3)?;
        let values: Vec<Vec3> = gltf::accessor::Iter::<[f32; 3]>::new(accessor.clone(), data)
            .into_iter()
            .flatten()
            .map(Vec3::from)
            .collect();
        complete_finite(name, accessor, values, |v: &Vec3| v.is_finite())
    };
    let translation = match document_accessor("TRANSLATION")? {
        Some(a) => {
            same_count("TRANSLATION", &a)?;
            Some(read3("TRANSLATION", &a)?)
        }
        None => None,
    };
    let scale = match document_accessor("SCALE")? {
        Some(a) => {
            same_count("SCALE", &a)?;
            Some(read3("SCALE", &a)?)
        }
        None => None,
    };
    let rotation = match document_accessor("ROTATION")? {
        Some(a) => {
            same_count("ROTATION", &a)?;
            // Float, or normalised signed integers (the extension's spec; glTF §3.11 decoding).
            check_accessor(
                &a,
                "ROTATION",
                &[DataType::F32, DataType::I8, DataType::I16],
                Dimensions::Vec4,
            )?;
            let values: Vec<[f32; 4]> = match a.data_type() {
                DataType::I8 => gltf::accessor::Iter::<[i8; 4]>::new(a.clone(), data)
                    .into_iter()
                    .flatten()
                    .map(|q| q.map(|c| (c as f32 / 127.0).max(-1.0)))
                    .collect(),
                DataType::I16 => gltf::accessor::Iter::<[i16; 4]>::new(a.clone(), data)
                    .into_iter()
                    .flatten()
                    .map(|q| q.map(|c| (c as f32 / 32767.0).max(-1.0)))
                    .collect(),
                _ => gltf::accessor::Iter::<[f32; 4]>::new(a.clone(), data)
                    .into_iter()
                    .flatten()
                    .collect(),
            };
            let values = values.into_iter().map(Quat::from_array).collect();
            Some(complete_finite("ROTATION", &a, values, |q: &Quat| {
                q.is_finite() && q.length_squared() > 0.0
            })?)
        }
        None => None,
    };
    let Some(count) = count else {
        return Err(format!(
            "{GPU_INSTANCING}: no TRANSLATION, ROTATION or SCALE attribute"
        ));
    };
    Ok(Some(
        (0..count)
            .map(|i| {
                Affine3A::from_scale_rotation_translation(
                    scale.as_ref().map_or(Vec3::ONE, |s| s[i]),
                    rotation
                        .as_ref()
                        .map_or(Quat::IDENTITY, |r| r[i].normalize()),
                    translation.as_ref().map_or(Vec3::ZERO, |t| t[i]),
                )
            })
            .collect(),
    ))
}

/// `values` when the reader returned every element of `accessor` and each
/// passes `ok`, else an error naming the attribute and the element.
fn complete_finite<T: std::fmt::Debug>(
    name: &str,
    accessor: &gltf::Accessor,
    values: Vec<T>,
    ok: impl Fn(&T) -> bool,
) -> Result<Vec<T>, String> {
    if values.len() != accessor.count() {
        return Err(format!(
            "{GPU_INSTANCING}: {name} accessor {}: read {} of {} elements",
            accessor.index(),
            values.len(),
            accessor.count()
        ));
    }
    match values.iter().position(|v| !ok(v)) {
        Some(i) => Err(format!(
            "{GPU_INSTANCING}: {name} of instance {i} is invalid ({:?})",
            values[i]
        )),
        None => Ok(values),
    }
}

/// A node's local transform (matrix, or T·R·S with the rotation normalised).
fn local_transform(node: &gltf::Node) -> Result<Affine3A, String> {
    let matrix = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => trs_matrix(
            Vec3::from(translation),
            Quat::from_array(rotation),
            Vec3::from(scale),
        )?,
    };
    if !matrix.is_finite() {
        return Err("transform is not finite".into());
    }
    Ok(Affine3A::from_mat4(matrix))
}

/// T·R·S with the rotation normalised (§3.5.2).
fn trs_matrix(translation: Vec3, rotation: Quat, scale: Vec3) -> Result<Mat4, String> {
    let length = rotation.length();
    if !(length > 0.0 && length.is_finite()) {
        return Err(format!(
            "rotation quaternion {rotation:?} cannot be normalised"
        ));
    }
    Ok(Mat4::from_scale_rotation_translation(
        scale,
        rotation / length,
        translation,
    ))
}

/// An animated node's local T·R·S at time `t` (§3.11; its rest values for
/// the paths no channel targets), checked as [`local_transform`] does.
fn animated_transform(
    node: &gltf::Node,
    animations: &Animations,
    t: f32,
) -> Result<Affine3A, String> {
    let (translation, rotation, scale) = node.transform().decomposed();
    let rest = (
        Vec3::from(translation),
        Quat::from_array(rotation),
        Vec3::from(scale),
    );
    let (translation, rotation, scale) = animations.node_trs(node.index(), rest, t);
    let matrix = trs_matrix(translation, rotation, scale)
        .map_err(|message| format!("animated at t = {t}: {message}"))?;
    if !matrix.is_finite() {
        return Err(format!("animated transform at t = {t} is not finite"));
    }
    Ok(Affine3A::from_mat4(matrix))
}

/// A primitive's attributes in local space, checked.
struct Attributes {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    /// TANGENT (xyz, w = bitangent sign), read for normal-mapped primitives.
    tangents: Option<Vec<Vec4>>,
    /// COLOR_0 as linear RGB (alpha dropped: alpha modes are not rendered).
    colors: Option<Vec<Vec3>>,
    indices: Option<Vec<u32>>,
}

/// Read POSITION, NORMAL, TEXCOORD_0, TANGENT (when `tangents`) and the
/// indices with the gltf crate's reader after [`check_accessor`]; check
/// counts and finiteness.
fn read_attributes(
    primitive: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    tangents: bool,
) -> Result<Attributes, String> {
    let position_accessor = primitive
        .get(&Semantic::Positions)
        .ok_or("no POSITION attribute")?;
    check_accessor(
        &position_accessor,
        "POSITION",
        &[DataType::F32],
        Dimensions::Vec3,
    )?;
    let normal_accessor = primitive.get(&Semantic::Normals);
    if let Some(accessor) = &normal_accessor {
        check_accessor(accessor, "NORMAL", &[DataType::F32], Dimensions::Vec3)?;
    }
    let uv_accessor = primitive.get(&Semantic::TexCoords(0));
    if let Some(accessor) = &uv_accessor {
        check_accessor(
            accessor,
            "TEXCOORD_0",
            &[DataType::F32, DataType::U8, DataType::U16],
            Dimensions::Vec2,
        )?;
    }
    let color_accessor = primitive.get(&Semantic::Colors(0));
    if let Some(accessor) = &color_accessor {
        let types = [DataType::F32, DataType::U8, DataType::U16];
        check_accessor(accessor, "COLOR_0", &types, Dimensions::Vec3)
            .or_else(|_| check_accessor(accessor, "COLOR_0", &types, Dimensions::Vec4))?;
    }
    let tangent_accessor = primitive.get(&Semantic::Tangents).filter(|_| tangents);
    if let Some(accessor) = &tangent_accessor {
        check_accessor(accessor, "TANGENT", &[DataType::F32], Dimensions::Vec4)?;
    }
    let index_accessor = primitive.indices();
    if let Some(accessor) = &index_accessor {
        check_accessor(
            accessor,
            "indices",
            &[DataType::U8, DataType::U16, DataType::U32],
            Dimensions::Scalar,
        )?;
    }

    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(|data| &data.0[..]));
    let vertex_count = position_accessor.count();
    // The reader yields nothing or fewer elements on data it cannot read: treat as an error.
    let complete = |name: &str, accessor: &gltf::Accessor, read: usize| {
        if read == accessor.count() {
            Ok(())
        } else {
            Err(format!(
                "{name} accessor {}: read {read} of {} elements",
                accessor.index(),
                accessor.count()
            ))
        }
    };
    let same_count = |name: &str, accessor: &gltf::Accessor| {
        if accessor.count() == vertex_count {
            Ok(())
        } else {
            Err(format!(
                "{name} has {} elements but POSITION has {vertex_count}",
                accessor.count()
            ))
        }
    };

    let positions: Vec<Vec3> = reader
        .read_positions()
        .into_iter()
        .flatten()
        .map(Vec3::from)
        .collect();
    complete("POSITION", &position_accessor, positions.len())?;
    if let Some((vertex, value)) = first_non_finite(&positions, Vec3::is_finite) {
        return Err(format!(
            "POSITION of vertex {vertex} is not finite ({value})"
        ));
    }
    let normals = match &normal_accessor {
        Some(accessor) => {
            same_count("NORMAL", accessor)?;
            let normals: Vec<Vec3> = reader
                .read_normals()
                .into_iter()
                .flatten()
                .map(Vec3::from)
                .collect();
            complete("NORMAL", accessor, normals.len())?;
            if let Some((vertex, value)) = first_non_finite(&normals, Vec3::is_finite) {
                return Err(format!("NORMAL of vertex {vertex} is not finite ({value})"));
            }
            Some(normals)
        }
        None => None,
    };
    let uvs = match &uv_accessor {
        Some(accessor) => {
            same_count("TEXCOORD_0", accessor)?;
            let uvs: Vec<Vec2> = reader
                .read_tex_coords(0)
                .into_iter()
                .flat_map(|uvs| uvs.into_f32())
                .map(Vec2::from)
                .collect();
            complete("TEXCOORD_0", accessor, uvs.len())?;
            if let Some((vertex, value)) = first_non_finite(&uvs, Vec2::is_finite) {
                return Err(format!(
                    "TEXCOORD_0 of vertex {vertex} is not finite ({value})"
                ));
            }
            Some(uvs)
        }
        None => None,
    };
    let colors = match &color_accessor {
        Some(accessor) => {
            same_count("COLOR_0", accessor)?;
            let colors: Vec<Vec3> = reader
                .read_colors(0)
                .into_iter()
                .flat_map(|c| c.into_rgb_f32())
                .map(Vec3::from)
                .collect();
            complete("COLOR_0", accessor, colors.len())?;
            if let Some((vertex, value)) = first_non_finite(&colors, Vec3::is_finite) {
                return Err(format!(
                    "COLOR_0 of vertex {vertex} is not finite ({value})"
                ));
            }
            Some(colors)
        }
        None => None,
    };
    let tangents = match &tangent_accessor {
        Some(accessor) => {
            same_count("TANGENT", accessor)?;
            let tangents: Vec<Vec4> = reader
                .read_tangents()
                .into_iter()
                .flatten()
                .map(Vec4::from)
                .collect();
            complete("TANGENT", accessor, tangents.len())?;
            if let Some((vertex, value)) = first_non_finite(&tangents, Vec4::is_finite) {
                return Err(format!(
                    "TANGENT of vertex {vertex} is not finite ({value})"
                ));
            }
            Some(tangents)
        }
        None => None,
    };
    let indices = match &index_accessor {
        Some(accessor) => {
            let indices: Vec<u32> = reader
                .read_indices()
                .into_iter()
                .flat_map(|i| i.into_u32())
                .collect();
            complete("indices", accessor, indices.len())?;
            Some(indices)
        }
        None => None,
    };
    Ok(Attributes {
        positions,
        normals,
        uvs,
        tangents,
        colors,
        indices,
    })
}

/// Largest image file a glTF may name: beyond any texture radcache accepts
/// (a [`MAX_TEXTURE_PIXELS`] texture of 16-bit RGBA, stored raw, is 512 MiB).
pub const MAX_IMAGE_FILE_BYTES: u64 = 1 << 30;
/// Longest texture side: the largest textures in use (16K) and GPUs' limit.
pub const MAX_TEXTURE_SIDE: u32 = 16_384;
/// Most texels in one texture: 8192², 1 GiB of f32 RGBA texels.
pub const MAX_TEXTURE_PIXELS: u64 = 8192 * 8192;
/// Most pixels a byte of encoded image can hold: deflate expands at most
/// 1032:1 (RFC 1951, a 258-byte match in two bits) and a 1-bit PNG packs 8
/// pixels per byte; baseline JPEG needs at least two bits per 8 × 8 block
/// (256 pixels per byte), well inside. An image declaring more pixels than
/// its bytes can encode is refused before its pixels are allocated.
pub const MAX_PIXELS_PER_ENCODED_BYTE: u64 = 1032 * 8;

/// Decode a PNG or JPEG (by MIME type, else by its signature), refusing
/// before allocation a size beyond the ceilings above or beyond what
/// `encoded` can hold.
fn decode_image(encoded: &[u8], mime: Option<&str>) -> Result<image::DynamicImage, String> {
    let format = match mime {
        Some("image/png") => image::ImageFormat::Png,
        Some("image/jpeg") => image::ImageFormat::Jpeg,
        _ => image::guess_format(encoded)
            .ok()
            .filter(|f| matches!(f, image::ImageFormat::Png | image::ImageFormat::Jpeg))
            .ok_or_else(|| "not a PNG or JPEG image".to_string())?,
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(encoded), format);
    let (width, height) = image::ImageReader::with_format(std::io::Cursor::new(encoded), format)
        .into_dimensions()
        .map_err(decode_error)?;
    let pixels = width as u64 * height as u64;
    let encodable = encoded.len() as u64 * MAX_PIXELS_PER_ENCODED_BYTE;
    if width == 0 || height == 0 {
        return Err(format!("unusable image size {width}×{height}"));
    }
    if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE || pixels > MAX_TEXTURE_PIXELS {
        return Err(format!(
            "{width}×{height} pixels, beyond the {MAX_TEXTURE_SIDE}-pixel side and \
             {MAX_TEXTURE_PIXELS}-pixel limits"
        ));
    }
    if pixels > encodable {
        return Err(format!(
            "{width}×{height} pixels, more than {} bytes of {format:?} can encode",
            encoded.len()
        ));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    // 16 bytes per pixel: the widest decoded format (32-bit float RGBA).
    limits.max_alloc = Some(pixels * 16 + (1 << 20));
    reader.limits(limits);
    crate::limits::contain_panic(|| reader.decode())
        .map_err(|panic| format!("cannot decode (the image crate panicked: {panic})"))?
        .map_err(decode_error)
}

/// An image crate error as one line (some of its messages end in a newline).
fn decode_error(error: image::ImageError) -> String {
    format!(
        "cannot decode: {}",
        error.to_string().trim().replace('\n', " ")
    )
}

/// Decoded image pixels to linear RGBA texels (sRGB colour channels decoded
/// when `srgb`; alpha and float images stay as stored).
fn convert_texels(image: &image::DynamicImage, srgb: bool) -> Result<Vec<Vec4>, String> {
    use image::ColorType;
    let (channels, bytes_per_channel) = match image.color() {
        ColorType::L8 => (1, 1),
        ColorType::La8 => (2, 1),
        ColorType::Rgb8 => (3, 1),
        ColorType::Rgba8 => (4, 1),
        ColorType::L16 => (1, 2),
        ColorType::La16 => (2, 2),
        ColorType::Rgb16 => (3, 2),
        ColorType::Rgba16 => (4, 2),
        ColorType::Rgb32F => (3, 4),
        ColorType::Rgba32F => (4, 4),
        other => return Err(format!("unsupported pixel format {other:?}")),
    };
    let (width, height) = (image.width(), image.height());
    let pixel_count = (width as usize)
        .checked_mul(height as usize)
        .filter(|&n| n > 0)
        .ok_or_else(|| format!("unusable image size {width}×{height}"))?;
    let pixel_bytes = channels * bytes_per_channel;
    let pixels = image.as_bytes();
    if pixel_count.checked_mul(pixel_bytes) != Some(pixels.len()) {
        return Err(format!(
            "{} bytes of pixels for a {width}×{height} {:?} image",
            pixels.len(),
            image.color()
        ));
    }
    // Channel values in [0, 1] (floats as stored); the decoders give native-endian samples.
    let to_linear: [f32; 256] = std::array::from_fn(|v| srgb_to_linear(v as f32 / 255.0));
    let channel = |bytes: &[u8], colour: bool| -> f32 {
        match *bytes {
            [v] if colour && srgb => to_linear[v as usize],
            [v] => v as f32 / 255.0,
            [a, b] => {
                let v = u16::from_ne_bytes([a, b]) as f32 / 65535.0;
                if colour && srgb {
                    srgb_to_linear(v)
                } else {
                    v
                }
            }
            [a, b, c, d] => f32::from_ne_bytes([a, b, c, d]),
            _ => 0.0,
        }
    };
    Ok(pixels
        .chunks_exact(pixel_bytes)
        .map(|pixel| {
            let mut samples = pixel.chunks_exact(bytes_per_channel);
            let mut next = |colour| samples.next().map_or(1.0, |bytes| channel(bytes, colour));
            match channels {
                1 | 2 => {
                    let grey = next(true);
                    Vec4::new(grey, grey, grey, next(false))
                }
                _ => Vec4::new(next(true), next(true), next(true), next(false)),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_and_fan_winding_follow_the_spec() {
        // §3.7.2.1: strip p_i = {v_i, v_{i+(1+i%2)}, v_{i+(2-i%2)}}, fan p_i = {v_{i+1}, v_{i+2}, v_0}.
        let strip = assemble_triangles(Mode::TriangleStrip, &[0, 1, 2, 3, 4]).unwrap();
        assert_eq!(strip, vec![[0, 1, 2], [1, 3, 2], [2, 3, 4]]);
        let fan = assemble_triangles(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap();
        assert_eq!(fan, vec![[1, 2, 0], [2, 3, 0]]);
        assert!(assemble_triangles(Mode::Triangles, &[0, 1]).is_err());
        assert!(assemble_triangles(Mode::TriangleStrip, &[0, 1])
            .unwrap()
            .is_empty());
    }

    #[test]
    fn percent_decoding_matches_urlencoding() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("100%.bin").as_deref(), Some("100%.bin"));
        assert_eq!(percent_decode("%2e%2E/x").as_deref(), Some("../x"));
        assert_eq!(percent_decode("%FF.bin"), None);
    }

    #[test]
    fn uri_checks() {
        let (path, folder) = (Path::new("s/scene.gltf"), Path::new("s"));
        let strict = LoadOptions::default();
        let ok = |uri: &str| resolve_uri(path, folder, "buffer 0", uri, &strict).is_ok();
        assert!(ok("data:application/octet-stream;base64,AAAA"));
        assert!(ok("a/../b.bin"));
        assert!(ok("./sub/b.bin"));
        assert!(!ok("../b.bin"));
        assert!(!ok("a/../../b.bin"));
        assert!(!ok("%2e%2e/b.bin"));
        assert!(!ok("/etc/passwd"));
        assert!(!ok("file:///etc/passwd"));
        assert!(!ok("http://example.com/b.bin"));
        let lax = LoadOptions {
            allow_external_uris: true,
            ..LoadOptions::default()
        };
        assert!(resolve_uri(path, folder, "buffer 0", "../b.bin", &lax).is_ok());
    }

    #[test]
    fn degenerate_test_is_scale_free() {
        for scale in [1e-6f32, 1.0, 1e6] {
            let (a, b, c) = (Vec3::ZERO, Vec3::X * scale, Vec3::Y * scale);
            assert!(!is_degenerate(a, b, c));
            assert!(is_degenerate(a, b, b * 2.0));
            assert!(is_degenerate(a, a, c));
        }
    }

    #[test]
    fn rigid_part_removes_scale_and_keeps_view_direction() {
        let world = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, -3.0, 0.5),
            Quat::from_rotation_y(0.3),
            Vec3::new(1.0, 2.0, 3.0),
        );
        let rigid = rigid_part(&world).unwrap();
        let m = Mat3::from(rigid.matrix3);
        assert!((m.determinant() - 1.0).abs() < 1e-5);
        assert!((m * Mat3::from(rigid.matrix3).transpose() - Mat3::IDENTITY)
            .abs_diff_eq(Mat3::ZERO, 1e-5));
        let z = Vec3::from(world.matrix3.z_axis).normalize();
        assert!((Vec3::from(rigid.matrix3.z_axis) - z).length() < 1e-6);
        assert_eq!(Vec3::from(rigid.translation), Vec3::new(1.0, 2.0, 3.0));
    }
}
