//! The third-party data folder (glTF samples, measured BRDFs), which is not in
//! the repository: `$RADCACHE_DATA`, else `<repository>/../shared/data`.
//!
//! [`data_dir`] decides, for one test or case, whether it runs:
//!
//! - `RADCACHE_DATA` set and non-empty: that folder; a test fails if it is not
//!   a folder (and, as always, if a file it needs is missing inside);
//! - else `CI` set: `<repository>/../shared/data`, failing if it is absent
//!   (CI never skips silently);
//! - else `<repository>/../shared/data` if it is a folder;
//! - else the test skips, with one `SKIPPED` line on stderr that a plain
//!   `cargo test` shows (libtest captures `eprintln!`, not the stderr handle).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Environment variable naming the data folder (as `radcache --data`).
pub const DATA_ENV: &str = "RADCACHE_DATA";

/// `<repository>/../shared/data`, the default data folder.
pub fn default_location() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
}

/// Where the data folder would be, without any check: for code that needs a
/// path argument but reads nothing from it (analytic library entries).
pub fn location() -> PathBuf {
    std::env::var_os(DATA_ENV)
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(default_location)
}

/// The data folder for `what` (a test or one of its cases), or `None` after
/// one loud `SKIPPED` line when it is absent outside CI and `RADCACHE_DATA`
/// is unset. Panics when `RADCACHE_DATA` or `CI` is set and the folder is not
/// a directory.
pub fn data_dir(what: &str) -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os(DATA_ENV).filter(|d| !d.is_empty()) {
        let dir = PathBuf::from(dir);
        assert!(
            dir.is_dir(),
            "{what}: {DATA_ENV}={} is not a directory (it must be the third-party data folder)",
            dir.display()
        );
        return Some(dir);
    }
    let dir = default_location();
    if std::env::var_os("CI").is_some() {
        assert!(
            dir.is_dir(),
            "{what}: CI is set but the data folder {} is not a directory; set {DATA_ENV} to the third-party data folder",
            dir.display()
        );
        return Some(dir);
    }
    if dir.is_dir() {
        return Some(dir);
    }
    skipped(what);
    None
}

/// One loud line on stderr, bypassing libtest's output capture.
fn skipped(what: &str) {
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {what}: needs the third-party data folder, which is not in the repository; run with {DATA_ENV}=/path/to/shared/data (CI does)"
    );
}
