//! Scene render descriptions (`.toml`): a glTF file, its BRDF-library
//! bindings and extra lights.
//!
//! ```toml
//! gltf = "cbox.gltf"          # relative to this file; "data:PATH" = relative to the data folder
//! camera = 0                  # optional: default camera index (--camera still wins)
//! [materials]                 # glTF material name, or index as a string -> library entry
//! "Floor" = "ward-aniso"
//! "3" = "gold-ggx"
//! [[lights]]                  # optional, added to the glTF's own lights
//! type = "point"              # position [x,y,z], intensity [r,g,b] (W/sr)
//! position = [0.0, 1.9, 0.0]
//! intensity = [5.0, 5.0, 5.0]
//! # type = "directional": direction (travel direction), irradiance
//! # type = "quad": corner, edge_u, edge_v, radiance — one-sided, emits towards edge_u × edge_v
//! # type = "environment": radiance (uniform; replaced by --env)
//! # type = "sunsky": elevation, azimuth (degrees) or direction, turbidity, albedo,
//! #   sun_scale, sky_scale, aperture (all optional; replaced by --env)
//! ```
//!
//! Unknown keys, unknown material names or indices and unknown library
//! entries are errors naming this file (and the line for syntax errors).
//! Quads become two emissive triangles, so next-event estimation and MIS
//! treat them like glTF emitters. Colours are `[r, g, b]` or one number.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};
use serde::Deserialize;

use super::description::{Material, PunctualLight, SceneDescription};
use super::error::SceneError;
use crate::brdf::library::Colour;
use crate::color::Rgb;
use crate::scene::lights::environment::SunSkySpec;
use crate::scene::lights::Environment;

/// Prefix of a `gltf` path relative to the data folder.
pub const DATA_PREFIX: &str = "data:";

/// One `[[lights]]` item.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightSpec {
    Point {
        position: [f32; 3],
        intensity: Colour,
    },
    Directional {
        direction: [f32; 3],
        irradiance: Colour,
    },
    Quad {
        corner: [f32; 3],
        edge_u: [f32; 3],
        edge_v: [f32; 3],
        radiance: Colour,
    },
    Environment {
        radiance: Colour,
    },
    /// The Hosek–Wilkie sun and sky (keys of [`SunSkySpec`]).
    Sunsky(SunSkySpec),
}

/// The file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    gltf: String,
    camera: Option<usize>,
    #[serde(default)]
    materials: BTreeMap<String, String>,
    #[serde(default)]
    lights: Vec<LightSpec>,
}

/// A parsed render description.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderDescription {
    /// The `.toml` file.
    pub path: PathBuf,
    /// The glTF file, resolved.
    pub gltf: PathBuf,
    pub camera: Option<usize>,
    /// (glTF material name or index, library entry name), in key order.
    pub materials: Vec<(String, String)>,
    pub lights: Vec<LightSpec>,
}

fn invalid(path: &Path, message: String) -> SceneError {
    SceneError::Invalid {
        path: path.to_path_buf(),
        message,
    }
}

/// Reads a render description; `data_dir` resolves `data:` glTF paths.
pub fn read(path: &Path, data_dir: &Path) -> Result<RenderDescription, SceneError> {
    let text = crate::limits::read_text_bounded(path, crate::limits::MAX_TEXT_FILE_BYTES).map_err(
        |cause| SceneError::Read {
            path: path.to_path_buf(),
            cause,
        },
    )?;
    let file: SceneFile = toml::from_str(&text).map_err(|e| {
        let line = e.span().map_or(0, |s| {
            text.as_bytes()[..s.start.min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1
        });
        let message = e.message().trim().replace('\n', " ");
        if line > 0 {
            invalid(path, format!("line {line}: {message}"))
        } else {
            invalid(path, message)
        }
    })?;
    let gltf = match file.gltf.strip_prefix(DATA_PREFIX) {
        Some(rest) => data_dir.join(rest),
        None => path.parent().unwrap_or(Path::new(".")).join(&file.gltf),
    };
    for light in &file.lights {
        check_light(path, light)?;
    }
    let environments = file
        .lights
        .iter()
        .filter(|l| matches!(l, LightSpec::Environment { .. } | LightSpec::Sunsky(_)))
        .count();
    if environments > 1 {
        return Err(invalid(
            path,
            format!("[[lights]]: {environments} environments (`environment`, `sunsky`); a scene has one"),
        ));
    }
    Ok(RenderDescription {
        path: path.to_path_buf(),
        gltf,
        camera: file.camera,
        materials: file.materials.into_iter().collect(),
        lights: file.lights,
    })
}

/// Finite vectors, non-negative colours, non-degenerate directions and quads.
fn check_light(path: &Path, light: &LightSpec) -> Result<(), SceneError> {
    let vector = |what: &str, v: [f32; 3], nonzero: bool| {
        let v = Vec3::from_array(v);
        if !v.is_finite() || (nonzero && v.length_squared() == 0.0) {
            return Err(invalid(
                path,
                format!("[[lights]] `{what}` = {v} is not a usable vector"),
            ));
        }
        Ok(v)
    };
    let colour = |what: &str, c: Colour| {
        if !c.0.is_finite() || c.0.min_element() < 0.0 {
            return Err(invalid(
                path,
                format!("[[lights]] `{what}` = {} must be finite and ≥ 0", c.0),
            ));
        }
        Ok(())
    };
    match light {
        LightSpec::Point {
            position,
            intensity,
        } => {
            vector("position", *position, false)?;
            colour("intensity", *intensity)
        }
        LightSpec::Directional {
            direction,
            irradiance,
        } => {
            vector("direction", *direction, true)?;
            colour("irradiance", *irradiance)
        }
        LightSpec::Quad {
            corner,
            edge_u,
            edge_v,
            radiance,
        } => {
            vector("corner", *corner, false)?;
            let u = vector("edge_u", *edge_u, true)?;
            let v = vector("edge_v", *edge_v, true)?;
            if u.cross(v).length_squared() <= 1e-12 * u.length_squared() * v.length_squared() {
                return Err(invalid(
                    path,
                    "[[lights]] quad: `edge_u` and `edge_v` are parallel".into(),
                ));
            }
            colour("radiance", *radiance)
        }
        LightSpec::Environment { radiance } => colour("radiance", *radiance),
        LightSpec::Sunsky(spec) => spec
            .build()
            .map(|_| ())
            .map_err(|e| invalid(path, format!("[[lights]] sunsky: {e}"))),
    }
}

/// Adds the description's lights to a loaded glTF; returns its environment,
/// if one is given.
pub fn add_lights(desc: &mut SceneDescription, lights: &[LightSpec]) -> Option<Environment> {
    let mut environment = None;
    for light in lights {
        match *light {
            LightSpec::Point {
                position,
                intensity,
            } => desc.lights.push(PunctualLight::Point {
                position: Vec3::from_array(position),
                intensity: intensity.0,
                range: f32::INFINITY,
            }),
            LightSpec::Directional {
                direction,
                irradiance,
            } => desc.lights.push(PunctualLight::Directional {
                direction: Vec3::from_array(direction).normalize(),
                irradiance: irradiance.0,
            }),
            LightSpec::Quad {
                corner,
                edge_u,
                edge_v,
                radiance,
            } => add_quad(
                desc,
                Vec3::from_array(corner),
                Vec3::from_array(edge_u),
                Vec3::from_array(edge_v),
                radiance.0,
            ),
            LightSpec::Environment { radiance } => {
                environment = Some(Environment::Uniform(radiance.0))
            }
            // `read` built it once already: it cannot fail here.
            LightSpec::Sunsky(spec) => environment = spec.build().ok().map(Environment::SunSky),
        }
    }
    environment
}

/// Two triangles (c, c+u, c+u+v), (c, c+u+v, c+v): counter-clockwise seen
/// from u × v, so the one-sided emitter faces u × v.
fn add_quad(desc: &mut SceneDescription, c: Vec3, u: Vec3, v: Vec3, radiance: Rgb) {
    let material = desc.materials.len() as u32;
    desc.materials.push(Material {
        name: format!("quad light {material}"),
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        specular_factor: 0.0,
        emissive: radiance,
        ..Material::default()
    });
    let mesh = &mut desc.mesh;
    let base = mesh.positions.len() as u32;
    let n = u.cross(v).normalize();
    for (p, uv) in [
        (c, Vec2::new(0.0, 0.0)),
        (c + u, Vec2::new(1.0, 0.0)),
        (c + u + v, Vec2::new(1.0, 1.0)),
        (c + v, Vec2::new(0.0, 1.0)),
    ] {
        mesh.positions.push(p);
        mesh.normals.push(n);
        mesh.uvs.push(uv);
    }
    mesh.indices.push([base, base + 1, base + 2]);
    mesh.indices.push([base, base + 2, base + 3]);
    mesh.material.extend([material, material]);
    if !mesh.tangents.is_empty() {
        mesh.tangents.resize(mesh.indices.len(), [Vec4::ZERO; 3]);
    }
    if !mesh.colors.is_empty() {
        mesh.colors.resize(mesh.positions.len(), Vec3::ONE);
    }
    desc.stats.triangles += 2;
}

/// The indices of the glTF materials a `[materials]` key names: every
/// material with that name, else the index the key spells.
pub fn material_indices(
    path: &Path,
    materials: &[Material],
    key: &str,
) -> Result<Vec<usize>, SceneError> {
    let by_name: Vec<usize> = materials
        .iter()
        .enumerate()
        .filter(|(_, m)| m.name == key)
        .map(|(i, _)| i)
        .collect();
    if !by_name.is_empty() {
        return Ok(by_name);
    }
    match key.parse::<usize>() {
        Ok(i) if i < materials.len() => Ok(vec![i]),
        Ok(i) => Err(invalid(
            path,
            format!(
                "[materials] \"{key}\": material index {i} out of range (the glTF has {} materials)",
                materials.len()
            ),
        )),
        Err(_) => Err(invalid(
            path,
            format!(
                "[materials] \"{key}\": no glTF material of that name (names: {})",
                materials
                    .iter()
                    .map(|m| format!("{:?}", m.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    }
}
