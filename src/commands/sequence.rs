//! `radcache render --frames FIRST..LAST`: an animation rendered as a
//! sequence of stills, frame f at t = f / fps, each through the one-frame
//! render (`render.rs`) with its output names' `#` run replaced by the frame
//! number. Every check that needs no rendering — the range, the names, an
//! animation in the scene — happens before the first frame. The stats JSON
//! holds every frame's stats and the totals.
//!
//! Each frame loads the scene at its time t. With a cache integrator and
//! `--temporal on` (the default) the cache is carried in memory from frame to
//! frame ([`super::render::Carry`]): while the scene's appearance (topology,
//! materials, textures, lights: everything but the vertex positions) is
//! unchanged, the cache's records are refreshed for the motion since the
//! previous frame and the overture adds records only where coverage is
//! missing (`cache/temporal.rs`, which says what frame k depends on). A
//! changed appearance starts a fresh cache.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use super::render::Carry;
use super::write_json;
use crate::cli::RenderArgs;
use crate::error::Error;

/// A `FIRST..LAST` frame range (inclusive, FIRST ≤ LAST, both ≥ 0).
pub fn parse_frames(spec: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--frames {spec}: expected FIRST..LAST, e.g. 0..47");
    let (a, b) = spec.split_once("..").ok_or_else(bad)?;
    let (a, b) = (
        a.trim().parse::<u32>().map_err(|_| bad())?,
        b.trim().parse::<u32>().map_err(|_| bad())?,
    );
    if a > b {
        return Err(format!("--frames {spec}: FIRST must be <= LAST"));
    }
    if b - a >= 1_000_000 {
        return Err(format!("--frames {spec}: at most 1000000 frames"));
    }
    Ok((a, b))
}

/// `path` with its file name's run of `#` replaced by `frame`, zero-padded to
/// the run's length; `Ok(None)` when the name has no `#`; an error for two
/// runs.
pub fn frame_path(path: &Path, frame: u32) -> Result<Option<PathBuf>, String> {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return Ok(None);
    };
    let runs = name
        .as_bytes()
        .windows(2)
        .filter(|w| w[0] != b'#' && w[1] == b'#')
        .count()
        + usize::from(name.starts_with('#'));
    match runs {
        0 => return Ok(None),
        1 => {}
        _ => {
            return Err(format!(
                "{}: more than one run of # in the name",
                path.display()
            ))
        }
    }
    let start = name.find('#').unwrap_or(0);
    let len = name[start..].bytes().take_while(|&b| b == b'#').count();
    let numbered = format!(
        "{}{:0len$}{}",
        &name[..start],
        frame,
        &name[start + len..],
        len = len
    );
    Ok(Some(path.with_file_name(numbered)))
}

/// The name of an output for `frame`: its `#` run replaced; a name without
/// `#` only when the sequence has one frame.
fn output_for(path: &Path, frame: u32, single: bool, flag: &str) -> Result<PathBuf, Error> {
    match frame_path(path, frame).map_err(Error::Usage)? {
        Some(p) => Ok(p),
        None if single => Ok(path.to_path_buf()),
        None => Err(Error::Usage(format!(
            "{flag} {}: several frames need a run of # in the name for the frame number (e.g. frame_####.exr)",
            path.display()
        ))),
    }
}

/// The arguments of frame `frame`'s render.
fn frame_args(args: &RenderArgs, frame: u32, single: bool) -> Result<RenderArgs, Error> {
    let mut a = args.clone();
    a.frames = None;
    a.stats_json = None;
    a.options.time = (f64::from(frame) / args.fps) as f32;
    a.output = output_for(&args.output, frame, single, "-o")?;
    if let Some(p) = &args.png {
        a.png = Some(output_for(p, frame, single, "--png")?);
    }
    if let Some(p) = &args.debug_records {
        a.debug_records = Some(output_for(p, frame, single, "--debug-records")?);
    }
    Ok(a)
}

/// Render the frames of `args.frames`.
pub fn run(args: &RenderArgs, spec: &str) -> Result<(), Error> {
    let (first, last) = parse_frames(spec).map_err(Error::Usage)?;
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Error::Usage(format!("--fps {}: must be > 0", args.fps)));
    }
    if let Some(p) = &args.stats_json {
        super::check_output(p, "json")?;
    }
    let single = first == last;
    // Every frame's names before any work (a bad name fails now, not at frame 100).
    let frames: Vec<(u32, RenderArgs)> = (first..=last)
        .map(|f| frame_args(args, f, single).map(|a| (f, a)))
        .collect::<Result<_, _>>()?;
    let cached = crate::integrators::cache_file::kind_of(args.options.integrator).is_some();
    let carry = (args.temporal && cached && !single).then(|| Carry::new(args.refresh));
    render_frames(args, &frames, (first, last), carry)
}

/// Render the prepared frames in order; the stats JSON and the summary.
fn render_frames(
    args: &RenderArgs,
    frames: &[(u32, RenderArgs)],
    (first, last): (u32, u32),
    mut carry: Option<Carry>,
) -> Result<(), Error> {
    let total = Instant::now();
    let mut per_frame = Vec::with_capacity(frames.len());
    let (mut samples, mut rays) = (0u64, 0u64);
    for (i, (frame, a)) in frames.iter().enumerate() {
        let mut stats = super::render::render_one(a, i == 0, carry.as_mut())?;
        samples += stats["samples"].as_u64().unwrap_or(0);
        rays += stats["rays"].as_u64().unwrap_or(0) + stats["shadow_rays"].as_u64().unwrap_or(0);
        if let Some(map) = stats.as_object_mut() {
            map.remove("seconds_cache_write");
            map.insert("frame".into(), json!(frame));
            map.insert("time".into(), json!(a.options.time));
            map.insert("output".into(), json!(a.output.display().to_string()));
        }
        per_frame.push(stats);
    }
    let seconds = total.elapsed().as_secs_f64();
    if let Some(p) = &args.stats_json {
        let totals = json!({
            "frames": per_frame.len(),
            "seconds": seconds,
            "seconds_per_frame": seconds / per_frame.len().max(1) as f64,
            "samples": samples,
            "rays": rays,
        });
        write_json(p, &json!({ "frames": per_frame, "totals": totals }))?;
    }
    if !args.quiet {
        eprintln!(
            "{} frames ({first}..{last} at {} fps) in {seconds:.2} s",
            per_frame.len(),
            args.fps
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_replace_the_run_of_hashes() {
        let p = |s: &str, f| frame_path(Path::new(s), f).unwrap();
        assert_eq!(
            p("out/frame_####.exr", 7),
            Some(PathBuf::from("out/frame_0007.exr"))
        );
        assert_eq!(p("#.png", 12), Some(PathBuf::from("12.png")));
        assert_eq!(p("a_##_b.exr", 123), Some(PathBuf::from("a_123_b.exr")));
        assert_eq!(p("plain.exr", 3), None);
        assert!(frame_path(Path::new("a#b#.exr"), 1).is_err());
    }

    #[test]
    fn frame_ranges_are_checked() {
        assert_eq!(parse_frames("0..47"), Ok((0, 47)));
        assert_eq!(parse_frames("5..5"), Ok((5, 5)));
        assert!(parse_frames("5..4").is_err());
        assert!(parse_frames("a..b").is_err());
        assert!(parse_frames("3").is_err());
        assert!(parse_frames("-1..2").is_err());
    }
}
