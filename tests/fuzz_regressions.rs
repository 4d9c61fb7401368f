//! Every input the fuzzers found a defect with, replayed through the same check as its fuzz
//! target (`tools/fuzz/src/checks.rs`), plus the shipped files as a baseline: none may panic.
//! `tools/fuzz/README.md` says how to fuzz and how a finding becomes a file here.

#[path = "../tools/fuzz/src/checks.rs"]
mod checks;

use std::path::Path;

/// The files under `tools/fuzz/regressions/TARGET/`, each passed to `check`.
fn replay(target: &str, check: fn(&[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/fuzz/regressions").join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else { return 0 };
    let mut n = 0;
    for entry in entries.flatten() {
        let bytes = std::fs::read(entry.path()).expect("read a regression input");
        eprintln!("{target}: {}", entry.path().display());
        check(&bytes);
        n += 1;
    }
    n
}

/// The files of a shipped folder with one of `extensions`, each passed to `check`.
fn baseline(folder: &str, extensions: &[&str], check: fn(&[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("a shipped folder").flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| extensions.iter().any(|x| e == *x)) {
            check(&std::fs::read(&path).expect("read a shipped file"));
            n += 1;
        }
    }
    n
}

#[test]
fn world_inputs() {
    replay("world", checks::world);
    assert!(baseline("worlds", &["world"], checks::world) >= 2);
}

#[test]
fn ksim_inputs() {
    replay("ksim", checks::ksim);
    // The real KSim worlds, where CI provides them (see .ci/run).
    if let Ok(dir) = std::env::var("YAKS_KSIM_WORLDS") {
        for entry in std::fs::read_dir(&dir).expect("YAKS_KSIM_WORLDS is a folder").flatten() {
            let bytes = std::fs::read(entry.path()).expect("read a KSim world");
            checks::ksim(&bytes);
            checks::world(&bytes);
        }
    }
}

#[test]
fn netfile_inputs() {
    replay("netfile", checks::netfile);
    assert!(baseline("tests/data", &["net"], checks::netfile) >= 2);
}

#[test]
fn csv_inputs() {
    replay("csv", checks::csv);
}

#[test]
fn checkpoint_inputs() {
    replay("checkpoint", checks::checkpoint);
}

#[test]
fn config_inputs() {
    replay("config", checks::config);
}

#[test]
fn protocol_inputs() {
    replay("protocol", checks::protocol);
    checks::protocol(b"n,12,8,3,0,0,5,40,33\r\nd\r\nD,5,-5\nz,Protocol error\r\n");
}
