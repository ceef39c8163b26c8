//! Measured and fitted BRDFs: tabulated data read from files, each type
//! holding heap tables (hence not `Copy`), with the same `eval` / `pdf` /
//! `eval_pdf` / `sample` methods as the analytic models of [`crate::brdf`].
//!
//! They are [`AnyBrdf`](crate::brdf::AnyBrdf) variants: `Rgl(&'static RglBrdf)`,
//! `Merl(&'static MerlBrdf)`, `Sgd(Sgd)`, `Abc(Abc)`. The tables are held by
//! `&'static` reference so that `AnyBrdf` stays `Copy` and monomorphic (no
//! `Arc`, no lifetime parameter through the integrators): whoever loads a file
//! calls [`RglBrdf::leak`] / [`MerlBrdf::leak`] once, and the table lives for
//! the rest of the process — one leak per loaded file, which for a CLI run is
//! the lifetime a loaded material has anyway. The fits are small `Copy` values.
//!
//! | type | source | file |
//! |---|---|---|
//! | [`RglBrdf`] | RGL database `.bsdf` (Dupuy & Jakob, SIGGRAPH Asia 2018) | `rgl.rs` |
//! | [`MerlBrdf`] | MERL `.binary` (Matusik et al., SIGGRAPH 2003) | `merl.rs` |
//! | [`fits::Sgd`], [`fits::Abc`] | analytic fits of the 100 MERL materials (Bagher et al. 2012; Löw et al. 2012) | `fits.rs` |
//!
//! # Conventions (as in [`crate::brdf`])
//! - Local frame, z = normal; `wo` (towards the viewer) and `wi` (towards the
//!   light) point away from the surface.
//! - `eval(wo, wi)` is f_r **without** the cosine of `wi`. The RGL tables store
//!   f_r · cos θi with the *viewer* as parameterising direction; [`RglBrdf`]
//!   divides the cosine out. MERL and the fits store f_r and are reciprocal.
//! - `pdf` is per steradian of `wi`; `sample` returns the `f` and `pdf` that
//!   `eval`/`pdf` give for the sampled `wi`; `None` when `wo.z ≤ 0` or the
//!   sampled direction is below the surface.
//! - Sampling: RGL importance-samples the tabulated luminance through the VNDF
//!   warp (as the paper); MERL samples the cosine hemisphere; the fits an even
//!   mixture of the cosine hemisphere and a half-vector lobe matched to the
//!   fit (Beckmann of the SGD peak, the ABC distribution itself; `fits.rs`).
//!
//! # Errors
//! Every reader returns a [`MeasuredError`] naming the file and the problem.

pub mod error;
pub mod fits;
pub mod merl;
pub mod rgl;

pub use error::MeasuredError;
pub use merl::MerlBrdf;
pub use rgl::RglBrdf;
