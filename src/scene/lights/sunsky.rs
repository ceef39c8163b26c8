//! The Hosek–Wilkie sun and sky, as Mitsuba 3.9.1's `sunsky` emitter defines it
//! in its RGB variants (`src/emitters/sunsky.cpp`, `include/mitsuba/render/sunsky.h`),
//! with the importance sampling radcache needs.
//!
//! # References
//! - L. Hošek, A. Wilkie, "An Analytic Model for Full Spectral Sky-Dome Radiance",
//!   ACM Trans. Graph. 31(4), SIGGRAPH 2012: the sky.
//! - L. Hošek, A. Wilkie, "Adding a Solar-Radiance Function to the Hošek–Wilkie
//!   Skylight Model", IEEE CG&A 33(3), 2013: the sun.
//! - Mitsuba 3.9.1 `sunsky`: the RGB datasets, their interpolation and the
//!   normalisation constants reproduced here. Tables and licence: `sunsky/`
//!   (`PROVENANCE.md`, `LICENSE`: the authors' 3-clause BSD).
//!
//! # Conventions
//! World +Y is the zenith (glTF). Mitsuba's emitter is Z-up, but its radiance
//! depends only on cos θ = d·up and on γ = ∠(d, sun), so world +Y plays
//! Mitsuba's local +Z (`tests/data/make_sunsky_mitsuba.py` builds Mitsuba's
//! emitter with `to_world` = rotate(x, −90°) to compare). A direction `d` points
//! from the scene toward the sky; [`SunSky::eval`] is the radiance arriving along
//! −d. Azimuths ([`SunSkyParams::from_elevation_azimuth`]) run from −Z toward +X,
//! like the u of [`direction_to_uv`]. Units are Mitsuba's (its RGB variants
//! render spectral radiance in W m⁻² sr⁻¹ nm⁻¹ converted to linear Rec. 709).
//!
//! # The sky (Hosek & Wilkie 2012, §4, the extended Perez formula)
//! Per RGB channel, L(θ, γ) = F(θ, γ) · L_M with
//!
//! ```text
//! F(θ, γ) = (1 + A·exp(B / (cos θ + 0.01)))
//!         · (C + D·exp(E·γ) + F·cos²γ + G·χ(H, γ) + I·√cos θ),
//! χ(g, γ) = (1 + cos²γ) / (1 + g² − 2g·cos γ)^(3/2).
//! ```
//!
//! The tables keep the authors' storage order A, B, C, D, E, F, G, I, H (index 7
//! multiplies √cos θ, index 8 is χ's g). Each coefficient and L_M is tabulated
//! for 10 turbidities (1…10), 2 ground albedos (0, 1) and 6 control points of a
//! quintic Bézier in x = (2η/π)^(1/3), η the sun's elevation (paper §5; Mitsuba's
//! `bezier_interp`, x clamped below 1): value = Σₖ C(5,k) xᵏ (1−x)⁵⁻ᵏ pₖ, after
//! linear interpolation in turbidity and then, per channel, in albedo
//! (Mitsuba's `bilinear_interp`). [`SunSky::new`] does all of it once; the
//! per-direction evaluation only computes F in f32 (Mitsuba's `eval_sky`).
//! The sky is 0 below the horizon (cos θ < 0) and everywhere when the sun is
//! below the horizon, as in Mitsuba.
//!
//! # The sun (Mitsuba's default, non-`complex_sun` disk)
//! A disk of constant radiance L_sun = sun_scale · E(T, η) · K · N / Ω, seen
//! where ∠(d, sun) ≤ α (half the `sun_aperture`, default 0.5358°), with
//! - E(T, η): the sun's RGB irradiance, bilinear in turbidity and elevation over
//!   a 10 × 30 table (η = 2°, 5°, …, 89°, clamped), converted from the 11-band
//!   spectral table `sun_irradiance` exactly as Mitsuba's RGB mode does
//!   (`spectrum_to_srgb / MI_CIE_Y_NORMALIZATION`, see `sunsky/make_tables.py`);
//! - K = `SPEC_TO_RGB_SUN_CONV` = 467.069280386 (sunsky.h);
//! - N = `MI_CIE_Y_NORMALIZATION` = 1/106.7502593994140625 (spectrum.h: a unit
//!   spectrum integrates to luminance 1), which also multiplies the sky;
//! - Ω = 2π(1 − cos α): Mitsuba divides by the default disk's solid angle and
//!   multiplies by `get_area_ratio` (default / actual solid angle), which is
//!   this. It computes 1 − cos α in f32, which at α = 0.27° rounds the solid
//!   angle by −0.22 %; radcache uses that same rounded value, so its sun matches
//!   Mitsuba's radiance and keeps Mitsuba's irradiance L_sun·Ω.
//!
//! Mitsuba's `hit_sun` tests d·sun ≥ cos α in f32, whose rounding (6e-8 against
//! 1 − cos α ≈ 1.1e-5) blurs the disk's edge by ~1 %; radcache tests the same cone
//! as |d × sun|² ≤ sin²α (with d·sun > 0), exact to f32 rounding of the small
//! quantity. Not reproduced: `complex_sun` (the 45-segment limb-darkened disk,
//! which integrates to the same power), Mitsuba's time/location sun position
//! and its spectral variants.
//!
//! # Sampling
//! [`SunSky::sample`] is a one-sample mixture: the sun (uniform in its cone)
//! with probability w = P_sun / (P_sun + P_sky) and the sky otherwise, where
//! P = ∫ luminance(L) dω over the visible part of each (the sun's cone above the
//! horizon, the sky's hemisphere), computed once in [`SunSky::new`]. The sky is
//! sampled from a piecewise-constant distribution (`Distribution2D`) on
//! radcache's equirectangular grid ([`direction_to_uv`]) of
//! [`SKY_TABLE_WIDTH`] × [`SKY_TABLE_HEIGHT`] cells, weight
//! max(luminance(L_sky(cell centre)), floor) · sin θ on the upper half (0 below),
//! the floor being [`SKY_PDF_FLOOR`] × the sky's mean luminance so that every
//! direction above the horizon has pdf > 0. The pdf of a sample is always
//! recomputed from its direction, so `sample` and `pdf` agree exactly.
//! This is not Mitsuba's sampling (a warp toward the horizon mixed with a
//! truncated Gaussian around the sun's azimuth): only the radiance is Mitsuba's.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use crate::color::{luminance, Rgb};
use crate::math::{Distribution2D, Frame};
use crate::scene::lights::environment::{direction_to_uv, uv_to_direction};

/// Columns (azimuth) of the sky's sampling table over the whole sphere.
pub const SKY_TABLE_WIDTH: usize = 512;
/// Rows (polar angle, 0…π) of the sky's sampling table; the lower half is 0.
pub const SKY_TABLE_HEIGHT: usize = 256;
/// Floor of the sky's tabulated luminance, relative to its mean over the
/// upper hemisphere: keeps pdf > 0 wherever the sky is positive at a cost of
/// at most 1 % of the samples.
pub const SKY_PDF_FLOOR: f32 = 0.01;

/// sunsky.h `SPEC_TO_RGB_SUN_CONV`: Mitsuba's factor from the spectral solar
/// table to RGB radiance (Mitsuba's literal, rounded to f32 as there).
#[allow(clippy::excessive_precision)]
const SPEC_TO_RGB_SUN_CONV: f32 = 467.069_280_386;
/// spectrum.h `MI_CIE_Y_NORMALIZATION`, as Mitsuba's f32 `ScalarFloat`.
#[allow(clippy::excessive_precision)]
const CIE_Y_NORMALIZATION: f32 = (1.0 / 106.750_259_399_414_062_5f64) as f32;
/// Sun half aperture below which the cone test uses |d × s|² (see module doc);
/// cos 60°.
const CROSS_TEST_MIN_COS: f32 = 0.5;

const TURBIDITY_LEVELS: usize = 10;
const CONTROL_POINTS: usize = 6;
const CHANNELS: usize = 3;
const SKY_COEFFICIENTS: usize = 9;
const SUN_ELEVATIONS: usize = 30;

/// [10 turbidity][2 albedo][6 control points][3 RGB][9 coefficients], f32 LE.
const SKY_PARAMS_TABLE: &[u8] = include_bytes!("sunsky/sky_params_rgb.f32");
/// [10 turbidity][2 albedo][6 control points][3 RGB], f32 LE.
const SKY_RADIANCE_TABLE: &[u8] = include_bytes!("sunsky/sky_radiance_rgb.f32");
/// [10 turbidity][30 elevations 2°, 5°, …, 89°][3 RGB], f32 LE.
const SUN_IRRADIANCE_TABLE: &[u8] = include_bytes!("sunsky/sun_irradiance_rgb.f32");

const _: () = assert!(SKY_PARAMS_TABLE.len() == 4 * TURBIDITY_LEVELS * 2 * CONTROL_POINTS * 27);
const _: () = assert!(SKY_RADIANCE_TABLE.len() == 4 * TURBIDITY_LEVELS * 2 * CONTROL_POINTS * 3);
const _: () = assert!(SUN_IRRADIANCE_TABLE.len() == 4 * TURBIDITY_LEVELS * SUN_ELEVATIONS * 3);

/// Entry `i` of a little-endian f32 table, widened.
fn table(bytes: &[u8], i: usize) -> f64 {
    let b = [
        bytes[4 * i],
        bytes[4 * i + 1],
        bytes[4 * i + 2],
        bytes[4 * i + 3],
    ];
    f32::from_le_bytes(b) as f64
}

/// Parameters of [`SunSky`], named and defaulted as Mitsuba's `sunsky` plugin.
///
/// | field | default | range |
/// |---|---|---|
/// | `sun_direction` | elevation 45°, azimuth 0 (toward −Z) | non-zero; normalised by [`SunSky::new`] |
/// | `turbidity` | 3 | [1, 10] |
/// | `albedo` | 0.3 (grey) | [0, 1] per channel |
/// | `sun_scale`, `sky_scale` | 1 | ≥ 0 |
/// | `sun_aperture_degrees` | 0.5358 (full angle) | (0, 180) |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunSkyParams {
    /// World direction toward the sun.
    pub sun_direction: Vec3,
    pub turbidity: f32,
    /// Ground albedo per channel.
    pub albedo: Rgb,
    pub sun_scale: f32,
    pub sky_scale: f32,
    /// Full apparent angle of the sun's disk.
    pub sun_aperture_degrees: f32,
}

impl Default for SunSkyParams {
    fn default() -> SunSkyParams {
        SunSkyParams {
            sun_direction: SunSkyParams::from_elevation_azimuth(45.0, 0.0),
            turbidity: 3.0,
            albedo: Rgb::splat(0.3),
            sun_scale: 1.0,
            sky_scale: 1.0,
            sun_aperture_degrees: 0.5358,
        }
    }
}

impl SunSkyParams {
    /// Unit direction at `elevation_deg` above the horizon and `azimuth_deg`
    /// from −Z toward +X.
    pub fn from_elevation_azimuth(elevation_deg: f32, azimuth_deg: f32) -> Vec3 {
        let (se, ce) = elevation_deg.to_radians().sin_cos();
        let (sa, ca) = azimuth_deg.to_radians().sin_cos();
        Vec3::new(ce * sa, se, -ce * ca)
    }
}

/// The sun and sky emitter (module doc).
#[derive(Clone, Debug)]
pub struct SunSky {
    /// The parameters, `sun_direction` normalised.
    params: SunSkyParams,
    sun: Vec3,
    /// The sun is at or above the horizon (else the emitter is black, as Mitsuba).
    sun_up: bool,
    /// A…I of F(θ, γ) in storage order, one RGB triple each.
    coefficients: [Vec3; SKY_COEFFICIENTS],
    /// L_M · sky_scale · N.
    sky_factor: Rgb,
    sun_radiance: Rgb,
    cos_half_aperture: f32,
    /// 1 − cos α, rounded as Mitsuba's f32.
    one_minus_cos_half_aperture: f32,
    sin2_half_aperture: f32,
    sun_frame: Frame,
    /// None when the sky is black.
    sky_distribution: Option<Distribution2D>,
    sun_weight: f32,
    sun_black: bool,
    mean_radiance: Rgb,
}

/// Check `value` ∈ [lo, hi] (NaN fails), naming the parameter.
fn check_range(name: &str, value: f32, lo: f32, hi: f32) -> Result<(), String> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("sunsky: {name} = {value} is outside [{lo}, {hi}]"))
    }
}

/// Check the parameters as Mitsuba's constructor does (and reject NaN).
fn validate(p: &SunSkyParams) -> Result<Vec3, String> {
    let d = p.sun_direction;
    let len2 = d.length_squared();
    if !d.is_finite() || len2 <= 0.0 || !len2.is_finite() {
        return Err(format!(
            "sunsky: sun_direction = {d} must be a non-zero finite vector"
        ));
    }
    check_range("turbidity", p.turbidity, 1.0, 10.0)?;
    for (c, name) in ["albedo.r", "albedo.g", "albedo.b"].iter().enumerate() {
        check_range(name, p.albedo[c], 0.0, 1.0)?;
    }
    for (name, v) in [("sun_scale", p.sun_scale), ("sky_scale", p.sky_scale)] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(format!("sunsky: {name} = {v} must be a finite number ≥ 0"));
        }
    }
    let a = p.sun_aperture_degrees;
    if !(a > 0.0 && a < 180.0) {
        return Err(format!(
            "sunsky: sun_aperture_degrees = {a} is outside (0, 180)"
        ));
    }
    Ok(d / len2.sqrt())
}

/// Mitsuba's `take_interp` position along an axis of `n` entries: (lower
/// index, weight), clamped so that the index pair stays inside.
fn lerp_position(t: f64, n: usize) -> (usize, f64) {
    let i = (t.floor().max(0.0) as usize).min(n - 2);
    (i, t - i as f64)
}

/// The sky's nine coefficients and mean radiance per channel for turbidity,
/// albedo and sun elevation `eta` (radians): turbidity, then albedo, then the
/// quintic Bézier (Mitsuba's `bilinear_interp` and `bezier_interp`).
fn sky_coefficients(turbidity: f32, albedo: Rgb, eta: f64) -> ([Vec3; SKY_COEFFICIENTS], Rgb) {
    let (t0, wt) = lerp_position(turbidity as f64 - 1.0, TURBIDITY_LEVELS);
    let x = (2.0 * eta / std::f64::consts::PI)
        .cbrt()
        .min(1.0 - f32::EPSILON as f64 / 2.0);
    const BINOMIAL: [f64; CONTROL_POINTS] = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];
    let bernstein: [f64; CONTROL_POINTS] =
        std::array::from_fn(|k| BINOMIAL[k] * x.powi(k as i32) * (1.0 - x).powi(5 - k as i32));
    // Value of entry (turbidity t, albedo a, control point k, rest r) of a
    // table with `inner` values per control point.
    let interpolate = |bytes: &[u8], inner: usize, c: usize, r: usize| -> f32 {
        let at = |t: usize, a: usize, k: usize| {
            table(bytes, ((t * 2 + a) * CONTROL_POINTS + k) * inner + r)
        };
        let albedo = albedo[c] as f64;
        (0..CONTROL_POINTS)
            .map(|k| {
                let by_albedo = |a| at(t0, a, k) * (1.0 - wt) + at(t0 + 1, a, k) * wt;
                bernstein[k] * (by_albedo(0) * (1.0 - albedo) + by_albedo(1) * albedo)
            })
            .sum::<f64>() as f32
    };
    let coefficients = std::array::from_fn(|i| {
        Vec3::from_array(std::array::from_fn(|c| {
            interpolate(
                SKY_PARAMS_TABLE,
                CHANNELS * SKY_COEFFICIENTS,
                c,
                c * SKY_COEFFICIENTS + i,
            )
        }))
    });
    let radiance = Vec3::from_array(std::array::from_fn(|c| {
        interpolate(SKY_RADIANCE_TABLE, CHANNELS, c, c)
    }));
    (coefficients, radiance)
}

/// The sun's RGB irradiance table bilinear in turbidity and elevation `eta`
/// (Mitsuba's `update_irradiance_data`: rows at 2° + 3°·k, clamped).
fn sun_irradiance(turbidity: f32, eta: f64) -> Rgb {
    let (t0, wt) = lerp_position(turbidity as f64 - 1.0, TURBIDITY_LEVELS);
    let row = ((eta.to_degrees() - 2.0) / 3.0).clamp(0.0, (SUN_ELEVATIONS - 1) as f64);
    let (e0, we) = lerp_position(row, SUN_ELEVATIONS);
    Vec3::from_array(std::array::from_fn(|c| {
        let at = |t: usize, e: usize| table(SUN_IRRADIANCE_TABLE, (t * SUN_ELEVATIONS + e) * 3 + c);
        let by_elevation = |e| at(t0, e) * (1.0 - wt) + at(t0 + 1, e) * wt;
        (by_elevation(e0) * (1.0 - we) + by_elevation(e0 + 1) * we) as f32
    }))
}

/// Angle between unit vectors, accurate for small and large angles (Dr.Jit's
/// `unit_angle`, which Mitsuba's `eval` uses for γ).
#[inline]
fn unit_angle(a: Vec3, b: Vec3) -> f32 {
    let dot = a.dot(b);
    let half_chord = 0.5 * (b - a * 1.0f32.copysign(dot)).length();
    let angle = 2.0 * half_chord.min(1.0).asin();
    if dot >= 0.0 {
        angle
    } else {
        PI - angle
    }
}

/// Solid angle of the part of the cone (axis `s`, 1 − cos α = `omc`) above
/// the horizon: rings in 1 − cos θ' by the midpoint rule, each with the
/// fraction of its azimuths where y ≥ 0 in closed form.
fn visible_cone_solid_angle(s: Vec3, omc: f32) -> f32 {
    let full = 2.0 * std::f64::consts::PI * omc as f64;
    let (sy, omc) = (s.y as f64, omc as f64);
    let sin_alpha = (omc * (2.0 - omc)).sqrt();
    let cos_alpha = 1.0 - omc;
    // Elevation ≥ α (y ≥ sin α for α < 90°): the whole cone is up.
    if cos_alpha > 0.0 && sy >= sin_alpha {
        return full as f32;
    }
    const RINGS: usize = 4096;
    let horizontal = (1.0 - sy * sy).max(0.0).sqrt();
    let visible: f64 = (0..RINGS)
        .map(|i| {
            let u = omc * (i as f64 + 0.5) / RINGS as f64;
            // Ring at 1 − cos θ' = u: y = cos θ'·s_y + sin θ'·|s_xz|·cos ψ.
            let (c, r) = ((1.0 - u) * sy, (u * (2.0 - u)).sqrt() * horizontal);
            if r <= c.abs() {
                if c >= 0.0 {
                    1.0
                } else {
                    0.0
                }
            } else {
                (-c / r).acos() / std::f64::consts::PI
            }
        })
        .sum();
    (full * visible / RINGS as f64) as f32
}

impl SunSky {
    /// Build the emitter: check the parameters (the error names the parameter
    /// and its allowed range), interpolate the tables, tabulate the sky's
    /// sampling distribution and the mixture weight.
    pub fn new(p: &SunSkyParams) -> Result<SunSky, String> {
        let sun = validate(p)?;
        let params = SunSkyParams {
            sun_direction: sun,
            ..*p
        };
        // Sun elevation η = π/2 − θ_sun (Mitsuba's `sun_eta`).
        let eta = std::f64::consts::FRAC_PI_2 - (sun.y as f64).clamp(-1.0, 1.0).acos();
        let sun_up = sun.y >= 0.0;

        // The sky's coefficients (stage 1).
        let (coefficients, mean) = sky_coefficients(p.turbidity, p.albedo, eta.max(0.0));
        let sky_factor = mean * (p.sky_scale * CIE_Y_NORMALIZATION);

        // The sun's disk (stage 2): 1 − cos α in f32 as Mitsuba.
        let half_aperture = (0.5 * p.sun_aperture_degrees).to_radians();
        let cos_half_aperture = ((half_aperture as f64).cos()) as f32;
        let one_minus_cos = 1.0 - cos_half_aperture;
        let sin2_half_aperture = (one_minus_cos as f64 * (2.0 - one_minus_cos as f64)) as f32;
        let solid_angle = 2.0 * PI * one_minus_cos;
        let sun_black = !sun_up || p.sun_scale == 0.0;
        let sun_radiance = if sun_black {
            Rgb::ZERO
        } else {
            sun_irradiance(p.turbidity, eta)
                * (p.sun_scale * SPEC_TO_RGB_SUN_CONV * CIE_Y_NORMALIZATION / solid_angle)
        };

        let mut sky = SunSky {
            params,
            sun,
            sun_up,
            coefficients,
            sky_factor,
            sun_radiance,
            cos_half_aperture,
            one_minus_cos_half_aperture: one_minus_cos,
            sin2_half_aperture,
            sun_frame: Frame::from_normal(sun),
            sky_distribution: None,
            sun_weight: 0.0,
            sun_black,
            mean_radiance: Rgb::ZERO,
        };

        // The sky's sampling table and power (stage 3), then the mixture.
        let sky_black = !sun_up || p.sky_scale == 0.0;
        let mut sky_power = Rgb::ZERO;
        if !sky_black {
            let (distribution, power) = sky.tabulate_sky();
            sky.sky_distribution = Some(distribution);
            sky_power = power;
        }
        let sun_power = if sun_black {
            Rgb::ZERO
        } else {
            sun_radiance * visible_cone_solid_angle(sun, one_minus_cos)
        };
        let (sun_y, sky_y) = (luminance(sun_power).max(0.0), luminance(sky_power).max(0.0));
        sky.sun_weight = if sun_y + sky_y > 0.0 {
            sun_y / (sun_y + sky_y)
        } else {
            0.0
        };
        sky.mean_radiance = (sky_power + sun_power) / (4.0 * PI);
        Ok(sky)
    }

    /// The sampling distribution of the sky and ∫ L_sky dω, from L_sky at the
    /// centres of the equirectangular cells (the midpoint rule per cell).
    fn tabulate_sky(&self) -> (Distribution2D, Rgb) {
        let (w, h) = (SKY_TABLE_WIDTH, SKY_TABLE_HEIGHT);
        let mut luminances = vec![0.0f32; w * h / 2];
        let mut power = Rgb::ZERO;
        let mut luminance_sum = 0.0f64;
        let mut solid_angle_sum = 0.0f64;
        for y in 0..h / 2 {
            let (v0, v1) = (y as f32 / h as f32, (y + 1) as f32 / h as f32);
            let cell_solid_angle = (2.0 * PI / w as f32) * ((v0 * PI).cos() - (v1 * PI).cos());
            for x in 0..w {
                let centre = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                let (d, _) = uv_to_direction(centre);
                let l = self.sky_radiance(d);
                power += l * cell_solid_angle;
                let y_l = luminance(l).max(0.0);
                luminances[y * w + x] = y_l;
                luminance_sum += (y_l * cell_solid_angle) as f64;
                solid_angle_sum += cell_solid_angle as f64;
            }
        }
        let floor = SKY_PDF_FLOOR * (luminance_sum / solid_angle_sum) as f32;
        let mut weights = vec![0.0f32; w * h];
        for y in 0..h / 2 {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                weights[y * w + x] = luminances[y * w + x].max(floor) * sin_theta;
            }
        }
        (Distribution2D::new(&weights, w, h), power)
    }

    /// The parameters, `sun_direction` normalised.
    pub fn params(&self) -> &SunSkyParams {
        &self.params
    }

    /// Unit world direction toward the sun.
    pub fn sun_direction(&self) -> Vec3 {
        self.sun
    }

    /// cos α, α half the sun's aperture (f32, as Mitsuba's `hit_sun`).
    pub fn cos_sun_half_aperture(&self) -> f32 {
        self.cos_half_aperture
    }

    /// Probability of the sun in [`SunSky::sample`]'s mixture.
    pub fn sun_weight(&self) -> f32 {
        self.sun_weight
    }

    /// Mean of [`SunSky::eval`] over the sphere, (1/4π) ∫ eval dω: the sky by
    /// the midpoint rule on the sampling table's cells, the sun as L_sun × the
    /// solid angle of its cone above the horizon.
    pub fn mean_radiance(&self) -> Rgb {
        self.mean_radiance
    }

    /// Sky radiance toward unit direction `d` (Mitsuba's `eval_sky` × sky_scale
    /// × `MI_CIE_Y_NORMALIZATION`); 0 below the horizon or with the sun below it.
    #[inline]
    pub fn sky_radiance(&self, d: Vec3) -> Rgb {
        debug_assert!((d.length_squared() - 1.0).abs() < 1e-3, "unit direction");
        let cos_theta = d.y;
        if cos_theta < 0.0 || cos_theta.is_nan() || !self.sun_up {
            return Rgb::ZERO;
        }
        let [a, b, c, dd, e, f, g, i, h] = self.coefficients;
        let gamma = unit_angle(self.sun, d);
        let cos_gamma = gamma.cos();
        let cos_gamma2 = cos_gamma * cos_gamma;
        let c1 = Vec3::ONE + a * (b / (cos_theta + 0.01)).exp();
        let base = Vec3::ONE + h * h - 2.0 * cos_gamma * h;
        let chi = (1.0 + cos_gamma2) / (base * base.sqrt());
        let c2 = c + dd * (e * gamma).exp() + f * cos_gamma2 + g * chi + i * cos_theta.sqrt();
        c1 * c2 * self.sky_factor
    }

    /// Radiance of the sun's disk (constant over it; Mitsuba's non-complex
    /// sun, with sun_scale); 0 when the sun is below the horizon.
    pub fn sun_radiance(&self) -> Rgb {
        self.sun_radiance
    }

    /// Unit direction `d` is within the sun's cone (module doc: Mitsuba's
    /// `hit_sun` cone, tested by |d × s|² for small apertures).
    #[inline]
    fn in_sun_cone(&self, d: Vec3) -> bool {
        let c = d.dot(self.sun);
        if self.cos_half_aperture > CROSS_TEST_MIN_COS {
            c > 0.0 && d.cross(self.sun).length_squared() <= self.sin2_half_aperture
        } else {
            c >= self.cos_half_aperture
        }
    }

    /// Radiance arriving along −`d` (unit): sky, plus the sun inside its disk,
    /// above the horizon (Mitsuba's `eval`).
    #[inline]
    pub fn eval(&self, d: Vec3) -> Rgb {
        let sky = self.sky_radiance(d);
        if d.y >= 0.0 && !self.sun_black && self.in_sun_cone(d) {
            sky + self.sun_radiance
        } else {
            sky
        }
    }

    /// Sample a direction from the mixture of sun and sky: (direction,
    /// [`SunSky::eval`] there, [`SunSky::pdf`] there per steradian), or None
    /// when the emitter is black or the draw fell below the horizon.
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
        let w = self.sun_weight;
        let d = if u.x < w {
            let ux = (u.x / w).min(1.0 - f32::EPSILON / 2.0);
            self.sample_sun_direction(Vec2::new(ux, u.y))?
        } else {
            let ux = ((u.x - w) / (1.0 - w)).min(1.0 - f32::EPSILON / 2.0);
            self.sample_sky_direction(Vec2::new(ux, u.y))?
        };
        let pdf = self.pdf(d);
        (pdf > 0.0).then(|| (d, self.eval(d), pdf))
    }

    /// Solid-angle pdf of [`SunSky::sample`] for unit `d`.
    #[inline]
    pub fn pdf(&self, d: Vec3) -> f32 {
        let w = self.sun_weight;
        let sun = if w > 0.0 { w * self.pdf_sun(d) } else { 0.0 };
        let sky = if w < 1.0 {
            (1.0 - w) * self.pdf_sky(d)
        } else {
            0.0
        };
        sun + sky
    }

    /// A direction from the sky's table, above the horizon.
    #[inline]
    fn sample_sky_direction(&self, u: Vec2) -> Option<Vec3> {
        let (uv, _) = self.sky_distribution.as_ref()?.sample(u);
        let (d, _) = uv_to_direction(uv);
        (d.y > 0.0).then_some(d)
    }

    /// Sample the sky alone: (direction, [`SunSky::sky_radiance`], [`SunSky::pdf_sky`]);
    /// None when the sky is black.
    #[inline]
    pub fn sample_sky(&self, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
        let d = self.sample_sky_direction(u)?;
        let pdf = self.pdf_sky(d);
        (pdf > 0.0).then(|| (d, self.sky_radiance(d), pdf))
    }

    /// Solid-angle pdf of [`SunSky::sample_sky`]: the table's cell density
    /// over the Jacobian 2π² sin θ of (u, v) → direction; 0 below the horizon.
    #[inline]
    pub fn pdf_sky(&self, d: Vec3) -> f32 {
        let Some(distribution) = &self.sky_distribution else {
            return 0.0;
        };
        if d.y < 0.0 || d.y.is_nan() {
            return 0.0;
        }
        let mut uv = direction_to_uv(d);
        // On the horizon itself (and where acos rounds up to π/2) the table's
        // last upper row applies, since the sky is positive there.
        uv.y = uv.y.min(0.5 - f32::EPSILON / 4.0);
        let sin_theta = (d.x * d.x + d.z * d.z).sqrt().max(1e-6);
        distribution.pdf(uv) / (2.0 * PI * PI * sin_theta)
    }

    /// A direction uniform in the sun's cone (1 − cos θ' sampled directly, so
    /// the tiny cone keeps f32 resolution), above the horizon.
    #[inline]
    fn sample_sun_direction(&self, u: Vec2) -> Option<Vec3> {
        if self.sun_black {
            return None;
        }
        let omc = u.x * self.one_minus_cos_half_aperture;
        let sin_theta = (omc * (2.0 - omc)).max(0.0).sqrt();
        let (sp, cp) = (2.0 * PI * u.y).sin_cos();
        let local = Vec3::new(sin_theta * cp, sin_theta * sp, 1.0 - omc);
        let d = self.sun_frame.from_local(local);
        (d.y >= 0.0).then_some(d)
    }

    /// Sample the sun alone: (direction, [`SunSky::sun_radiance`], [`SunSky::pdf_sun`]);
    /// None when the sun is black or the draw fell below the horizon.
    #[inline]
    pub fn sample_sun(&self, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
        let d = self.sample_sun_direction(u)?;
        let pdf = self.pdf_sun(d);
        (pdf > 0.0).then_some((d, self.sun_radiance, pdf))
    }

    /// Solid-angle pdf of [`SunSky::sample_sun`]: 1 / (2π(1 − cos α)) inside the
    /// cone above the horizon, else 0.
    #[inline]
    pub fn pdf_sun(&self, d: Vec3) -> f32 {
        if self.sun_black || d.y < 0.0 || d.y.is_nan() || !self.in_sun_cone(d) {
            return 0.0;
        }
        1.0 / (2.0 * PI * self.one_minus_cos_half_aperture)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Elevation and azimuth follow the documented frame: azimuth 0 is −Z,
    /// 90° is +X, elevation 90° is +Y; and it matches `direction_to_uv`'s u.
    #[test]
    fn elevation_azimuth_frame() {
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
        assert!(close(
            SunSkyParams::from_elevation_azimuth(0.0, 0.0),
            -Vec3::Z
        ));
        assert!(close(
            SunSkyParams::from_elevation_azimuth(0.0, 90.0),
            Vec3::X
        ));
        assert!(close(
            SunSkyParams::from_elevation_azimuth(90.0, 37.0),
            Vec3::Y
        ));
        let d = SunSkyParams::from_elevation_azimuth(20.0, 45.0);
        assert!((direction_to_uv(d).x - (0.5 + 45.0 / 360.0)).abs() < 1e-6);
        let p = SunSkyParams::default();
        assert!(close(
            p.sun_direction,
            Vec3::new(0.0, 0.5f32.sqrt(), -(0.5f32.sqrt()))
        ));
    }

    /// Bad parameters are errors that name the parameter.
    #[test]
    fn bad_parameters_are_named() {
        let base = SunSkyParams::default();
        let cases: Vec<(SunSkyParams, &str)> = vec![
            (
                SunSkyParams {
                    turbidity: 0.5,
                    ..base
                },
                "turbidity",
            ),
            (
                SunSkyParams {
                    turbidity: 11.0,
                    ..base
                },
                "turbidity",
            ),
            (
                SunSkyParams {
                    turbidity: f32::NAN,
                    ..base
                },
                "turbidity",
            ),
            (
                SunSkyParams {
                    albedo: Rgb::new(0.3, -0.1, 0.3),
                    ..base
                },
                "albedo.g",
            ),
            (
                SunSkyParams {
                    albedo: Rgb::splat(1.5),
                    ..base
                },
                "albedo.r",
            ),
            (
                SunSkyParams {
                    albedo: Rgb::new(0.3, 0.3, f32::NAN),
                    ..base
                },
                "albedo.b",
            ),
            (
                SunSkyParams {
                    sun_scale: -1.0,
                    ..base
                },
                "sun_scale",
            ),
            (
                SunSkyParams {
                    sky_scale: -0.01,
                    ..base
                },
                "sky_scale",
            ),
            (
                SunSkyParams {
                    sky_scale: f32::NAN,
                    ..base
                },
                "sky_scale",
            ),
            (
                SunSkyParams {
                    sun_aperture_degrees: 0.0,
                    ..base
                },
                "sun_aperture_degrees",
            ),
            (
                SunSkyParams {
                    sun_aperture_degrees: 180.0,
                    ..base
                },
                "sun_aperture_degrees",
            ),
            (
                SunSkyParams {
                    sun_aperture_degrees: f32::NAN,
                    ..base
                },
                "sun_aperture_degrees",
            ),
            (
                SunSkyParams {
                    sun_direction: Vec3::ZERO,
                    ..base
                },
                "sun_direction",
            ),
            (
                SunSkyParams {
                    sun_direction: Vec3::new(f32::NAN, 1.0, 0.0),
                    ..base
                },
                "sun_direction",
            ),
        ];
        for (p, name) in cases {
            match SunSky::new(&p) {
                Ok(_) => panic!("{p:?} accepted"),
                Err(e) => assert!(e.contains(name), "{e:?} does not name {name}"),
            }
        }
        // The ends of the closed ranges are fine.
        for p in [
            SunSkyParams {
                turbidity: 1.0,
                albedo: Rgb::ZERO,
                sun_scale: 0.0,
                ..base
            },
            SunSkyParams {
                turbidity: 10.0,
                albedo: Rgb::ONE,
                sky_scale: 0.0,
                ..base
            },
        ] {
            assert!(SunSky::new(&p).is_ok(), "{p:?}");
        }
        let s = SunSky::new(&SunSkyParams {
            sun_direction: Vec3::new(0.0, 3.0, -4.0),
            ..base
        })
        .unwrap();
        assert!((s.sun_direction() - Vec3::new(0.0, 0.6, -0.8)).length() < 1e-6);
        assert_eq!(s.params().sun_direction, s.sun_direction());
    }

    /// A sun below the horizon makes the whole emitter black, as Mitsuba.
    #[test]
    fn sun_below_horizon_is_black() {
        let p = SunSkyParams {
            sun_direction: SunSkyParams::from_elevation_azimuth(-3.0, 10.0),
            ..SunSkyParams::default()
        };
        let s = SunSky::new(&p).unwrap();
        assert_eq!(s.eval(Vec3::Y), Rgb::ZERO);
        assert_eq!(s.eval(s.sun_direction()), Rgb::ZERO);
        assert_eq!(s.mean_radiance(), Rgb::ZERO);
        assert!(s.sample(Vec2::new(0.3, 0.7)).is_none());
        assert_eq!(s.pdf(Vec3::Y), 0.0);
    }

    /// The sun's constant radiance times the cone's solid angle is the
    /// tabulated irradiance × K × N, whatever the aperture (Mitsuba's
    /// `get_area_ratio` keeps the irradiance).
    #[test]
    fn sun_irradiance_is_independent_of_aperture() {
        let irradiance = |aperture: f32| {
            let s = SunSky::new(&SunSkyParams {
                sun_aperture_degrees: aperture,
                ..SunSkyParams::default()
            })
            .unwrap();
            s.sun_radiance() * (2.0 * PI * (1.0 - s.cos_sun_half_aperture()))
        };
        let reference = irradiance(0.5358);
        for aperture in [0.1, 2.0, 30.0] {
            let e = irradiance(aperture);
            // The same f32 value of 1 − cos α divides and multiplies: only f32
            // rounding of the products (~1e-7) remains.
            assert!(
                (e - reference).abs().max_element() < 1e-5 * reference.max_element(),
                "{e} vs {reference}"
            );
        }
    }
}
