//! Which material the radiance cache serves how: HSH tables for BRDFs whose
//! projection meets the band tolerance (or that the band pilot admits), the
//! Lambertian or envelope split for BRDFs with a constant part, path tracing
//! for the rest ([`ShadingMode`]).

use std::sync::Arc;

use crate::brdf::hsh_table::{band_report, BandReport, HshBrdfTable};
use crate::brdf::AnyBrdf;
use crate::cache::envelope::LambertianEnvelope;
use crate::cache::radiance::{MaterialShading, ShadingMode};
use crate::color::Rgb;
use crate::scene::description::Material;
use crate::scene::Scene;

/// Whether a material's BRDF varies over the surface (then no single table
/// serves it: [`base_textured_shading`] handles a base-colour texture alone).
fn is_textured(m: &Material) -> bool {
    m.vertex_colors
        || m.base_color_texture.is_some()
        || m.metallic_roughness_texture.is_some()
        || m.specular_texture.is_some()
        || m.specular_color_texture.is_some()
}

/// Whether f_r is zero everywhere (checked on a fixed set of directions).
fn is_black(brdf: &crate::brdf::AnyBrdf) -> bool {
    let dirs =
        [0.05f32, 0.3, 0.6, 0.9, 0.99].map(|z| glam::Vec3::new((1.0 - z * z).sqrt(), 0.0, z));
    let flip = |v: glam::Vec3| glam::Vec3::new(-v.x, v.y, v.z);
    dirs.iter().all(|&wo| {
        dirs.iter()
            .all(|&wi| brdf.eval(wo, wi) == Rgb::ZERO && brdf.eval(wo, flip(wi)) == Rgb::ZERO)
    })
}

/// Per-material shading modes, tables and band counts: each untextured
/// material's band report (16 θo nodes) gives the smallest band count within
/// `tolerance` (or the forced `bands`), baked at that count →
/// [`ShadingMode::Table`] (a metal textured in its base colour alone: the
/// report at the texture's mean colour, two tables,
/// [`MaterialShading::base_table`]); otherwise, if
/// its BRDF has a Lambertian part (checked at normal incidence and 60°) or
/// a lower envelope holding ≥ 10 % of its albedo ([`LambertianEnvelope`]),
/// [`ShadingMode::LambertianSplit`]; else path traced.
pub fn material_shading(
    scene: &Scene,
    tolerance: f64,
    forced_bands: Option<usize>,
) -> Vec<(MaterialShading, Option<BandReport>)> {
    use rayon::prelude::*;
    // Untextured, unbound materials with equal BRDFs share one bake (and its
    // table); the distinct ones are projected in parallel (a scene with many
    // materials spends most of its bake here).
    let brdfs: Vec<_> = scene
        .materials
        .iter()
        .map(|m| m.brdf_at(&scene.textures, glam::Vec2::ZERO))
        .collect();
    let shareable =
        |i: usize| !is_textured(&scene.materials[i]) && scene.materials[i].bound_brdf.is_none();
    let first: Vec<usize> = (0..brdfs.len())
        .map(|i| {
            (0..i)
                .find(|&j| shareable(i) && shareable(j) && brdfs[j] == brdfs[i])
                .unwrap_or(i)
        })
        .collect();
    let distinct: Vec<usize> = (0..brdfs.len()).filter(|&i| first[i] == i).collect();
    let shaded: Vec<(MaterialShading, Option<BandReport>)> = distinct
        .par_iter()
        .map(|&i| {
            let m = &scene.materials[i];
            match base_textured_shading(m, &scene.textures, tolerance, forced_bands) {
                Some(shading) => (shading, None),
                None => shade_material(m, &scene.textures, &brdfs[i], tolerance, forced_bands),
            }
        })
        .collect();
    first
        .iter()
        .map(|f| {
            let k = distinct
                .binary_search(f)
                .expect("first occurrence is distinct");
            shaded[k].clone()
        })
        .collect()
}

/// Whether `brdf` has an analytic Lambertian part (checked at normal
/// incidence and θo = 60°).
fn has_lambertian_part(brdf: &AnyBrdf) -> bool {
    [glam::Vec3::Z, glam::Vec3::new(0.866, 0.0, 0.5)]
        .iter()
        .all(|&wo| brdf.lambertian_part(wo).is_some())
}

/// Table shading of a glTF material without a Lambertian part whose only
/// texture is its base colour ([`MaterialShading::base_table`]), when its
/// BRDF at the texture's mean colour meets `tolerance` (or bands are
/// forced); `None` otherwise (then [`shade_material`] splits it or path
/// traces it).
fn base_textured_shading(
    m: &Material,
    textures: &[crate::scene::texture::Texture],
    tolerance: f64,
    forced_bands: Option<usize>,
) -> Option<MaterialShading> {
    let texture = m.base_color_texture.as_ref()?;
    let other_textures = m.metallic_roughness_texture.is_some()
        || m.specular_texture.is_some()
        || m.specular_color_texture.is_some();
    // Vertex colours vary the base colour again per vertex: no mean serves.
    if other_textures || m.bound_brdf.is_some() || m.vertex_colors {
        return None;
    }
    let with_base = |base: Rgb| {
        let mut plain = m.clone();
        plain.base_color_texture = None;
        plain.base_color = base.extend(m.base_color.w);
        plain.brdf_at(textures, glam::Vec2::ZERO)
    };
    let mean = m.base_color.truncate() * textures[texture.texture as usize].mean().truncate();
    // With a Lambertian part (a dielectric) the split already caches the
    // texel's diffuse light and k continuations sample the rest; measured
    // as good or better than two tables (`docs/decisions.md`, "Materials and
    // splits"), so only materials the split cannot serve (metals) take the
    // tables.
    let mean_brdf = with_base(mean);
    if has_lambertian_part(&mean_brdf) {
        return None;
    }
    let report = band_report(&mean_brdf, tolerance);
    let bands = forced_bands
        .or(report.chosen)?
        .clamp(2, crate::hsh::MAX_BANDS);
    let black = HshBrdfTable::bake_reported(&with_base(Rgb::ZERO), bands, &report);
    let white = HshBrdfTable::bake_reported(&with_base(Rgb::ONE), bands, &report);
    if black.is_tabulated_in_theta_only() != white.is_tabulated_in_theta_only() {
        // Not expected of the glTF BRDF; no table pair then, not a panic.
        return None;
    }
    Some(MaterialShading {
        mode: ShadingMode::Table,
        base_table: Some(Arc::new(white.difference(&black))),
        table: Some(Arc::new(black)),
        bands,
        error: report.error(bands),
        envelope: None,
    })
}

/// [`material_shading`] of one material whose BRDF (at uv 0) is `brdf`, and
/// its band report when the tolerance rejects it (a candidate of the band
/// pilot, [`crate::integrators::radiance_cache::band_pilot`]).
fn shade_material(
    m: &Material,
    textures: &[crate::scene::texture::Texture],
    brdf: &crate::brdf::AnyBrdf,
    tolerance: f64,
    forced_bands: Option<usize>,
) -> (MaterialShading, Option<BandReport>) {
    let max = crate::hsh::MAX_BANDS;
    let textured = is_textured(m);
    if !textured && is_black(brdf) {
        // f_r = 0 (e.g. an emitter's black base): nothing to cache.
        return (MaterialShading::default(), None);
    }
    // A textured material splits if any texel has a Lambertian part (on a
    // 32 × 32 grid over [0, 1)² in uv): each hit then caches its own texel's
    // part, or is path traced where it has none (a metal texel).
    let has_lambertian = if textured {
        (0..32 * 32).any(|k| {
            let uv = (glam::Vec2::new((k % 32) as f32, (k / 32) as f32) + 0.5) / 32.0;
            has_lambertian_part(&m.brdf_at(textures, uv))
        })
    } else {
        has_lambertian_part(brdf)
    };
    // Not cacheable: an analytic Lambertian part, else (untextured) the
    // tabulated lower envelope, else path traced.
    let split_or_path = |error: f64| {
        let envelope = (!has_lambertian && !textured)
            .then(|| LambertianEnvelope::compute(brdf))
            .flatten();
        let split = has_lambertian || envelope.is_some();
        MaterialShading {
            mode: if split {
                ShadingMode::LambertianSplit
            } else {
                ShadingMode::PathTraced
            },
            table: None,
            base_table: None,
            bands: if split { 2 } else { 0 },
            error,
            envelope,
        }
    };
    if textured {
        return (split_or_path(f64::NAN), None);
    }
    // A BRDF-library binding brings its baked table (band choice made by
    // the library at the entry's tolerance) or none (not cacheable).
    if m.bound_brdf.is_some() && forced_bands.is_none() {
        let shading = match &m.bound_table {
            Some(t) => MaterialShading {
                mode: ShadingMode::Table,
                table: Some(t.clone()),
                base_table: None,
                bands: t.bands(),
                error: t.band_report(tolerance).error(t.bands()),
                envelope: None,
            },
            None => split_or_path(f64::NAN),
        };
        return (shading, None);
    }
    // Band choice from the coarse report, then one bake at that count.
    let report = band_report(brdf, tolerance);
    match forced_bands.or(report.chosen) {
        Some(n) => (table_shading(brdf, n, &report), None),
        None => (split_or_path(report.error(max)), Some(report)),
    }
}

/// Hex SHA-256 of a material's HSH table(s), empty when it has none: a cache
/// file records it, so its records are never shaded through another table.
pub fn table_hash(s: &MaterialShading) -> String {
    use sha2::{Digest, Sha256};
    let tables = [&s.table, &s.base_table];
    if tables.iter().all(|t| t.is_none()) {
        return String::new();
    }
    let mut h = Sha256::new();
    for t in tables.iter().copied().flatten() {
        h.update(t.fingerprint());
    }
    crate::brdf::library::hex(&h.finalize())
}

/// Table shading of `brdf` at `bands` (clamped to 2..=10) from its report.
pub(super) fn table_shading(
    brdf: &crate::brdf::AnyBrdf,
    bands: usize,
    report: &BandReport,
) -> MaterialShading {
    let n = bands.clamp(2, crate::hsh::MAX_BANDS);
    MaterialShading {
        mode: ShadingMode::Table,
        table: Some(Arc::new(HshBrdfTable::bake_reported(brdf, n, report))),
        base_table: None,
        bands: n,
        error: report.error(n),
        envelope: None,
    }
}
