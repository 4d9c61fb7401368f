//! `--robots N` on the command line: `sim` and `run` with a team, the trajectory CSV's
//! `robot` column, and every robot its own colour in `render`'s pictures and replay.
#![cfg(feature = "cli")]

use std::path::PathBuf;
use std::process::{Command, Output};

fn yaks(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).current_dir(dir).output().expect("run yaks-rs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("yaks-team-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn root(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p).display().to_string()
}

#[test]
fn sim_with_a_team_writes_a_robot_column_and_render_draws_each_robot() {
    let dir = scratch("sim");
    let maze = root("worlds/maze.world");
    let o =
        yaks(&["sim", &maze, "--robots", "3", "--steps", "50", "--trajectory", "team.csv", "--svg", "team.svg"], &dir);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("robots:     3 (3 on world starts, 0 on random free poses)"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("team.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(yaks::sim::episode::TEAM_TRAJECTORY_HEADER));
    let robots: Vec<&str> = lines.map(|l| l.rsplit(',').next().expect("robot")).collect();
    assert_eq!(robots.len(), 3 * 51);
    assert_eq!(&robots[..6], ["0", "1", "2", "0", "1", "2"]);
    // The same seed gives the same bytes.
    let again = yaks(&["sim", &maze, "--robots", "3", "--steps", "50", "--trajectory", "again.csv"], &dir);
    assert!(again.status.success());
    assert_eq!(std::fs::read(dir.join("again.csv")).expect("csv"), csv.as_bytes());

    // render splits a team's file by robot: three paths, three colours, and a replay of three.
    let o = yaks(&["render", &maze, "--trajectory", "team.csv", "-o", "r.svg", "--html", "r.html"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(dir.join("r.svg")).expect("svg");
    for k in 0..3 {
        assert!(svg.contains(&format!("team robot {k}:")), "legend of robot {k}");
        assert!(svg.contains(yaks::render::world::path_colour(k)), "colour of robot {k}");
    }
    let html = std::fs::read_to_string(dir.join("r.html")).expect("html");
    assert!(html.contains("<option>team robot 2</option>"), "the replay lists robot 2");
    // A lone robot's CSV reads as before: one path.
    let o = yaks(&["sim", &maze, "--steps", "20", "--trajectory", "one.csv"], &dir);
    assert!(o.status.success());
    let one = yaks::render::read_trajectories(&dir.join("one.csv")).expect("one robot");
    assert_eq!((one.len(), one[0].label.as_str(), one[0].steps.len()), (1, "one", 21));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_with_a_team_reports_the_team_and_bad_counts_are_usage_errors() {
    let dir = scratch("run");
    let maze = root("worlds/maze.world");
    let net = root("tests/data/maze-champion.net");
    let o = yaks(&["run", &maze, &net, "--robots", "2", "--steps", "100", "--trajectory", "t.csv"], &dir);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    for want in ["robots:      2", "fitness:     ", "(team: the mean of the robots')", "coverage:    "] {
        assert!(stdout.contains(want), "{want} in {stdout}");
    }
    for bad in ["0", "-1", "two", "100001"] {
        let o = yaks(&["sim", &maze, "--robots", bad], &dir);
        assert_eq!(o.status.code(), Some(2), "--robots {bad}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // More robots than the arena holds: an input error, not a hang or a panic.
    std::fs::write(dir.join("tiny.world"), "arena 200 200\n").expect("world");
    let o = yaks(&["sim", "tiny.world", "--robots", "50", "--steps", "1"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no free place"), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_team_evolved_with_lamps_and_light_inputs_runs_and_resumes_with_them() {
    let dir = scratch("lamps");
    let arena = root("worlds/arena.world");
    let evolve = [
        "evolve",
        &arena,
        "--robots",
        "3",
        "--robot-lamp",
        "0.8",
        "--robot-lamp-range",
        "400",
        "--inputs",
        "light",
        "--population",
        "6",
        "--generations",
        "1",
        "--steps",
        "40",
        "--champions",
        "0",
        "--out",
        "run",
        "-q",
    ];
    let o = yaks(&evolve, &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = std::fs::read_to_string(dir.join("run/config")).expect("config");
    assert!(config.contains("inputs = light\nrobot-lamp = 0.8\nrobot-lamp-range = 400\n"), "{config}");
    let net = std::fs::read_to_string(dir.join("run/best.net")).expect("net");
    assert!(net.contains("layers 8 4 2\nsteepness 1\ninputs light\n"), "{net}");
    let o = yaks(&["evolve", "--resume", "run", "--generations", "2", "-q"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = yaks(&["evolve", "--resume", "run", "--robot-lamp", "1"], &dir);
    assert_eq!(o.status.code(), Some(2), "the lamp is the run's: {}", String::from_utf8_lossy(&o.stderr));
    let run = ["run", &arena, "run/best.net", "--robots", "3", "--robot-lamp", "0.8", "--robot-lamp-range", "400"];
    let o = yaks(&[&run[..], &["--steps", "40"]].concat(), &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = yaks(&["analyze", &arena, "run/best.net", "--steps", "40", "--trials", "1", "--robot-lamp", "0.8"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (bad, why) in [(&["--robot-lamp-range", "400"][..], "needs a lamp"), (&["--robot-lamp", "0"], "positive")] {
        let o = yaks(&[&["run", &arena, "run/best.net"][..], bad].concat(), &dir);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && stderr.contains(why), "{stderr}");
    }
}
