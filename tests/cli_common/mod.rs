//! Helpers shared by the end-to-end CLI tests.

pub mod json;

use std::path::{Path, PathBuf};
use std::process::Output;

/// The command's standard output, after asserting it succeeded (else both streams are shown).
pub fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// The path of a shipped world, as a string for the command line.
pub fn world(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name).display().to_string()
}

/// A fresh, empty temporary folder for one test (the process id keeps test binaries apart).
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("yaks-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}
