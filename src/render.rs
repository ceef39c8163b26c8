//! Tiled parallel rendering on rayon with an indicatif progress bar.
//!
//! Determinism: every pixel sample draws from its own [`Sampler`] stream keyed
//! by (seed, pixel, sample index), each pixel is accumulated by one task in a
//! fixed sample order, and tile results (pixels and counters) are merged in
//! tile order, so the image and the counters are identical for any thread count.

use std::io::IsTerminal;
use std::time::Instant;

use glam::Vec2;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::camera::PerspectiveCamera;
use crate::color::Rgb;
use crate::film::PixelAccumulator;
use crate::image_io::Image;
use crate::integrators::Integrator;
use crate::math::Sampler;
use crate::scene::Scene;
use crate::settings::{RenderSettings, TILE_SIZE};
use crate::stats::Counters;

/// Sampler domain of camera paths (other passes, e.g. cache gathers, use others).
pub const DOMAIN_CAMERA: u32 = 0;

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
                    let l = integrator.li(scene, ray, &mut sampler, &mut counters);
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
