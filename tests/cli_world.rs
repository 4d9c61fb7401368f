//! End-to-end: the `yaks-rs world` commands as a user runs them.
#![cfg(feature = "cli")]

mod data_common;

use std::path::PathBuf;
use std::process::Command;

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name)
}

fn ksim_dir() -> Option<PathBuf> {
    data_common::dataset(data_common::Dataset::KsimWorlds)
}

#[test]
fn check_accepts_the_shipped_and_the_ksim_worlds() {
    let mut files: Vec<PathBuf> =
        ["avoid-walls.world", "maze.world", "arena.world", "calibration.world"].map(shipped).into();
    if let Some(dir) = ksim_dir() {
        let mut k: Vec<PathBuf> = std::fs::read_dir(dir)
            .expect("read KSim folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "world"))
            .collect();
        k.sort();
        assert_eq!(k.len(), 19);
        files.extend(k);
    }
    let out = yaks().arg("world").arg("check").args(&files).output().expect("run");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout:\n{stdout}\nstderr:\n{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(stdout.lines().count(), files.len());
    assert!(stdout.contains("avoid-walls.world: ok (yaks): arena 800 x 670 mm"), "{stdout}");
    assert!(stdout.contains("maze.world: ok (yaks): arena 1000 x 1000 mm, 9 walls, 6 starts, 2 zones"), "{stdout}");
    assert!(stdout.contains("calibration.world: ok (yaks): arena 1200 x 800 mm, 1 wall, 2 starts"), "{stdout}");
    if files.len() > 4 {
        assert!(stdout.contains("chaos.world: ok (ksim2)"), "{stdout}");
    }
}

#[test]
fn three_mistakes_give_three_located_errors_and_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("yaks-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.world");
    std::fs::write(&bad, "arena 800 600\nbox 100 100 50\ncylinder 300 300 abc\nstrat 100 100 0\n").expect("write");
    let out = yaks().args(["world", "check"]).arg(&bad).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let located: Vec<&str> = stderr.lines().filter(|l| l.contains(": error: ")).collect();
    let shown = bad.display().to_string();
    assert_eq!(located.len(), 3, "{stderr}");
    assert!(located[0].starts_with(&format!("{shown}:2:15: error: `box` is missing field H")), "{stderr}");
    assert!(located[1].starts_with(&format!("{shown}:3:18: error: `abc` is not a number")), "{stderr}");
    assert!(located[2].starts_with(&format!("{shown}:4:1: error: unknown statement `strat`")), "{stderr}");
    assert!(stderr.contains("3 errors found"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_file_is_bad_input() {
    let out = yaks().args(["world", "check", "no/such.world"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("world file no/such.world does not exist"));
}

#[test]
fn usage_errors_exit_2_and_help_and_version_work() {
    assert_eq!(yaks().args(["world", "frobnicate"]).output().expect("run").status.code(), Some(2));
    let help = yaks().arg("--help").output().expect("run");
    assert!(help.status.success() && String::from_utf8_lossy(&help.stdout).contains("world"));
    let version = yaks().arg("--version").output().expect("run");
    assert_eq!(String::from_utf8_lossy(&version.stdout).trim(), format!("yaks-rs {}", env!("CARGO_PKG_VERSION")));
}

#[test]
fn show_tells_the_robots_lamp() {
    let dir = std::env::temp_dir().join(format!("yaks-show-lamp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("lit.world");
    std::fs::write(&file, "arena 500 500\nrobot-lamp 0.5 range 600\n").expect("write");
    let out = yaks().args(["world", "show"]).arg(&file).output().expect("run");
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && s.contains("robot lamp: intensity 0.5, range 600 mm, on every robot"), "{s}");
    std::fs::write(&file, "arena 500 500\nrobot-lamp 0.5 range 600 beam 45\n").expect("write");
    let out = yaks().args(["world", "show"]).arg(&file).output().expect("run");
    let s = String::from_utf8_lossy(&out.stdout);
    let tail = "robot lamp: intensity 0.5, range 600 mm, shining backwards ±45 deg, on every robot";
    assert!(out.status.success() && s.contains(tail), "{s}");
}

#[test]
fn show_summarises_and_convert_round_trips() {
    let out = yaks().args(["world", "show"]).arg(shipped("maze.world")).output().expect("run");
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{s}");
    assert!(s.contains("arena:     1000 x 1000 mm") && s.contains("starts:    6") && s.contains("zones:     2"), "{s}");
    let dir = std::env::temp_dir().join(format!("yaks-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out_file = dir.join("maze-copy.world");
    let st =
        yaks().args(["world", "convert"]).arg(shipped("maze.world")).arg("-o").arg(&out_file).status().expect("run");
    assert!(st.success());
    let original = yaks::world::load(&shipped("maze.world")).expect("load").0;
    let copy = yaks::world::load(&out_file).expect("load copy").0;
    assert_eq!(original, copy);
    if let Some(k) = ksim_dir() {
        let out_file = dir.join("maze-ksim.world");
        let st =
            yaks().args(["world", "convert"]).arg(k.join("maze.world")).arg("-o").arg(&out_file).status().expect("run");
        assert!(st.success());
        let (converted, format) = yaks::world::load(&out_file).expect("converted KSim world reads back");
        assert_eq!(format, yaks::world::Format::Yaks);
        let (original, _) = yaks::world::load(&k.join("maze.world")).expect("load KSim");
        assert_eq!(converted.boxes, original.boxes);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn maze_writes_a_checked_world_and_mirror_mirrors_it() {
    use yaks::world::maze::{MazeSpec, perfect_maze};
    let dir = std::env::temp_dir().join(format!("yaks-maze-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let maze = dir.join("maze.world");
    let flags = ["--columns", "6", "--rows", "4", "--seed", "3"];
    let out = yaks().args(["world", "maze"]).args(flags).arg("-o").arg(&maze).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("wrote "));
    let text = std::fs::read_to_string(&maze).expect("read the maze");
    let header = "# made by `yaks-rs world maze --columns 6 --rows 4 --cell-mm 200 --thickness 10 --seed 3 --starts 6 \
                  --zones 2 --zone-radius-mm 55`\n";
    assert!(text.starts_with(header), "{text}");
    let (w, _) = yaks::world::load(&maze).expect("the maze reads back");
    assert_eq!(w, perfect_maze(&MazeSpec { columns: 6, rows: 4, ..MazeSpec::default() }, 3).expect("valid"));
    assert_eq!(w.name.as_deref(), Some("Perfect maze 6x4 seed 3"));

    let check = yaks().args(["world", "check"]).arg(&maze).output().expect("run");
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success() && stdout.contains("ok (yaks): arena 1200 x 800 mm"), "{stdout}");
    let to_stdout = yaks().args(["world", "maze"]).args(flags).args(["-o", "-"]).output().expect("run");
    assert_eq!(String::from_utf8_lossy(&to_stdout.stdout), text, "the same flags give the same bytes");

    let mirror = dir.join("mirror.world");
    let out = yaks().args(["world", "mirror"]).arg(&maze).arg("-o").arg(&mirror).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mirror_text = std::fs::read_to_string(&mirror).expect("read the mirror");
    assert!(mirror_text.starts_with("# the mirror image (x -> width - x) of "), "{mirror_text}");
    let (m, _) = yaks::world::load(&mirror).expect("the mirror reads back");
    assert_eq!(m, w.mirrored());
    assert_eq!(m.name.as_deref(), Some("Perfect maze 6x4 seed 3 (mirrored)"));
    let back = yaks().args(["world", "mirror"]).arg(&mirror).args(["-o", "-"]).output().expect("run");
    let back = yaks::world::yaks_style::parse("back", &String::from_utf8_lossy(&back.stdout)).expect("parses");
    assert_eq!(back, w, "the mirror of the mirror is the maze");

    // The paper's maze, mirrored, passes the checks too.
    let out = yaks().args(["world", "mirror"]).arg(shipped("maze.world")).args(["-o", "-"]).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mirrored = yaks::world::yaks_style::parse("m", &String::from_utf8_lossy(&out.stdout)).expect("valid");
    assert_eq!(mirrored, yaks::world::load(&shipped("maze.world")).expect("load").0.mirrored());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_maze_flags_exit_2_with_a_clear_message() {
    let cases: [(&[&str], &str); 8] = [
        (&["--columns", "0"], "a maze needs at least 2 cells, not 0 x 5"),
        (&["--rows", "101"], "too large: at most 100 cells per side"),
        (&["--cell-mm", "75"], "no wider than a 70 mm Khepera II"),
        (&["--cell-mm", "-5"], "the cell size must be more than 0"),
        (&["--thickness", "nan"], "the wall thickness must be a positive number"),
        (&["--columns", "2", "--rows", "2"], "6 starts and 2 zones need 8 cells"),
        (&["--columns", "abc"], "invalid value 'abc'"),
        (&["--colums", "5"], "unexpected argument '--colums'"),
    ];
    for (flags, message) in cases {
        let out = yaks().args(["world", "maze", "-o", "-"]).args(flags).output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(message), "{flags:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{flags:?}");
    }
    let out = yaks().args(["world", "maze"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2), "-o is required");
    let out = yaks().args(["world", "mirror", "no/such.world", "-o", "-"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("world file no/such.world does not exist"));
}

/// The worlds that `world check` once passed and then broke a command: each is refused by
/// `world check` and by every command that reads a world, located, with exit code 2.
#[test]
fn worlds_beyond_the_limits_are_refused_by_every_command() {
    let dir = std::env::temp_dir().join(format!("yaks-cli-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let cases = [
        (
            "wide.world",
            "arena 99999999999 600\nstart 300 300 0\n",
            ":1:7: error: the arena width must be 1 to 20000 mm",
        ),
        ("tall.world", "arena 600 4294967296\n", ":1:11: error: the arena height must be 1 to 20000 mm"),
        (
            "far.world",
            "arena 1000 1000\nwall 600 600 1e39 600\nstart 100 300 90\n",
            ":2:1: error: this wall reaches x = 1.000e39 mm, more than one arena size (1000 mm) outside the arena",
        ),
        ("zone.world", "arena 1000 1000\nzone 500 500 1.8e19\n", ":2:1: error: this zone reaches"),
    ];
    for (name, text, message) in cases {
        let file = dir.join(name);
        std::fs::write(&file, text).expect("write");
        let w = file.display().to_string();
        let out_dir = dir.join(format!("run-{name}")).display().to_string();
        let png = dir.join("x.png").display().to_string();
        let n = net.display().to_string();
        let commands: [Vec<&str>; 6] = [
            vec!["world", "check", &w],
            vec!["sim", &w, "--steps", "5"],
            vec!["evolve", &w, "--population", "4", "--generations", "1", "--steps", "5", "--out", &out_dir],
            vec!["run", &w, &n, "--steps", "5"],
            vec!["render", &w, "-o", &png],
            vec!["analyze", &w, &n, "--steps", "5"],
        ];
        for args in commands {
            let out = yaks().args(&args).output().expect("run");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
            assert!(stderr.contains(&format!("{w}{message}")), "{args:?}: {stderr}");
        }
    }
}

/// A trajectory CSV or binary data given as a world is named as such in one line.
#[test]
fn files_that_are_not_worlds_are_named_as_such() {
    let dir = std::env::temp_dir().join(format!("yaks-cli-notworld-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("path.csv");
    let rows: String = (0..3000).map(|i| format!("{i},0.0,100,200,90,0,0,0,0,0,0,0,0,0,0,0,0\n")).collect();
    std::fs::write(&csv, format!("{}\n{rows}", yaks::sim::episode::TRAJECTORY_HEADER)).expect("write");
    let bin = dir.join("b.world");
    std::fs::write(&bin, [0x7f, b'E', b'L', b'F', 2, 1, 1, 0, 0, 0, 0xff, 0xfe, b'\n', 0]).expect("write");
    for (file, what) in [(&csv, "looks like a trajectory CSV file"), (&bin, "looks like binary data")] {
        let out = yaks().args(["world", "check"]).arg(file).output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.contains("error:")).collect();
        assert_eq!(errors.len(), 1, "{stderr}");
        assert!(
            errors[0].starts_with(&format!("{}: error: this {what}", file.display()))
                && errors[0].ends_with("not a world file"),
            "{stderr}"
        );
        assert!(stderr.lines().count() <= 3, "{stderr}");
    }
}

/// A file of junk lines gets the first 20 errors and a count of the rest.
#[test]
fn errors_are_capped() {
    let dir = std::env::temp_dir().join(format!("yaks-cli-junk-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let junk = dir.join("junk.world");
    std::fs::write(&junk, "qwerty 1 2\n".repeat(500)).expect("write");
    let out = yaks().args(["world", "check"]).arg(&junk).output().expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.matches(": error: ").count(), 20, "{stderr}");
    assert!(stderr.contains("… and 481 more errors"), "{stderr}");
    assert!(stderr.contains("501 errors found"), "{stderr}");
}
