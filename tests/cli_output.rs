//! What the commands print, for a person and for a log file: `-q` leaves only results and
//! errors, and output that is not a terminal carries no colour codes.

mod cli_common;

use std::process::Command;

use cli_common::{ok, temp, world};

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

#[test]
fn quiet_evolve_prints_only_its_result() {
    let dir = temp("quiet-evolve");
    let out = yaks()
        .current_dir(&dir)
        .args([
            "-q",
            "evolve",
            &world("avoid-walls.world"),
            "--generations",
            "3",
            "--population",
            "10",
            "--out",
            "quiet",
        ])
        .output()
        .expect("run yaks-rs");
    let stdout = ok(&out);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    assert!(lines[0].starts_with("done in "), "{stdout}");
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));

    // Without -q the same run reports every generation.
    let out = yaks()
        .current_dir(&dir)
        .args(["evolve", &world("avoid-walls.world"), "--generations", "3", "--population", "10", "--out", "loud"])
        .output()
        .expect("run yaks-rs");
    let stdout = ok(&out);
    assert_eq!(stdout.lines().filter(|l| l.starts_with("generation ")).count(), 3, "{stdout}");
}

#[test]
fn logs_written_to_a_file_have_no_colour_codes() {
    let net = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let out = yaks()
        .args(["-v", "analyze", &world("avoid-walls.world"), &net.display().to_string(), "--trials", "1"])
        .output()
        .expect("run yaks-rs");
    ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("analysed"), "the info line is logged: {stderr}");
    assert!(!stderr.contains('\u{1b}'), "no ANSI escape codes off a terminal: {stderr:?}");
}
