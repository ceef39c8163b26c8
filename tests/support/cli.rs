//! Running the built binary: the helpers of the command-line tests.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `radcache` with `args` and waits for it.
pub fn radcache(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args(args)
        .output()
        .expect("run radcache")
}

/// `path` (relative to the repository) as an absolute path string.
pub fn repo(path: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(path)
        .display()
        .to_string()
}

/// An empty folder `radcache-{name}-{pid}` in the system's temporary folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radcache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}
