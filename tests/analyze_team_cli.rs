//! End-to-end: `yaks-rs analyze --robots N` on a shipped world with a shipped champion: the
//! group measures are present and sane, the same on any thread count; the picture has a path
//! per robot, each in its own colour; a lone robot's analysis is as it was, byte for byte.
#![cfg(feature = "cli")]

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output};
use yaks::math;

mod cli_common;
use cli_common::json::{Json, parse_json};
use cli_common::{ok, temp, world};

fn yaks(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).output().expect("run yaks-rs")
}

fn champion() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maze-champion.net").display().to_string()
}

#[test]
fn a_team_of_three_reports_its_group_measures() {
    let (w, net) = (world("maze.world"), champion());
    let args = ["analyze", &w, &net, "--robots", "3", "--steps", "300", "--json"];
    let text = ok(&Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("run"));
    let again = ok(&Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(args)
        .env("RAYON_NUM_THREADS", "3")
        .output()
        .expect("run"));
    assert_eq!(text, again, "the same on any thread count");
    let r = parse_json(&text);
    let o = r.get("options");
    assert_eq!((o.num("robots"), o.num("window_steps"), o.num("link_mm")), (3.0, 100.0, 140.0));
    let episodes = r.arr("episodes");
    assert_eq!(episodes.len(), 6, "one per start of the maze");
    let diagonal_mm = math::hypot(2000.0f64, 2000.0);
    let mut contacts = 0.0;
    for e in episodes {
        let g = e.get("group");
        let robots = e.arr("robots");
        assert_eq!(robots.len(), 3);
        for (i, m) in robots.iter().enumerate() {
            assert_eq!(m.num("robot"), i as f64);
            assert_eq!(m.num("steps"), 300.0);
            assert!(m.num("covered_cells") <= m.num("reachable_cells"), "{m:?}");
            // The champion follows the wall on its right, in a team as alone.
            assert_eq!(m.str("wall_side"), "right", "{m:?}");
        }
        for k in ["radius_start_mm", "radius_end_mm", "radius_mean_mm", "radius_max_mm"] {
            assert!((0.0..diagonal_mm / 2.0).contains(&g.num(k)), "{k}: {g:?}");
        }
        assert!(g.num("radius_max_mm") >= g.num("radius_mean_mm"), "{g:?}");
        assert!(g.num("radius_start_mm") > 70.0, "the robots start apart: {g:?}");
        assert!((1.0..=3.0).contains(&g.num("largest_cluster_end")), "{g:?}");
        assert!((1.0..=3.0).contains(&g.num("largest_cluster_mean")), "{g:?}");
        assert!((0.0..=1.0).contains(&g.num("alignment_mean")), "{g:?}");
        // Three wall followers at about 80 % of full speed move their centre, not as fast.
        assert!(g.num("centre_speed") > 0.0 && g.num("centre_speed") < 1.0, "{g:?}");
        assert_eq!(g.num("window_steps"), 100.0);
        let best_alone = robots.iter().map(|m| m.num("covered_cells")).fold(0.0, f64::max);
        assert!(g.num("team_covered_cells") >= best_alone, "the union covers at least each path: {g:?}");
        assert!((0.0..=1.0).contains(&g.num("team_coverage")), "{g:?}");
        contacts += g.num("robot_contacts") + g.num("wall_contacts");
    }
    assert!(contacts >= 0.0);
    assert_eq!(r.get("totals").num("episodes"), 18.0, "every robot's episodes");
    assert_eq!(r.get("group").num("episodes"), 6.0);
    assert_eq!(r.arr("starts")[0].get("group").num("episodes"), 1.0);
    // The table and CSV carry the same: a group table, a row per episode and robot.
    let table = ok(&yaks(&["analyze", &w, &net, "--robots", "3", "--steps", "60", "--start", "2"]));
    assert!(table.contains("team:       3 robots") && table.contains("robot contacts"), "{table}");
    let csv = ok(&yaks(&["analyze", &w, &net, "--robots", "3", "--steps", "60", "--start", "2", "--csv"]));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for k in ["robot", "radius_mean_mm", "largest_cluster_end", "alignment_mean", "centre_speed", "robot_contacts"] {
        assert!(header.contains(&k), "{k}: {header:?}");
    }
    assert!(lines[1..].iter().all(|l| l.split(',').count() == header.len()));
}

#[test]
fn the_picture_has_a_path_per_robot_in_its_own_colour() {
    let dir = temp("team-picture");
    let (w, net) = (world("maze.world"), champion());
    let svg_path = dir.join("team.svg");
    let svg_s = svg_path.display().to_string();
    ok(&yaks(&["analyze", &w, &net, "--robots", "4", "--steps", "200", "--start", "1", "--svg", &svg_s]));
    let svg = std::fs::read_to_string(&svg_path).expect("picture");
    let runs: Vec<&str> = svg.split("<g class=\"run\" stroke=\"").skip(1).collect();
    assert_eq!(runs.len(), 4, "one path per robot");
    let colours: BTreeSet<&str> = runs.iter().map(|r| r.split('"').next().unwrap_or("")).collect();
    assert_eq!(colours.len(), 4, "{colours:?}");
    assert_eq!(svg.matches("class=\"trajectory\"").count(), 4);
    assert_eq!(svg.matches("body-start").count(), 4, "each start marked");
    assert_eq!(svg.matches("body-end").count(), 4, "each end marked");
    assert!(svg.contains("robot 3"), "the legend names the robots");
    let png = dir.join("team.png");
    ok(&yaks(&[
        "analyze",
        &w,
        &net,
        "--robots",
        "2",
        "--steps",
        "20",
        "--start",
        "1",
        "--svg",
        &png.display().to_string(),
    ]));
    assert!(std::fs::read(&png).expect("png").starts_with(b"\x89PNG"));
}

#[test]
fn a_lone_robot_is_analysed_as_before() {
    // The fixture is the CSV of a lone robot's analysis from before teams were analysed.
    let (w, net) = (world("maze.world"), champion());
    let csv = ok(&yaks(&["analyze", &w, &net, "--steps", "200", "--trials", "2", "--csv"]));
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maze-champion-analysis.csv");
    assert_eq!(csv, std::fs::read_to_string(fixture).expect("fixture"));
    let one = ok(&yaks(&["analyze", &w, &net, "--steps", "50", "--robots", "1", "--json"]));
    assert_eq!(one, ok(&yaks(&["analyze", &w, &net, "--steps", "50", "--json"])));
    assert!(!matches!(parse_json(&one).get("options"), Json::Obj(o) if o.contains_key("robots")));
}

#[test]
fn bad_team_flags_exit_2_with_a_message() {
    let (w, net) = (world("maze.world"), champion());
    for (args, says) in [
        (vec!["analyze", &w, &net, "--robots", "0"], "must be 1..="),
        (vec!["analyze", &w, &net, "--robots", "3", "--population"], "cannot be used with"),
        (vec!["analyze", &w, &net, "--robots", "3", "--window-steps", "0"], "window-steps"),
        (vec!["analyze", &w, &net, "--robots", "3", "--link-mm=-1", "--steps", "5"], "link distance"),
        (vec!["analyze", &w, &net, "--robots", "2", "--svg", "team.txt"], "team.txt"),
    ] {
        let out = yaks(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

#[test]
fn run_covers_what_analyze_covers_for_a_team_standing_still() {
    // Two robots that never move cover two discs, not the band between them: `run --robots`
    // and `analyze --robots` measure the same coverage.
    let dir = temp("still-team");
    let mut text = String::from("yaks-net 1\nlayers 8 4 2\nweights\n");
    text.push_str(&"0 0 0 0 0 0 0 0 0\n".repeat(4));
    text.push_str(&"0 0 0 0 0\n".repeat(2));
    let net = dir.join("still.net");
    std::fs::write(&net, text).expect("write net");
    let (w, net) = (world("avoid-walls.world"), net.display().to_string());
    let flags = ["--robots", "2", "--start", "0", "--steps", "20", "--motor-noise", "0"];
    let run = ok(&yaks(&[&["run", &w, &net][..], &flags].concat()));
    let line = run.lines().find(|l| l.starts_with("coverage:")).expect("a coverage line");
    let report = parse_json(&ok(&yaks(&[&["analyze", &w, &net, "--json"][..], &flags].concat())));
    let g = report.arr("episodes")[0].get("group");
    assert_eq!(g.num("robot_contacts") + report.get("totals").num("distance_mm"), 0.0);
    let want = format!("coverage:    {:.1} %", 100.0 * g.num("team_coverage"));
    assert!(line.starts_with(&want), "{line} / {want}");
}
