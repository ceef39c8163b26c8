//! Scenes: loaders (glTF 2.0) produce a [`description::SceneDescription`]; the
//! renderer-ready [`Scene`] adds the acceleration structure, the lights and the
//! scene bounds, and answers ray queries with full [`SurfaceHit`]s.

pub mod animation;
pub mod camera;
pub mod description;
pub mod error;
pub mod fingerprint;
pub mod gltf;
pub mod lights;
pub mod material;
pub mod texture;
pub mod toml_scene;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;

use crate::accel::Accel;
use crate::color::Rgb;
use crate::geometry::{Ray, SurfaceHit};
use crate::math::Frame;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::lights::{Environment, LightSet};

use animation::AnimationSelection;
use description::{AnimationInfo, Camera, LoadStats, Material, SceneDescription, TriangleMesh};
use error::SceneError;
use texture::Texture;

/// Radiance of the default environment of a scene without any light.
pub const DEFAULT_ENVIRONMENT_RADIANCE: f32 = 1.0;

/// Where the BRDF library and the data folder are (the global `--brdfs` /
/// `--data`); `None` falls back to the environment, then the defaults of
/// [`crate::brdf::library`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LibraryLocation {
    pub brdfs: Option<PathBuf>,
    pub data: Option<PathBuf>,
}

/// How to load a scene.
#[derive(Clone, Debug, Default)]
pub struct SceneOptions {
    /// Allow glTF buffer/image URIs outside the scene file's folder.
    pub allow_external_uris: bool,
    /// BRDF library used by material bindings.
    pub library: LibraryLocation,
    /// Also attach the bound entries' HSH tables (read, or baked and saved
    /// when absent or stale); the radiance cache needs them.
    pub load_tables: bool,
    /// Time in seconds at which glTF node animations are evaluated (§3.11).
    pub time: f32,
    /// Which glTF animations apply.
    pub animation: AnimationSelection,
}

/// A scene ready to render.
pub struct Scene {
    pub path: PathBuf,
    pub mesh: TriangleMesh,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub cameras: Vec<Camera>,
    pub lights: LightSet,
    pub accel: Accel,
    /// Bounding sphere of the geometry.
    pub center: Vec3,
    pub radius: f32,
    pub load_stats: LoadStats,
    /// Seconds spent building the BVH.
    pub bvh_seconds: f64,
    /// True when the default uniform environment was added (no light in the file).
    pub default_environment: bool,
    /// Camera used when none is asked for (a scene `.toml`'s `camera`).
    pub default_camera: Option<usize>,
    /// The glTF file's animations.
    pub animation: AnimationInfo,
}

/// Load a scene file (`.gltf` / `.glb`, or a `.toml` render description
/// naming a glTF file) and prepare it for rendering; materials bound to BRDF
/// library entries (glTF extras `"radcache_brdf"`, the `.toml`'s
/// `[materials]`) get their library BRDF. `environment` replaces the default
/// lighting (and a `.toml` environment): without any, a scene with no light
/// at all gets a uniform white environment of radiance
/// [`DEFAULT_ENVIRONMENT_RADIANCE`].
pub fn load(
    path: &Path,
    options: &SceneOptions,
    environment: Option<Environment>,
) -> Result<Scene, SceneError> {
    let extension = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
    };
    // A render description names the glTF file.
    let render = match extension(path).as_deref() {
        Some("toml") => {
            let data_dir = crate::brdf::library::resolve_data_dir(options.library.data.as_deref());
            Some(toml_scene::read(path, &data_dir)?)
        }
        Some("gltf") | Some("glb") => None,
        _ => {
            return Err(SceneError::Invalid {
                path: path.to_path_buf(),
                message: "unsupported scene file type (expected .gltf, .glb or .toml)".into(),
            })
        }
    };
    let gltf_path = render.as_ref().map_or(path, |r| r.gltf.as_path());
    if !matches!(extension(gltf_path).as_deref(), Some("gltf") | Some("glb")) {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "`gltf` = {}: expected a .gltf or .glb file",
                gltf_path.display()
            ),
        });
    }
    let mut desc = gltf::load_gltf(
        gltf_path,
        &gltf::LoadOptions {
            allow_external_uris: options.allow_external_uris,
            time: options.time,
            animation: options.animation.clone(),
        },
    )
    .map_err(|error| match error {
        // A glTF file a render description names but that cannot be read:
        // say which description names it.
        SceneError::Read { path: gltf, cause } if render.is_some() => SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!("`gltf` = {}: cannot read the file: {cause}", gltf.display()),
        },
        error => error,
    })?;
    // Extra lights, then library bindings.
    let toml_environment = render
        .as_ref()
        .and_then(|r| toml_scene::add_lights(&mut desc, &r.lights));
    bind_materials(path, &mut desc, render.as_ref(), options)?;
    if desc.mesh.indices.is_empty() {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: "scene has no triangles to render".into(),
        });
    }
    let default_camera = render.as_ref().and_then(|r| r.camera);
    if let Some(i) = default_camera.filter(|&i| i >= desc.cameras.len()) {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "`camera` = {i}: the glTF has {} perspective camera(s)",
                desc.cameras.len()
            ),
        });
    }
    let environment = environment.or(toml_environment.map(Environment::Uniform));
    let mut scene = Scene::from_description(path, desc, environment);
    scene.default_camera = default_camera;
    Ok(scene)
}

/// Resolves the library bindings of the materials: glTF extras first, then
/// the `.toml`'s `[materials]` (which wins). Opens the library only when a
/// binding exists; an unknown entry is an error naming `path` and the entry.
fn bind_materials(
    path: &Path,
    desc: &mut SceneDescription,
    render: Option<&toml_scene::RenderDescription>,
    options: &SceneOptions,
) -> Result<(), SceneError> {
    use crate::brdf::library::{resolve_data_dir, resolve_library_dir, Library};
    let mut bindings: Vec<(usize, String)> = desc
        .materials
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.brdf_override.clone().map(|n| (i, n)))
        .collect();
    if let Some(r) = render {
        for (key, entry) in &r.materials {
            for i in toml_scene::material_indices(path, &desc.materials, key)? {
                bindings.retain(|(j, _)| *j != i);
                bindings.push((i, entry.clone()));
            }
        }
    }
    if bindings.is_empty() {
        return Ok(());
    }
    let invalid = |message: String| SceneError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let library = Library::open(
        &resolve_library_dir(options.library.brdfs.as_deref()),
        &resolve_data_dir(options.library.data.as_deref()),
    )
    .map_err(|e| invalid(format!("BRDF library: {e}")))?;
    let mut tables = std::collections::HashMap::new();
    for (i, name) in bindings {
        let material = &mut desc.materials[i];
        let context = |e: crate::brdf::library::LibraryError| {
            invalid(format!(
                "material {i} {:?} is bound to BRDF library entry `{name}`: {e}",
                material.name
            ))
        };
        let entry = library.entry(&name).map_err(context)?;
        let brdf = entry.brdf().map_err(context)?;
        if options.load_tables && !tables.contains_key(&name) {
            let (table, _) = library.table(entry).map_err(context)?;
            let cacheable = entry.is_cacheable(&table);
            tables.insert(name.clone(), cacheable.then_some(table));
        }
        material.bound_brdf = Some(brdf);
        material.bound_table = tables.get(&name).cloned().flatten();
        material.bound_name = Some(name);
    }
    Ok(())
}

impl Scene {
    /// Build the acceleration structure and lights for a loaded description.
    pub fn from_description(
        path: &Path,
        desc: SceneDescription,
        environment: Option<Environment>,
    ) -> Scene {
        let SceneDescription {
            mesh,
            materials,
            textures,
            lights: punctual,
            cameras,
            stats,
            animation,
        } = desc;
        let triangles: Vec<[Vec3; 3]> = mesh
            .indices
            .iter()
            .map(|i| {
                [
                    mesh.positions[i[0] as usize],
                    mesh.positions[i[1] as usize],
                    mesh.positions[i[2] as usize],
                ]
            })
            .collect();
        let start = Instant::now();
        let (accel, _) = Accel::build(&triangles);
        let bvh_seconds = start.elapsed().as_secs_f64();

        let (lo, hi) = mesh.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let (center, radius) = if lo.x <= hi.x {
            (0.5 * (lo + hi), 0.5 * (hi - lo).length())
        } else {
            (Vec3::ZERO, 1.0)
        };

        let has_emitter = mesh.indices.iter().enumerate().any(|(i, _)| {
            let m = &materials[mesh.material[i] as usize];
            m.emissive.max_element() > 0.0
        });
        let default_environment = environment.is_none() && !has_emitter && punctual.is_empty();
        let environment = if default_environment {
            Some(Environment::Uniform(Rgb::splat(
                DEFAULT_ENVIRONMENT_RADIANCE,
            )))
        } else {
            environment
        };
        let lights = LightSet::new(&mesh, &materials, &textures, &punctual, environment, radius);
        Scene {
            path: path.to_path_buf(),
            mesh,
            materials,
            textures,
            cameras,
            lights,
            accel,
            center,
            radius,
            load_stats: stats,
            bvh_seconds,
            default_environment,
            default_camera: None,
            animation,
        }
    }

    /// The render camera: glTF camera `index` (default: [`Scene::default_camera`],
    /// else the first), or a camera framing the scene bounds when the scene has none.
    pub fn camera(
        &self,
        index: Option<usize>,
        width: usize,
        height: usize,
    ) -> Result<PerspectiveCamera, SceneError> {
        match (index.or(self.default_camera), self.cameras.first()) {
            (None, None) => Ok(PerspectiveCamera::framing(
                self.center,
                self.radius,
                width,
                height,
            )),
            (None, Some(c)) => Ok(PerspectiveCamera::new(c, width, height)),
            (Some(i), _) => match self.cameras.get(i) {
                Some(c) => Ok(PerspectiveCamera::new(c, width, height)),
                None => Err(SceneError::Invalid {
                    path: self.path.clone(),
                    message: format!(
                        "--camera {i}: the scene has {} perspective camera(s)",
                        self.cameras.len()
                    ),
                }),
            },
        }
    }

    /// Closest surface hit along `ray`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let h = self.accel.intersect(ray)?;
        let idx = self.mesh.indices[h.triangle as usize];
        let (i0, i1, i2) = (idx[0] as usize, idx[1] as usize, idx[2] as usize);
        let b0 = 1.0 - h.b1 - h.b2;
        let (p0, p1, p2) = (
            self.mesh.positions[i0],
            self.mesh.positions[i1],
            self.mesh.positions[i2],
        );
        let p = p0 * b0 + p1 * h.b1 + p2 * h.b2;
        let ng = (p1 - p0).cross(p2 - p0).normalize();
        let ns = self.mesh.normals[i0] * b0
            + self.mesh.normals[i1] * h.b1
            + self.mesh.normals[i2] * h.b2;
        let ns = ns.try_normalize().unwrap_or(ng);
        let uv = self.mesh.uvs[i0] * b0 + self.mesh.uvs[i1] * h.b1 + self.mesh.uvs[i2] * h.b2;
        Some(SurfaceHit {
            p,
            ng,
            shading: Frame::from_normal_tangent(ns, p1 - p0),
            uv,
            t: h.t,
            triangle: h.triangle,
            material: self.mesh.material[h.triangle as usize],
            front_face: ray.dir.dot(ng) < 0.0,
        })
    }

    /// True if anything blocks `ray` before its `tmax`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }
}
