//! Tangent-space normal maps (glTF 2.0 §3.9.3 `normalTexture`, §3.7.2.1
//! TANGENT): the mapped shading normal at a hit, and the corrections that keep
//! it consistent with the geometry.
//!
//! # The mapping (glTF 2.0)
//! With the interpolated unit vertex normal n, the interpolated tangent t
//! (Gram–Schmidt against n) and the bitangent b = (n × t) · w (w = ±1, the
//! TANGENT's fourth component), a texel (r, g, b) ∈ [0, 1]³ encodes the
//! tangent-space normal m = ((2r − 1) s, (2g − 1) s, 2b − 1) (`scale` s on x
//! and y, as the spec defines it), and the shading normal is
//! normalize(m.x t + m.y b + m.z n). MikkTSpace tangents (Mikkelsen 2008),
//! which glTF prescribes when TANGENT is absent, come from the loader.
//!
//! # The corrections, and why
//! A mapped normal ignores the geometry, which breaks two things:
//! 1. *Light leaks*: a mapped normal below the geometric surface would take
//!    light from behind it. Such a normal is reflected into the geometric
//!    hemisphere across the tangent plane (Mitsuba 3 `normalmap`'s
//!    `flip_invalid_normals`).
//! 2. *Black fringes*: where the viewer is above the surface but below the
//!    mapped normal's horizon, or the mirror direction about the mapped normal
//!    points into the surface, every BRDF evaluates to zero or loses its lobe
//!    under the surface. Keller et al. ("The Iray Light Transport Simulation
//!    and Rendering System", arXiv:1705.01263, 2017, on shading normals) bend the normal so the
//!    mirror direction r of the view stays just above the geometric horizon:
//!    r′ = normalize(r_tangential + ε n_g), n′ = normalize(ω_o + r′). The view
//!    is then above n′ (ω_o · n′ > 0) and the specular peak stays visible; n′
//!    differs from the mapped normal only where the mapped normal would have
//!    rendered black. It depends on ω_o, so it is applied per hit (the camera
//!    ray's, each gather ray's), which is where radcache builds every shading
//!    frame; records and lookups of the caches use that frame.
//!
//! Rejected: Schüssler et al., "Microfacet-based Normal Mapping for Robust
//! Monte Carlo Path Tracing" (SIGGRAPH Asia 2017) is energy conserving but
//! turns every BRDF into a three-facet model, which the HSH tables of the
//! radiance cache cannot represent; plain use of the mapped normal (pbrt-v4)
//! leaves the black fringes.

use glam::Vec3;

/// Height of the corrected mirror direction above the geometric horizon
/// (cos of its angle to the horizon plane's normal): 0.01 ≈ 0.6°.
const HORIZON_EPSILON: f32 = 0.01;

/// The mapped shading normal from the interpolated unit normal `n`, tangent
/// `tangent` (any length) with bitangent sign `w`, the normal texture's
/// `texel` and the material's `scale`; `None` when the tangent frame is
/// degenerate (no tangent, or one along `n`), and the vertex normal stays.
#[inline]
pub fn mapped_normal(n: Vec3, tangent: Vec3, w: f32, texel: Vec3, scale: f32) -> Option<Vec3> {
    let t = (tangent - n * n.dot(tangent)).try_normalize()?;
    let b = n.cross(t) * if w < 0.0 { -1.0 } else { 1.0 };
    let m = Vec3::new(
        (2.0 * texel.x - 1.0) * scale,
        (2.0 * texel.y - 1.0) * scale,
        2.0 * texel.z - 1.0,
    );
    (t * m.x + b * m.y + n * m.z).try_normalize()
}

/// The mapped normal `mapped` made consistent with the geometric normal `ng`
/// (either orientation; the side of the vertex normal `ns` is the front) for
/// the view direction `wo` (toward the viewer): both corrections of the
/// module doc.
#[inline]
pub fn corrected(mapped: Vec3, ns: Vec3, ng: Vec3, wo: Vec3) -> Vec3 {
    let g = if ng.dot(ns) >= 0.0 { ng } else { -ng };
    // 1. Into the geometric hemisphere.
    let d = mapped.dot(g);
    let n = if d < 0.0 {
        mapped - 2.0 * d * g
    } else {
        mapped
    };
    // 2. Keller et al. 2017, on the side the viewer is on.
    let side = if wo.dot(g) >= 0.0 { 1.0 } else { -1.0 };
    let (n, g) = (n * side, g * side);
    let r = 2.0 * wo.dot(n) * n - wo;
    if r.dot(g) >= HORIZON_EPSILON {
        return n * side;
    }
    let tangential = r - r.dot(g) * g;
    let Some(r_fixed) = (tangential.normalize_or_zero() + HORIZON_EPSILON * g).try_normalize()
    else {
        return n * side;
    };
    (wo + r_fixed).try_normalize().unwrap_or(g) * side
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: Vec3 = Vec3::Y;

    /// The flat texel (0.5, 0.5, 1) keeps the vertex normal; a texel tilted
    /// along +x of tangent space tilts toward the tangent, along +y toward
    /// the bitangent n × t (w = +1) or away from it (w = −1).
    #[test]
    fn texels_map_as_the_spec_says() {
        let t = Vec3::X;
        let flat = mapped_normal(UP, t, 1.0, Vec3::new(0.5, 0.5, 1.0), 1.0).unwrap();
        assert!((flat - UP).length() < 1e-6);
        // m = (1, 0, 1)/√2 → halfway between n and t.
        let x = mapped_normal(UP, t, 1.0, Vec3::new(1.0, 0.5, 1.0), 1.0).unwrap();
        assert!((x - (UP + t).normalize()).length() < 1e-6, "{x}");
        let b = UP.cross(t); // −Z
        let y = mapped_normal(UP, t, 1.0, Vec3::new(0.5, 1.0, 1.0), 1.0).unwrap();
        assert!((y - (UP + b).normalize()).length() < 1e-6, "{y}");
        let mirrored = mapped_normal(UP, t, -1.0, Vec3::new(0.5, 1.0, 1.0), 1.0).unwrap();
        assert!(
            (mirrored - (UP - b).normalize()).length() < 1e-6,
            "{mirrored}"
        );
        // scale multiplies x and y only.
        let half = mapped_normal(UP, t, 1.0, Vec3::new(1.0, 0.5, 1.0), 0.5).unwrap();
        assert!(
            (half - (UP + 0.5 * t).normalize()).length() < 1e-6,
            "{half}"
        );
        // A tangent along n gives no frame.
        assert!(mapped_normal(UP, UP, 1.0, Vec3::ONE, 1.0).is_none());
    }

    /// A normal under the geometric surface is reflected above it; a view
    /// below the mapped horizon gets a normal it sees, inside the geometric
    /// hemisphere; a normal that needs neither is left exactly alone.
    #[test]
    fn corrections_leave_no_leak_and_no_fringe() {
        let below = Vec3::new(1.0, -0.2, 0.0).normalize();
        let wo = Vec3::new(0.0, 1.0, 0.3).normalize();
        let n = corrected(below, UP, UP, wo);
        assert!(n.dot(UP) > 0.0, "{n}");
        // Grazing view, mapped normal tilted away from the viewer.
        let tilted = Vec3::new(0.0, 0.5, -1.0).normalize();
        let wo = Vec3::new(0.0, 0.1, 1.0).normalize();
        assert!(wo.dot(tilted) < 0.0, "the case is a fringe");
        let n = corrected(tilted, UP, UP, wo);
        assert!(wo.dot(n) > 0.0 && n.dot(UP) > 0.0, "{n}");
        let r = 2.0 * wo.dot(n) * n - wo;
        assert!(
            (r.dot(UP) - HORIZON_EPSILON).abs() < 1e-3,
            "mirror direction {r}"
        );
        // Nothing to correct: bit-identical.
        let gentle = Vec3::new(0.1, 1.0, 0.0).normalize();
        let wo = Vec3::new(0.0, 1.0, 0.2).normalize();
        assert_eq!(corrected(gentle, UP, UP, wo), gentle);
        // Seen from behind (a double-sided surface): mirrored logic.
        let n = corrected(-tilted, -UP, UP, -Vec3::new(0.0, 0.1, 1.0).normalize());
        assert!(n.dot(-UP) > 0.0, "{n}");
    }
}
