//! The commands behind the CLI, one file each: [`run`] dispatches a parsed
//! command line to them. Each parses nothing (clap did), validates its inputs
//! before doing expensive work, and returns a crate [`Error`] that names the
//! file and the cause.
//!
//! | file | command |
//! |---|---|
//! | `prepare.rs` | scene and settings preparation shared by `render`, `validate`, `bench` |
//! | `render.rs` | `radcache render` (one still) |
//! | `sequence.rs` | `radcache render --frames` (an animation, frame by frame) |
//! | `validate.rs` | `radcache validate` (the renders are driven by [`crate::validate`]) |
//! | `compare.rs` | `radcache compare` |
//! | `assemble.rs` | `radcache assemble` (joins `render --crop` / `--tile` parts) |
//! | `brdf.rs` | `radcache brdf list / show / bake / plot / add` |
//! | `bench.rs` | `radcache bench` |
//! | `cache.rs` | `radcache cache fill / info` |
//! | `hsh.rs` | `radcache hsh accuracy / bench` |

use std::io::Write;
use std::path::Path;

use crate::cli::{Cli, Command};
use crate::error::Error;
use crate::image_io::atomic_write;
use crate::scene::LibraryLocation;

mod assemble;
mod bench;
mod bench_mitsuba;
pub mod bench_scaling;
mod brdf;
mod cache;
mod compare;
mod hsh;
pub mod prepare;
mod render;
mod sequence;
mod validate;
mod validate_frames;

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), Error> {
    // The global --brdfs / --data reach scene loading through the render options.
    let location = LibraryLocation {
        brdfs: cli.global.brdfs.clone(),
        data: cli.global.data.clone(),
    };
    match cli.command {
        Command::Render(mut args) => {
            args.options.library = location;
            render::run(&args)
        }
        Command::Compare(args) => compare::run(&args),
        Command::Assemble(args) => assemble::run(&args),
        Command::Validate(mut args) => {
            args.options.library = location;
            validate::run(&args)
        }
        Command::Bench(args) if args.scaling => {
            bench_scaling::run(args.json, args.unique, args.scaling_dir.as_deref())
        }
        Command::Bench(args) if args.against_mitsuba.is_some() => {
            let scene = args.scene.clone().unwrap_or_else(bench::default_scene_path);
            let xml = args.against_mitsuba.clone().flatten();
            bench_mitsuba::run(&args, &scene, xml.as_deref())
        }
        Command::Bench(mut args) => {
            args.options.library = location;
            bench::run(&args)
        }
        Command::Cache(mut command) => {
            if let crate::cli::CacheCommand::Fill(args) = &mut command {
                args.options.library = location;
            }
            cache::run(&command)
        }
        Command::Hsh(command) => hsh::run(&command),
        Command::Brdf(command) => brdf::run(&command, &location),
    }
}

/// Refuse an output path whose extension is wrong or whose folder does not exist,
/// before any rendering time is spent.
fn check_output(path: &Path, extension: &str) -> Result<(), Error> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(extension));
    if !ok {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: format!("output must be a .{extension} file"),
        });
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: "the output folder does not exist".into(),
        });
    }
    Ok(())
}

/// Write `value` as pretty JSON (and a final newline) to `path`, atomically.
fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Error> {
    atomic_write(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    Ok(())
}
