//! Fuzzing harness over every reader radcache has (stable Rust, no
//! instrumentation): mutants of real files — the repository's scenes and BRDF
//! library, the data folder's samples when it is there, and small files made
//! here — are fed to the real entry points (the CLI's `render` and `compare`,
//! the BRDF library, the measured-data readers). Each mutant must end in
//! success or a clean error; it fails the run if it
//! - panics (caught per mutant; the program itself catches panics only at
//!   its calls into the gltf, image and exr readers, `limits::contain_panic`),
//! - aborts, or allocates more than [`BASE_BYTES`] plus the target's expansion
//!   factor times the input's size (a counting global allocator refuses the
//!   allocation, which aborts the child process),
//! - runs longer than [`HANG_SECONDS`] (a watchdog thread ends the child),
//! - leaves an output file behind after an error, writes a non-finite pixel or
//!   BRDF value, or reports an error that is not one line naming a file.
//!
//! Mutants run in child processes (this binary re-executed with
//! `RADCACHE_FUZZ_CHILD`), so an abort names the mutant's seed instead of
//! ending the run. Mutant `s` of a target is a pure function of `(target, s)`.
//!
//! ```text
//! cargo test --release --test fuzz                                   # bounded (CI)
//! RADCACHE_FUZZ_SCALE=20 cargo test --release --test fuzz            # 20× longer
//! RADCACHE_FUZZ_MUTANTS=20000 cargo test --release --test fuzz       # per target
//! RADCACHE_FUZZ_ONLY=glb RADCACHE_FUZZ_FIRST=5000 cargo test --release --test fuzz
//! RADCACHE_FUZZ_REPLAY=glb:1234 cargo test --release --test fuzz     # one mutant, files kept
//! ```
//! Inputs that found bugs live in `tests/data/fuzz/<target>/<seed>.<n>.<ext>`
//! and are replayed first on every run.

#[path = "../support/mod.rs"]
mod support;

mod mutate;
mod targets;

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use targets::{Outcome, Target};

/// Memory every mutant may use whatever its size: the readers' working sets
/// and a tiny render's buffers. The largest clean peak of the bounded run is
/// 162 MB (NormalTangentTest.glb, its textures as f32 texels).
const BASE_BYTES: usize = 256 << 20;

/// A mutant running longer than this hangs (the slowest clean mutant, a
/// 33 MB MERL file, takes ≈ 0.3 s).
const HANG_SECONDS: u64 = 20;

// ------------------------------------------------------------ the allocator

/// Counts live bytes and their peak; refuses an allocation that would take
/// the live bytes past `LIMIT` (the process then aborts, naming the size).
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);

impl Counting {
    fn reserve(size: usize) -> bool {
        let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
        if live > LIMIT.load(Ordering::Relaxed) {
            LIVE.fetch_sub(size, Ordering::Relaxed);
            return false;
        }
        PEAK.fetch_max(live, Ordering::Relaxed);
        true
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !Counting::reserve(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !Counting::reserve(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old && !Counting::reserve(new_size - old) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if p.is_null() {
            if new_size > old {
                LIVE.fetch_sub(new_size - old, Ordering::Relaxed);
            }
        } else if new_size < old {
            LIVE.fetch_sub(old - new_size, Ordering::Relaxed);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

// ------------------------------------------------------------------ driver

/// Number of mutants of `target`: its bounded count (sized so that the
/// whole run stays well under two minutes on two cores) times
/// `RADCACHE_FUZZ_SCALE`, or `RADCACHE_FUZZ_MUTANTS` for every target.
fn mutant_count(target: &Target) -> u64 {
    std::env::var("RADCACHE_FUZZ_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(target.bounded_mutants * env_u64("RADCACHE_FUZZ_SCALE", 1))
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    // `cargo test` passes libtest flags (e.g. `--nocapture`, a filter): ignored.
    if let Ok(spec) = std::env::var("RADCACHE_FUZZ_CHILD") {
        std::process::exit(child(&spec));
    }
    let all = targets::all();
    if let Ok(spec) = std::env::var("RADCACHE_FUZZ_REPLAY") {
        std::process::exit(replay(&all, &spec));
    }
    std::process::exit(parent(&all));
}

/// Work folder of one child (or replay).
fn work_root() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz")
}

/// Runs every target's regression inputs, then its mutants, in child
/// processes, two at a time; prints one line per target.
fn parent(all: &[Target]) -> i32 {
    let only = std::env::var("RADCACHE_FUZZ_ONLY").ok();
    let first = env_u64("RADCACHE_FUZZ_FIRST", 0);
    let mut chosen: Vec<&Target> = all
        .iter()
        .filter(|t| {
            only.as_deref()
                .is_none_or(|o| o.split(',').any(|n| n == t.name))
        })
        .collect();
    if chosen.is_empty() {
        eprintln!(
            "RADCACHE_FUZZ_ONLY names no target; targets: {}",
            names(all)
        );
        return 2;
    }
    // One loud line when the data folder's seeds are left out, one more per
    // target left without seeds.
    if targets::data_dir().is_none() {
        chosen.retain(|t| {
            let keep = !t.has_no_seeds();
            if !keep {
                let _ = writeln!(
                    std::io::stderr(),
                    "SKIPPED fuzz target {}: all its seeds are in the data folder",
                    t.name
                );
            }
            keep
        });
    }
    let start = Instant::now();
    let queue = Mutex::new(chosen.to_vec());
    let reports = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let Some(target) = queue.lock().unwrap().pop() else {
                    break;
                };
                let report = run_target(target, first, first + mutant_count(target));
                println!("{}", report.line());
                reports.lock().unwrap().push(report);
            });
        }
    });
    let reports = reports.into_inner().unwrap();
    let failures: Vec<&String> = reports.iter().flat_map(|r| &r.failures).collect();
    let mutants: u64 = reports.iter().map(|r| r.mutants).sum();
    println!(
        "fuzz: {} targets, {mutants} mutants in {:.0} s, {} failures",
        reports.len(),
        start.elapsed().as_secs_f64(),
        failures.len()
    );
    for failure in &failures {
        println!("FAILED {failure}");
    }
    let failed_targets = reports.iter().filter(|r| !r.failures.is_empty()).count();
    // The line CI's summary counts (one "test" per target).
    println!(
        "test result: {}. {} passed; {failed_targets} failed",
        if failures.is_empty() { "ok" } else { "FAILED" },
        reports.len() - failed_targets
    );
    i32::from(!failures.is_empty())
}

fn names(all: &[Target]) -> String {
    all.iter().map(|t| t.name).collect::<Vec<_>>().join(", ")
}

struct Report {
    name: &'static str,
    mutants: u64,
    clean: u64,
    refused: u64,
    regressions: u64,
    /// Most memory one mutant used, bytes.
    peak: u64,
    seconds: f64,
    failures: Vec<String>,
}

impl Report {
    fn line(&self) -> String {
        format!(
            "fuzz {:<14} {:>6} mutants ({:>5} loaded, {:>5} refused), {} regression inputs, peak {:>4.0} MB, {:>5.1} s, {} failures",
            self.name,
            self.mutants,
            self.clean,
            self.refused,
            self.regressions,
            self.peak as f64 / 1e6,
            self.seconds,
            self.failures.len()
        )
    }
}

/// A job of a target's run: regression input `k`, or mutant `seed`.
#[derive(Clone, Copy, Debug)]
enum Job {
    Regression(usize),
    Mutant(u64),
}

impl Job {
    /// Job `j` of a run of `regressions` inputs, then mutants from `first`.
    fn nth(j: u64, regressions: u64, first: u64) -> Job {
        if j < regressions {
            Job::Regression(j as usize)
        } else {
            Job::Mutant(first + (j - regressions))
        }
    }

    /// How `RADCACHE_FUZZ_REPLAY` names it.
    fn spec(self) -> String {
        match self {
            Job::Regression(k) => format!("r{k}"),
            Job::Mutant(seed) => seed.to_string(),
        }
    }

    fn parse(spec: &str) -> Option<Job> {
        match spec.strip_prefix('r') {
            Some(k) => k.parse().ok().map(Job::Regression),
            None => spec.parse().ok().map(Job::Mutant),
        }
    }
}

/// Runs the regression inputs of `target`, then its mutants `first..end`,
/// in child processes, restarting after a child that died.
fn run_target(target: &Target, first: u64, end: u64) -> Report {
    let start = Instant::now();
    let regressions = target.regressions().len() as u64;
    let mut report = Report {
        name: target.name,
        mutants: 0,
        clean: 0,
        refused: 0,
        regressions,
        peak: 0,
        seconds: 0.0,
        failures: Vec::new(),
    };
    let dir = work_root().join(format!("{}-parent", target.name));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("fuzz work folder");
    let jobs = regressions + end.saturating_sub(first);
    let mut next = 0u64;
    while next < jobs {
        let progress = dir.join("progress");
        let _ = std::fs::remove_file(&progress);
        let status = Command::new(std::env::current_exe().expect("test binary"))
            .env(
                "RADCACHE_FUZZ_CHILD",
                format!("{}:{next}:{jobs}:{first}:{}", target.name, dir.display()),
            )
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(dir.join("stdout")).expect("log"))
            .stderr(std::fs::File::create(dir.join("stderr")).expect("log"))
            .status()
            .expect("child process");
        // The child's tallies and failures.
        let summary = std::fs::read_to_string(dir.join("summary")).unwrap_or_default();
        for line in summary.lines() {
            let mut words = line.split_whitespace();
            let count = |w: Option<&str>| w.and_then(|n| n.parse::<u64>().ok()).unwrap_or(0);
            match words.next() {
                Some("clean") => report.clean += count(words.next()),
                Some("refused") => report.refused += count(words.next()),
                Some("mutants") => report.mutants += count(words.next()),
                Some("peak") => report.peak = report.peak.max(count(words.next())),
                _ => {}
            }
        }
        let _ = std::fs::remove_file(dir.join("summary"));
        let failed = std::fs::read_to_string(dir.join("failures")).unwrap_or_default();
        report.failures.extend(
            failed
                .lines()
                .map(|line| format!("{}: {line}", target.name)),
        );
        let _ = std::fs::remove_file(dir.join("failures"));
        if status.success() {
            break;
        }
        // The child ended early: its last job is the culprit.
        // What the child said last: an allocation refused, a panic, an abort.
        let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap_or_default();
        let mut tail: Vec<&str> = stderr
            .lines()
            .filter(|l| {
                l.contains("memory allocation") || l.starts_with("panic") || l.contains("fatal")
            })
            .collect();
        if tail.is_empty() {
            tail = stderr.lines().rev().take(3).collect();
        }
        let Some(last) = std::fs::read_to_string(&progress)
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
        else {
            report.failures.push(format!(
                "{}: the child failed before its first job ({status}): {}",
                target.name,
                tail.join(" | ")
            ));
            break;
        };
        let job = Job::nth(last, regressions, first);
        report.mutants += 1;
        if failed.is_empty() {
            report.failures.push(format!(
                "{}: {job:?} ended the process ({status}): {}; replay: RADCACHE_FUZZ_REPLAY={}:{} cargo test --release --test fuzz",
                target.name,
                tail.join(" | "),
                target.name,
                job.spec()
            ));
        }
        if report.failures.len() >= 20 {
            break;
        }
        next = last + 1;
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}

/// `RADCACHE_FUZZ_CHILD=target:from:to:first:dir`: runs jobs `from..to`,
/// writing the current job to `dir/progress` before each, failures to
/// `dir/failures` and tallies to `dir/summary`. Exit code 0 unless the
/// process is ended.
fn child(spec: &str) -> i32 {
    let fields: Vec<&str> = spec.splitn(5, ':').collect();
    let [name, from, to, first, dir] = fields[..] else {
        eprintln!("bad RADCACHE_FUZZ_CHILD {spec:?}");
        return 2;
    };
    let number = |s: &str| s.parse::<u64>().expect("RADCACHE_FUZZ_CHILD number");
    let (from, to, first) = (number(from), number(to), number(first));
    let dir = PathBuf::from(dir);
    let all = targets::all();
    let target = all.iter().find(|t| t.name == name).expect("target");
    install_panic_hook();
    start_watchdog(dir.join("failures"));

    let regressions = target.regressions();
    let work = dir.join("work");
    let (mut clean, mut refused, mut mutants) = (0u64, 0u64, 0u64);
    for j in from..to {
        std::fs::write(dir.join("progress"), j.to_string()).expect("progress file");
        let job = Job::nth(j, regressions.len() as u64, first);
        let mutant = match job {
            Job::Regression(k) => target.regression_mutant(&regressions[k]),
            Job::Mutant(seed) => target.mutant(seed),
        };
        mutants += 1;
        match run_one(target, &mutant, &work) {
            Ok(Outcome::Loaded) => clean += 1,
            Ok(Outcome::Refused) => refused += 1,
            Err(failure) => {
                let mut failures = std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(dir.join("failures"))
                    .expect("failures file");
                let _ = writeln!(
                    failures,
                    "{job:?} ({}): {failure}; replay: RADCACHE_FUZZ_REPLAY={name}:{} cargo test --release --test fuzz",
                    mutant.describe(),
                    job.spec()
                );
            }
        }
    }
    std::fs::write(
        dir.join("summary"),
        format!(
            "clean {clean}\nrefused {refused}\nmutants {mutants}\npeak {}\n",
            MAX_USED.load(Ordering::Relaxed)
        ),
    )
    .expect("summary file");
    0
}

/// Stages the mutant in `work`, runs it under the memory limit and the
/// watchdog, catching panics.
fn run_one(target: &Target, mutant: &targets::Mutant, work: &Path) -> Result<Outcome, String> {
    let _ = std::fs::remove_dir_all(work);
    std::fs::create_dir_all(work).expect("work folder");
    let input_bytes = mutant.stage(work);
    let bound = BASE_BYTES.saturating_add(input_bytes.saturating_mul(target.expansion));
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    *PANIC.lock().unwrap() = None;
    MUTANT_START.store(now_ms(), Ordering::Relaxed);
    LIMIT.store(before.saturating_add(bound), Ordering::Relaxed);
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target.run(work, mutant)));
    LIMIT.store(usize::MAX, Ordering::Relaxed);
    let used = PEAK.load(Ordering::Relaxed).saturating_sub(before);
    MAX_USED.fetch_max(used, Ordering::Relaxed);
    if std::env::var_os("RADCACHE_FUZZ_VERBOSE").is_some() {
        println!("used {used} bytes: {}", mutant.describe());
    }
    MUTANT_START.store(0, Ordering::Relaxed);
    match result {
        Ok(outcome) => outcome,
        Err(_) => {
            let at = PANIC
                .lock()
                .unwrap()
                .take()
                .unwrap_or_else(|| "unknown".into());
            Err(format!("panicked at {at}"))
        }
    }
}

/// The most memory one mutant of this child used above its baseline.
static MAX_USED: AtomicUsize = AtomicUsize::new(0);

/// Location and message of the last panic (the hook runs before unwinding).
static PANIC: Mutex<Option<String>> = Mutex::new(None);

fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        let location = info
            .location()
            .map(|l| format!("{}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let text = format!("{location}: {message}");
        eprintln!("panic {text}");
        if let Ok(mut slot) = PANIC.lock() {
            *slot = Some(text);
        }
    }));
}

/// Milliseconds since the first call; 0 means "no mutant running".
static MUTANT_START: AtomicU64 = AtomicU64::new(0);

fn now_ms() -> u64 {
    static ORIGIN: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    ORIGIN.get_or_init(Instant::now).elapsed().as_millis() as u64 + 1
}

/// Ends the process when one mutant has run for [`HANG_SECONDS`].
fn start_watchdog(failures: PathBuf) {
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(200));
        let started = MUTANT_START.load(Ordering::Relaxed);
        if started != 0 && now_ms().saturating_sub(started) > HANG_SECONDS * 1000 {
            if let Ok(mut f) = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&failures)
            {
                let _ = writeln!(f, "a mutant ran past {HANG_SECONDS} s (hang)");
            }
            std::process::exit(3);
        }
    });
}

/// `RADCACHE_FUZZ_REPLAY=target:job` (a seed, or `rK` for regression input
/// K): runs one job in this process and keeps its files.
fn replay(all: &[Target], spec: &str) -> i32 {
    let Some((name, job)) = spec.split_once(':') else {
        eprintln!("RADCACHE_FUZZ_REPLAY=target:seed (or target:rK)");
        return 2;
    };
    let Some(target) = all.iter().find(|t| t.name == name) else {
        eprintln!("no target {name}; targets: {}", names(all));
        return 2;
    };
    let Some(job) = Job::parse(job) else {
        eprintln!("RADCACHE_FUZZ_REPLAY: {job:?} is neither a seed nor rK");
        return 2;
    };
    let mutant = match job {
        Job::Regression(k) => match target.regressions().get(k) {
            Some(input) => target.regression_mutant(input),
            None => {
                eprintln!("{name} has no regression input {k}");
                return 2;
            }
        },
        Job::Mutant(seed) => target.mutant(seed),
    };
    let work = work_root()
        .join("replay")
        .join(format!("{name}-{}", job.spec()));
    install_panic_hook();
    let outcome = run_one(target, &mutant, &work);
    let kept = work.with_extension("input");
    let _ = std::fs::remove_dir_all(&kept);
    std::fs::create_dir_all(&kept).expect("replay folder");
    mutant.stage(&kept);
    println!("{name} {job:?} ({}): {outcome:?}", mutant.describe());
    println!(
        "input files: {}; keep it as a regression input with\n  cp {}/{} tests/data/fuzz/{name}/{}.N.{}",
        kept.display(),
        kept.display(),
        mutant.mutated_file(),
        mutant.seed_label(),
        mutant.extension()
    );
    i32::from(outcome.is_err())
}
