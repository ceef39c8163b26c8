//! `radcache hsh …`: the HSH accuracy report ([`crate::hsh::accuracy_report`])
//! and micro-benchmarks of the HSH kernels the radiance cache calls per
//! gather, per record and per lookup, and of the BRDF tables it shades with
//! ([`benchmark`]).
//!
//! Each figure is the median over 7 repetitions of a timed batch
//! (std::time::Instant, inputs and results through `std::hint::black_box`),
//! divided by the batch size: nanoseconds per call on one thread.

use std::hint::black_box;
use std::time::Instant;

use glam::{DVec3, Vec2, Vec3};
use serde_json::{json, Value};

use crate::brdf::hsh_table::HshBrdfTable;
use crate::brdf::{AnyBrdf, GgxConductor};
use crate::cli::HshCommand;
use crate::color::Rgb;
use crate::error::Error;
use crate::hsh::basis::{eval_basis, eval_basis_f64, eval_recurrence};
use crate::hsh::projection::{stratum_direction, StrataProjector};
use crate::hsh::rotation::{tilt_table, EulerZyz, Rotation, TiltQuadrature, TiltTable};
use crate::hsh::{accuracy_report, Coefficients, RgbCoefficients, MAX_COEFFICIENTS};

const REPETITIONS: usize = 7;

/// Run one `hsh` subcommand: the accuracy report (table or JSON) or the
/// benchmark figures (pretty JSON).
pub fn run(command: &HshCommand) -> Result<(), Error> {
    match command {
        HshCommand::Accuracy { bands, json } => {
            let report = accuracy_report(*bands).map_err(|e| Error::Usage(e.to_string()))?;
            if *json {
                println!("{}", report.to_json());
            } else {
                println!("{report}");
            }
        }
        HshCommand::Bench => println!("{:#}", benchmark()),
    }
    Ok(())
}

/// Median over [`REPETITIONS`] of the ns per call of `batch` calls of `f`.
fn time_ns(batch: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut samples: Vec<f64> = (0..REPETITIONS)
        .map(|_| {
            let start = Instant::now();
            for k in 0..batch {
                f(k);
            }
            start.elapsed().as_secs_f64() * 1e9 / batch as f64
        })
        .collect();
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[REPETITIONS / 2]
}

/// A few hundred unit directions of the upper hemisphere.
fn directions() -> Vec<Vec3> {
    (0..256)
        .map(|k| stratum_direction(k / 16, k % 16, 16, 16, Vec2::new(0.37, 0.61)))
        .collect()
}

fn basis_figures<const N2: usize>(dirs: &[Vec3]) -> Value {
    let count = dirs.len();
    let bands = Coefficients::<N2>::BANDS;
    let fast_f32 = time_ns(20_000, |k| {
        black_box(eval_basis::<N2>(black_box(dirs[k % count])));
    });
    let dirs64: Vec<DVec3> = dirs.iter().map(|d| d.as_dvec3()).collect();
    let fast_f64 = time_ns(20_000, |k| {
        black_box(eval_basis_f64::<N2>(black_box(dirs64[k % count])));
    });
    let mut out32 = [0.0f32; MAX_COEFFICIENTS];
    let recurrence_f32 = time_ns(20_000, |k| {
        let d = black_box(dirs[k % count]);
        eval_recurrence(bands, d.x, d.y, d.z, &mut out32);
        black_box(&out32);
    });
    let mut out64 = [0.0f64; MAX_COEFFICIENTS];
    let recurrence_f64 = time_ns(20_000, |k| {
        let d = black_box(dirs64[k % count]);
        eval_recurrence(bands, d.x, d.y, d.z, &mut out64);
        black_box(&out64);
    });
    json!({
        "fast_f32": fast_f32, "fast_f64": fast_f64,
        "recurrence_f32": recurrence_f32, "recurrence_f64": recurrence_f64,
    })
}

fn projection_figure<const N2: usize>() -> f64 {
    // One 16 × 32 gather: jittered equal-solid-angle strata, RGB radiance.
    let samples: Vec<(Vec3, Rgb)> = (0..16 * 32)
        .map(|k| {
            let d = stratum_direction(k / 32, k % 32, 16, 32, Vec2::new(0.3, 0.7));
            (d, Rgb::new(d.x.abs(), d.y.abs(), d.z))
        })
        .collect();
    time_ns(200, |_| {
        let mut p = StrataProjector::<N2>::new();
        for &(d, v) in black_box(&samples) {
            p.add(d, v);
        }
        black_box(p.finish(samples.len()));
    })
}

fn rotation_figure<const N2: usize>() -> f64 {
    let mut record = RgbCoefficients::<N2>::default();
    for (c, channel) in record.channels.iter_mut().enumerate() {
        for (i, v) in channel.0.iter_mut().enumerate() {
            *v = 1.0 / (1.0 + i as f32 + c as f32);
        }
    }
    let angles = EulerZyz {
        alpha: 0.7,
        beta: 12.3f32.to_radians(),
        gamma: -1.9,
    };
    // Prepare the rotation (frames → table interval, multiple angles) and
    // apply it, as the cache does once per record and lookup.
    time_ns(20_000, |_| {
        let r = Rotation::new(black_box(angles)).expect("inside the table");
        black_box(r.apply_rgb(black_box(&record)));
    })
}

/// ns per shading lookup `Σ λ_i f_i(wo)` from a baked BRDF table: θo
/// interpolation, the z-rotation by φo and the RGB dot product; plus the
/// bake time (s, all threads) and table size (bytes) of that table.
fn brdf_table_figures<const N2: usize>() -> Value {
    let brdf: AnyBrdf = GgxConductor::new(Rgb::new(0.9, 0.7, 0.3), 0.3).into();
    let start = Instant::now();
    let table = HshBrdfTable::bake(&brdf, Coefficients::<N2>::BANDS);
    let bake_s = start.elapsed().as_secs_f64();
    let mut incident = RgbCoefficients::<N2>::default();
    for (c, channel) in incident.channels.iter_mut().enumerate() {
        for (i, v) in channel.0.iter_mut().enumerate() {
            *v = 1.0 / (1.0 + i as f32 + c as f32);
        }
    }
    let dirs = directions();
    let count = dirs.len();
    let shade_ns = time_ns(20_000, |k| {
        black_box(table.shade::<N2>(black_box(dirs[k % count]), black_box(&incident)));
    });
    json!({"shade_ns": shade_ns, "bake_s": bake_s, "table_bytes": table.size_bytes()})
}

/// Measure the HSH kernels; returns one JSON object of ns per call:
/// `basis_eval_ns` (n = 6, 10; fast path and recurrence, f32 and f64),
/// `projection_16x32_rgb_ns` (one gather of 512 strata, RGB, n = 6, 10),
/// `rotation_rgb_ns` (one record, three channels: Rz + interpolated tilt + Rz,
/// including its preparation from Euler angles), `brdf_table_ggx_alpha_0_3`
/// (shading ns per lookup incl. the z-rotation, bake seconds, table bytes,
/// n = 6, 10), and the one-off
/// `tilt_table_build_s` (all 91 tilts at 10 bands, all threads). Takes a few
/// seconds.
pub fn benchmark() -> Value {
    let dirs = directions();
    // Warm the shared table so rotation timings exclude the build.
    let _ = tilt_table();
    let build_start = Instant::now();
    black_box(TiltTable::build(TiltQuadrature::DEFAULT));
    let build_s = build_start.elapsed().as_secs_f64();
    json!({
        "basis_eval_ns": {
            "n6": basis_figures::<36>(&dirs),
            "n10": basis_figures::<100>(&dirs),
        },
        "projection_16x32_rgb_ns": {
            "n6": projection_figure::<36>(),
            "n10": projection_figure::<100>(),
        },
        "rotation_rgb_ns": {
            "n6": rotation_figure::<36>(),
            "n10": rotation_figure::<100>(),
        },
        "tilt_table_build_s": build_s,
        "brdf_table_ggx_alpha_0_3": {
            "n6": brdf_table_figures::<36>(),
            "n10": brdf_table_figures::<100>(),
        },
        "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "method": "median of 7 timed batches, ns per call on one thread (table build: all threads)",
    })
}
