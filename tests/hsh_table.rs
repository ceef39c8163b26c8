//! BRDF HSH tables (issue 4): shading by a dot product equals direct
//! integration of L·f·cos to the table's stated accuracy, and the tables'
//! Phong truncation errors agree with `radcache hsh accuracy`.

use glam::{DVec3, Vec3};
use radcache::brdf::hsh_table::{truncation_errors_at, HshBrdfTable};
use radcache::brdf::{AnyBrdf, GgxConductor, ModifiedPhong, Ward};
use radcache::color::Rgb;
use radcache::hsh::accuracy::{lobe_quadrature, phong_lobe, truncation_errors, PHONG_EXPONENTS};
use radcache::hsh::basis::eval_basis_f64;
use radcache::hsh::quadrature::HemisphereQuadrature;
use radcache::hsh::{Coefficients, RgbCoefficients, MAX_COEFFICIENTS};

/// A smooth incident radiance with some angular structure (a broad lobe).
fn radiance(w: DVec3) -> f64 {
    let d = DVec3::new(0.4, -0.3, 0.866).normalize();
    0.3 + 0.4 * w.x + 0.2 * w.z * w.z + 1.5 * (-(w - d).length_squared() / 0.35).exp()
}

fn fine() -> HemisphereQuadrature {
    HemisphereQuadrature::gauss_legendre_sqrt_cos(160, 480)
}

/// Σ λ_i f_i(wo) from the table equals ∫ L f cos dωi by direct quadrature up
/// to a bound derived per case: by Cauchy–Schwarz the truncation part of the
/// error is |⟨L − PL, g − Pg⟩| ≤ ‖L − PL‖·‖g − Pg‖ (g = f·cos at wo, P the
/// 10-band projection, both norms measured here by quadrature), plus the
/// table's own error — linear interpolation between θo nodes 1.4° apart and
/// f32 storage — allowed as 0.5 % of the result (measured ≤ 0.1 %).
#[test]
fn dot_product_equals_direct_integration() {
    let q = fine();
    // λ of L for 10 bands, and ‖L − PL‖.
    let mut lambda = [0.0f64; MAX_COEFFICIENTS];
    for &(d, w) in &q.nodes {
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(d);
        let l = radiance(d);
        for (c, b) in lambda.iter_mut().zip(h.iter()) {
            *c += w * l * b;
        }
    }
    let l_norm2 = q.integrate(|d| radiance(d).powi(2));
    let l_res = (l_norm2 - lambda.iter().map(|c| c * c).sum::<f64>())
        .max(0.0)
        .sqrt();
    let mut incident = RgbCoefficients::<MAX_COEFFICIENTS>::default();
    for ch in &mut incident.channels {
        *ch = Coefficients(lambda.map(|v| v as f32));
    }
    let brdfs: [(&str, AnyBrdf); 3] = [
        (
            "phong e=20",
            ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.6), 20.0).into(),
        ),
        (
            "ggx α=0.3",
            GgxConductor::new(Rgb::new(0.9, 0.7, 0.3), 0.3).into(),
        ),
        (
            "ward αx=0.2 αy=0.5",
            Ward::new(Rgb::splat(0.1), Rgb::splat(0.5), 0.2, 0.5).into(),
        ),
    ];
    for (name, brdf) in brdfs {
        let table = HshBrdfTable::bake(&brdf, 10);
        for theta_deg in [0.0f64, 25.0, 50.0, 70.0] {
            for phi in [0.0f64, 1.1, 2.5] {
                let t = theta_deg.to_radians();
                let wo = DVec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos());
                let wo32 = wo.as_vec3();
                let shaded = table.shade::<MAX_COEFFICIENTS>(wo32, &incident);
                let errors = truncation_errors_at(&brdf, wo32);
                for ch in 0..3 {
                    let g = |d: DVec3| f64::from(brdf.eval(wo32, d.as_vec3())[ch]) * d.z;
                    let direct = q.integrate(|d| radiance(d) * g(d));
                    let g_norm = q.integrate(|d| g(d).powi(2)).sqrt();
                    let bound = l_res * errors[ch][9] * g_norm + 0.005 * direct.abs();
                    let err = (f64::from(shaded[ch]) - direct).abs();
                    assert!(
                        err <= bound,
                        "{name} θo {theta_deg}° φo {phi} ch {ch}: table {} direct {direct} (error {err:.2e} > bound {bound:.2e})",
                        shaded[ch]
                    );
                }
            }
        }
    }
}

/// The table's per-θo truncation errors of the normalised Phong lobe (kd = 0,
/// ks = 1) equal the HSH accuracy report's (same lobe, an independent
/// quadrature: Gauss–Legendre in √cos θ, 96 × 384) to 2 % relative at every
/// band count where the error exceeds 1e-3 (below, both are at the
/// quadratures' resolution).
#[test]
fn phong_errors_agree_with_accuracy_report() {
    let report_rule = lobe_quadrature();
    for e in PHONG_EXPONENTS {
        let brdf: AnyBrdf = ModifiedPhong::new(Rgb::ZERO, Rgb::ONE, e as f32).into();
        for theta_deg in [0.0f64, 45.0, 70.0] {
            let t = theta_deg.to_radians();
            let wo = Vec3::new(t.sin() as f32, 0.0, t.cos() as f32);
            let table = truncation_errors_at(&brdf, wo)[0];
            let report = truncation_errors(&report_rule, phong_lobe(f64::from(e), t));
            for n in 2..=10 {
                let (a, b) = (table[n - 1], report[n]);
                if b < 1e-3 {
                    continue;
                }
                assert!(
                    (a - b).abs() <= 0.02 * b,
                    "e {e} θo {theta_deg}° n {n}: table {a:.5} vs report {b:.5}"
                );
            }
        }
    }
}
