//! The Hosek–Wilkie sun and sky (`radcache::scene::lights::sunsky`):
//!
//! 1. `eval` against Mitsuba 3.9.1's own `sunsky` eval (scalar_rgb), read from
//!    `tests/data/sunsky_mitsuba.csv` (made by `tests/data/make_sunsky_mitsuba.py`):
//!    eight parameter sets × 27–30 directions, below-horizon values 0 in both.
//! 2. Sampling: chi-square goodness of fit of `sample_sky` against `pdf_sky`
//!    through the shared harness (`tests/support/chi2.rs`, Šidák-corrected);
//!    `sample`/`sample_sky`/`sample_sun` return `pdf(direction)` and
//!    `eval(direction)`; pdf > 0 wherever eval > 0; the estimators Σ eval/pdf
//!    of `sample` and `sample_sky` are unbiased against an adaptive quadrature
//!    of the sky plus the sun's L·Ω, within their standard error; the sun's
//!    disk measured by quadrature has radiance × solid angle L·2π(1 − cos α).
//! 3. `mean_radiance` against the same quadrature over the sphere.
//!
//! Radcache is +Y up; the harness bins the +z hemisphere, so directions are
//! rotated (x, y, z) → (x, −z, y) into its frame. Fixed seeds throughout.

mod support;

use std::f64::consts::PI;

use glam::{DVec3, Vec2, Vec3};
use radcache::color::{luminance, Rgb};
use radcache::scene::lights::sunsky::{SunSky, SunSkyParams, SKY_TABLE_HEIGHT, SKY_TABLE_WIDTH};
use support::chi2::{sidak, Chi2Test, HemisphereGrid};
use support::Pcg32;

/// Radcache world (+Y up) → the harness frame (+z up); a rotation.
fn to_harness(d: Vec3) -> Vec3 {
    Vec3::new(d.x, -d.z, d.y)
}

/// Inverse of [`to_harness`].
fn from_harness(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.z, -w.y)
}

/// One row of the Mitsuba CSV.
struct Row {
    case: String,
    label: String,
    params: SunSkyParams,
    direction: Vec3,
    radiance: Rgb,
}

fn read_mitsuba_csv() -> Vec<Row> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sunsky_mitsuba.csv");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 18, "{line}");
        let n = |i: usize| -> f32 { f[i].parse().unwrap_or_else(|e| panic!("{line}: {e}")) };
        rows.push(Row {
            case: f[0].to_string(),
            label: f[11].to_string(),
            params: SunSkyParams {
                sun_direction: Vec3::new(n(5), n(6), n(7)),
                turbidity: n(1),
                albedo: Rgb::new(n(2), n(3), n(4)),
                sun_scale: n(8),
                sky_scale: n(9),
                sun_aperture_degrees: n(10),
            },
            direction: Vec3::new(n(12), n(13), n(14)),
            radiance: Rgb::new(n(15), n(16), n(17)),
        });
    }
    rows
}

/// Relative tolerance against Mitsuba. Both evaluate F(θ, γ) in f32 from the
/// same f32 tables; radcache interpolates the tables in f64 and orders the
/// products differently, so single values differ by f32 rounding amplified by
/// the formula's cancellations (1 + A·e^…, with A ≈ −1, loses up to ~10×;
/// 1 + H² − 2H cos γ near the sun ~100×): ≲ 1e-5 expected, 3.2e-6 measured
/// at most, 1e-3 allowed.
const MITSUBA_RELATIVE_TOLERANCE: f32 = 1e-3;
/// Absolute floor for near-zero channels (the sun's blue at 1° elevation
/// crosses 0 in Rec. 709): 1e-6 of the largest channel of the row's case.
const MITSUBA_ABSOLUTE_FLOOR: f32 = 1e-6;

/// Check 1: radcache's eval equals Mitsuba's, per channel; 0 below the horizon in both.
#[test]
fn eval_matches_mitsuba() {
    let rows = read_mitsuba_csv();
    assert!(rows.len() >= 8 * 20, "{} rows", rows.len());
    let mut cases: Vec<String> = rows.iter().map(|r| r.case.clone()).collect();
    cases.dedup();
    assert!(cases.len() >= 4, "{cases:?}");
    let mut worst = (0.0f32, String::new());
    let mut checked_sun = 0;
    for case in &cases {
        let case_rows: Vec<&Row> = rows.iter().filter(|r| &r.case == case).collect();
        let sky = SunSky::new(&case_rows[0].params).unwrap();
        let scale = case_rows
            .iter()
            .map(|r| r.radiance.abs().max_element())
            .fold(0.0f32, f32::max);
        for r in case_rows {
            let d = r.direction.normalize();
            let ours = sky.eval(d);
            if d.y < 0.0 {
                assert_eq!(r.radiance, Rgb::ZERO, "{case} {}: Mitsuba", r.label);
                assert_eq!(ours, Rgb::ZERO, "{case} {}: radcache", r.label);
                continue;
            }
            if r.label.starts_with("sun_") && scale > 0.0 {
                checked_sun += 1;
                // Inside the disk: the sun is added.
                assert_eq!(
                    ours,
                    sky.sky_radiance(d) + sky.sun_radiance(),
                    "{case} {}",
                    r.label
                );
            }
            for c in 0..3 {
                let (a, b) = (ours[c], r.radiance[c]);
                let error = (a - b).abs();
                let allowed = MITSUBA_RELATIVE_TOLERANCE * b.abs() + MITSUBA_ABSOLUTE_FLOOR * scale;
                assert!(
                    error <= allowed,
                    "{case} {} channel {c}: radcache {a}, Mitsuba {b} (d = {d})",
                    r.label
                );
                if b.abs() > MITSUBA_ABSOLUTE_FLOOR * scale {
                    let relative = error / b.abs();
                    if relative > worst.0 {
                        worst = (relative, format!("{case} {} channel {c}", r.label));
                    }
                }
            }
        }
    }
    assert!(checked_sun >= 14, "{checked_sun} sun-disk rows");
    eprintln!(
        "sunsky vs Mitsuba: max relative error {:.2e} at {}",
        worst.0, worst.1
    );
}

/// Parameter sets for the sampling tests: low sun with coloured ground, the
/// defaults, a hazy high sun with scales, a wide sun partly below the horizon.
fn sampling_cases() -> Vec<(&'static str, SunSkyParams)> {
    let base = SunSkyParams::default();
    vec![
        (
            "t2 e5",
            SunSkyParams {
                sun_direction: SunSkyParams::from_elevation_azimuth(5.0, 30.0),
                turbidity: 2.0,
                albedo: Rgb::new(0.1, 0.5, 0.9),
                ..base
            },
        ),
        ("defaults e45", base),
        (
            "t9 e80 scaled",
            SunSkyParams {
                sun_direction: SunSkyParams::from_elevation_azimuth(80.0, -60.0),
                turbidity: 9.0,
                sun_scale: 0.5,
                sky_scale: 2.0,
                ..base
            },
        ),
        (
            "t4 e2 aperture 10",
            SunSkyParams {
                sun_direction: SunSkyParams::from_elevation_azimuth(2.0, 200.0),
                turbidity: 4.0,
                sun_aperture_degrees: 10.0,
                ..base
            },
        ),
    ]
}

/// Harness grid aligned with the sky's table: each bin is 4 × 8 table cells
/// (the table's φ boundaries map to multiples of 2π/512 in the harness
/// frame), so the adaptive quadrature of the piecewise-constant pdf converges
/// after 3 subdivisions.
const CHI2_GRID: HemisphereGrid = HemisphereGrid {
    theta_bins: SKY_TABLE_HEIGHT / 2 / 4,
    phi_bins: SKY_TABLE_WIDTH / 8,
};

/// Check 2a: sample_sky's draws fit pdf_sky (chi-square, family-wise α = 1 %), and
/// pdf_sky integrates to 1 over the upper hemisphere.
#[test]
fn sky_sampling_chi_square() {
    let cases = sampling_cases();
    let significance = sidak(0.01, cases.len());
    for (k, (name, p)) in cases.iter().enumerate() {
        let sky = SunSky::new(p).unwrap();
        let test = Chi2Test {
            grid: CHI2_GRID,
            samples: 1_000_000,
            seed: 17 + k as u64,
        };
        let outcome = test.run(
            |rng| {
                sky.sample_sky(rng.next_vec2())
                    .map(|(d, _, _)| to_harness(d))
            },
            |w| sky.pdf_sky(from_harness(w)) as f64,
        );
        assert!(
            outcome.accepts(significance),
            "{name}: {}",
            outcome.summary()
        );
        // f32 pdf values summed over 2048 bins: ~1e-6.
        assert!(
            (outcome.pdf_integral - 1.0).abs() < 1e-4,
            "{name}: ∫ pdf_sky = {}",
            outcome.pdf_integral
        );
    }
}

/// Check 2b: every sampler returns eval/radiance and pdf of its direction, and the
/// pdf is positive wherever eval is.
#[test]
fn samples_carry_their_pdf_and_radiance() {
    for (name, p) in sampling_cases() {
        let sky = SunSky::new(&p).unwrap();
        let mut rng = Pcg32::new(5, 9);
        for _ in 0..20_000 {
            let u = rng.next_vec2();
            let relative = |a: f32, b: f32| (a - b).abs() <= 1e-4 * b.abs();
            if let Some((d, l, pdf)) = sky.sample(u) {
                assert!(
                    relative(pdf, sky.pdf(d)),
                    "{name}: sample pdf {pdf} vs {}",
                    sky.pdf(d)
                );
                assert_eq!(l, sky.eval(d), "{name}");
                assert!(d.y >= 0.0);
            }
            if let Some((d, l, pdf)) = sky.sample_sky(u) {
                assert!(relative(pdf, sky.pdf_sky(d)), "{name}: sample_sky pdf");
                assert_eq!(l, sky.sky_radiance(d), "{name}");
            }
            if let Some((d, l, pdf)) = sky.sample_sun(u) {
                assert!(relative(pdf, sky.pdf_sun(d)), "{name}: sample_sun pdf");
                assert_eq!(l, sky.sun_radiance(), "{name}");
                assert!(sky.eval(d).max_element() >= sky.sun_radiance().max_element());
            }
        }
        // pdf > 0 wherever eval > 0: a fine grid of the upper hemisphere (the
        // horizon and the zenith included) and rings around the sun.
        let mut directions = Vec::new();
        for i in 0..=200 {
            for j in 0..400 {
                let theta = 0.5 * PI * i as f64 / 200.0;
                let phi = 2.0 * PI * j as f64 / 400.0;
                directions.push(from_harness(support::chi2::direction(theta, phi)));
            }
        }
        let s = sky.sun_direction();
        let frame = radcache::math::Frame::from_normal(s);
        let alpha = (sky.cos_sun_half_aperture() as f64).acos();
        for i in 0..50 {
            for j in 0..16 {
                let t = alpha * 1.2 * i as f64 / 50.0;
                let phi = 2.0 * PI * j as f64 / 16.0;
                let local = Vec3::new(
                    (t.sin() * phi.cos()) as f32,
                    (t.sin() * phi.sin()) as f32,
                    t.cos() as f32,
                );
                directions.push(frame.from_local(local).normalize());
            }
        }
        for d in directions {
            let l = sky.eval(d);
            if l.max_element() > 0.0 {
                assert!(sky.pdf(d) > 0.0, "{name}: pdf 0 where eval = {l} at {d}");
            }
            if sky.sky_radiance(d).max_element() > 0.0 {
                assert!(sky.pdf_sky(d) > 0.0, "{name}: pdf_sky 0 at {d}");
            }
        }
    }
}

/// ∫ sky_radiance dω over the upper hemisphere (per channel) by the harness's
/// adaptive Gauss–Legendre rule on a 16 × 32 grid, to ~1e-7 relative.
fn sky_integral(sky: &SunSky) -> DVec3 {
    let grid = HemisphereGrid {
        theta_bins: 16,
        phi_bins: 32,
    };
    let mut total = DVec3::ZERO;
    for c in 0..3 {
        total[c] = grid.integrate_total(|w| sky.sky_radiance(from_harness(w))[c] as f64, 1e-10);
    }
    total
}

/// ∫_cone (eval − sky_radiance) dω: the sun's disk measured by quadrature in
/// its own frame, rings of θ' ∈ [0, 1.25 α] (midpoint rule, 4000 rings × 256
/// azimuths, directions built in f64).
fn sun_integral(sky: &SunSky) -> DVec3 {
    let s = sky.sun_direction().as_dvec3();
    let (t, b) = s.any_orthonormal_pair();
    let alpha = (sky.cos_sun_half_aperture() as f64).acos();
    let (rings, azimuths) = (4000, 256);
    let dt = 1.25 * alpha / rings as f64;
    let mut total = DVec3::ZERO;
    for i in 0..rings {
        let theta = (i as f64 + 0.5) * dt;
        let ring_solid_angle = 2.0 * PI * ((theta - 0.5 * dt).cos() - (theta + 0.5 * dt).cos());
        let mut ring = DVec3::ZERO;
        for j in 0..azimuths {
            let phi = 2.0 * PI * (j as f64 + 0.5) / azimuths as f64;
            let d = s * theta.cos() + (t * phi.cos() + b * phi.sin()) * theta.sin();
            let d = d.as_vec3();
            ring += (sky.eval(d) - sky.sky_radiance(d)).as_dvec3();
        }
        total += ring * (ring_solid_angle / azimuths as f64);
    }
    total
}

/// Mean of eval/pdf over `n`² stratified (jittered) samples of `sampler`, and
/// its standard error by the i.i.d. formula (conservative for stratified
/// samples), in luminance.
fn estimate(sampler: impl Fn(Vec2) -> Option<(Vec3, Rgb, f32)>, n: usize, seed: u64) -> (f64, f64) {
    let mut rng = Pcg32::new(seed, 3);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for i in 0..n {
        for j in 0..n {
            let jitter = rng.next_vec2();
            let u = Vec2::new(
                (i as f32 + jitter.x) / n as f32,
                (j as f32 + jitter.y) / n as f32,
            );
            let value = match sampler(u) {
                Some((_, l, pdf)) => luminance(l) as f64 / pdf as f64,
                None => 0.0,
            };
            sum += value;
            sum2 += value * value;
        }
    }
    let count = (n * n) as f64;
    let mean = sum / count;
    let variance = (sum2 / count - mean * mean).max(0.0);
    (mean, (variance / count).sqrt())
}

/// Check 2c: the sun's disk has radiance × solid angle L·2π(1 − cos α) (when wholly
/// above the horizon), and the estimators of `sample_sun`, `sample_sky` and
/// `sample` are unbiased.
#[test]
fn sampling_is_unbiased() {
    for (name, p) in sampling_cases() {
        let sky = SunSky::new(&p).unwrap();
        let sky_reference = luminance(sky_integral(&sky).as_vec3()) as f64;
        let sun_measured = luminance(sun_integral(&sky).as_vec3()) as f64;
        let omega = 2.0 * PI * (1.0 - sky.cos_sun_half_aperture() as f64);
        let sun_closed_form = luminance(sky.sun_radiance()) as f64 * omega;
        let elevation = sky.sun_direction().y.asin() as f64;
        if elevation > omega.sqrt() {
            // Ring width 1.25α/4000 on the disk's edge: ≤ 2·1.25/4000 = 6e-4.
            assert!(
                (sun_measured - sun_closed_form).abs() <= 1e-3 * sun_closed_form,
                "{name}: sun disk ∫ = {sun_measured}, L·Ω = {sun_closed_form}"
            );
        } else {
            assert!(sun_measured < sun_closed_form, "{name}: partly hidden sun");
        }
        let (sun_estimate, _) = estimate(|u| sky.sample_sun(u), 64, 1);
        assert!(
            (sun_estimate - sun_measured).abs() <= 2e-3 * sun_measured,
            "{name}: sample_sun {sun_estimate} vs quadrature {sun_measured}"
        );
        for (what, reference, (mean, error)) in [
            (
                "sample_sky",
                sky_reference,
                estimate(|u| sky.sample_sky(u), 512, 2),
            ),
            (
                "sample",
                sky_reference + sun_measured,
                estimate(|u| sky.sample(u), 512, 3),
            ),
        ] {
            eprintln!("{name}: {what} {mean} ± {error} vs {reference}");
            // 4 standard errors, plus 1e-5 of the quadratures' own error.
            let allowed = 4.0 * error + 1e-5 * reference;
            assert!(
                (mean - reference).abs() <= allowed,
                "{name}: {what} estimates {mean} ± {error}, quadrature {reference}"
            );
        }
    }
}

/// Check 3: mean_radiance = (1/4π) ∫ eval dω. Its sky part is the midpoint
/// rule on the 512 × 256 table, whose error on the circumsolar peak and the
/// horizon's steep rows is measured ≤ 2.5e-4; 1e-3 allowed.
#[test]
fn mean_radiance_is_the_mean_of_eval() {
    for (name, p) in sampling_cases() {
        let sky = SunSky::new(&p).unwrap();
        let reference = (sky_integral(&sky) + sun_integral(&sky)) / (4.0 * PI);
        let mean = sky.mean_radiance().as_dvec3();
        eprintln!(
            "{name}: mean_radiance relative error {:.2e}, sun weight {}",
            ((mean - reference) / reference).abs().max_element(),
            sky.sun_weight()
        );
        for c in 0..3 {
            assert!(
                (mean[c] - reference[c]).abs() <= 1e-3 * reference[c].abs(),
                "{name} channel {c}: mean_radiance {} vs quadrature {}",
                mean[c],
                reference[c]
            );
        }
        // The mixture's weight is the sun's share of the luminance power.
        let sun = luminance(sun_integral(&sky).as_vec3()) as f64;
        let total = 4.0 * PI * luminance(reference.as_vec3()) as f64;
        assert!(
            (sky.sun_weight() as f64 - sun / total).abs() < 2e-3,
            "{name}: sun weight {} vs {}",
            sky.sun_weight(),
            sun / total
        );
    }
}
