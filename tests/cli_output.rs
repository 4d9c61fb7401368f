//! What the commands print, for a person and for a log file: `-q` leaves only results and
//! errors, and output that is not a terminal carries no colour codes.
#![cfg(feature = "cli")]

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

#[test]
fn render_warns_when_a_path_was_recorded_in_another_world() {
    let dir = temp("render-misfit");
    let net = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let csv = dir.join("aw.csv").display().to_string();
    let out = yaks()
        .args(["run", &world("avoid-walls.world"), &net.display().to_string(), "--steps", "300", "--trajectory", &csv])
        .output()
        .expect("run yaks-rs");
    ok(&out);
    let svg = dir.join("x.svg").display().to_string();
    let own =
        yaks().args(["render", &world("avoid-walls.world"), "--trajectory", &csv, "-o", &svg]).output().expect("run");
    ok(&own);
    assert!(own.stderr.is_empty(), "no warning in its own world: {}", String::from_utf8_lossy(&own.stderr));
    let other = yaks().args(["render", &world("maze.world"), "--trajectory", &csv, "-o", &svg]).output().expect("run");
    ok(&other);
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(stderr.starts_with("warning: ") && stderr.contains("inside obstacles"), "{stderr}");
    assert!(stderr.contains("maze.world"), "{stderr}");
}

#[test]
fn plot_keeps_runs_of_different_experiments_apart() {
    let dir = temp("plot-kinds");
    for (name, w) in [("a1", "avoid-walls.world"), ("a2", "avoid-walls.world"), ("m1", "maze.world")] {
        let out = yaks()
            .current_dir(&dir)
            .args(["-q", "evolve", &world(w), "--generations", "2", "--population", "10", "--steps", "50"])
            .args(["--champions", "1", "--champion-trials", "1", "--out", name])
            .output()
            .expect("run yaks-rs");
        ok(&out);
    }
    let out = yaks().current_dir(&dir).args(["plot", "a1", "m1", "a2", "-o", "f.svg"]).output().expect("run yaks-rs");
    let stdout = ok(&out);
    assert!(stdout.contains("f-avoid-walls.svg (2 runs)"), "{stdout}");
    assert!(stdout.contains("f-maze.svg (1 run)"), "{stdout}");
    assert!(!dir.join("f.svg").exists());
    // One kind: the file named as given.
    let out = yaks().current_dir(&dir).args(["plot", "a1", "a2", "-o", "g.svg"]).output().expect("run yaks-rs");
    ok(&out);
    assert!(dir.join("g.svg").exists());
}

#[test]
fn a_reader_that_stops_early_ends_the_command_without_a_panic() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    let net = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    // About 200 kB of CSV: more than a pipe holds, so writing goes on after the reader is gone.
    let mut child = yaks()
        .args(["analyze", &world("avoid-walls.world"), &net.display().to_string(), "--csv", "--steps", "5"])
        .args(["--trials", "400"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run yaks-rs");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout")).read_line(&mut first).expect("a first line");
    assert!(!first.is_empty());
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.signal(), Some(13), "ended by SIGPIPE, as `head` expects: {:?} {stderr}", out.status);
}

/// Standard error of `yaks-rs ARGS` (which must succeed).
fn stderr_of(args: &[&str], dir: &std::path::Path) -> String {
    let out = yaks().current_dir(dir).args(args).env_remove("RUST_LOG").output().expect("run yaks-rs");
    ok(&out);
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn verbose_sim_and_evolve_log_each_step_generation_and_evaluation() {
    let dir = temp("verbose");
    let w = world("avoid-walls.world");
    let sim = |v: &[&str]| stderr_of(&[v, &["sim", &w, "--steps", "5", "--start", "0"]].concat(), &dir);
    assert_eq!(sim(&[]), "", "by default sim logs nothing");
    let info = sim(&["-v"]);
    assert!(info.contains("episode starts") && !info.contains(" step "), "{info}");
    let debug = sim(&["-vv"]);
    assert_eq!(
        debug.lines().filter(|l| l.contains(" step ")).count(),
        1 + 5,
        "the start, then one line per step: {debug}"
    );

    let evolve = |v: &[&str], out: &str| {
        let args = ["evolve", &w, "--generations", "2", "--population", "4", "--steps", "20", "--out", out];
        stderr_of(&[v, &args].concat(), &dir)
    };
    assert_eq!(evolve(&[], "quiet"), "", "by default evolve logs nothing");
    let info = evolve(&["-v"], "info");
    assert_eq!(info.lines().filter(|l| l.contains("generation done")).count(), 2, "{info}");
    assert!(!info.contains("evaluated "), "{info}");
    let debug = evolve(&["-vv"], "debug");
    assert_eq!(debug.lines().filter(|l| l.contains(": evaluated ")).count(), 2 * 4, "one line per evaluation: {debug}");
}

#[test]
fn every_simd_level_gives_the_same_trajectory_and_a_missing_one_is_refused() {
    // `YAKS_SIMD` picks the IR read's instruction set: each one this CPU has writes the same
    // trajectory, byte for byte; a name that is no level, or one the CPU lacks, is a clear
    // input error (exit code 2) before anything runs.
    let dir = temp("simd");
    let levels = yaks::sim::sensor::SimdLevel::available();
    let mut trajectories = Vec::new();
    for level in &levels {
        let path = dir.join(format!("{}.csv", level.name()));
        let out = yaks()
            .env("YAKS_SIMD", level.name())
            .args(["-q", "sim", &world("avoid-walls.world"), "--steps", "300", "--seed", "3", "--trajectory"])
            .arg(&path)
            .output()
            .expect("run yaks-rs");
        ok(&out);
        trajectories.push(std::fs::read(&path).expect("trajectory"));
    }
    assert!(trajectories.windows(2).all(|w| w[0] == w[1]), "levels {levels:?} differ");
    let mut refused = vec!["neon"];
    refused.extend(["sse2", "avx2", "avx512"].into_iter().filter(|n| levels.iter().all(|l| l.name() != *n)));
    for name in refused {
        let out = yaks().env("YAKS_SIMD", name).args(["-q", "sim", &world("avoid-walls.world")]).output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains("YAKS_SIMD=") && stderr.contains(name), "{name}: {stderr}");
    }
}

/// A whole-number flag given a negative, fractional or too large value says what it takes (as
/// the Python keywords do), not the parser's "invalid digit found in string".
#[test]
fn a_whole_number_flag_out_of_its_range_says_what_is_allowed() {
    for (args, allowed) in [
        (&["evolve", "worlds/avoid-walls.world", "--steps=-1"][..], "from 0 to 18446744073709551615"),
        (&["evolve", "worlds/avoid-walls.world", "--trials", "1.5"][..], "from 0 to 4294967295"),
        (&["sim", "worlds/avoid-walls.world", "--seed", "18446744073709551616"][..], "from 0 to 18446744073709551615"),
    ] {
        let out = yaks().args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("yaks-rs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("must be a whole number {allowed}")), "{args:?}: {err}");
        assert!(!err.contains("invalid digit"), "{err}");
    }
}
