//! Measured and fitted BRDFs (`radcache::brdf::measured`): the RGL `.bsdf`
//! reader against the four real files of the data folder, the SGD/ABC fit
//! tables, and the MERL reader on a file synthesised from a fit.
//!
//! Data: the third-party data folder (`tests/support/data.rs`); without it
//! the tests reading it skip with one `SKIPPED` line, the others still run.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use radcache::brdf::measured::fits::{self, Abc, Sgd};
use radcache::brdf::measured::merl::{self, MerlBrdf};
use radcache::brdf::measured::{MeasuredError, RglBrdf};
use radcache::color::{luminance, Rgb};

use support::chi2::{sidak, Chi2Test, HemisphereGrid};
use support::Pcg32;

const RGL_FILES: [&str; 4] = [
    "paper_white_rgb",
    "colodur_napoli_4f_rgb",
    "cc_ibiza_sunset_rgb",
    "satin_rosaline_rgb",
];

/// The data folder for the test `test`, or `None` (it skips) when absent.
fn data_dir(test: &str) -> Option<PathBuf> {
    support::data::data_dir(&format!("brdf_measured::{test}"))
}

fn rgl_path(data: &Path, name: &str) -> PathBuf {
    data.join(format!("brdf/rgl/{name}.bsdf"))
}

fn load_rgl(data: &Path, name: &str) -> RglBrdf {
    let path = rgl_path(data, name);
    RglBrdf::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Direction at polar angle θ (degrees) and azimuth φ (degrees).
fn dir_deg(theta: f64, phi: f64) -> Vec3 {
    let (t, p) = (theta.to_radians(), phi.to_radians());
    Vec3::new(
        (t.sin() * p.cos()) as f32,
        (t.sin() * p.sin()) as f32,
        t.cos() as f32,
    )
}

/// Directional albedo ∫ f(wo, wi) cos θi dωi by the midpoint rule on a
/// 90 × 180 (θ, φ) grid (1° × 2° cells).
fn albedo(eval: impl Fn(Vec3) -> Rgb) -> [f64; 3] {
    let (nt, np) = (90, 180);
    let (dt, dp) = (FRAC_PI_2 / nt as f64, 2.0 * PI / np as f64);
    let mut sum = [0.0f64; 3];
    for i in 0..nt {
        let t = (i as f64 + 0.5) * dt;
        for j in 0..np {
            let p = (j as f64 + 0.5) * dp;
            let wi = Vec3::new(
                (t.sin() * p.cos()) as f32,
                (t.sin() * p.sin()) as f32,
                t.cos() as f32,
            );
            let f = eval(wi);
            for c in 0..3 {
                sum[c] += f[c] as f64 * t.cos() * t.sin() * dt * dp;
            }
        }
    }
    sum
}

/// Directional albedo ∫ f(wo, wi) cos θi dωi integrated over the half vector
/// h (dωi = 4 |wo·h| dωh), with θh = t² π/2 on a 400-point midpoint grid in t
/// (as MERL's θh bins: dense near the normal, where the specular lobes of
/// mirror-like materials concentrate) × 180 in φh.
fn albedo_half(eval: impl Fn(Vec3) -> Rgb, wo: Vec3) -> [f64; 3] {
    let (nt, np) = (400, 180);
    let (dt, dp) = (1.0 / nt as f64, 2.0 * PI / np as f64);
    let o = wo.as_dvec3();
    let mut sum = [0.0f64; 3];
    for i in 0..nt {
        let t = (i as f64 + 0.5) * dt;
        let theta = t * t * FRAC_PI_2;
        for j in 0..np {
            let p = (j as f64 + 0.5) * dp;
            let h = glam::DVec3::new(theta.sin() * p.cos(), theta.sin() * p.sin(), theta.cos());
            let i_dir = 2.0 * o.dot(h) * h - o;
            if i_dir.z <= 0.0 {
                continue;
            }
            let f = eval(i_dir.as_vec3());
            let weight = i_dir.z * 4.0 * o.dot(h) * theta.sin() * t * PI * dt * dp;
            for c in 0..3 {
                sum[c] += f[c] as f64 * weight;
            }
        }
    }
    sum
}

fn lum(c: [f64; 3]) -> f64 {
    luminance(Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32)) as f64
}

// ---------------------------------------------------------------------------
// RGL .bsdf
// ---------------------------------------------------------------------------

/// All four files parse, and f is finite and ≥ 0 over a (θo, θi, φ) sweep.
#[test]
fn rgl_files_parse_with_finite_nonnegative_values() {
    let Some(data) = data_dir("rgl_files_parse_with_finite_nonnegative_values") else {
        return;
    };
    for name in RGL_FILES {
        let brdf = load_rgl(&data, name);
        assert!(!brdf.description().is_empty(), "{name}: empty description");
        for to in (0..90).step_by(7) {
            for ti in (0..90).step_by(7) {
                for phi in (0..360).step_by(30) {
                    let (wo, wi) = (dir_deg(to as f64, 0.0), dir_deg(ti as f64, phi as f64));
                    let f = brdf.eval(wo, wi);
                    assert!(
                        f.is_finite() && f.min_element() >= 0.0,
                        "{name}: f({wo}, {wi}) = {f}"
                    );
                    let pdf = brdf.pdf(wo, wi);
                    assert!(pdf.is_finite() && pdf >= 0.0, "{name}: pdf = {pdf}");
                }
            }
        }
        // Below the surface: zero.
        assert_eq!(
            brdf.eval(dir_deg(30.0, 0.0), Vec3::new(0.0, 0.6, -0.8)),
            Rgb::ZERO
        );
        assert_eq!(brdf.pdf(Vec3::new(0.0, 0.6, -0.8), dir_deg(30.0, 0.0)), 0.0);
    }
}

/// paper_white: directional albedo by quadrature is plausible for white paper
/// and nearly constant over θo (a near-Lambertian material).
#[test]
fn rgl_paper_white_albedo_is_near_lambertian() {
    let Some(data) = data_dir("rgl_paper_white_albedo_is_near_lambertian") else {
        return;
    };
    let brdf = load_rgl(&data, "paper_white_rgb");
    let mut albedos = Vec::new();
    for theta_o in [0.0, 15.0, 30.0, 45.0, 60.0, 70.0] {
        let wo = dir_deg(theta_o, 0.0);
        let a = albedo(|wi| brdf.eval(wo, wi));
        eprintln!(
            "paper_white θo = {theta_o:>4}°: albedo RGB {a:.4?}, luminance {:.4}",
            lum(a)
        );
        albedos.push(lum(a));
    }
    // White 160 gsm paper reflects 60–90 % of the light (the brief's range).
    for &a in &albedos {
        assert!(
            (0.6..=0.9).contains(&a),
            "albedo {a} outside [0.6, 0.9]: {albedos:?}"
        );
    }
    // Near-Lambertian: the albedo varies by less than 15 % up to θo = 70°.
    let (lo, hi) = albedos
        .iter()
        .fold((f64::MAX, 0f64), |(l, h), &a| (l.min(a), h.max(a)));
    assert!(
        hi / lo < 1.15,
        "albedo varies too much over θo: {albedos:?}"
    );
}

/// The glossy vinyls peak near the mirror direction: the largest f·cos over a
/// 1° grid in the plane of incidence lies within 4° of the mirror direction,
/// and the peak is over 5× the value 30° further from the normal.
#[test]
fn rgl_glossy_vinyls_peak_near_mirror() {
    let Some(data) = data_dir("rgl_glossy_vinyls_peak_near_mirror") else {
        return;
    };
    for name in ["cc_ibiza_sunset_rgb", "satin_rosaline_rgb"] {
        let brdf = load_rgl(&data, name);
        for theta_o in [20.0, 40.0] {
            let wo = dir_deg(theta_o, 0.0);
            // Plane of incidence: wi at azimuth 180° (mirror side), θi ∈ [0, 89°].
            let value = |ti: f64| {
                luminance(brdf.eval(wo, dir_deg(ti, 180.0))) as f64 * ti.to_radians().cos()
            };
            let (peak_theta, peak) = (0..90)
                .map(|t| (t as f64, value(t as f64)))
                .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let off = value(theta_o + 30.0);
            eprintln!("{name} θo = {theta_o}°: peak at θi = {peak_theta}°, value {peak:.3}, 30° further {off:.3}");
            assert!(
                (peak_theta - theta_o).abs() <= 4.0,
                "{name}: peak at {peak_theta}° for θo = {theta_o}°"
            );
            assert!(peak > 5.0 * off, "{name}: peak {peak} vs {off} 30° further");
        }
    }
}

/// sample() returns f = eval and pdf = pdf; the pdf integrates to ≤ 1 and near
/// 1; and the sampling estimate of the albedo matches the quadrature.
#[test]
fn rgl_sample_agrees_with_eval_and_pdf() {
    let Some(data) = data_dir("rgl_sample_agrees_with_eval_and_pdf") else {
        return;
    };
    for name in RGL_FILES {
        let brdf = load_rgl(&data, name);
        for theta_o in [10.0, 45.0, 70.0] {
            let wo = dir_deg(theta_o, 30.0);
            let mut rng = Pcg32::new(7, theta_o as u64);
            let n = 200_000;
            let mut estimate = [0.0f64; 3];
            for _ in 0..n {
                let Some(s) = brdf.sample(wo, rng.next_f32(), rng.next_vec2()) else {
                    continue;
                };
                assert!(s.wi.z > 0.0 && (s.wi.length() - 1.0).abs() < 1e-5);
                assert!(s.pdf > 0.0 && s.pdf == brdf.pdf(wo, s.wi));
                assert_eq!(s.f, brdf.eval(wo, s.wi));
                let weight = (s.f * s.wi.z / s.pdf).as_dvec3() / n as f64;
                estimate = (glam::DVec3::from(estimate) + weight).to_array();
            }
            let quadrature = albedo(|wi| brdf.eval(wo, wi));
            const GRID: HemisphereGrid = HemisphereGrid {
                theta_bins: 16,
                phi_bins: 32,
            };
            let pdf_mass = GRID.integrate_total(|wi| brdf.pdf(wo, wi) as f64, 1e-5);
            eprintln!(
                "{name} θo = {theta_o}°: albedo quadrature {:.4}, sampled {:.4}, ∫pdf = {pdf_mass:.4}",
                lum(quadrature),
                lum(estimate)
            );
            // ∫ pdf ≤ 1 (mass reflected below the horizon is lost) up to the
            // midpoint rule's error on a peaked pdf (≲ 2 %).
            assert!(
                pdf_mass < 1.02 && pdf_mass > 0.8,
                "{name}: ∫pdf = {pdf_mass}"
            );
            // 200 000 samples of a well-matched importance sampler: relative
            // standard error well below 1 %; the midpoint rule's error on the
            // peaked lobes is ≲ 3 %: 5 % tolerance.
            let (q, e) = (lum(quadrature), lum(estimate));
            assert!(
                (q - e).abs() < 0.05 * q,
                "{name} θo = {theta_o}: quadrature {q} vs sampled {e}"
            );
        }
    }
}

/// Chi-square goodness of fit of the luminance/VNDF sampler against its pdf.
#[test]
fn rgl_sampling_passes_chi_square() {
    let Some(data) = data_dir("rgl_sampling_passes_chi_square") else {
        return;
    };
    // 16×32 bins keep ≥ 5 expected counts per bin at 2e5 samples except where
    // pooled; one θo per file (alternating 15°, 55°) keeps the test under ~15 s,
    // the pdf quadrature per bin being the cost.
    const GRID: HemisphereGrid = HemisphereGrid {
        theta_bins: 16,
        phi_bins: 32,
    };
    let cases: Vec<(&str, f64)> = RGL_FILES
        .iter()
        .enumerate()
        .map(|(i, &n)| (n, if i % 2 == 0 { 15.0 } else { 55.0 }))
        .collect();
    let significance = sidak(0.01, cases.len());
    let mut failures = Vec::new();
    for (k, &(name, theta_o)) in cases.iter().enumerate() {
        let brdf = load_rgl(&data, name);
        let wo = dir_deg(theta_o, 10.0);
        let test = Chi2Test {
            grid: GRID,
            samples: 200_000,
            seed: 11 + k as u64,
        };
        let outcome = test.run(
            |rng| {
                brdf.sample(wo, rng.next_f32(), rng.next_vec2())
                    .map(|s| s.wi)
            },
            |wi| brdf.pdf(wo, wi) as f64,
        );
        eprintln!("{name} θo = {theta_o}: {}", outcome.summary());
        if !outcome.accepts(significance) {
            failures.push(format!("{name} θo = {theta_o}: {}", outcome.summary()));
        }
    }
    assert!(
        failures.is_empty(),
        "chi-square failures:\n{}",
        failures.join("\n")
    );
}

/// Malformed copies of a real file give the expected error, naming the file.
#[test]
fn rgl_malformed_files_give_errors_naming_the_file() {
    let Some(data) = data_dir("rgl_malformed_files_give_errors_naming_the_file") else {
        return;
    };
    let original =
        std::fs::read(rgl_path(&data, "paper_white_rgb")).expect("read paper_white_rgb.bsdf");
    let dir = temp_dir("rgl");
    // Byte offsets in paper_white_rgb.bsdf: the descriptor of field 0
    // (`version`) starts at 18; its dtype byte follows the 2-byte length, the
    // 7-byte name and the 2-byte ndim.
    let field_start = 18;
    let find_name = |name: &[u8]| {
        original
            .windows(name.len())
            .position(|w| w == name)
            .expect("field name in file")
    };
    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", Vec::new(), "truncated: header"),
        ("short_header", original[..15].to_vec(), "truncated: header"),
        (
            "short_descriptor",
            original[..field_start + 5].to_vec(),
            "truncated: descriptor",
        ),
        (
            "short_data",
            original[..original.len() - 100].to_vec(),
            "truncated: data of field",
        ),
    ];
    let mut magic = original.clone();
    magic[0] = b'T';
    cases.push(("bad_magic", magic, "bad magic"));
    let mut version = original.clone();
    version[12] = 2;
    cases.push((
        "bad_version",
        version,
        "unsupported tensor_file version 2.0",
    ));
    // Rename the `vndf` field: it is then missing.
    let mut missing = original.clone();
    let at = find_name(b"vndf");
    missing[at..at + 4].copy_from_slice(b"vnxf");
    cases.push(("missing_field", missing, "missing field `vndf`"));
    // `vndf` declared as i32 (dtype byte after the name and ndim).
    let mut dtype = original.clone();
    let at = find_name(b"vndf") + 4 + 2;
    assert_eq!(dtype[at], 10);
    dtype[at] = 6; // i32: same size as f32, so the data still fits
    cases.push((
        "wrong_dtype",
        dtype,
        "field `vndf` has dtype i32, expected f32",
    ));
    let mut unknown = original.clone();
    unknown[at] = 42;
    cases.push(("unknown_dtype", unknown, "unknown dtype code 42"));
    // `ndf` declared with 1 dimension: wrong shape. Its descriptor is
    // name, ndim (u16), dtype, offset, shape; changing ndim shifts the
    // descriptor stream, so change a shape extent instead: the rgb channel count.
    let mut shape = original.clone();
    let at = find_name(b"rgb") + 3 + 2 + 1 + 8 + 2 * 8;
    assert_eq!(u64::from_le_bytes(shape[at..at + 8].try_into().unwrap()), 3);
    shape[at..at + 8].copy_from_slice(&2u64.to_le_bytes());
    cases.push((
        "wrong_shape",
        shape,
        "field `rgb` has shape [1, 8, 2, 32, 32]",
    ));
    // Two phi_i entries: anisotropic.
    let mut aniso = original.clone();
    let at = find_name(b"phi_i") + 5 + 2 + 1 + 8;
    aniso[at..at + 8].copy_from_slice(&2u64.to_le_bytes());
    cases.push((
        "anisotropic",
        aniso,
        "anisotropic BRDF (2 phi_i slices) is not supported",
    ));

    for (label, bytes, expected) in cases {
        let path = dir.join(format!("{label}.bsdf"));
        std::fs::write(&path, &bytes).expect("write temp file");
        let err = RglBrdf::load(&path).expect_err(label).to_string();
        assert!(
            err.contains(&path.display().to_string()) && err.contains(expected),
            "{label}: error `{err}` should name the file and contain `{expected}`"
        );
    }
    // A file that does not exist.
    let err = RglBrdf::load(dir.join("absent.bsdf")).unwrap_err();
    assert!(matches!(err, MeasuredError::Io { .. }) && err.to_string().contains("absent.bsdf"));
    std::fs::remove_dir_all(&dir).ok();
}

fn temp_dir(label: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "radcache_brdf_measured_{label}_{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

// ---------------------------------------------------------------------------
// Fits (SGD, ABC)
// ---------------------------------------------------------------------------

/// A fitted model as a closure (SGD and ABC side by side).
type Model = Box<dyn Fn(Vec3, Vec3) -> Rgb>;

fn sgd_table(data: &Path) -> fits::FitTable<Sgd> {
    fits::load_sgd_table(data.join("brdf/fits/merl_sgd_bagher2012.csv"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn abc_table(data: &Path) -> fits::FitTable<Abc> {
    fits::load_abc_table(data.join("brdf/fits/merl_abc_low2012.csv"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Both tables hold the same 100 MERL materials; every fit gives finite,
/// non-negative values over a sweep.
#[test]
fn fits_all_materials_parse_and_evaluate() {
    let Some(data) = data_dir("fits_all_materials_parse_and_evaluate") else {
        return;
    };
    let (sgd, abc) = (sgd_table(&data), abc_table(&data));
    assert_eq!(sgd.len(), 100);
    assert_eq!(abc.len(), 100);
    let mut names: Vec<&str> = sgd.names().collect();
    let mut abc_names: Vec<&str> = abc.names().collect();
    names.sort_unstable();
    abc_names.sort_unstable();
    assert_eq!(names, abc_names, "the two tables list different materials");
    assert_eq!(fits::names().unwrap().len(), 100);
    for name in names {
        let (s, a) = (sgd.get(name).unwrap(), abc.get(name).unwrap());
        for to in (0..90).step_by(11) {
            for ti in (0..90).step_by(11) {
                for phi in (0..360).step_by(45) {
                    let (wo, wi) = (dir_deg(to as f64, 0.0), dir_deg(ti as f64, phi as f64));
                    for f in [s.eval(wo, wi), a.eval(wo, wi)] {
                        assert!(f.is_finite() && f.min_element() >= 0.0, "{name}: f = {f}");
                    }
                }
            }
        }
    }
    assert!(matches!(
        fits::sgd("no-such-material"),
        Err(MeasuredError::UnknownMaterial { .. })
    ));
}

/// Known materials: plausible albedo (≤ 1 + 5 %) and the expected character —
/// white-diffuse-bball and pink-felt flat over θi, gold-metallic-paint,
/// chrome-steel and specular-black-phenolic peaked at the mirror direction.
#[test]
fn fits_known_materials_have_expected_character() {
    let Some(data) = data_dir("fits_known_materials_have_expected_character") else {
        return;
    };
    let (sgd, abc) = (sgd_table(&data), abc_table(&data));
    let diffuse = ["white-diffuse-bball", "pink-felt"];
    let specular = [
        "gold-metallic-paint",
        "chrome-steel",
        "specular-black-phenolic",
    ];
    for name in diffuse.iter().chain(&specular) {
        let (s, a) = (sgd.get(name).unwrap(), abc.get(name).unwrap());
        let models: [(&str, Model); 2] = [
            ("sgd", Box::new(move |o, i| s.eval(o, i))),
            ("abc", Box::new(move |o, i| a.eval(o, i))),
        ];
        for (model, f) in &models {
            let mut line = format!("{name} ({model}):");
            for theta_o in [0.0, 30.0, 60.0] {
                let wo = dir_deg(theta_o, 0.0);
                let a = albedo_half(|wi| f(wo, wi), wo);
                line += &format!(" θo {theta_o}° albedo {:.3}", lum(a));
                // Energy: ≤ 1 + 5 % (the fits are not constrained to conserve
                // energy; 5 % admits their fitting error at moderate angles).
                assert!(
                    a.iter().all(|&x| x <= 1.05),
                    "{name} ({model}) θo {theta_o}: albedo {a:?}"
                );
            }
            // Character: ratio of f at the mirror direction to f 30° off it (θo = 30°).
            let wo = dir_deg(30.0, 0.0);
            let ratio =
                luminance(f(wo, dir_deg(30.0, 180.0))) / luminance(f(wo, dir_deg(60.0, 180.0)));
            line += &format!(" mirror/off ratio {ratio:.2}");
            eprintln!("{line}");
            if diffuse.contains(name) {
                assert!(
                    ratio < 2.0,
                    "{name} ({model}) should be diffuse: ratio {ratio}"
                );
            } else {
                assert!(
                    ratio > 2.5,
                    "{name} ({model}) should be specular: ratio {ratio}"
                );
            }
        }
    }
}

/// A malformed CSV gives an error naming the file and line.
#[test]
fn fits_malformed_csv_names_file_and_line() {
    let dir = temp_dir("csv");
    // A real table with one bad line (the bad header below needs no data).
    if let Some(data) = data_dir("fits_malformed_csv_names_file_and_line (the bad-line case)") {
        let text = std::fs::read_to_string(data.join("brdf/fits/merl_abc_low2012.csv")).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[3] = lines[3].replacen(",", ",abc,", 1);
        let path = dir.join("bad.csv");
        std::fs::write(&path, lines.join("\n")).unwrap();
        let err = fits::load_abc_table(&path).unwrap_err().to_string();
        assert!(err.contains(&format!("{}:4:", path.display())), "{err}");
    }
    let header = dir.join("header.csv");
    std::fs::write(&header, "name,x\n").unwrap();
    let err = fits::load_abc_table(&header).unwrap_err().to_string();
    assert!(
        err.contains(&format!("{}:1: header", header.display())),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------
// MERL binary
// ---------------------------------------------------------------------------

/// A MERL file tabulating one SGD fit at the bin centres reads back: exactly
/// at bin-centre directions, and within the binning error at random ones.
#[test]
fn merl_synthesised_from_fit_reads_back() {
    // `fits::sgd` reads the data folder's table.
    if data_dir("merl_synthesised_from_fit_reads_back").is_none() {
        return;
    }
    const MERL_MEDIAN: f32 = 0.01;
    const MERL_P99: f32 = 0.10;
    let fit = fits::sgd("white-diffuse-bball").unwrap();
    let dir = temp_dir("merl");
    let path = dir.join("white-diffuse-bball.binary");
    let eval_angles = |th: f64, td: f64, pd: f64| {
        let (wo, wi) = merl::directions_from_half_diff(th, 0.3, td, pd);
        let f = fit.eval(wo, wi);
        [f.x as f64, f.y as f64, f.z as f64]
    };
    MerlBrdf::write_tabulated(&path, eval_angles).unwrap();
    let brdf = MerlBrdf::load(&path).unwrap_or_else(|e| panic!("{e}"));

    // 1. At bin centres (a random selection): the stored value, up to the f32
    //    storage (relative 1e-5) — checks the half/diff conversion and indexing.
    let mut rng = Pcg32::new(3, 4);
    let mut checked = 0;
    for _ in 0..20_000 {
        let (i, j, k) = (
            (rng.next_f32() * 90.0) as usize % 90,
            (rng.next_f32() * 90.0) as usize % 90,
            (rng.next_f32() * 180.0) as usize % 180,
        );
        let th = ((i as f64 + 0.5) / 90.0).powi(2) * FRAC_PI_2;
        let td = (j as f64 + 0.5) / 90.0 * FRAC_PI_2;
        let pd = (k as f64 + 0.5) / 180.0 * PI;
        let (wo, wi) = merl::directions_from_half_diff(th, rng.next_f32() as f64 * 6.0, td, pd);
        // θh bin 0 (θh < 0.011°) is skipped: there the azimuth of h, hence φd,
        // is ill-conditioned, and the f32 rounding of wo, wi moves φd by up to
        // ~2° (observed), i.e. into a neighbouring φd bin.
        if i == 0 || wo.z <= 1e-3 || wi.z <= 1e-3 {
            continue;
        }
        checked += 1;
        let (h, _, d, p) = merl::half_diff_angles(wo, wi);
        let bin = merl::bin_of(h, d, p);
        assert_eq!(
            bin,
            (i, j, k),
            "θh {h:e} vs {th:e}, θd {d} vs {td}, φd {p} vs {pd}"
        );
        let expected = eval_angles(th, td, pd);
        let got = brdf.eval(wo, wi);
        for c in 0..3 {
            assert!(
                (got[c] as f64 - expected[c]).abs() <= 1e-5 * expected[c] + 1e-9,
                "bin ({i}, {j}, {k}): {got} vs {expected:?}"
            );
        }
        // Reciprocity of the lookup.
        assert_eq!(brdf.eval(wi, wo), got);
    }
    assert!(checked > 5_000);

    // 2. Random directions vs the fit at the direction itself: the difference
    //    is the nearest-bin error, the fit's change over up to half a bin
    //    (θh bins 0.02°–2° wide, θd and φd bins 1°). Statistics over 20 000
    //    pairs with cos θ ≥ 0.2 (printed); the bounds are the measured values
    //    rounded up, a regression guard, not a derived error bound.
    let mut rel = Vec::new();
    for _ in 0..20_000 {
        let theta = |r: &mut Pcg32| (r.next_f32() as f64).acos().min(1.37);
        let wo = support::chi2::direction(theta(&mut rng), rng.next_f32() as f64 * 2.0 * PI);
        let wi = support::chi2::direction(theta(&mut rng), rng.next_f32() as f64 * 2.0 * PI);
        let (got, exact) = (brdf.eval(wo, wi), fit.eval(wo, wi));
        rel.push(((got - exact).abs() / exact).max_element());
    }
    rel.sort_by(f32::total_cmp);
    let (median, p99, worst) = (
        rel[rel.len() / 2],
        rel[rel.len() * 99 / 100],
        rel[rel.len() - 1],
    );
    eprintln!("MERL nearest-bin vs SGD fit (white-diffuse-bball): relative difference median {median:.4}, 99th percentile {p99:.4}, worst {worst:.4}");
    assert!(
        median < MERL_MEDIAN && p99 < MERL_P99,
        "median {median}, 99th percentile {p99}"
    );

    // 3. Sampling is cosine-weighted and agrees with eval/pdf.
    let wo = dir_deg(40.0, 0.0);
    let s = brdf.sample(wo, 0.5, Vec2::new(0.3, 0.7)).unwrap();
    assert_eq!(s.f, brdf.eval(wo, s.wi));
    assert!((s.pdf - s.wi.z / std::f32::consts::PI).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();
}

/// Wrong dimensions and truncated data give errors naming the file.
#[test]
fn merl_malformed_files_give_errors_naming_the_file() {
    let dir = temp_dir("merl_bad");
    let write = |name: &str, bytes: &[u8]| -> (PathBuf, String) {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = MerlBrdf::load(&path).unwrap_err().to_string();
        (path, err)
    };
    let dims = |a: i32, b: i32, c: i32| {
        [a, b, c]
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect::<Vec<u8>>()
    };
    let (p, e) = write("dims.binary", &dims(90, 90, 360));
    assert!(
        e.contains(&p.display().to_string()) && e.contains("MERL dimensions [90, 90, 360]"),
        "{e}"
    );
    let (p, e) = write("header.binary", &[1, 2, 3]);
    assert!(
        e.contains(&p.display().to_string()) && e.contains("truncated: header"),
        "{e}"
    );
    let mut short = dims(90, 90, 180);
    short.resize(12 + 8 * 1000, 0);
    let (p, e) = write("short.binary", &short);
    assert!(
        e.contains(&p.display().to_string()) && e.contains("truncated: data"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------
// AnyBrdf variants
// ---------------------------------------------------------------------------

/// The leaked tables and the fits as [`AnyBrdf`] variants evaluate, give
/// densities and sample exactly as the types they hold (the same calls, so
/// bit for bit); equality of the table variants is identity.
#[test]
fn measured_variants_match_their_types() {
    let Some(data) = data_dir("measured_variants_match_their_types") else {
        return;
    };
    use radcache::brdf::AnyBrdf;
    let rgl: &'static RglBrdf = load_rgl(&data, "satin_rosaline_rgb").leak();
    let sgd = sgd_table(&data).get("gold-metallic-paint").unwrap();
    let abc = abc_table(&data).get("gold-metallic-paint").unwrap();
    let variants = [AnyBrdf::from(rgl), AnyBrdf::from(sgd), AnyBrdf::from(abc)];
    assert_eq!(variants[0], AnyBrdf::Rgl(rgl));
    assert_ne!(
        variants[0],
        AnyBrdf::from(load_rgl(&data, "satin_rosaline_rgb").leak()),
        "distinct loads are distinct tables"
    );
    let mut rng = Pcg32::new(21, 2);
    for _ in 0..20_000 {
        let wo = dir_deg(89.0 * rng.next_f32() as f64, 360.0 * rng.next_f32() as f64);
        let wi = dir_deg(89.0 * rng.next_f32() as f64, 360.0 * rng.next_f32() as f64);
        let (u_lobe, u) = (rng.next_f32(), rng.next_vec2());
        let direct = [
            (rgl.eval(wo, wi), rgl.pdf(wo, wi), rgl.sample(wo, u_lobe, u)),
            (sgd.eval(wo, wi), sgd.pdf(wo, wi), sgd.sample(wo, u_lobe, u)),
            (abc.eval(wo, wi), abc.pdf(wo, wi), abc.sample(wo, u_lobe, u)),
        ];
        for (v, (f, pdf, s)) in variants.iter().zip(direct) {
            assert_eq!(v.eval(wo, wi), f);
            assert_eq!(v.pdf(wo, wi), pdf);
            assert_eq!(v.eval_pdf(wo, wi), (f, pdf));
            let t = v.sample(wo, u_lobe, u);
            assert_eq!(t.map(|t| (t.wi, t.f, t.pdf)), s.map(|s| (s.wi, s.f, s.pdf)));
        }
    }
    assert!(variants.iter().all(AnyBrdf::is_isotropic));
}
