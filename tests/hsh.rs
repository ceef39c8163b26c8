//! Hemispherical harmonics: basis against an independent implementation
//! (scipy, `tests/data/make_hsh_golden.py`), orthonormality, projection
//! figures, and rotation as properties and against the full-sphere SH oracle
//! (Ivanic–Ruedenberg). Conventions: `radcache::hsh` module header.
//!
//! Every tolerance says where it comes from. The shared tilt table is built
//! once per test binary (~0.5 s).

use glam::{DMat3, DVec3, Vec2, Vec3};
use radcache::color::Rgb;
use radcache::hsh::accuracy::{
    accuracy_report, ggx_lobe, gram_errors, lobe_quadrature, operator_distance, phong_lobe,
    truncation_errors,
};
use radcache::hsh::basis::{eval_basis, eval_basis_f64, eval_recurrence};
use radcache::hsh::projection::{project, project_f64, project_strata, stratum_direction};
use radcache::hsh::quadrature::{HemisphereQuadrature, PolarVariable};
use radcache::hsh::rotation::{
    block_sizes, rotate_z, rotate_z_f64, rotation_between, tilt_node, tilt_table, EulerZyz,
    Rotation, TiltOperator, TiltQuadrature, EVEN_INDICES, ODD_INDICES, TILT_INTERVALS,
    TILT_MAX_DEG, TILT_NODES,
};
use radcache::hsh::sh_oracle::{rotate_hsh_via_sh, ShRotation};
use radcache::hsh::{
    band_and_order, Coefficients, HshError, RgbCoefficients, MAX_BANDS, MAX_COEFFICIENTS,
};
use radcache::math::Frame;
use radcache::with_band_count;

const GOLDEN: &str = include_str!("data/hsh_golden.csv");

fn spherical(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG, Knuth MMIX).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn direction(&mut self) -> DVec3 {
        let z = self.next();
        let phi = 2.0 * std::f64::consts::PI * self.next();
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

fn relative_distance(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n).sqrt()
}

/// A smooth (C³) bump of angular radius `radius` around `centre`:
/// ((c·ω − cos r) / (1 − cos r))⁴ inside, 0 outside.
fn bump(centre: DVec3, radius: f64) -> impl Fn(DVec3) -> f64 {
    let c = radius.cos();
    move |w: DVec3| {
        let x = ((centre.dot(w) - c) / (1.0 - c)).max(0.0);
        x * x * x * x
    }
}

/// The smooth test radiance of the rotation tests: a wide C³ bump of radius
/// 63° centred 5.7° off the pole (so every order m is present), zero below
/// θ = 69° (and below 81° after the 12.3° tilt of the tests). Its relative
/// L2 truncation error is 0.4 % at 6 bands, 0.1 % at 8.
fn test_radiance(frame_rotation: DMat3) -> impl Fn(DVec3) -> f64 {
    let a = bump(spherical(0.1, 0.4), 1.1);
    move |w: DVec3| a(frame_rotation * w)
}

#[test]
fn hsh_orthonormality_within_1e_10() {
    // Both rules are exact for the Gram matrix of 10 bands (N_θ ≥ 2n = 20,
    // N_φ > 2(n−1) = 18), so the error is the round-off of the f64 basis.
    for polar in [PolarVariable::CosTheta, PolarVariable::SqrtCosTheta] {
        let rule = HemisphereQuadrature::new(polar, 32, 32);
        let errors = gram_errors(&rule, false);
        for (n, &e) in errors.iter().enumerate().skip(1) {
            assert!(e <= 1e-10, "{polar:?} n={n}: |G - I| = {e:e}");
        }
        // f32 fast path: a few f32 ulps (measured 6e-7 at n = 10).
        let single = gram_errors(&rule, true);
        assert!(single[MAX_BANDS] < 5e-6, "f32: {:e}", single[MAX_BANDS]);
    }
}

#[test]
fn hsh_golden_values_match_scipy() {
    let mut rows = 0;
    let mut recurrence = [0.0f64; MAX_COEFFICIENTS];
    let mut recurrence32 = [0.0f32; MAX_COEFFICIENTS];
    for line in GOLDEN.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let z: f64 = f[0].parse().unwrap();
        let phi: f64 = f[1].parse().unwrap();
        let l: usize = f[2].parse().unwrap();
        let m: i32 = f[3].parse().unwrap();
        let value: f64 = f[4].parse().unwrap();
        let r = (1.0 - z * z).sqrt();
        let d = DVec3::new(r * phi.cos(), r * phi.sin(), z);
        let i = radcache::hsh::index(l, m);
        let fast = eval_basis_f64::<MAX_COEFFICIENTS>(d)[i];
        eval_recurrence(MAX_BANDS, d.x, d.y, d.z, &mut recurrence);
        let d32 = d.as_vec3();
        let fast32 = eval_basis::<MAX_COEFFICIENTS>(d32)[i];
        eval_recurrence(MAX_BANDS, d32.x, d32.y, d32.z, &mut recurrence32);
        // scipy's lpmv and the factorials are accurate to ~1e-15 relative;
        // |H| ≤ ~6 here: 1e-12 absolute leaves room for both round-offs.
        let scale = value.abs().max(1.0);
        assert!(
            (fast - value).abs() < 1e-12 * scale,
            "fast {l},{m} at {z},{phi}: {fast} vs {value}"
        );
        assert!(
            (recurrence[i] - value).abs() < 1e-12 * scale,
            "recurrence {l},{m}: {} vs {value}",
            recurrence[i]
        );
        // f32: the direction itself is rounded to f32 (6e-8), amplified by
        // |dH/dz| ≲ 50 for l = 9 (and by 1/√z at z = 1/1024), plus round-off.
        assert!(
            (fast32 as f64 - value).abs() < 2e-5 * scale,
            "fast f32 {l},{m}: {fast32} vs {value}"
        );
        assert!(
            (recurrence32[i] as f64 - value).abs() < 2e-5 * scale,
            "recurrence f32 {l},{m}"
        );
        rows += 1;
    }
    assert_eq!(rows, 17 * MAX_COEFFICIENTS);
}

fn fast_equals_recurrence<const N2: usize>(directions: &[DVec3]) {
    let bands = Coefficients::<N2>::BANDS;
    let mut reference = [0.0f64; MAX_COEFFICIENTS];
    for &d in directions {
        let fast = eval_basis_f64::<N2>(d);
        eval_recurrence(bands, d.x, d.y, d.z, &mut reference);
        for i in 0..N2 {
            // Two stable f64 recurrences: agreement to ~1e-14.
            assert!(
                (fast[i] - reference[i]).abs() < 1e-12,
                "n={bands} i={i} {d}"
            );
        }
    }
}

#[test]
fn hsh_fast_path_equals_recurrence_for_every_band_count() {
    let mut rng = Lcg(7);
    let mut directions: Vec<DVec3> = (0..200).map(|_| rng.direction()).collect();
    directions.extend([DVec3::Z, DVec3::X, DVec3::new(0.6, -0.8, 0.0)]);
    for n in 2..=MAX_BANDS {
        with_band_count!(n, N2 => fast_equals_recurrence::<N2>(&directions)).unwrap();
    }
}

#[test]
fn hsh_known_phong_truncation_figures() {
    // The figures, from independent numerical checks; printed by
    // tests/data/make_hsh_golden.py (scipy): 18.3318 %, 0.7953 %, 0.1082 %.
    let rule = lobe_quadrature();
    let e20 = truncation_errors(&rule, phong_lobe(20.0, 0.0));
    let e5 = truncation_errors(&rule, phong_lobe(5.0, 0.0));
    // Issue: ±1 percentage point around ≈18 %, ≈0.8 %, ≈0.1 %.
    assert!((e20[6] - 0.18).abs() <= 0.01, "e=20 n=6: {}", e20[6]);
    assert!((e20[10] - 0.008).abs() <= 0.01, "e=20 n=10: {}", e20[10]);
    assert!((e5[6] - 0.001).abs() <= 0.01, "e=5 n=6: {}", e5[6]);
    // And the scipy values to their printed 4 decimals (of a percent).
    assert!((100.0 * e20[6] - 18.3318).abs() < 1e-3);
    assert!((100.0 * e20[10] - 0.7953).abs() < 1e-3);
    assert!((100.0 * e5[6] - 0.1082).abs() < 1e-3);
    // e = 5 at θo = 0 is the polynomial cos⁶θ: exact from 7 bands on.
    assert!(e5[7] < 1e-7, "{}", e5[7]);
}

#[test]
fn hsh_lobe_quadrature_converged() {
    // The sharpest lobes of the report against a rule of twice the order in
    // θ and φ: the report's figures are converged to 1e-6 relative.
    let fine = HemisphereQuadrature::gauss_legendre_sqrt_cos(192, 768);
    let rule = lobe_quadrature();
    let theta_o = 70f64.to_radians();
    for (name, a, b) in [
        (
            "ggx 0.1",
            truncation_errors(&rule, ggx_lobe(0.1, theta_o)),
            truncation_errors(&fine, ggx_lobe(0.1, theta_o)),
        ),
        (
            "phong 100",
            truncation_errors(&rule, phong_lobe(100.0, theta_o)),
            truncation_errors(&fine, phong_lobe(100.0, theta_o)),
        ),
    ] {
        for n in 3..=MAX_BANDS {
            assert!(
                ((a[n] - b[n]) / b[n]).abs() < 1e-6,
                "{name} n={n}: {} vs {}",
                a[n],
                b[n]
            );
        }
    }
}

#[test]
fn hsh_reconstruction_and_projection_round_trip() {
    // eval of a unit coefficient vector is the basis function.
    let d = Vec3::new(0.3, -0.4, 0.866).normalize();
    let h = eval_basis::<36>(d);
    for k in [0usize, 5, 17, 35] {
        let mut c = Coefficients::<36>::zero();
        c.0[k] = 1.0;
        assert!((c.eval(d) - h[k]).abs() < 1e-6);
    }
    // Projection of a reconstruction gives the coefficients back (exact rule).
    let mut rng = Lcg(3);
    let coefficients: Vec<f64> = (0..49).map(|_| rng.next() - 0.5).collect();
    let rule = HemisphereQuadrature::gauss_legendre_sqrt_cos(24, 24);
    let mut back = [0.0; 49];
    project_f64(
        7,
        &rule,
        |w| radcache::hsh::basis::reconstruct_f64(7, &coefficients, w),
        &mut back,
    );
    assert!(relative_distance(&back, &coefficients) < 1e-13);
    // f32 projection and RGB reconstruction agree with the f64 path.
    let f32c: Coefficients<49> = project(&rule, |w| {
        radcache::hsh::basis::reconstruct_f64(7, &coefficients, w.as_dvec3()) as f32
    });
    let rgb = RgbCoefficients::<49> {
        channels: [f32c, f32c, f32c],
    };
    let expected = radcache::hsh::basis::reconstruct_f64(7, &coefficients, d.as_dvec3()) as f32;
    // f32 sums of 49 terms of size ≤ 6: ~1e-5.
    assert!((rgb.eval(d) - Rgb::splat(expected)).abs().max_element() < 1e-4);
}

#[test]
fn hsh_strata_projection_matches_quadrature() {
    // A constant radiance: exact (λ_0 = c √(2π), the rest 0) for any strata,
    // since every stratum has the solid angle 2π/N.
    let constant = project_strata::<36>(
        (0..16 * 32).map(|k| {
            (
                stratum_direction(k / 32, k % 32, 16, 32, Vec2::new(0.3, 0.8)),
                Rgb::ONE,
            )
        }),
        16 * 32,
    );
    let c0 = (2.0 * std::f32::consts::PI).sqrt();
    assert!((constant.channels[1].0[0] - c0).abs() < 1e-5);
    // One sample at the centre of each stratum of a smooth radiance is the
    // midpoint rule: error O(h²), so 4× smaller per doubling of the strata
    // in each direction (measured 2.5e-2 at 32 × 64, 6.4e-3 at 64 × 128).
    let radiance = test_radiance(DMat3::IDENTITY);
    let mut exact = [0.0; 36];
    project_f64(6, &lobe_quadrature(), &radiance, &mut exact);
    let error = |m: usize, n: usize| {
        let samples = (0..m * n).map(|k| {
            let d = stratum_direction(k / n, k % n, m, n, Vec2::splat(0.5));
            let v = radiance(d.as_dvec3()) as f32;
            (d, Rgb::new(v, 2.0 * v, 0.5 * v))
        });
        let strata: RgbCoefficients<36> = project_strata(samples, m * n);
        let green: Vec<f64> = strata.channels[1]
            .0
            .iter()
            .map(|&v| v as f64 / 2.0)
            .collect();
        relative_distance(&green, &exact)
    };
    let (coarse, fine) = (error(32, 64), error(64, 128));
    assert!(fine < 1e-2, "{fine}");
    assert!((3.0..5.0).contains(&(coarse / fine)), "{coarse} / {fine}");
}

#[test]
fn hsh_z_rotation_of_z_symmetric_function_changes_nothing() {
    // cos θ-only lobe: every m ≠ 0 coefficient is 0 (to quadrature round-off)
    // and a rotation about z leaves the vector unchanged.
    let rule = HemisphereQuadrature::gauss_legendre_sqrt_cos(48, 64);
    let c: Coefficients<64> = project(&rule, |w| (w.z.max(0.0)).powi(7) + 0.5 * w.z);
    for (i, &v) in c.0.iter().enumerate() {
        if band_and_order(i).1 != 0 {
            assert!(v.abs() < 1e-6, "i={i}: {v}");
        }
    }
    for alpha in [0.3f32, -2.0, 3.1] {
        let mut r = c;
        rotate_z(&mut r, alpha);
        let d: f32 =
            r.0.iter()
                .zip(&c.0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
        assert!(d < 1e-6, "alpha {alpha}: {d}");
        // A full rotation without tilt is a z-rotation too.
        let full = Rotation::new(EulerZyz {
            alpha,
            beta: 0.0,
            gamma: 0.7,
        })
        .unwrap()
        .apply(&c);
        let d: f32 = full
            .0
            .iter()
            .zip(&c.0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(d < 1e-6);
    }
}

#[test]
fn hsh_z_rotations_compose_and_match_function_rotation() {
    let mut rng = Lcg(11);
    let c: Vec<f64> = (0..MAX_COEFFICIENTS).map(|_| rng.next() - 0.5).collect();
    let (a, b) = (0.7, -2.3);
    let mut twice = c.clone();
    rotate_z_f64(MAX_BANDS, &mut twice, a);
    rotate_z_f64(MAX_BANDS, &mut twice, b);
    let mut once = c.clone();
    rotate_z_f64(MAX_BANDS, &mut once, a + b);
    assert!(relative_distance(&twice, &once) < 1e-14);
    // Rz(α)·Ry(0)·Rz(γ) = Rz(α + γ) in f32.
    let c32 = Coefficients::<100>(std::array::from_fn(|i| c[i] as f32));
    let r = Rotation::new(EulerZyz {
        alpha: a as f32,
        beta: 0.0,
        gamma: b as f32,
    })
    .unwrap()
    .apply(&c32);
    let mut z = c32;
    rotate_z(&mut z, (a + b) as f32);
    assert!(r.0.iter().zip(&z.0).all(|(x, y)| (x - y).abs() < 1e-5));
    // Active: the coefficients of f(Rz(α)⁻¹ω) (exact rule, f64 round-off).
    let f = test_radiance(DMat3::IDENTITY);
    let rule = HemisphereQuadrature::gauss_legendre_sqrt_cos(64, 128);
    let mut lambda = [0.0; MAX_COEFFICIENTS];
    project_f64(MAX_BANDS, &rule, &f, &mut lambda);
    rotate_z_f64(MAX_BANDS, &mut lambda, a);
    let inverse = DMat3::from_rotation_z(-a);
    let mut rotated = [0.0; MAX_COEFFICIENTS];
    project_f64(MAX_BANDS, &rule, |w| f(inverse * w), &mut rotated);
    // The rule is not exactly invariant under the rotation (the φ nodes
    // move) and the bump is only C³: measured 3e-13.
    assert!(
        relative_distance(&lambda, &rotated) < 1e-11,
        "{}",
        relative_distance(&lambda, &rotated)
    );
}

#[test]
fn hsh_tilt_at_zero_is_identity() {
    let direct = TiltOperator::project(MAX_BANDS, 0.0, TiltQuadrature::DEFAULT);
    let (spectral, _) = operator_distance(&direct, &TiltOperator::identity(MAX_BANDS));
    // Orthonormality by the tilt rule: round-off of 2240-node sums (measured
    // 1.4e-12 in spectral norm).
    assert!(spectral < 1e-11, "{spectral:e}");
    let table = tilt_table().interpolated(MAX_BANDS, 0.0).unwrap();
    assert_eq!(table, TiltOperator::identity(MAX_BANDS));
    // T(β) − I is first order in β (T is C¹ at 0, not C²): the first two
    // nodes (0.129°, 0.267°) are at distances in the ratio of their angles.
    let distance = |node: usize| {
        let t = tilt_table().at_node(MAX_BANDS, node);
        operator_distance(&t, &TiltOperator::identity(MAX_BANDS)).0
    };
    let ratio = (distance(2) / distance(1)) / (tilt_node(2) / tilt_node(1));
    // Measured 0.92 (0.109 and 0.208 at 10 bands: ‖T'(0)‖ ≈ 50 per radian).
    assert!((ratio - 1.0).abs() < 0.15, "{ratio}");
}

#[test]
fn hsh_tilt_quadrature_converged() {
    // The table rule against twice its order, at nodes from 0.125° to 45°.
    let q = TiltQuadrature::DEFAULT;
    let fine = TiltQuadrature {
        psi_count: 2 * q.psi_count,
        chi_count: 2 * q.chi_count,
    };
    for node in [1usize, 17, 50, TILT_INTERVALS] {
        let beta = tilt_node(node);
        let a = TiltOperator::project(MAX_BANDS, beta, q);
        let b = TiltOperator::project(MAX_BANDS, beta, fine);
        let max = a
            .even
            .iter()
            .zip(&b.even)
            .chain(a.odd.iter().zip(&b.odd))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        // Exponential convergence down to round-off: measured ≤ 1.3e-12
        // (at 0.125°), far below the f32 storage (6e-8).
        assert!(max < 1e-11, "node {node}: {max:e}");
    }
}

/// T(β) of `bands` bands by an independent rule in the target frame's (z, φ):
/// z ∈ [sin β, 1] sees the whole circle (uniform φ), z ∈ [0, sin β] only
/// φ ∈ (−φ_m, φ_m) with cos φ_m = −cot β · z / √(1 − z²) (sine-mapped
/// Gauss–Legendre in φ). Algebraic convergence at z = sin β (the source
/// horizon touches the circle there): a brute-force check.
fn tilt_target_frame(bands: usize, beta: f64, nz: usize, nphi: usize) -> Vec<f64> {
    use radcache::hsh::quadrature::gauss_legendre;
    use std::f64::consts::PI;
    let n2 = bands * bands;
    let mut m = vec![0.0; n2 * n2];
    let inverse = DMat3::from_rotation_y(-beta);
    let zb = beta.sin();
    let mut add = |w: DVec3, weight: f64| {
        let source = inverse * w;
        if source.z < 0.0 {
            return;
        }
        let a = eval_basis_f64::<MAX_COEFFICIENTS>(w);
        let b = eval_basis_f64::<MAX_COEFFICIENTS>(source);
        for i in 0..n2 {
            for j in 0..n2 {
                m[i * n2 + j] += weight * a[i] * b[j];
            }
        }
    };
    let rule = gauss_legendre(nz);
    let rule_phi = gauss_legendre(nphi / 2);
    for &(x, wx) in &rule {
        // Upper part, z = zb + (1 − zb) u², clustering at z = zb.
        let u = 0.5 * (x + 1.0);
        let z = zb + (1.0 - zb) * u * u;
        let wz = 0.5 * wx * 2.0 * (1.0 - zb) * u;
        let r = (1.0 - z * z).sqrt();
        for k in 0..nphi {
            let phi = 2.0 * PI * (k as f64 + 0.5) / nphi as f64;
            add(
                DVec3::new(r * phi.cos(), r * phi.sin(), z),
                wz * 2.0 * PI / nphi as f64,
            );
        }
        // Lower part, z = zb sin²(πv/2): clusters at both ends.
        let v = 0.5 * (x + 1.0);
        let z = zb * (0.5 * PI * v).sin().powi(2);
        let wz = 0.5 * wx * zb * 2.0 * (0.5 * PI * v).sin() * (0.5 * PI * v).cos() * 0.5 * PI;
        let r = (1.0 - z * z).sqrt();
        let phi_m = (-z / (r * beta.tan())).clamp(-1.0, 1.0).acos();
        for &(t, wt) in &rule_phi {
            let phi = phi_m * (0.5 * PI * t).sin();
            let wphi = wt * phi_m * 0.5 * PI * (0.5 * PI * t).cos();
            add(DVec3::new(r * phi.cos(), r * phi.sin(), z), wz * wphi);
        }
    }
    m
}

#[test]
fn hsh_tilt_matches_independent_target_frame_quadrature() {
    let beta = 20f64.to_radians();
    let bands = 6;
    let table = TiltOperator::project(bands, beta, TiltQuadrature::DEFAULT).dense();
    let brute = tilt_target_frame(bands, beta, 160, 640);
    let max = table
        .iter()
        .zip(&brute)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // The brute-force rule converges only algebraically at z = sin β, yet
    // agrees to 4e-11 here (measured); the entries outside the two parity
    // blocks are zero in both.
    assert!(max < 1e-9, "{max:e}");
}

#[test]
fn hsh_tilt_reflection_symmetry() {
    // T(β)_ji = s_i s_j T(β)_ij with s the parity of H_i under x → −x
    // ((−1)^m for m ≥ 0, (−1)^{m+1} for m < 0): T(β)_ij = T(−β)_ji and
    // x-reflection maps Ry(β) to Ry(−β).
    let parity = |i: usize| {
        let (_, m) = band_and_order(i);
        let sign = if m.abs() % 2 == 0 { 1.0 } else { -1.0 };
        if m < 0 {
            -sign
        } else {
            sign
        }
    };
    for node in [3usize, 40, TILT_INTERVALS] {
        let t = tilt_table().at_node(MAX_BANDS, node);
        let (ne, no) = block_sizes(MAX_BANDS);
        for (block, list, k) in [
            (&t.even, &EVEN_INDICES[..], ne),
            (&t.odd, &ODD_INDICES[..], no),
        ] {
            for p in 0..k {
                for q in 0..k {
                    let s = parity(list[p]) * parity(list[q]);
                    // f32 storage: 6e-8 relative to entries ≤ 1.
                    assert!((block[q * k + p] - s * block[p * k + q]).abs() < 3e-7);
                }
            }
        }
    }
}

#[test]
fn hsh_tilt_interpolation_error_below_0_2_percent_for_6_bands() {
    // Issue: ≤ 0.2 % operator error of the interpolated table for n = 6,
    // here at the midpoint of every table interval (where linear
    // interpolation errs most), spectral norm. Measured max 0.121 % at 44.6°.
    let table = tilt_table();
    let mut worst: f64 = 0.0;
    for k in 0..TILT_INTERVALS {
        let beta = 0.5 * (tilt_node(k) + tilt_node(k + 1));
        let direct = TiltOperator::project(6, beta, TiltQuadrature::DEFAULT);
        let (e, _) = operator_distance(&table.interpolated(6, beta).unwrap(), &direct);
        worst = worst.max(e);
    }
    assert!(worst <= 2e-3, "worst {worst}");
    assert_eq!(TILT_NODES, TILT_INTERVALS + 1);
}

#[test]
fn hsh_sh_oracle_ivanic_ruedenberg_matches_reprojection() {
    let r = DMat3::from_rotation_z(0.4)
        * DMat3::from_rotation_y(1.1)
        * DMat3::from_rotation_z(-2.2)
        * DMat3::from_rotation_x(0.3);
    let bands = 9;
    let a = ShRotation::ivanic_ruedenberg(&r, bands);
    let b = ShRotation::by_reprojection(&r, bands);
    for l in 0..bands {
        let e = a.blocks[l]
            .iter()
            .zip(&b.blocks[l])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        // Both exact: round-off (measured 2e-15).
        assert!(e < 1e-12, "l={l}: {e:e}");
    }
}

/// The frames of the end-to-end rotation tests: normals 12.3° apart (between
/// table nodes) with unrelated tangents, so α, β and γ are all non-trivial.
fn test_frames() -> (Frame, Frame) {
    let n1 = Vec3::new(0.1, 0.2, 1.0).normalize();
    let axis = n1.cross(Vec3::new(0.7, -0.3, 0.1)).normalize();
    let n2 = glam::Quat::from_axis_angle(axis, 12.3f32.to_radians()) * n1;
    (
        Frame::from_normal_tangent(n1, Vec3::new(1.0, 0.4, -0.2)),
        Frame::from_normal_tangent(n2, Vec3::new(-0.3, 1.0, 0.5)),
    )
}

/// Matrix of `v ↦ to.to_local(from.from_local(v))` in f64 (not via Euler angles).
fn frame_matrix(from: &Frame, to: &Frame) -> DMat3 {
    let local = |v: Vec3| {
        let v = v.as_dvec3();
        DVec3::new(
            v.dot(to.t.as_dvec3()),
            v.dot(to.b.as_dvec3()),
            v.dot(to.n.as_dvec3()),
        )
    };
    DMat3::from_cols(local(from.t), local(from.b), local(from.n))
}

fn commute_check<const N2: usize>(tolerance_oracle: f64, tolerance_commute: f64) {
    let bands = Coefficients::<N2>::BANDS;
    let (from, to) = test_frames();
    let angles = rotation_between(&from, &to);
    assert!((angles.beta.to_degrees() - 12.3).abs() < 1e-3);
    let r = frame_matrix(&from, &to);
    // Radiance in the source frame, vanishing ≥ 20° above both horizons.
    let g = test_radiance(DMat3::IDENTITY);
    let rule = HemisphereQuadrature::gauss_legendre_sqrt_cos(64, 128);
    let mut lambda = vec![0.0; N2];
    project_f64(bands, &rule, &g, &mut lambda);
    // rotate ∘ project: the table path (f32).
    let lambda32 = Coefficients::<N2>(std::array::from_fn(|i| lambda[i] as f32));
    let a: Vec<f64> = Rotation::new(angles)
        .unwrap()
        .apply(&lambda32)
        .0
        .iter()
        .map(|&v| v as f64)
        .collect();
    // project ∘ rotate: the same radiance expressed in the target frame.
    let inverse = r.transpose();
    let mut b = vec![0.0; N2];
    project_f64(bands, &rule, |w| g(inverse * w), &mut b);
    // The oracle: HSH → SH (3n bands) → Ivanic–Ruedenberg → HSH, on the
    // matrix of the frames (independent of the Euler decomposition).
    let c = rotate_hsh_via_sh(bands, &lambda, &r, 3 * bands);
    let oracle = relative_distance(&a, &c);
    let commute = relative_distance(&a, &b);
    assert!(
        oracle < tolerance_oracle,
        "n={bands}: table vs SH oracle {oracle:e}"
    );
    assert!(
        commute < tolerance_commute,
        "n={bands}: rotate∘project vs project∘rotate {commute:e}"
    );
}

#[test]
fn hsh_rotate_project_commute_against_sh_oracle() {
    // Table vs oracle: the table's interpolation error at 12.3° plus the
    // oracle's own error (the 3n-band SH fit of the small jump of the
    // truncated reconstruction at the horizon); measured 8.4e-5, 5.9e-5 and
    // 5.7e-5 for n = 6, 8, 10 (the floor is the interpolation: with 4n SH
    // bands the n = 6 figure drops to the same 5.8e-5).
    // rotate∘project vs project∘rotate differ by the truncation of the bump
    // mixed back into the first n bands by the tilt: measured 7.9e-4, 2.8e-4
    // and 1.3e-4.
    commute_check::<36>(3e-4, 3e-3);
    commute_check::<64>(3e-4, 1e-3);
    commute_check::<100>(3e-4, 5e-4);
}

#[test]
fn hsh_record_rotation_rgb_and_frames() {
    let (from, to) = test_frames();
    let angles = rotation_between(&from, &to);
    let rotation = Rotation::new(angles).unwrap();
    let mut rng = Lcg(5);
    let channel = || Coefficients::<36>(std::array::from_fn(|_| 0.0));
    let mut record = RgbCoefficients::<36> {
        channels: [channel(), channel(), channel()],
    };
    for c in &mut record.channels {
        for v in &mut c.0 {
            *v = rng.next() as f32 - 0.5;
        }
    }
    let rgb = rotation.apply_rgb(&record);
    for k in 0..3 {
        assert_eq!(rgb.channels[k], rotation.apply(&record.channels[k]));
    }
    // Frames too far apart are refused; the boundary is accepted.
    let far = Frame::from_normal(glam::Quat::from_rotation_x(50f32.to_radians()) * from.n);
    assert!(radcache::hsh::rotate_rgb(&record, rotation_between(&from, &far)).is_none());
    let edge = EulerZyz {
        alpha: 0.1,
        beta: (TILT_MAX_DEG as f32).to_radians(),
        gamma: 0.2,
    };
    assert!(Rotation::new(edge).is_some());
    assert!(Rotation::new(EulerZyz {
        beta: 46f32.to_radians(),
        ..edge
    })
    .is_none());
    assert!(Rotation::new(EulerZyz {
        beta: f32::NAN,
        ..edge
    })
    .is_none());
    // A negative β is the same rotation as (α + π, −β, γ − π).
    let neg = EulerZyz {
        alpha: 0.3,
        beta: -0.2,
        gamma: -0.5,
    };
    let pos = EulerZyz {
        alpha: 0.3 + std::f32::consts::PI,
        beta: 0.2,
        gamma: -0.5 - std::f32::consts::PI,
    };
    let (x, y) = (
        Rotation::new(neg).unwrap().apply(&record.channels[0]),
        Rotation::new(pos).unwrap().apply(&record.channels[0]),
    );
    assert!(x.0.iter().zip(&y.0).all(|(p, q)| (p - q).abs() < 1e-5));
}

#[test]
fn hsh_accuracy_report_shape() {
    let report = accuracy_report(Some(6)).unwrap();
    let json = report.to_json();
    for (key, fields, rows) in [
        ("orthonormality", &["bands", "max_error"][..], 1),
        (
            "phong",
            &["exponent", "theta_o_deg", "bands", "rel_l2_error"][..],
            15,
        ),
        (
            "ggx",
            &["alpha", "theta_o_deg", "bands", "rel_l2_error"][..],
            15,
        ),
        ("rotation", &["bands", "tilt_deg", "operator_error"][..], 5),
    ] {
        let list = json[key].as_array().unwrap_or_else(|| panic!("{key}"));
        assert_eq!(list.len(), rows, "{key}");
        for row in list {
            for f in fields {
                assert!(row[*f].is_number(), "{key}.{f}");
            }
        }
    }
    // The figure and the rotation bound, through the report.
    let phong = json["phong"].as_array().unwrap();
    let e20 = phong
        .iter()
        .find(|r| r["exponent"] == 20 && r["theta_o_deg"] == 0.0)
        .unwrap();
    assert!((e20["rel_l2_error"].as_f64().unwrap() - 0.1833).abs() < 1e-4);
    assert!(report.rotation.iter().all(|r| r.operator_error <= 2e-3));
    assert!(report.orthonormality[0].max_error < 1e-10);
    let text = report.to_string();
    for part in ["(a)", "(b)", "(c)", "e=20", "a=0.1"] {
        assert!(text.contains(part), "{part}");
    }
    // Out-of-range band counts are refused with a message naming the option.
    for bad in [0usize, 1, 11] {
        let e = accuracy_report(Some(bad)).unwrap_err();
        assert_eq!(e, HshError::BandsOutOfRange(bad));
        assert!(e.to_string().contains("--bands"));
    }
}
