//! `radcache cache fill` (the filling passes alone, written to a cache file)
//! and `radcache cache info` (what a cache file holds).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde_json::json;

use super::prepare::{prepare, Prepared};
use super::{check_output, write_json};
use crate::cache::file::{self, CacheFile, Payload};
use crate::cli::{CacheCommand, CacheFillArgs};
use crate::error::Error;
use crate::integrators::cache_file;

pub fn run(command: &CacheCommand) -> Result<(), Error> {
    match command {
        CacheCommand::Fill(args) => fill(args),
        CacheCommand::Info { file, json } => info(file, *json),
        CacheCommand::Merge {
            base,
            parts,
            output,
        } => merge(base, parts, output),
    }
}

fn fill(args: &CacheFillArgs) -> Result<(), Error> {
    check_output(&args.output, "rcache")?;
    if let Some(p) = &args.stats_json {
        check_output(p, "json")?;
    }
    if cache_file::kind_of(args.options.integrator).is_none() {
        return Err(Error::Usage(
            "cache fill: the path tracer has no cache; use --integrator radiance-cache or irradiance-cache".into(),
        ));
    }
    let total = Instant::now();
    let prepared = prepare(&args.scene, &args.options)?;
    let Prepared {
        scene,
        settings,
        camera,
        ..
    } = &prepared;
    let scope = match (args.passes, &args.share) {
        (Some(k), _) => cache_file::FillScope::Passes(k),
        (None, Some(spec)) => {
            let (i, n) = crate::settings::PixelWindow::parse_tile(spec)
                .map_err(|e| Error::Usage(e.replace("--tile", "--share")))?;
            cache_file::FillScope::Share(i, n)
        }
        (None, None) => cache_file::FillScope::Complete,
    };
    if matches!(scope, cache_file::FillScope::Share(..)) && args.cache_in.is_none() {
        return Err(Error::Usage(
            "--share needs --cache-in: the file the pass starts from (e.g. `cache fill --passes 0`)".into(),
        ));
    }
    let loaded = match &args.cache_in {
        Some(path) => Some(cache_file::load(path, scene, camera, settings)?),
        None => None,
    };
    let load_seconds = loaded.as_ref().map_or(0.0, |l| l.seconds);
    let passes_done = loaded.as_ref().map_or(0, |l| l.passes_done);
    let plan =
        cache_file::plan(settings, passes_done, scope).map_err(|e| match &args.cache_in {
            Some(p) => Error::File {
                path: p.clone(),
                message: e,
            },
            None => Error::Usage(e),
        })?;
    let (previous, input, base) = match loaded {
        Some(l) => (Some(l.meta), Some(l.input), l.checksum),
        None => (None, None, String::new()),
    };
    let fill_start = Instant::now();
    let (_, mut report) = cache_file::run_cached(
        scene,
        camera,
        settings,
        !args.quiet,
        input,
        &plan,
        false,
        None,
    );
    let fill_seconds = fill_start.elapsed().as_secs_f64();
    let mut stats = report.to_json();
    let cache_file = cache_file::file_of(
        &mut report,
        scene,
        camera,
        settings,
        previous.as_ref(),
        &plan,
        &base,
    );
    let write_start = Instant::now();
    file::write(&args.output, &cache_file)?;
    let write_seconds = write_start.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&args.output).map_or(0, |m| m.len());
    let records = record_count(&cache_file);
    if let Some(map) = stats.as_object_mut() {
        map.insert("scene".into(), json!(args.scene.display().to_string()));
        map.insert("integrator".into(), json!(settings.integrator.name()));
        map.insert("records".into(), json!(records));
        map.insert("file_bytes".into(), json!(bytes));
        map.insert("seconds_fill".into(), json!(fill_seconds));
        map.insert("seconds_cache_load".into(), json!(load_seconds));
        map.insert("seconds_cache_write".into(), json!(write_seconds));
        map.insert("seconds".into(), json!(total.elapsed().as_secs_f64()));
    }
    if let Some(p) = &args.stats_json {
        write_json(p, &stats)?;
    }
    if !args.quiet {
        eprintln!(
            "{}: {} cache, {records} records ({:.1} MB), filled in {fill_seconds:.2} s",
            args.scene.display(),
            settings.integrator.name(),
            bytes as f64 * 1e-6,
        );
        eprintln!("  wrote {}", args.output.display());
    }
    Ok(())
}

/// `radcache cache merge BASE PARTS… -o OUT`.
fn merge(base: &Path, parts: &[std::path::PathBuf], output: &Path) -> Result<(), Error> {
    check_output(output, "rcache")?;
    let base_file = file::read(base)?;
    let mut read = Vec::with_capacity(parts.len());
    for p in parts {
        read.push((p.display().to_string(), file::read(p)?));
    }
    let merged = cache_file::merge(base_file, read).map_err(|message| Error::File {
        path: base.to_path_buf(),
        message,
    })?;
    file::write(output, &merged)?;
    Ok(())
}

fn record_count(f: &CacheFile) -> usize {
    match &f.payload {
        Payload::Irradiance(c) => c.records.len(),
        Payload::Radiance(c) => c.records.len(),
    }
}

/// What `cache info` reports, as JSON.
fn summary(path: &Path, f: &CacheFile) -> serde_json::Value {
    let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
    let (memory, per) = match &f.payload {
        Payload::Irradiance(c) => {
            let mut per = BTreeMap::new();
            per.insert("depth 1".to_string(), json!({ "records": c.records.len() }));
            (c.memory_bytes(), per)
        }
        Payload::Radiance(c) => {
            let mut counts: BTreeMap<(u8, u8), usize> = BTreeMap::new();
            for r in &c.records {
                *counts.entry((r.depth, r.bands)).or_default() += 1;
            }
            let mut per: BTreeMap<String, serde_json::Value> = BTreeMap::new();
            for ((depth, bands), n) in counts {
                let entry = per
                    .entry(format!("depth {depth}"))
                    .or_insert_with(|| json!({}));
                entry[format!("{bands} bands")] = json!(n);
            }
            (c.memory_bytes(), per)
        }
    };
    let m = &f.meta;
    json!({
        "file": path.display().to_string(),
        "format_version": file::VERSION,
        "kind": m.kind.integrator(),
        "made_by": m.made_by,
        "scene": m.scene,
        "scene_hash": m.scene_hash,
        "records": record_count(f),
        "records_per_depth_and_bands": per,
        "file_bytes": bytes,
        "memory_bytes": memory,
        "settings": m.settings.iter().cloned().collect::<BTreeMap<_, _>>(),
        "made_with": m.made_with.iter().cloned().collect::<BTreeMap<_, _>>(),
        "materials": m.materials,
        "views": m.views,
        "progress": m.progress,
        "part": m.part,
        "fill_rays": m.fill_rays,
    })
}

fn info(path: &Path, as_json: bool) -> Result<(), Error> {
    let f = file::read(path)?;
    let s = summary(path, &f);
    if as_json {
        println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
        return Ok(());
    }
    let m = &f.meta;
    println!(
        "{}: radcache cache file, format version {}",
        path.display(),
        file::VERSION
    );
    println!(
        "  kind        {} (made by {})",
        m.kind.integrator(),
        m.made_by
    );
    println!("  scene       {} (hash {})", m.scene, m.scene_hash);
    println!(
        "  records     {} ({:.2} MB in the file, {:.2} MB in memory with its index)",
        record_count(&f),
        s["file_bytes"].as_u64().unwrap_or(0) as f64 * 1e-6,
        s["memory_bytes"].as_u64().unwrap_or(0) as f64 * 1e-6
    );
    if let Some(per) = s["records_per_depth_and_bands"].as_object() {
        for (depth, counts) in per {
            let counts = counts
                .as_object()
                .map(|c| {
                    c.iter()
                        .map(|(k, v)| format!("{v} × {k}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                })
                .unwrap_or_else(|| counts.to_string());
            println!("    {depth}: {counts}");
        }
    }
    let pairs = |v: &[(String, String)]| {
        v.iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  settings    {}", pairs(&m.settings));
    println!("  made with   {}", pairs(&m.made_with));
    for (i, mat) in m.materials.iter().enumerate() {
        println!(
            "  material {i:<3} {:?}: {:?}, {} bands, k = {}",
            mat.name, mat.mode, mat.bands, mat.vertex_samples
        );
    }
    if let Some(p) = &m.progress {
        println!(
            "  unfinished  {} of {} overture passes merged for a {}x{} view",
            p.passes_done, p.passes, p.view.width, p.view.height
        );
    }
    if let Some(p) = &m.part {
        println!(
            "  part        share {}/{} of overture pass {} (base {}…)",
            p.share.0,
            p.share.1,
            p.pass,
            &p.base[..p.base.len().min(16)]
        );
    }
    for v in &m.views {
        println!(
            "  view        {}x{}, camera {}",
            v.width,
            v.height,
            &v.camera[..v.camera.len().min(16)]
        );
    }
    Ok(())
}
