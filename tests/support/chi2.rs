//! Chi-square goodness-of-fit test of a direction sampler against its claimed
//! density, in the manner of Mitsuba 3's `chi2.py` (W. Jakob et al.).
//!
//! 1. Draw `samples` directions with the sampler; bin them on a regular
//!    (θ, φ) grid over the upper hemisphere, θ ∈ [0, π/2] from +z, φ ∈ [0, 2π)
//!    from +x. Rejected draws (`None`) go to one extra "invalid" cell, so the
//!    cells partition every outcome of a draw and the counts are multinomial.
//! 2. Integrate the pdf over each bin by adaptive 5×5-point Gauss–Legendre
//!    quadrature ([`integrate_rectangle`]; the pdfs tested are smooth inside
//!    the open hemisphere, so the rule converges geometrically) to 1e-10
//!    absolute + 1e-6 relative per cell, and multiply by `samples`: the
//!    expected counts. The invalid cell expects
//!    samples · (1 − ∫ pdf), the mass a sampler loses below the horizon.
//! 3. Sort cells by expected count and pool those below 5 (the usual validity
//!    condition of Pearson's approximation) until each pool expects ≥ 5.
//! 4. Pearson's statistic Σ (O − E)²/E with (cells − 1) degrees of freedom; the
//!    p-value is the chi-square survival function (`statrs`). The caller
//!    rejects when p < its significance, Šidák-corrected for the number of
//!    tests run ([`sidak`]).
//!
//! Any sample in a direction cell whose expected count is exactly zero, or a
//! `Some` direction at or below the horizon, fails outright.

use glam::Vec3;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::{FRAC_PI_2, PI};

use super::Pcg32;

/// Expected count below which cells are pooled (Mitsuba 3 uses 5 as well).
const POOL_THRESHOLD: f64 = 5.0;

/// Absolute quadrature tolerance per cell for the pdf integrals: 1e-10 × 10⁶
/// samples = 1e-4 expected counts per cell, < 1 count over all cells.
const PDF_TOLERANCE: f64 = 1e-10;

/// Gauss–Legendre nodes on [−1, 1] (5 points; Abramowitz & Stegun 25.4.30).
const GAUSS_NODES: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
/// The matching Gauss–Legendre weights (sum 2).
const GAUSS_WEIGHTS: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    128.0 / 225.0,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

/// Per-test significance that keeps the family-wise error rate at `family`
/// over `tests` independent tests (Šidák 1967): 1 − (1 − family)^(1/tests).
pub fn sidak(family: f64, tests: usize) -> f64 {
    1.0 - (1.0 - family).powf(1.0 / tests as f64)
}

/// Unit direction of spherical angles (θ from +z, φ from +x), as f32.
pub fn direction(theta: f64, phi: f64) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new((st * cp) as f32, (st * sp) as f32, ct as f32)
}

/// A regular (θ, φ) grid over the upper hemisphere.
#[derive(Clone, Copy, Debug)]
pub struct HemisphereGrid {
    pub theta_bins: usize,
    pub phi_bins: usize,
}

impl HemisphereGrid {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.theta_bins * self.phi_bins
    }

    /// Cell of a direction with z > 0 (index θ-major).
    pub fn cell(&self, w: Vec3) -> usize {
        let (x, y, z) = (w.x as f64, w.y as f64, w.z as f64);
        let theta = (x * x + y * y).sqrt().atan2(z);
        let phi = y.atan2(x).rem_euclid(2.0 * PI);
        let i = ((theta / FRAC_PI_2 * self.theta_bins as f64) as usize).min(self.theta_bins - 1);
        let j = ((phi / (2.0 * PI) * self.phi_bins as f64) as usize).min(self.phi_bins - 1);
        i * self.phi_bins + j
    }

    /// (θ0, θ1, φ0, φ1) of a cell.
    pub fn bounds(&self, cell: usize) -> (f64, f64, f64, f64) {
        let (i, j) = (cell / self.phi_bins, cell % self.phi_bins);
        let dt = FRAC_PI_2 / self.theta_bins as f64;
        let dp = 2.0 * PI / self.phi_bins as f64;
        (
            i as f64 * dt,
            (i + 1) as f64 * dt,
            j as f64 * dp,
            (j + 1) as f64 * dp,
        )
    }

    /// ∫_cell f(ω) dω for every cell, each to an absolute accuracy of about
    /// `tolerance` (see [`integrate_rectangle`]).
    pub fn integrate(&self, f: impl Fn(Vec3) -> f64, tolerance: f64) -> Vec<f64> {
        (0..self.len())
            .map(|cell| {
                let (t0, t1, p0, p1) = self.bounds(cell);
                integrate_rectangle(&f, [t0, t1, p0, p1], tolerance)
            })
            .collect()
    }

    /// ∫ f dω over the hemisphere, each cell to about `tolerance`.
    pub fn integrate_total(&self, f: impl Fn(Vec3) -> f64, tolerance: f64) -> f64 {
        self.integrate(f, tolerance).iter().sum()
    }
}

/// 5×5-point Gauss–Legendre product rule for ∫∫ f(θ, φ) sin θ dθ dφ over the
/// rectangle [θ0, θ1] × [φ0, φ1].
fn gauss_rectangle(f: &impl Fn(Vec3) -> f64, [t0, t1, p0, p1]: [f64; 4]) -> f64 {
    let (tm, th) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
    let (pm, ph) = (0.5 * (p0 + p1), 0.5 * (p1 - p0));
    let mut sum = 0.0;
    for (xt, wt) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS) {
        let theta = tm + th * xt;
        let sin_theta = theta.sin();
        for (xp, wp) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS) {
            sum += wt * wp * sin_theta * f(direction(theta, pm + ph * xp));
        }
    }
    sum * th * ph
}

/// Adaptive quadrature over a (θ, φ) rectangle: compare the 5×5 rule on the
/// rectangle with the sum of the rule on its four quarters, and recurse into
/// the quarters (half the tolerance each, at most [`MAX_DEPTH`] levels) until
/// they agree to `tolerance` + [`RELATIVE_TOLERANCE`] × the value. The rule converges geometrically on smooth
/// integrands, so the returned (finer) value is far more accurate than the
/// difference; only cells that resolve a sharp lobe badly are refined — a GGX
/// lobe at grazing θo is narrower in φ than a grid cell.
pub fn integrate_rectangle(f: &impl Fn(Vec3) -> f64, rectangle: [f64; 4], tolerance: f64) -> f64 {
    fn refine(
        f: &impl Fn(Vec3) -> f64,
        [t0, t1, p0, p1]: [f64; 4],
        whole: f64,
        tolerance: f64,
        depth: u32,
    ) -> f64 {
        let (tm, pm) = (0.5 * (t0 + t1), 0.5 * (p0 + p1));
        let quarters = [
            [t0, tm, p0, pm],
            [t0, tm, pm, p1],
            [tm, t1, p0, pm],
            [tm, t1, pm, p1],
        ];
        let values = quarters.map(|q| gauss_rectangle(f, q));
        let sum: f64 = values.iter().sum();
        if depth >= MAX_DEPTH || (sum - whole).abs() <= tolerance + RELATIVE_TOLERANCE * sum.abs() {
            return sum;
        }
        quarters
            .iter()
            .zip(values)
            .map(|(&q, v)| refine(f, q, v, 0.5 * tolerance, depth + 1))
            .sum()
    }
    refine(f, rectangle, gauss_rectangle(f, rectangle), tolerance, 0)
}

/// Relative part of the tolerance of [`integrate_rectangle`]: ten times the
/// rounding noise of f32 integrands (≈ 1e-7), below which refining cannot
/// converge; 1e-6 of a cell expecting 10⁵ samples is 0.1 of a count.
const RELATIVE_TOLERANCE: f64 = 1e-6;

/// Deepest subdivision of [`integrate_rectangle`] (a cell split 2⁸ ways per axis).
const MAX_DEPTH: u32 = 8;

/// One chi-square test configuration.
#[derive(Clone, Copy, Debug)]
pub struct Chi2Test {
    pub grid: HemisphereGrid,
    /// Number of draws.
    pub samples: usize,
    /// Seed of the [`Pcg32`] handed to the sampler.
    pub seed: u64,
}

/// Outcome of [`Chi2Test::run`].
#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    /// Pearson's statistic over the pooled cells.
    pub statistic: f64,
    /// Degrees of freedom (pooled cells − 1).
    pub dof: usize,
    /// P(χ²_dof ≥ statistic).
    pub p_value: f64,
    /// ∫ pdf over the hemisphere (quadrature).
    pub pdf_integral: f64,
    /// Draws that returned `None`.
    pub invalid_observed: u64,
    /// samples · (1 − ∫ pdf), clamped to ≥ 0.
    pub invalid_expected: f64,
    /// Hard failures (samples where the expected count is zero, directions
    /// below the horizon); empty when none.
    pub errors: Vec<String>,
    /// The cells contributing most to the statistic, for the failure message.
    pub worst_cells: Vec<String>,
}

impl Chi2Outcome {
    /// True when there is no hard failure and p ≥ `significance`.
    pub fn accepts(&self, significance: f64) -> bool {
        self.errors.is_empty() && self.p_value >= significance
    }

    /// One-paragraph summary for test messages.
    pub fn summary(&self) -> String {
        format!(
            "χ² = {:.1}, dof = {}, p = {:.3e}, ∫pdf = {:.6}, invalid {} (expected {:.1}){}{}",
            self.statistic,
            self.dof,
            self.p_value,
            self.pdf_integral,
            self.invalid_observed,
            self.invalid_expected,
            if self.errors.is_empty() {
                String::new()
            } else {
                format!("; errors: {}", self.errors.join("; "))
            },
            if self.worst_cells.is_empty() {
                String::new()
            } else {
                format!("; worst cells: {}", self.worst_cells.join(", "))
            },
        )
    }
}

impl Chi2Test {
    /// Run the test: `sample` draws one direction (or `None`) from the
    /// generator; `pdf` is the density it claims, per steradian.
    pub fn run(
        &self,
        mut sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
        pdf: impl Fn(Vec3) -> f64,
    ) -> Chi2Outcome {
        let grid = self.grid;
        let mut errors = Vec::new();

        // 1. Observed counts; the last cell is "invalid".
        let mut observed = vec![0u64; grid.len() + 1];
        let mut below = 0u64;
        let mut rng = Pcg32::new(self.seed, 0x00c0_ffee);
        for _ in 0..self.samples {
            match sample(&mut rng) {
                Some(w) if w.z > 0.0 && w.is_finite() => observed[grid.cell(w)] += 1,
                Some(_) => below += 1,
                None => observed[grid.len()] += 1,
            }
        }
        if below > 0 {
            errors.push(format!(
                "{below} samples at or below the horizon (or not finite) were returned"
            ));
        }

        // 2. Expected counts.
        let integrals = grid.integrate(&pdf, PDF_TOLERANCE);
        let pdf_integral: f64 = integrals.iter().sum();
        let n = self.samples as f64;
        let mut expected: Vec<f64> = integrals.iter().map(|i| i * n).collect();
        expected.push((n * (1.0 - pdf_integral)).max(0.0));

        // Samples where nothing is expected: the sampler has support the pdf lacks.
        // (The invalid cell is exempt: its expectation is a difference of two
        // numbers near 1 and is pooled like any small cell.)
        for (cell, (&o, &e)) in observed.iter().zip(&expected).enumerate().take(grid.len()) {
            if e == 0.0 && o > 0 {
                errors.push(format!(
                    "{o} samples in {} where the pdf integrates to 0",
                    describe(&grid, cell)
                ));
            }
        }

        // 3. Pool low-expectation cells, smallest first.
        let mut order: Vec<usize> = (0..expected.len()).collect();
        order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
        let mut cells: Vec<(f64, f64, Option<usize>)> = Vec::new(); // (observed, expected, cell if unpooled)
        let (mut pool_o, mut pool_e) = (0.0, 0.0);
        for &c in &order {
            let (o, e) = (observed[c] as f64, expected[c]);
            if e == 0.0 && o == 0.0 {
                continue;
            }
            if e < POOL_THRESHOLD {
                pool_o += o;
                pool_e += e;
                if pool_e >= POOL_THRESHOLD {
                    cells.push((pool_o, pool_e, None));
                    pool_o = 0.0;
                    pool_e = 0.0;
                }
            } else {
                cells.push((o, e, Some(c)));
            }
        }
        // A remainder pool that never reached the threshold joins the last pool,
        // or, when there is none, the cell with the smallest expectation (the
        // first unpooled one: cells are visited in increasing order).
        if pool_e > 0.0 || pool_o > 0.0 {
            let target = match cells.iter().rposition(|c| c.2.is_none()) {
                Some(last) => Some(last),
                None => (!cells.is_empty()).then_some(0),
            };
            match target {
                Some(k) => {
                    cells[k].0 += pool_o;
                    cells[k].1 += pool_e;
                    cells[k].2 = None;
                }
                None => cells.push((pool_o, pool_e.max(f64::MIN_POSITIVE), None)),
            }
        }

        // 4. Pearson's statistic and its p-value.
        let contributions: Vec<f64> = cells
            .iter()
            .map(|&(o, e, _)| (o - e) * (o - e) / e)
            .collect();
        let statistic: f64 = contributions.iter().sum();
        let dof = cells.len().saturating_sub(1);
        let p_value = if dof == 0 {
            errors.push("fewer than two cells after pooling".into());
            0.0
        } else {
            ChiSquared::new(dof as f64)
                .map(|d| d.sf(statistic))
                .unwrap_or(0.0)
        };

        let mut ranked: Vec<usize> = (0..cells.len()).collect();
        ranked.sort_by(|&a, &b| contributions[b].total_cmp(&contributions[a]));
        let worst_cells = ranked
            .iter()
            .take(4)
            .map(|&k| {
                let (o, e, c) = cells[k];
                let place = c.map_or_else(|| "a pooled cell".to_string(), |c| describe(&grid, c));
                format!("{place}: observed {o}, expected {e:.1}")
            })
            .collect();

        Chi2Outcome {
            statistic,
            dof,
            p_value,
            pdf_integral,
            invalid_observed: observed[grid.len()],
            invalid_expected: expected[grid.len()],
            errors,
            worst_cells,
        }
    }
}

/// Human-readable name of a cell (angles in degrees).
fn describe(grid: &HemisphereGrid, cell: usize) -> String {
    if cell == grid.len() {
        return "the invalid-sample cell".into();
    }
    let (t0, t1, p0, p1) = grid.bounds(cell);
    format!(
        "θ ∈ [{:.1}°, {:.1}°], φ ∈ [{:.1}°, {:.1}°]",
        t0.to_degrees(),
        t1.to_degrees(),
        p0.to_degrees(),
        p1.to_degrees()
    )
}
