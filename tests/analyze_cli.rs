//! End-to-end: `yaks-rs analyze` on a shipped world with hand-made networks: the JSON parses
//! and its numbers are in range and agree with each other; the table and CSV have their rows;
//! bad input exits 2 with a message.
#![cfg(feature = "cli")]

use std::path::Path;
use std::process::{Command, Output};

mod cli_common;
use cli_common::json::{Json, parse_json};
use cli_common::{ok, temp, world};

fn yaks(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).output().expect("run yaks-rs")
}

/// An 8-4-2 `.net` whose wheels ignore the sensors: output biases `left`, `right`, every
/// other weight 0 (bias 0 stands still, 20 is full speed ahead).
fn fixed_net(dir: &Path, name: &str, left: f32, right: f32) -> String {
    let mut text = String::from("yaks-net 1\nlayers 8 4 2\nweights\n");
    for _ in 0..4 {
        text.push_str("0 0 0 0 0 0 0 0 0\n");
    }
    text.push_str(&format!("{left} 0 0 0 0\n{right} 0 0 0 0\n"));
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write net");
    path.display().to_string()
}

#[test]
fn json_report_parses_and_its_numbers_agree() {
    let dir = temp("json");
    let net = fixed_net(&dir, "ahead.net", 20.0, 20.0);
    let w = world("avoid-walls.world");
    let out = yaks(&["analyze", &w, &net, "--steps", "300", "--json"]);
    let report = parse_json(&ok(&out));
    assert_eq!(report.str("experiment"), "avoid-walls");
    assert_eq!(report.get("options").num("steps"), 300.0);
    let episodes = report.arr("episodes");
    assert_eq!(episodes.len(), 6);
    let (mut hits, mut clean, mut zones, mut distance) = (0.0, 0.0, 0.0, 0.0);
    let (mut net_sum, mut farthest_sum, mut in_place) = (0.0, 0.0, 0);
    for e in episodes {
        let (steps, lived, h) = (e.num("steps"), e.num("steps_lived"), e.num("hits"));
        assert_eq!(steps, 300.0);
        assert!((1.0..=steps).contains(&lived), "{e:?}");
        if h == 0.0 {
            assert_eq!(lived, steps);
            assert_eq!(e.num("contact_steps"), 0.0);
            clean += 1.0;
        } else {
            assert!(e.num("contact_steps") >= h && e.num("contact_steps") <= steps - lived + 1.0, "{e:?}");
        }
        for k in ["active_share", "right_contact_share", "left_contact_share", "coverage"] {
            assert!((0.0..=1.0).contains(&e.num(k)), "{k}: {e:?}");
        }
        // Both wheels are always set to full speed ahead; the robot moves forward or not at all.
        assert_eq!(e.num("mean_wheel_speed"), 1.0);
        assert!((0.0..=1.1).contains(&e.num("forward_speed")), "{e:?}");
        assert!(e.num("coverage") > 0.0 && e.num("covered_cells") <= e.num("reachable_cells"));
        assert!(["none", "right", "left", "both"].contains(&e.str("wall_side")));
        // The straight line from start to end is no longer than the farthest the robot got,
        // which is no longer than the path.
        let (net, farthest) = (e.num("net_displacement_mm"), e.num("farthest_from_start_mm"));
        assert!(0.0 <= net && net <= farthest + 1e-9 && farthest <= e.num("distance_mm") + 1e-9, "{e:?}");
        assert_eq!(e.get("stays_in_place"), &Json::Bool(farthest < 70.0), "{e:?}");
        hits += h;
        zones += e.num("zone_visits");
        distance += e.num("distance_mm");
        (net_sum, farthest_sum) = (net_sum + net, farthest_sum + farthest);
        in_place += u32::from(farthest < 70.0);
    }
    // Driving straight in a corridor ring of 140 mm, every start ends at a wall.
    assert!(hits >= 6.0, "{hits}");
    let totals = report.get("totals");
    assert_eq!(totals.num("episodes"), 6.0);
    assert_eq!(totals.num("hits"), hits);
    assert_eq!(totals.num("episodes_without_hit"), clean);
    assert_eq!(totals.num("zone_visits"), zones);
    assert!((totals.num("distance_mm") - distance).abs() < 1e-6 * distance.max(1.0));
    assert!(totals.num("min_coverage") <= totals.num("mean_coverage"));
    assert!((totals.num("mean_net_displacement_mm") - net_sum / 6.0).abs() < 1e-6);
    assert!((totals.num("mean_farthest_from_start_mm") - farthest_sum / 6.0).abs() < 1e-6);
    assert_eq!(totals.num("episodes_in_place"), f64::from(in_place));
    let starts = report.arr("starts");
    assert_eq!(starts.len(), 6);
    assert_eq!(starts[3].num("start"), 3.0);
    assert_eq!(starts[3].get("summary").num("episodes"), 1.0);
}

#[test]
fn table_and_csv_have_a_row_per_start_and_per_episode() {
    let dir = temp("table");
    let net = fixed_net(&dir, "still.net", 0.0, 0.0);
    let w = world("avoid-walls.world");
    let table = ok(&yaks(&["analyze", &w, &net, "--steps", "50", "--start", "0,2", "--start", "4"]));
    assert!(table.contains("steps lived") && table.contains("coverage %"), "{table}");
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.split_whitespace().next().is_some_and(|f| f == "total" || f.parse::<usize>().is_ok()))
        .collect();
    assert_eq!(rows.len(), 4, "{table}");
    assert!(rows[0].trim_start().starts_with("0 ") && rows[3].trim_start().starts_with("total"), "{table}");
    // Standing still: every start lives all 50 steps and goes nowhere.
    assert!(rows[3].split_whitespace().nth(1) == Some("50"), "{table}");
    assert!(table.contains("net m") && table.contains("farthest m"), "{table}");
    let last3: Vec<&str> = rows[3].split_whitespace().rev().take(3).collect();
    assert_eq!(last3, ["0.00"; 3], "no distance, no displacement: {table}");
    assert!(table.contains("in place:   3 of 3 episodes never got a body diameter (70 mm)"), "{table}");
    let csv = ok(&yaks(&["analyze", &w, &net, "--steps", "50", "--trials", "2", "--start", "1", "--csv"]));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let columns = lines[0].split(',').count();
    assert!(lines[0].starts_with("start,trial,seed,steps,steps_lived,hits"));
    assert!(lines[0].ends_with(",distance_mm,net_displacement_mm,farthest_from_start_mm,stays_in_place"), "{csv}");
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), columns, "{l}");
        assert!(l.starts_with("1,"), "{l}");
        assert!(l.ends_with(",0.0,0.0,0.0,1"), "standing still stays in place: {l}");
    }
    assert_ne!(lines[1].split(',').nth(2), lines[2].split(',').nth(2), "trials have their own seeds");
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = temp("bad");
    let net = fixed_net(&dir, "still.net", 0.0, 0.0);
    let w = world("avoid-walls.world");
    let junk = dir.join("junk.net");
    std::fs::write(&junk, "not a network\n").expect("write");
    let missing = dir.join("missing.world").display().to_string();
    for (args, says) in [
        (vec!["analyze", &w, &net, "--start", "6"], "start 6 does not exist (6 starts, numbered 0 to 5)"),
        (vec!["analyze", &w, &net, "--grid-mm", "0"], "grid cell"),
        (vec!["analyze", &w, &net, "--contact-mm=-1"], "contact distance"),
        (vec!["analyze", &w, &net, "--steps", "0"], "at least 1 step"),
        (vec!["analyze", &w, junk.to_str().expect("utf-8")], "not a yaks-rs network file"),
        (vec!["analyze", &missing, &net], "does not exist"),
        (vec!["analyze", &w, &net, "--json", "--csv"], "cannot be used with"),
    ] {
        let out = yaks(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

#[test]
fn population_measures_every_robot_of_a_run_folder() {
    let dir = temp("population");
    let run = dir.join("run");
    let w = world("avoid-walls.world");
    let run_s = run.display().to_string();
    ok(&yaks(&["evolve", &w, "--population", "6", "--generations", "2", "--champions", "0", "--out", &run_s, "-q"]));
    let csv = ok(&yaks(&["analyze", &w, &run_s, "--population", "--steps", "40", "--start", "0,3", "--csv"]));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7, "a header and one row per robot: {csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let full = header.iter().position(|h| *h == "full_speed_share").expect("full_speed_share column");
    for (i, l) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{l}");
        assert_eq!(cells[0], i.to_string());
        assert_eq!(cells[1], "2", "two starts, one trial: {l}");
        let share: f64 = cells[full].parse().expect("a number");
        assert!((0.0..=1.0).contains(&share), "{l}");
    }
    // Robots are measured in parallel; the rows come out the same every time.
    let again = ok(&yaks(&["analyze", &w, &run_s, "--population", "--steps", "40", "--start", "0,3", "--csv"]));
    assert_eq!(csv, again, "deterministic");
    let table = ok(&yaks(&["analyze", &w, &run_s, "--population", "--steps", "40"]));
    assert!(table.contains("population: 6 robots") && table.contains("full speed %"), "{table}");
    assert!(table.contains("of 6 robots have both wheels at full speed forward in every step"), "{table}");
    // A folder without --population, and --population on something that is not a run.
    for (args, says) in [
        (vec!["analyze", &w, &run_s], "--population"),
        (vec!["analyze", &w, &w, "--population"], "NET must be a run folder"),
    ] {
        let out = yaks(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}
