//! radcache: an offline renderer for glossy global illumination.
//!
//! The reference path tracer (this crate's `integrators::path`) is validated
//! against Mitsuba 3; the radiance cache (HSH records, Křivánek et al. 2005) is
//! validated against the path tracer. How the radiance cache works:
//! `docs/radiance-cache.md`; how to use radcache: the repository's `README.md`.

pub mod accel;
pub mod brdf;
pub mod cache;
pub mod cli;
pub mod color;
pub mod commands;
pub mod compare;
pub mod display;
pub mod draw;
pub mod error;
pub mod film;
pub mod geometry;
pub mod hsh;
pub mod image_io;
pub mod integrators;
pub mod limits;
pub mod math;
pub mod render;
pub mod scene;
pub mod settings;
pub mod stats;
pub mod transport;
pub mod validate;
