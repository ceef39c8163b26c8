//! `radcache validate SCENE --frames A..B`: an animation's runs against
//! per-frame references — the path tracer at each `--path-spp`, and each
//! cache of `--caches` twice, temporal (carried from frame to frame as
//! `render --frames` carries it, `--refresh`) and fresh per frame — with
//! each run's relMSE per frame, its flicker and low-pass flicker
//! ([`crate::compare::flicker`], 8 × 8 blocks) and its time per frame.
//!
//! The references are path-traced at `--reference-spp` with a seed of their
//! own (their noise is independent of the runs'), or read from
//! `--reference` with a run of `#` for the frame number.

use std::time::Instant;

use serde_json::json;

use super::prepare::prepare;
use super::render::{from_carry, into_carry, Carry};
use crate::cli::ValidateArgs;
use crate::compare;
use crate::error::Error;
use crate::image_io::{self, Image};
use crate::integrators::{cache_file, render_with_report};
use crate::settings::{IntegratorKind, RenderSettings};

/// Block size of the low-pass flicker.
const FLICKER_BOX: usize = 8;

/// One run over the frames.
struct FrameRun {
    name: String,
    images: Vec<Image>,
    seconds: Vec<f64>,
}

/// How a run renders a frame.
#[derive(Clone, Copy)]
enum Mode {
    Path(u32),
    Temporal(IntegratorKind),
    Fresh(IntegratorKind),
}

pub fn run(args: &ValidateArgs, spec: &str) -> Result<(), Error> {
    use super::sequence::{frame_path, parse_frames};
    let (first, last) = parse_frames(spec).map_err(Error::Usage)?;
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Error::Usage(format!("--fps {}: must be > 0", args.fps)));
    }
    let references: Option<Vec<std::path::PathBuf>> = match &args.reference {
        Some(pattern) => Some(
            (first..=last)
                .map(|f| {
                    frame_path(pattern, f).map_err(Error::Usage)?.ok_or_else(|| {
                        Error::Usage(format!(
                            "--reference {}: --frames needs a run of # in the name for the frame number",
                            pattern.display()
                        ))
                    })
                })
                .collect::<Result<_, _>>()?,
        ),
        None => None,
    };
    let mut modes: Vec<Mode> = args.path_spp.iter().map(|&s| Mode::Path(s)).collect();
    for &c in &args.caches {
        modes.push(Mode::Temporal(c));
        modes.push(Mode::Fresh(c));
    }
    let mut runs: Vec<FrameRun> = modes
        .iter()
        .map(|m| FrameRun {
            name: match m {
                Mode::Path(spp) => format!("path {spp} spp"),
                Mode::Temporal(c) => format!("{} temporal", c.name()),
                Mode::Fresh(c) => format!("{} fresh", c.name()),
            },
            images: Vec::new(),
            seconds: Vec::new(),
        })
        .collect();
    let mut carries: Vec<Option<Carry>> = modes
        .iter()
        .map(|m| matches!(m, Mode::Temporal(_)).then(|| Carry::new(args.refresh)))
        .collect();
    let mut reference_images = Vec::new();
    let mut require_animation = true;
    for (i, frame) in (first..=last).enumerate() {
        let mut options = args.options.clone();
        options.time = (f64::from(frame) / args.fps) as f32;
        let prepared = prepare(&args.scene, &options)?;
        let (scene, camera, settings) = (&prepared.scene, &prepared.camera, &prepared.settings);
        if require_animation && scene.animation.count == 0 {
            return Err(Error::File {
                path: args.scene.clone(),
                message: "has no animations: --frames needs one".into(),
            });
        }
        require_animation = false;
        let reference = match &references {
            Some(paths) => {
                let image = image_io::read_exr(&paths[i])?;
                if (image.width, image.height) != (settings.width, settings.height) {
                    return Err(Error::Usage(format!(
                        "{}: reference is {}x{}, the render is {}x{}",
                        paths[i].display(),
                        image.width,
                        image.height,
                        settings.width,
                        settings.height
                    )));
                }
                image
            }
            None => {
                let s = RenderSettings {
                    integrator: IntegratorKind::Path,
                    spp: args.reference_spp,
                    seed: settings.seed.wrapping_add(0x5eed),
                    ..settings.clone()
                };
                render_with_report(scene, camera, &s, false).0.image
            }
        };
        reference_images.push(reference);
        for ((mode, run), carry) in modes.iter().zip(&mut runs).zip(&mut carries) {
            let start = Instant::now();
            let image = match *mode {
                Mode::Path(spp) => {
                    let s = RenderSettings {
                        integrator: IntegratorKind::Path,
                        spp,
                        ..settings.clone()
                    };
                    render_with_report(scene, camera, &s, false).0.image
                }
                Mode::Fresh(kind) => {
                    let s = RenderSettings {
                        integrator: kind,
                        ..settings.clone()
                    };
                    render_with_report(scene, camera, &s, false).0.image
                }
                Mode::Temporal(kind) => {
                    let s = RenderSettings {
                        integrator: kind,
                        ..settings.clone()
                    };
                    let carry = carry.as_mut().expect("temporal runs carry");
                    let (input, step) = from_carry(carry, scene, camera, &s);
                    let plan = cache_file::plan(&s, 0, cache_file::FillScope::Complete)
                        .map_err(Error::Usage)?;
                    let (out, report) =
                        cache_file::run_cached(scene, camera, &s, false, input, &plan, true, step);
                    into_carry(carry, report, scene, camera, &s);
                    out.ok_or_else(|| Error::Usage("the final pass did not run".into()))?
                        .image
                }
            };
            run.seconds.push(start.elapsed().as_secs_f64());
            run.images.push(image);
        }
        if !args.json {
            eprintln!("frame {frame} done");
        }
    }
    report(args, &runs, &reference_images, (first, last))
}

/// The table or JSON of the runs.
fn report(
    args: &ValidateArgs,
    runs: &[FrameRun],
    references: &[Image],
    (first, last): (u32, u32),
) -> Result<(), Error> {
    let err = |e| Error::Usage(format!("compare: {e}"));
    let mut rows = Vec::new();
    for r in runs {
        let relmse: Vec<f64> = r
            .images
            .iter()
            .zip(references)
            .map(|(i, reference)| compare::compare(i, reference).map(|m| m.relmse))
            .collect::<Result<_, _>>()
            .map_err(err)?;
        let flicker = compare::flicker(&r.images, references, 1).map_err(err)?;
        let lowpass = compare::flicker(&r.images, references, FLICKER_BOX).map_err(err)?;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let after_first = if r.seconds.len() > 1 {
            mean(&r.seconds[1..])
        } else {
            mean(&r.seconds)
        };
        rows.push(json!({
            "run": r.name,
            "relmse": relmse,
            "mean_relmse": mean(&relmse),
            "flicker": flicker,
            "flicker_lowpass": lowpass,
            "seconds": r.seconds,
            "seconds_first": r.seconds.first(),
            "seconds_per_frame_after_first": after_first,
        }));
    }
    if args.json {
        println!(
            "{}",
            json!({ "scene": args.scene.display().to_string(), "frames": [first, last],
                    "fps": args.fps, "refresh": args.refresh, "runs": rows })
        );
        return Ok(());
    }
    println!(
        "{}, frames {first}..{last} at {} fps (refresh {})",
        args.scene.display(),
        args.fps,
        args.refresh
    );
    println!(
        "{:<28} {:>11} {:>11} {:>11} {:>9} {:>9}",
        "run", "mean relMSE", "flicker", "flicker/8x8", "s frame0", "s/frame"
    );
    for r in &rows {
        println!(
            "{:<28} {:>11.4e} {:>11.4e} {:>11.4e} {:>9.3} {:>9.3}",
            r["run"].as_str().unwrap_or(""),
            r["mean_relmse"].as_f64().unwrap_or(f64::NAN),
            r["flicker"].as_f64().unwrap_or(f64::NAN),
            r["flicker_lowpass"].as_f64().unwrap_or(f64::NAN),
            r["seconds_first"].as_f64().unwrap_or(f64::NAN),
            r["seconds_per_frame_after_first"]
                .as_f64()
                .unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
