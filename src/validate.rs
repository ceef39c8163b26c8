//! `radcache validate`: the path tracer at increasing spp and the cache
//! integrators at their defaults, each against a reference, and the
//! **equal-error speed-up** of each cache (issue 6).
//!
//! Equal-error time: the path tracer's (seconds, relMSE) runs are
//! interpolated piecewise linearly in log–log; below its smallest relMSE the
//! last segment is extended with slope −1 (an unbiased estimator's relMSE
//! falls as 1/time) and the result is flagged `extrapolated`. The speed-up is
//! that time divided by the cache's time. All renders run in the same process,
//! one after another, on the same threads.
//!
//! The reference is `--reference REF.exr` or a path-traced image at
//! `--reference-spp` (default [`DEFAULT_REFERENCE_SPP`]); a noisy reference
//! adds its own relMSE to every row (the path tracer's rows show it).
//!
//! Seeds (`--seeds N`): every run is repeated at seeds s, s + 1, …, s + N − 1
//! and reported by the median of each metric over them and the mean time;
//! the equal-error speed-up compares medians. Scenes lit through sharp
//! speculars have heavy-tailed errors (one sample of a sun glint can
//! dominate a whole image's relMSE), so one seed's speed-up is a draw from
//! a wide distribution and the mean over a few seeds is dominated by its
//! rarest draw; the median is the render a user typically gets. The
//! per-seed relMSEs are printed too.

use std::time::Instant;

use serde_json::json;

use crate::compare::{compare, heatmap, Metrics};
use crate::draw::{grid, Raster};
use crate::image_io::Image;
use crate::integrators::render_with;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::IntegratorKind;
use crate::settings::RenderSettings;

/// Path-tracer spp of the comparison runs.
pub const DEFAULT_PATH_SPP: [u32; 5] = [16, 32, 64, 128, 256];
/// Most seeds `--seeds` takes.
pub const MAX_SEEDS: u32 = 64;
/// spp of the path-traced reference when none is given.
pub const DEFAULT_REFERENCE_SPP: u32 = 2048;
/// White pixels between the panels of [`Validation::side_by_side`].
const PANEL_GAP: usize = 4;

/// One configuration's renders (one per seed) and their error.
#[derive(Clone, Debug)]
pub struct Run {
    pub integrator: IntegratorKind,
    pub spp: u32,
    /// Mean over the seeds.
    pub seconds: f64,
    /// Each metric's median over the seeds (module doc).
    pub metrics: Metrics,
    /// relMSE at each seed, in seed order.
    pub relmse_per_seed: Vec<f64>,
    /// The first seed's image.
    pub image: Image,
}

/// A cache run with its equal-error comparison.
#[derive(Clone, Debug)]
pub struct CacheRun {
    pub run: Run,
    /// Seconds the path tracer needs for the cache's relMSE.
    pub path_seconds: f64,
    pub speedup: f64,
    pub extrapolated: bool,
}

/// Everything `validate` measured.
#[derive(Clone, Debug)]
pub struct Validation {
    pub reference: Image,
    pub reference_description: String,
    pub reference_seconds: Option<f64>,
    pub path: Vec<Run>,
    pub caches: Vec<CacheRun>,
    /// Seeds per run (module doc).
    pub seeds: u32,
}

fn run(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    reference: &Image,
    seeds: u32,
) -> Run {
    let mut seconds = 0.0;
    let mut metrics: Vec<Metrics> = Vec::new();
    let mut image = None;
    for k in 0..u64::from(seeds.max(1)) {
        let s = RenderSettings {
            seed: settings.seed.wrapping_add(k),
            ..settings.clone()
        };
        let start = Instant::now();
        let out = render_with(scene, camera, &s, false);
        seconds += start.elapsed().as_secs_f64();
        metrics.push(compare(&out.image, reference).expect("same size by construction"));
        image.get_or_insert(out.image);
    }
    let of = |f: fn(&Metrics) -> f64| median(&metrics.iter().map(f).collect::<Vec<_>>());
    let flips: Vec<f64> = metrics.iter().filter_map(|m| m.flip).collect();
    let first = &metrics[0];
    Run {
        integrator: settings.integrator,
        spp: settings.spp,
        seconds: seconds / metrics.len() as f64,
        metrics: Metrics {
            rmse: of(|m| m.rmse),
            relmse: of(|m| m.relmse),
            mean_lum_test: of(|m| m.mean_lum_test),
            mean_lum_ref: first.mean_lum_ref,
            lum_ratio: of(|m| m.lum_ratio),
            flip: (!flips.is_empty()).then(|| median(&flips)),
            width: first.width,
            height: first.height,
        },
        relmse_per_seed: metrics.iter().map(|m| m.relmse).collect(),
        image: image.expect("at least one seed"),
    }
}

/// Time the path tracer needs for `relmse`, from its runs (module doc).
pub fn equal_error_seconds(path: &[(f64, f64)], relmse: f64) -> Option<(f64, bool)> {
    let mut pts: Vec<(f64, f64)> = path
        .iter()
        .filter(|(t, e)| *t > 0.0 && *e > 0.0)
        .map(|&(t, e)| (t.ln(), e.ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.is_empty() || relmse <= 0.0 {
        return None;
    }
    let target = relmse.ln();
    for w in pts.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if (e0 >= target && target >= e1) || (e1 >= target && target >= e0) {
            let f = if e1 == e0 {
                0.0
            } else {
                (target - e0) / (e1 - e0)
            };
            return Some(((t0 + f * (t1 - t0)).exp(), false));
        }
    }
    let (t_last, e_last) = *pts.last().unwrap();
    let (t_first, e_first) = pts[0];
    if target < e_last {
        // Slope −1 beyond the longest run.
        Some(((t_last + (e_last - target)).exp(), true))
    } else {
        // Cheaper than the shortest run: slope −1 below it.
        Some(((t_first - (target - e_first)).exp(), true))
    }
}

/// Median of `v` (the mean of the middle two for an even count); NaN if empty.
fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Render the reference (unless given), the path tracer at `path_spp` and
/// each cache integrator at `settings`' spp, each at `seeds` seeds from
/// `settings.seed` on.
#[allow(clippy::too_many_arguments)]
pub fn validate(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    reference: Option<(Image, String)>,
    reference_spp: u32,
    path_spp: &[u32],
    caches: &[IntegratorKind],
    seeds: u32,
) -> Validation {
    let (reference, reference_description, reference_seconds) = match reference {
        Some((image, name)) => (image, name, None),
        None => {
            let s = RenderSettings {
                integrator: IntegratorKind::Path,
                spp: reference_spp,
                // A different seed: the reference's noise is independent of the
                // runs' (they use at most MAX_SEEDS seeds from `settings.seed`).
                seed: settings.seed.wrapping_add(0x5eed),
                ..settings.clone()
            };
            let start = Instant::now();
            let image = render_with(scene, camera, &s, false).image;
            (
                image,
                format!("path tracer, {reference_spp} spp"),
                Some(start.elapsed().as_secs_f64()),
            )
        }
    };
    let path: Vec<Run> = path_spp
        .iter()
        .map(|&spp| {
            let s = RenderSettings {
                integrator: IntegratorKind::Path,
                spp,
                ..settings.clone()
            };
            run(scene, camera, &s, &reference, seeds)
        })
        .collect();
    let curve: Vec<(f64, f64)> = path.iter().map(|r| (r.seconds, r.metrics.relmse)).collect();
    let caches = caches
        .iter()
        .map(|&kind| {
            let s = RenderSettings {
                integrator: kind,
                ..settings.clone()
            };
            let run = run(scene, camera, &s, &reference, seeds);
            let (path_seconds, extrapolated) =
                equal_error_seconds(&curve, run.metrics.relmse).unwrap_or((f64::NAN, true));
            CacheRun {
                speedup: path_seconds / run.seconds,
                path_seconds,
                extrapolated,
                run,
            }
        })
        .collect();
    Validation {
        reference,
        reference_description,
        reference_seconds,
        path,
        caches,
        seeds: seeds.max(1),
    }
}

impl Validation {
    fn metrics_json(r: &Run) -> serde_json::Value {
        let m = &r.metrics;
        json!({"relmse": m.relmse, "rmse": m.rmse, "flip": m.flip, "lum_ratio": m.lum_ratio,
               "relmse_per_seed": r.relmse_per_seed})
    }

    /// One JSON object (the `--json` output).
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "seeds": self.seeds,
            "reference": self.reference_description,
            "reference_seconds": self.reference_seconds,
            "path": self.path.iter().map(|r| {
                let mut v = Self::metrics_json(r);
                v["spp"] = json!(r.spp);
                v["seconds"] = json!(r.seconds);
                v
            }).collect::<Vec<_>>(),
            "caches": self.caches.iter().map(|c| {
                let mut v = Self::metrics_json(&c.run);
                v["integrator"] = json!(c.run.integrator.name());
                v["spp"] = json!(c.run.spp);
                v["seconds"] = json!(c.run.seconds);
                v["path_seconds_at_equal_error"] = json!(c.path_seconds);
                v["equal_error_speedup"] = json!(c.speedup);
                v["extrapolated"] = json!(c.extrapolated);
                v
            }).collect::<Vec<_>>(),
        })
    }

    /// Side-by-side PNG (RGB8, width, height): reference | path tracer at the
    /// run closest in time to the first cache | that cache, above their FLIP
    /// heat maps (reference row: blank).
    pub fn side_by_side(&self, exposure: f32) -> Option<(usize, usize, Vec<u8>)> {
        let reference = &self.reference;
        let cache = self.caches.first()?;
        let pt = self.path.iter().min_by(|a, b| {
            (a.seconds.ln() - cache.run.seconds.ln())
                .abs()
                .total_cmp(&(b.seconds.ln() - cache.run.seconds.ln()).abs())
        })?;
        let (w, h) = (reference.width, reference.height);
        let mut panels: Vec<Raster> = [reference, &pt.image, &cache.run.image]
            .iter()
            .map(|image| Raster::from_bytes(w, h, image.to_srgb8(exposure)))
            .collect();
        panels.push(Raster::new(w, h, [0; 3]));
        for image in [&pt.image, &cache.run.image] {
            let (_, _, map) = heatmap(image, reference).ok()?;
            panels.push(Raster::from_bytes(w, h, map));
        }
        Some(grid(&panels, 3, PANEL_GAP, [255; 3]).into_parts())
    }
}

impl std::fmt::Display for Validation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "reference: {}", self.reference_description)?;
        if self.seeds > 1 {
            writeln!(
                f,
                "medians over {} seeds (seconds: means); relMSE per seed below",
                self.seeds
            )?;
        }
        writeln!(
            f,
            "{:<18} {:>6} {:>9} {:>11} {:>9} {:>8}",
            "integrator", "spp", "seconds", "relMSE", "RMSE", "FLIP"
        )?;
        let row = |f: &mut std::fmt::Formatter<'_>, r: &Run| {
            writeln!(
                f,
                "{:<18} {:>6} {:>9.2} {:>11.3e} {:>9.5} {:>8.4}",
                r.integrator.name(),
                r.spp,
                r.seconds,
                r.metrics.relmse,
                r.metrics.rmse,
                r.metrics.flip.unwrap_or(f64::NAN)
            )
        };
        for r in &self.path {
            row(f, r)?;
        }
        for c in &self.caches {
            row(f, &c.run)?;
        }
        if self.seeds > 1 {
            for r in self.path.iter().chain(self.caches.iter().map(|c| &c.run)) {
                let list: Vec<String> = r
                    .relmse_per_seed
                    .iter()
                    .map(|e| format!("{e:.3e}"))
                    .collect();
                writeln!(
                    f,
                    "{:<18} {:>6}  {}",
                    r.integrator.name(),
                    r.spp,
                    list.join(" ")
                )?;
            }
        }
        for c in &self.caches {
            writeln!(
                f,
                "{}: equal-error speed-up {:.2}x (path tracer needs {:.2} s{})",
                c.run.integrator.name(),
                c.speedup,
                c.path_seconds,
                if c.extrapolated {
                    ", extrapolated with relMSE ∝ 1/time"
                } else {
                    ""
                }
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 146.0]), 3.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 146.0]), 3.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn equal_error_interpolates_and_extrapolates() {
        // relMSE = 1/t exactly.
        let curve = [(1.0, 1.0), (2.0, 0.5), (4.0, 0.25)];
        let (t, x) = equal_error_seconds(&curve, 1.0 / 3.0).unwrap();
        assert!((t - 3.0).abs() < 1e-9 && !x);
        let (t, x) = equal_error_seconds(&curve, 0.1).unwrap();
        assert!((t - 10.0).abs() < 1e-9 && x);
        let (t, x) = equal_error_seconds(&curve, 2.0).unwrap();
        assert!((t - 0.5).abs() < 1e-9 && x);
    }
}
