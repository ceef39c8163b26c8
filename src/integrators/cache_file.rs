//! Cache files at the integrators' level: what a render takes from
//! `--cache-in` and what it leaves in `--cache-out` (the format is
//! [`crate::cache::file`]).
//!
//! A file holds the records and the decisions they depend on: the settings
//! that shape records (which must equal the render's), each material's
//! shading and band count (the band pilot's outcome: re-baked and checked,
//! the pilot is not re-run), k per material (the vertex-sample pilot's), and
//! the camera views whose overture the records complete.
//!
//! Reading for a view the file lists runs no overture at all: the final pass
//! reads exactly the records a single process would have, so a tile rendered
//! from the file is bit-identical to the same pixels of one process's render
//! (the final pass is read-only). For another view the overture runs over it
//! starting from the file's records (a fly-through extends the cache); that
//! extension is deterministic, so every tile of that view computes the same
//! one — `radcache cache fill --cache-in` does it once for a farm.

use std::path::Path;
use std::time::Instant;

use super::irradiance_cache::run_irradiance_cache;
use super::radiance_cache::{input_materials, run_radiance_cache, RadianceInput};
use super::CacheReport;
use super::TemporalStep;
use crate::cache::file::{
    made_with, settings_key, CacheFile, CacheFileError, CacheKind, CacheMeta, MaterialChoice, Part,
    Payload, Progress, View,
};
use crate::cache::overture::PassPlan;
use crate::cache::IrradianceCache;
use crate::render::RenderOutput;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::fingerprint::{camera_hash, scene_hash};
use crate::scene::Scene;
use crate::settings::{IntegratorKind, RenderSettings};

/// What a cached render starts from.
pub enum CacheInput {
    /// Records, and the rays their fill spent.
    Irradiance(IrradianceCache, u64),
    Radiance(RadianceInput),
}

/// A checked cache file, ready to render from.
pub struct Loaded {
    pub input: CacheInput,
    pub meta: CacheMeta,
    /// Its checksum (a part made from it names it).
    pub checksum: String,
    /// Records in the file.
    pub records: usize,
    /// Overture passes of this render's view already merged (all of them
    /// when the file's fill covered the view).
    pub passes_done: usize,
    /// Seconds to read, check and index the file (and re-bake tables).
    pub seconds: f64,
}

/// How much of the fill one run does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FillScope {
    /// Every overture pass not yet merged (then the vertex-sample pilot).
    Complete,
    /// At most this many further passes (`cache fill --passes K`).
    Passes(usize),
    /// Share i of n of the next pass's tiles: a part file (`cache fill --share I/N`).
    Share(usize, usize),
}

/// The cache kind of an integrator (`None`: the path tracer has none).
pub fn kind_of(integrator: IntegratorKind) -> Option<CacheKind> {
    match integrator {
        IntegratorKind::Path => None,
        IntegratorKind::IrradianceCache => Some(CacheKind::Irradiance),
        IntegratorKind::RadianceCache => Some(CacheKind::Radiance),
    }
}

/// The view a render of `camera` at the settings' size is.
pub fn view_of(camera: &PerspectiveCamera, settings: &RenderSettings) -> View {
    View {
        camera: camera_hash(camera),
        width: settings.width,
        height: settings.height,
    }
}

/// The overture passes a run does, given how many are merged already.
pub fn plan(
    settings: &RenderSettings,
    passes_done: usize,
    scope: FillScope,
) -> Result<PassPlan, String> {
    let total = settings.cache.overture_spacings.len();
    let done = passes_done.min(total);
    Ok(match scope {
        FillScope::Complete => PassPlan {
            passes: done..total,
            share: None,
        },
        FillScope::Passes(k) => PassPlan {
            passes: done..(done + k).min(total),
            share: None,
        },
        FillScope::Share(i, n) => {
            if done >= total {
                return Err(format!(
                    "all {total} overture passes of this view are merged: no pass left to share"
                ));
            }
            PassPlan {
                passes: done..done + 1,
                share: Some((i, n)),
            }
        }
    })
}

/// Read `path` and check it serves this scene, camera and settings.
pub fn load(
    path: &Path,
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
) -> Result<Loaded, CacheFileError> {
    let start = Instant::now();
    let invalid = |message: String| CacheFileError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let kind = kind_of(settings.integrator).ok_or_else(|| {
        invalid("the path tracer reads no cache (use a cache --integrator)".into())
    })?;
    let file = crate::cache::file::read(path)?;
    let meta = &file.meta;
    if let Some(part) = &meta.part {
        return Err(invalid(format!(
            "is part {}/{} of overture pass {}: merge the parts with `radcache cache merge` first",
            part.share.0, part.share.1, part.pass
        )));
    }
    meta.check(kind, &scene_hash(scene), settings)
        .map_err(invalid)?;
    let view = view_of(camera, settings);
    let total = settings.cache.overture_spacings.len();
    let passes_done = match &meta.progress {
        Some(p) if p.view == view => p.passes_done,
        Some(p) => {
            return Err(invalid(format!(
                "holds an unfinished fill ({} of {} passes) of another view ({}x{}, camera {}…): finish it with `radcache cache fill --cache-in` for that view first",
                p.passes_done,
                p.passes,
                p.view.width,
                p.view.height,
                &p.view.camera[..p.view.camera.len().min(12)]
            )))
        }
        None if meta.views.contains(&view) => total,
        None => 0,
    };
    let k_chosen = meta.progress.is_none();
    let (input, records) = match file.payload {
        Payload::Irradiance(cache) => {
            let n = cache.records.len();
            (CacheInput::Irradiance(cache, meta.fill_rays), n)
        }
        Payload::Radiance(cache) => {
            let bake = Instant::now();
            let (materials, vertex_samples) =
                input_materials(scene, settings, &meta.materials).map_err(invalid)?;
            let n = cache.records.len();
            let input = RadianceInput {
                cache,
                materials,
                vertex_samples: k_chosen.then_some(vertex_samples),
                bake_seconds: bake.elapsed().as_secs_f64(),
                fill_rays: meta.fill_rays,
            };
            (CacheInput::Radiance(input), n)
        }
    };
    Ok(Loaded {
        input,
        meta: file.meta,
        checksum: file.checksum,
        records,
        passes_done,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Run the settings' cache integrator, from `input` if given, over the
/// overture passes `plan`, with or without the final pass, as a frame of a
/// temporal sequence with `temporal` (`cache/temporal.rs`).
/// `settings.integrator` must be a cache's.
#[allow(clippy::too_many_arguments)]
pub fn run_cached(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
    input: Option<CacheInput>,
    plan: &PassPlan,
    final_pass: bool,
    temporal: Option<TemporalStep>,
) -> (Option<RenderOutput>, CacheReport) {
    match settings.integrator {
        IntegratorKind::IrradianceCache => {
            let input = match input {
                Some(CacheInput::Irradiance(c, rays)) => Some((c, rays)),
                _ => None,
            };
            let (out, r) = run_irradiance_cache(
                scene,
                camera,
                settings,
                show_progress,
                input,
                plan,
                final_pass,
                temporal,
            );
            (out, CacheReport::Irradiance(Box::new(r)))
        }
        _ => {
            let input = match input {
                Some(CacheInput::Radiance(r)) => Some(r),
                _ => None,
            };
            let (out, r) = run_radiance_cache(
                scene,
                camera,
                settings,
                show_progress,
                input,
                plan,
                final_pass,
                temporal,
            );
            (out, CacheReport::Radiance(Box::new(r)))
        }
    }
}

/// The cache file of a finished run: its records (taken out of `report`),
/// the settings and decisions they depend on, the views they cover
/// (`previous`'s, plus this one once its overture is complete), the fill's
/// progress otherwise, and for a share the part it is (of the file whose
/// checksum is `base`).
pub fn file_of(
    report: &mut CacheReport,
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    previous: Option<&CacheMeta>,
    plan: &PassPlan,
    base: &str,
) -> CacheFile {
    let c = &settings.cache;
    let mut views = previous.map(|m| m.views.clone()).unwrap_or_default();
    let view = view_of(camera, settings);
    let (complete, fill_rays) = match report {
        CacheReport::Irradiance(r) => (r.overture_complete, r.fill_rays),
        CacheReport::Radiance(r) => (r.overture_complete, r.fill_rays),
    };
    let passes = c.overture_spacings.len();
    let (progress, part) = match plan.share {
        Some(share) => (
            Some(Progress {
                view: view.clone(),
                passes_done: plan.passes.start,
                passes,
            }),
            Some(Part {
                pass: plan.passes.start,
                share,
                base: base.to_string(),
            }),
        ),
        None if complete => {
            if !views.contains(&view) {
                views.push(view.clone());
            }
            (None, None)
        }
        None => (
            Some(Progress {
                view: view.clone(),
                passes_done: plan.passes.end,
                passes,
            }),
            None,
        ),
    };
    let (kind, materials, payload) = match report {
        CacheReport::Irradiance(r) => (
            CacheKind::Irradiance,
            Vec::new(),
            Payload::Irradiance(std::mem::take(&mut r.cache)),
        ),
        CacheReport::Radiance(r) => (
            CacheKind::Radiance,
            r.materials
                .iter()
                .map(|(name, s)| MaterialChoice {
                    name: name.clone(),
                    mode: s.mode,
                    bands: s.bands,
                    vertex_samples: s.vertex_samples,
                    table_hash: s.table_hash.clone(),
                })
                .collect(),
            Payload::Radiance(std::mem::take(&mut r.cache)),
        ),
    };
    CacheFile {
        meta: CacheMeta {
            kind,
            made_by: format!("radcache {}", env!("CARGO_PKG_VERSION")),
            scene: scene.path.display().to_string(),
            scene_hash: scene_hash(scene),
            settings: settings_key(settings, kind),
            made_with: made_with(settings),
            min_quality: c.quality * c.quality_adjustment,
            materials,
            views,
            progress,
            part,
            fill_rays,
        },
        payload,
        checksum: String::new(),
    }
}

/// `radcache cache merge`: the parts of one distributed overture pass
/// appended to `base` in share order, then neighbour-clamped as one
/// process's pass is (`cache::overture`) — the same records as one process.
/// Refuses parts of another base or pass, a share missing or given twice.
pub fn merge(mut base: CacheFile, parts: Vec<(String, CacheFile)>) -> Result<CacheFile, String> {
    if base.meta.part.is_some() {
        return Err("the base is itself a part".into());
    }
    let Some(progress) = base.meta.progress.clone() else {
        return Err("the base holds no unfinished fill (nothing to merge into)".into());
    };
    let mut parts = parts;
    let n = match parts.first() {
        Some((_, p)) => p.meta.part.as_ref().map_or(0, |p| p.share.1),
        None => return Err("no parts given".into()),
    };
    for (name, p) in &parts {
        let Some(part) = &p.meta.part else {
            return Err(format!("{name}: not a part file"));
        };
        if part.base != base.checksum {
            return Err(format!(
                "{name}: made from another base file (checksum {}…, the base's {}…)",
                &part.base[..part.base.len().min(12)],
                &base.checksum[..base.checksum.len().min(12)]
            ));
        }
        if part.pass != progress.passes_done {
            return Err(format!(
                "{name}: a part of pass {}, the base's next pass is {}",
                part.pass, progress.passes_done
            ));
        }
        if part.share.1 != n {
            return Err(format!(
                "{name}: share {}/{}, others are of {n}",
                part.share.0, part.share.1
            ));
        }
        if p.meta.settings != base.meta.settings || p.meta.scene_hash != base.meta.scene_hash {
            return Err(format!("{name}: made with another scene or settings"));
        }
    }
    let share_of = |p: &CacheFile| p.meta.part.as_ref().map_or(0, |p| p.share.0);
    for i in 1..=n {
        let named: Vec<&str> = parts
            .iter()
            .filter(|(_, p)| share_of(p) == i)
            .map(|(name, _)| name.as_str())
            .collect();
        match named.len() {
            0 => return Err(format!("share {i}/{n} is missing")),
            1 => {}
            _ => {
                return Err(format!(
                    "share {i}/{n} is given twice ({})",
                    named.join(", ")
                ))
            }
        }
    }
    parts.sort_by_key(|(_, p)| share_of(p));
    let clamp = base
        .meta
        .settings
        .iter()
        .any(|(k, v)| k == "neighbour clamping" && v == "true");
    let first_new = match &base.payload {
        Payload::Radiance(c) => c.records.len(),
        Payload::Irradiance(c) => c.records.len(),
    };
    let mut rays = base.meta.fill_rays;
    for (name, p) in parts {
        rays += p.meta.fill_rays.saturating_sub(base.meta.fill_rays);
        match (&mut base.payload, p.payload) {
            (Payload::Radiance(c), Payload::Radiance(part)) => {
                c.append_part(part);
            }
            (Payload::Irradiance(c), Payload::Irradiance(part)) => {
                c.records.extend(part.records);
            }
            _ => return Err(format!("{name}: holds the other cache kind")),
        }
    }
    // The end of the pass, as in one process (`overture::run_passes`).
    use crate::cache::overture::OvertureRecords;
    match &mut base.payload {
        Payload::Radiance(c) if clamp => {
            c.neighbour_clamp(first_new);
        }
        Payload::Irradiance(c) if clamp => {
            c.neighbour_clamp(first_new);
        }
        _ => {}
    }
    base.meta.fill_rays = rays;
    base.meta.progress = Some(Progress {
        passes_done: progress.passes_done + 1,
        ..progress
    });
    base.checksum = String::new();
    Ok(base)
}
