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
//! The pre-pass of a cropped render covers the crop grown by one pixel, so
//! a pixel on the crop's border decides as in the whole image's render.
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
use crate::settings::{PixelWindow, RenderSettings, TILE_SIZE};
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
    /// Mean radiance per pixel of [`RenderOutput::window`].
    pub image: Image,
    /// Variance of each pixel's mean.
    pub variance: Image,
    /// The pixels rendered, in full-image coordinates: the crop, else the
    /// whole image. `image` pixel (x, y) is full-image pixel (x0 + x, y0 + y).
    pub window: PixelWindow,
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

/// Render with integrator `I` (monomorphic): the pixels of
/// `settings.window()` (a crop outside the image is clipped to it), each as
/// in the whole image's render.
pub fn render<I: Integrator>(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    integrator: &I,
    show_progress: bool,
) -> RenderOutput {
    let (w, h) = (settings.width, settings.height);
    let full = PixelWindow::full(w, h);
    let window = settings
        .window()
        .intersect(&full)
        .unwrap_or(PixelWindow::full(0, 0));
    // The whole image's tile grid, clipped to the window.
    let tiles: Vec<Tile> = (window.y0 / TILE_SIZE..window.y1.div_ceil(TILE_SIZE))
        .flat_map(|ty| {
            (window.x0 / TILE_SIZE..window.x1.div_ceil(TILE_SIZE)).map(move |tx| Tile {
                x0: (tx * TILE_SIZE).max(window.x0),
                y0: (ty * TILE_SIZE).max(window.y0),
                x1: ((tx + 1) * TILE_SIZE).min(window.x1),
                y1: ((ty + 1) * TILE_SIZE).min(window.y1),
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

    // Indexed like the window's pixels.
    let edges = if settings.emitter_samples > 1 {
        emitter_edge_pixels_in(scene, camera, w, h, window)
    } else {
        Vec::new()
    };
    let ww = window.width();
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
                    let local = (y - window.y0) * ww + (x - window.x0);
                    if edges.get(local).copied().unwrap_or(false) {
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
        if crate::display::active() {
            let means: Vec<Rgb> = pixels.iter().map(|p| p.0).collect();
            crate::display::tile(
                tile.x0,
                tile.y0,
                tile.x1 - tile.x0,
                tile.y1 - tile.y0,
                &means,
            );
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

    let mut image = Image::new(ww, window.height());
    let mut variance = Image::new(ww, window.height());
    let mut counters = Counters::default();
    for (tile, (pixels, c)) in tiles.iter().zip(results.iter()) {
        counters.merge(c);
        let mut k = 0;
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let local = (y - window.y0) * ww + (x - window.x0);
                (image.pixels[local], variance.pixels[local]) = pixels[k];
                k += 1;
            }
        }
    }
    RenderOutput {
        image,
        variance,
        window,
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
    emitter_edge_pixels_in(scene, camera, w, h, PixelWindow::full(w, h))
}

/// [`emitter_edge_pixels`] of the pixels of `window` (row-major over the
/// window, which must lie in the `w` × `h` image): the same decisions as the
/// whole image's, from the centre rays of the window grown by one pixel.
pub fn emitter_edge_pixels_in(
    scene: &Scene,
    camera: &PerspectiveCamera,
    w: usize,
    h: usize,
    window: PixelWindow,
) -> Vec<bool> {
    let g = window.grown(1, w, h);
    let gw = g.width();
    let sees: Vec<bool> = (0..gw * g.height())
        .into_par_iter()
        .map(|i| {
            let (x, y) = (g.x0 + i % gw, g.y0 + i / gw);
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            primary_surface_emission(scene, &camera.generate_ray(p)).max_element() > 0.0
        })
        .collect();
    let mut edges = Vec::with_capacity(window.width() * window.height());
    for y in window.y0..window.y1 {
        for x in window.x0..window.x1 {
            let (mut any, mut all) = (false, true);
            // The neighbourhood clipped to the image, which `g` holds.
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let s = sees[(yy - g.y0) * gw + (xx - g.x0)];
                    any |= s;
                    all &= s;
                }
            }
            edges.push(any && !all);
        }
    }
    edges
}
