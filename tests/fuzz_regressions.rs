//! Every input the fuzzers found a defect with, replayed through the same check as its fuzz
//! target (`tools/fuzz/src/checks.rs`), with the real files the fuzzers start from: none may
//! panic. `tools/fuzz/README.md` says how to fuzz and how a finding becomes a file here.
#![cfg(feature = "png")]

#[path = "../tools/fuzz/src/checks.rs"]
mod checks;

use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Pass every file in `dir` (if it exists) to `check`; how many there were.
fn feed(dir: &Path, check: fn(&[u8])) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let mut n = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_file() {
            eprintln!("{}", path.display());
            check(&std::fs::read(&path).expect("read an input"));
            n += 1;
        }
    }
    n
}

/// A target's findings (`tools/fuzz/regressions/TARGET`) and seeds (`tools/fuzz/seeds/TARGET`,
/// and `shipped`, a folder of real files the fuzzer also starts from); there must be inputs.
fn replay(target: &str, shipped: Option<&Path>, check: fn(&[u8])) {
    let findings = feed(&repo("tools/fuzz/regressions").join(target), check);
    let seeds = feed(&repo("tools/fuzz/seeds").join(target), check) + shipped.map_or(0, |d| feed(d, check));
    assert!(seeds > 0, "{target}: no seed inputs ({findings} findings)");
}

#[test]
fn world_inputs() {
    replay("world", Some(&repo("worlds")), checks::world);
}

#[test]
fn ksim_inputs() {
    // The real KSim worlds, where CI provides them (see .ci/run); else the shipped worlds,
    // which the KSim parser must refuse without a panic.
    let ksim = std::env::var_os("YAKS_KSIM_WORLDS").map_or_else(|| repo("worlds"), PathBuf::from);
    replay("ksim", Some(&ksim), checks::ksim);
    feed(&ksim, checks::world);
}

#[test]
fn netfile_inputs() {
    replay("netfile", Some(&repo("tests/data")), checks::netfile);
}

#[test]
fn csv_inputs() {
    replay("csv", None, checks::csv);
}

#[test]
fn checkpoint_inputs() {
    replay("checkpoint", None, checks::checkpoint);
}

#[test]
fn config_inputs() {
    replay("config", None, checks::config);
}

#[test]
fn protocol_inputs() {
    replay("protocol", Some(&repo("protocol/sessions")), checks::protocol);
}
