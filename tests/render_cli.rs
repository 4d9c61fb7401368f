//! The picture commands end to end: `render` (SVG, PNG, HTML), `plot`, `sim --svg`,
//! `run --svg`, and the pictures `evolve` leaves in its run folder; bad input exits 2 with a
//! located message.
#![cfg(feature = "cli")]

use std::path::Path;
use std::process::{Command, Output};

mod cli_common;
use cli_common::{ok, temp, world};

fn yaks(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).current_dir(dir).output().expect("run yaks-rs")
}

fn xml(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if let Err(e) = roxmltree::Document::parse(&text) {
        panic!("{} is not XML: {e}", path.display());
    }
    text
}

fn count_class(svg: &str, tag: &str, class: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("xml");
    doc.descendants().filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(class)).count()
}

fn png_size(path: &Path) -> (u32, u32) {
    let f = std::fs::File::open(path).expect("png file");
    let reader = png::Decoder::new(std::io::BufReader::new(f)).read_info().expect("a PNG");
    (reader.info().width, reader.info().height)
}

fn svg_size(svg: &str) -> (u32, u32) {
    let doc = roxmltree::Document::parse(svg).expect("xml");
    let get = |a: &str| doc.root_element().attribute(a).and_then(|v| v.parse::<f64>().ok()).expect(a) as u32;
    (get("width"), get("height"))
}

#[test]
fn sim_then_render_as_svg_png_and_replay() {
    let dir = temp("sim");
    let aw = world("avoid-walls.world");
    let out =
        ok(&yaks(&["sim", &aw, "--steps", "80", "--start", "0", "--trajectory", "a.csv", "--svg", "sim.svg"], &dir));
    assert!(out.contains("picture:    sim.svg"), "{out}");
    assert_eq!(count_class(&xml(&dir.join("sim.svg")), "path", "trajectory"), 1);
    ok(&yaks(&["sim", &aw, "--steps", "60", "--start", "3", "--trajectory", "b.csv"], &dir));

    let args = ["render", &aw, "--trajectory", "a.csv", "--trajectory", "b.csv", "-o", "w.svg", "--html", "w.html"];
    let out = ok(&yaks(&args, &dir));
    assert!(out.contains("picture: w.svg") && out.contains("replay:  w.html"), "{out}");
    let svg = xml(&dir.join("w.svg"));
    assert_eq!(count_class(&svg, "path", "trajectory"), 2);
    assert_eq!(count_class(&svg, "g", "start"), 6);
    assert!(svg.contains("Avoid walls"), "the world's name is the title");
    let html = std::fs::read_to_string(dir.join("w.html")).expect("html");
    assert!(html.contains("id=\"replay-data\"") && !html.contains("http"), "self-contained");
    assert_eq!(html.matches("],[").count() + 2, 81 + 61, "every row of both trajectories");

    ok(&yaks(&["render", &aw, "--trajectory", "a.csv", "-o", "w.png", "--png-scale", "0.5"], &dir));
    ok(&yaks(&["render", &aw, "--trajectory", "a.csv", "-o", "w1.svg"], &dir));
    let (w, h) = svg_size(&xml(&dir.join("w1.svg")));
    assert_eq!(png_size(&dir.join("w.png")), (w.div_ceil(2), h.div_ceil(2)));

    // No output named: WORLD-STEM.svg here.
    ok(&yaks(&["render", &world("maze.world")], &dir));
    assert_eq!(count_class(&xml(&dir.join("maze.svg")), "circle", "zone"), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_render_input_exits_2_with_a_located_message() {
    let dir = temp("bad");
    let aw = world("avoid-walls.world");
    let header = yaks::sim::episode::TRAJECTORY_HEADER;
    std::fs::write(
        dir.join("bad.csv"),
        format!("{header}\n0,0,1,2,3,0,0,0,0,0,0,0,0,0,0,0,0\n1,0.1,x,2,3,0,0,0,0,0,0,0,0,0,0,0,0\n"),
    )
    .expect("write");
    let cases: [(&[&str], &str); 5] = [
        (&["render", &aw, "--trajectory", "bad.csv"], "bad.csv:3: column `x_mm`: `x` is not a number"),
        (&["render", &aw, "--trajectory", "missing.csv"], "cannot read missing.csv"),
        (&["render", &aw, "-o", "w.jpg"], "must end in .svg or .png"),
        (&["render", &aw, "--html", "r.html"], "give at least one --trajectory"),
        (&["plot", "bad.csv"], "bad.csv:1: the header lacks the columns `generation`"),
    ];
    for (args, message) in cases {
        let out = yaks(args, &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    assert!(!dir.join("w.jpg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn evolve_leaves_fitness_and_best_pictures_and_plot_and_run_draw() {
    let dir = temp("evolve");
    let maze = world("maze.world");
    for seed in ["1", "2"] {
        let out = ok(&yaks(
            &[
                "evolve",
                &maze,
                "--population",
                "8",
                "--generations",
                "3",
                "--steps",
                "40",
                "--seed",
                seed,
                "--threads",
                "1",
                "--out",
                &format!("run{seed}"),
            ],
            &dir,
        ));
        assert!(out.contains("pictures:"), "{out}");
    }
    let fitness = xml(&dir.join("run1/fitness.svg"));
    assert_eq!(count_class(&fitness, "path", "series-best"), 1);
    let best = xml(&dir.join("run1/best.svg"));
    assert_eq!(count_class(&best, "path", "trajectory"), 6, "one path per start");
    assert_eq!(count_class(&best, "circle", "zone"), 2);

    // Two runs: a band; a run folder stands for its log.csv.
    ok(&yaks(&["plot", "run1", "run2/log.csv", "-o", "both.svg"], &dir));
    assert_eq!(count_class(&xml(&dir.join("both.svg")), "polygon", "band-best"), 1);
    ok(&yaks(&["plot", "run1/log.csv", "-o", "f.png"], &dir));
    let (w, h) = svg_size(&fitness);
    assert_eq!(png_size(&dir.join("f.png")), (w, h));

    let out = ok(&yaks(&["run", &maze, "run1/best.net", "--start", "2", "--steps", "40", "--svg", "run.svg"], &dir));
    assert!(out.contains("picture:     run.svg"), "{out}");
    assert_eq!(count_class(&xml(&dir.join("run.svg")), "path", "trajectory"), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A team run and a lone run of the same world and seed go to folders of their own, and
/// `plot` never averages them together: a picture for the lone runs, one for the team.
#[test]
fn team_runs_have_their_own_folder_and_plot() {
    let dir = temp("team-plot");
    let maze = world("maze.world");
    let quick = ["--population", "4", "--generations", "2", "--steps", "20", "--threads", "1"];
    for extra in [&["--robots", "3"][..], &[], &["--seed", "2"]] {
        let mut args = vec!["evolve", maze.as_str()];
        args.extend(quick);
        args.extend(extra);
        ok(&yaks(&args, &dir));
    }
    for run in ["runs/maze-team3-1", "runs/maze-1", "runs/maze-2"] {
        assert!(dir.join(run).join("checkpoint").is_file(), "{run}");
    }
    let out = ok(&yaks(&["plot", "runs/maze-1", "runs/maze-team3-1", "runs/maze-2", "-o", "f.svg"], &dir));
    assert!(out.contains("plot: f-maze.svg (2 runs)"), "{out}");
    assert!(out.contains("plot: f-maze-team3.svg (1 run)"), "{out}");
    assert_eq!(count_class(&xml(&dir.join("f-maze.svg")), "polygon", "band-best"), 1);
    assert_eq!(count_class(&xml(&dir.join("f-maze-team3.svg")), "path", "series-best"), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
