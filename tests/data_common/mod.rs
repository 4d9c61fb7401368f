//! The data and tools some tests need from outside the repository, and how a test that
//! cannot run says so.
//!
//! Without its data a test returns early, and passes: libtest hides what a passing test
//! prints (its `print!` and `eprint!` are captured), so [`skipped`] writes its
//! `SKIPPED: <test>: <why>` line to the process's standard error itself, which the default
//! `cargo test` shows. Under CI (`CI` set, as `.ci/run` does) missing data is a failure instead.
//! (`#[ignore]` would be counted, but it is decided at compile time, and the data can come
//! and go without a rebuild.)

#![allow(dead_code)]

use std::io::Write as _;
use std::path::PathBuf;

/// A data set some tests read.
#[derive(Debug, Clone, Copy)]
pub enum Dataset {
    /// Khepera Simulator 2.0's sample worlds (its `WORLD` folder).
    KsimWorlds,
    /// Evorobot's Khepera sample tables (`khepera-wall.sample`, `khepera-cylinder.sample`).
    EvorobotSamples,
}

impl Dataset {
    /// The environment variable that names its folder.
    fn var(self) -> &'static str {
        match self {
            Self::KsimWorlds => "YAKS_KSIM_WORLDS",
            Self::EvorobotSamples => "YAKS_EVOROBOT_SAMPLES",
        }
    }

    /// What it is, for messages.
    fn what(self) -> &'static str {
        match self {
            Self::KsimWorlds => "KSim sample worlds",
            Self::EvorobotSamples => "Evorobot sample tables",
        }
    }

    /// Its folder: the variable's, else where `.ci/run` finds it beside the repository.
    fn dir(self) -> PathBuf {
        std::env::var_os(self.var()).map(PathBuf::from).unwrap_or_else(|| {
            let rel = match self {
                Self::KsimWorlds => "../shared/worlds-upstream/ksim2/WORLD",
                Self::EvorobotSamples => "../shared/worlds-upstream/evorobot-samples",
            };
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
        })
    }

    /// Whether `dir` holds it.
    fn is_in(self, dir: &std::path::Path) -> bool {
        match self {
            Self::KsimWorlds => dir.is_dir(),
            Self::EvorobotSamples => {
                dir.join("khepera-wall.sample").is_file() && dir.join("khepera-cylinder.sample").is_file()
            }
        }
    }
}

/// The folder of `data`; `None`, after a [`skipped`] line, when it is missing (a failure under CI).
pub fn dataset(data: Dataset) -> Option<PathBuf> {
    let dir = data.dir();
    if data.is_in(&dir) {
        return Some(dir);
    }
    needs(&format!("needs {} (not in {}); set {}", data.what(), dir.display(), data.var()), ci());
    None
}

/// Whether missing data is a failure: under CI.
pub fn ci() -> bool {
    std::env::var_os("CI").is_some()
}

/// A test that cannot run because of `why`: a failure when `required`, else a [`skipped`] line.
pub fn needs(why: &str, required: bool) {
    assert!(!required, "{why}");
    skipped(why);
}

/// Say, where the default `cargo test` shows it, that the running test checked nothing.
pub fn skipped(why: &str) {
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("a test");
    let _ = writeln!(std::io::stderr().lock(), "SKIPPED: {test}: {why}");
}
