//! Tiled parallel rendering on rayon with an indicatif progress bar.
//!
//! Determinism: every pixel sample draws from its own [`Sampler`] stream keyed
//! by (seed, pixel, sample index), each pixel is accumulated by one task in a
//! fixed sample order, and tile results (pixels and counters) are merged in
//! tile order, so the image and the counters are identical for any thread count.
//!
//! # Emitter edges
//! A pixel straddling the silhouette of an emitting surface (an area light's
//! border) is a binary integrand of huge contrast:
//! at N samples its estimate of the directly seen emission ∫ Le dx has
//! variance ≈ p(1 − p) Le² / N for coverage p. There, each pixel sample adds
//! the control-variate term `(1/M) Σ_m Le(x_m) − Le(x)`: M extra camera rays
//! at positions x_m from their own Sobol stream (indices s·M + m, so the N·M
//! positions of a pixel are one stratified set), minus the emission of the
//! sample's own ray. Its expectation is zero, so the pixel stays unbiased;
//! the directly seen emission is then estimated from N·M positions.
//! Which pixels: those whose 3 × 3 neighbourhood of pixel-centre rays holds
//! both rays that see emission and rays that do not (a pre-pass of one ray
//! per pixel, independent of the samples, so the choice adds no bias; an
//! emitter thinner than a pixel between centres is missed and just keeps
//! the plain estimate). `--emitter-samples 1` turns it off.
//!
//! The environment is not treated so: its silhouettes (every object's
//! outline against the sky) cover many pixels at a contrast that is rarely
//! high, so the extra rays cost more than they remove (`metal_rough_spheres`,
//! a grey sky: `docs/decisions.md`, "Light sampling and direct light").

use std::io::IsTerminal;
use std::time::Instant;

use glam::Vec2;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::color::Rgb;
use crate::film::PixelAccumulator;
use crate::geometry::Ray;
use crate::image_io::Image;
use crate::math::Sampler;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{RenderSettings, TILE_SIZE};
use crate::stats::Counters;
use crate::transport::primary_surface_emission;

/// Estimates the radiance arriving along a camera ray.
pub trait Integrator: Sync {
    /// Radiance along `ray` (one sample); `sampler` is this pixel sample's stream.
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb;
}

/// Sampler domain of camera paths (other passes, e.g. cache gathers, use others).
pub const DOMAIN_CAMERA: u32 = 0;
/// Sampler domain of the extra emission rays at emitter edges.
pub const DOMAIN_EMITTER_EDGE: u32 = 0x6564_6765;

/// What a render returns.
pub struct RenderOutput {
    /// Mean radiance per pixel.
    pub image: Image,
    /// Variance of each pixel's mean.
    pub variance: Image,
    pub counters: Counters,
    /// Wall-clock seconds of the render loop (excludes loading and BVH build).
    pub seconds: f64,
    /// Threads used.
    pub threads: usize,
}

struct Tile {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

/// Render with integrator `I` (monomorphic).
pub fn render<I: Integrator>(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    integrator: &I,
    show_progress: bool,
) -> RenderOutput {
    let (w, h) = (settings.width, settings.height);
    let tiles: Vec<Tile> = (0..h.div_ceil(TILE_SIZE))
        .flat_map(|ty| {
            (0..w.div_ceil(TILE_SIZE)).map(move |tx| Tile {
                x0: tx * TILE_SIZE,
                y0: ty * TILE_SIZE,
                x1: ((tx + 1) * TILE_SIZE).min(w),
                y1: ((ty + 1) * TILE_SIZE).min(h),
            })
        })
        .collect();
    let progress = if show_progress && std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(tiles.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {percent}% eta {eta}")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };

    let edges = if settings.emitter_samples > 1 {
        emitter_edge_pixels(scene, camera, w, h)
    } else {
        Vec::new()
    };
    let m = settings.emitter_samples;
    let render_tile = |tile: &Tile| -> (Vec<(Rgb, Rgb)>, Counters) {
        let mut counters = Counters::default();
        let mut pixels = Vec::with_capacity((tile.x1 - tile.x0) * (tile.y1 - tile.y0));
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let pixel_index = (y * w + x) as u32;
                let mut acc = PixelAccumulator::default();
                for s in 0..settings.spp {
                    let mut sampler = Sampler::new(settings.seed, DOMAIN_CAMERA, pixel_index, s);
                    let jitter = sampler.next_2d();
                    let ray = camera.generate_ray(Vec2::new(x as f32, y as f32) + jitter);
                    counters.camera_rays += 1;
                    counters.samples += 1;
                    let mut l = integrator.li(scene, ray, &mut sampler, &mut counters);
                    if edges.get(pixel_index as usize).copied().unwrap_or(false) {
                        // Control variate at an emitter edge (module doc).
                        let mut mean = Rgb::ZERO;
                        for k in 0..m {
                            let mut e = Sampler::new(
                                settings.seed,
                                DOMAIN_EMITTER_EDGE,
                                pixel_index,
                                s * m + k,
                            );
                            let p = Vec2::new(x as f32, y as f32) + e.next_2d();
                            mean += primary_surface_emission(scene, &camera.generate_ray(p));
                        }
                        l += mean / m as f32 - primary_surface_emission(scene, &ray);
                        counters.rays += u64::from(m) + 1;
                    }
                    if l.is_finite() {
                        acc.add(l);
                    } else {
                        counters.nonfinite_samples += 1;
                        acc.add_zero();
                    }
                }
                pixels.push((acc.mean(), acc.variance_of_mean()));
            }
        }
        progress.inc(1);
        (pixels, counters)
    };

    let threads = settings.threads.unwrap_or_else(rayon::current_num_threads);
    let start = Instant::now();
    let results: Vec<(Vec<(Rgb, Rgb)>, Counters)> =
        match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(pool) => pool.install(|| tiles.par_iter().map(render_tile).collect()),
            // A pool cannot be built (resource limits): render on the global pool.
            Err(_) => tiles.par_iter().map(render_tile).collect(),
        };
    let seconds = start.elapsed().as_secs_f64();
    progress.finish_and_clear();

    let mut image = Image {
        width: w,
        height: h,
        pixels: vec![Rgb::ZERO; w * h],
    };
    let mut variance = Image {
        width: w,
        height: h,
        pixels: vec![Rgb::ZERO; w * h],
    };
    let mut counters = Counters::default();
    for (tile, (pixels, c)) in tiles.iter().zip(results.iter()) {
        counters.merge(c);
        let mut k = 0;
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                (image.pixels[y * w + x], variance.pixels[y * w + x]) = pixels[k];
                k += 1;
            }
        }
    }
    RenderOutput {
        image,
        variance,
        counters,
        seconds,
        threads,
    }
}

/// Per pixel (row-major): whether its 3 × 3 neighbourhood of pixel-centre
/// rays mixes rays that see surface emission with rays that do not (module
/// doc).
pub fn emitter_edge_pixels(
    scene: &Scene,
    camera: &PerspectiveCamera,
    w: usize,
    h: usize,
) -> Vec<bool> {
    let sees: Vec<bool> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let p = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            primary_surface_emission(scene, &camera.generate_ray(p)).max_element() > 0.0
        })
        .collect();
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let (mut any, mut all) = (false, true);
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    any |= sees[yy * w + xx];
                    all &= sees[yy * w + xx];
                }
            }
            any && !all
        })
        .collect()
}
