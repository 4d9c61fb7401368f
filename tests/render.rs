//! Pictures: every SVG parses as XML (roxmltree) and holds the expected elements, PNGs
//! decode (png) at the declared size and show text, the replay page embeds the trajectory
//! and refers to nothing outside itself, the CSV readers locate errors and never panic.
#![cfg(feature = "png")]

mod data_common;

use std::path::Path;

use proptest::prelude::*;
use yaks::math;
use yaks::render::csv::{parse_log, parse_trajectory};
use yaks::render::{
    FitnessLog, LogRow, PictureOptions, PlotOptions, ReplayOptions, Trajectory, TrajectoryStep, fitness_svg,
    replay_html, svg_to_png, world_svg,
};
use yaks::sim::Body;
use yaks::sim::episode::{TRAJECTORY_HEADER, TrajectoryCsv, trajectory_row};
use yaks::world::{BoxObstacle, KsimObject, KsimObjectKind, Light, Origin, Point, World};

fn shipped(name: &str) -> World {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
    yaks::world::load(&path).unwrap_or_else(|e| panic!("{e}")).0
}

/// A path along a straight line from (x, y) heading east; `hits` lists the rows in contact.
fn line_path(label: &str, x: f64, y: f64, rows: usize, hits: &[usize]) -> Trajectory {
    let steps = (0..rows)
        .map(|i| TrajectoryStep {
            step: i as u64,
            time_s: i as f64 * 0.1,
            x_mm: x + 5.0 * i as f64,
            y_mm: y,
            heading_deg: 0.0,
            ir: [i as u16 % 1024, 0, 0, 0, 0, 0, 0, 1023],
            left: 5,
            right: 5,
            hit: hits.contains(&i),
            zone_visits: 0,
        })
        .collect();
    Trajectory::new(label, steps)
}

fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML: {e}\n{svg}"))
}

/// Elements named `tag` with class `class`.
fn count(doc: &roxmltree::Document<'_>, tag: &str, class: &str) -> usize {
    doc.descendants().filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(class)).count()
}

fn size(doc: &roxmltree::Document<'_>) -> (f64, f64) {
    let root = doc.root_element();
    let get = |a: &str| root.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap_or_else(|| panic!("no {a}"));
    (get("width"), get("height"))
}

#[test]
fn the_avoid_walls_picture_has_every_part() {
    let world = shipped("avoid-walls.world");
    let paths = [
        line_path("a", 100.0, 70.0, 60, &[]),
        // Contacts at rows 10-12 (one contact) and 40 (another): two crosses.
        line_path("b", 100.0, 600.0, 60, &[10, 11, 12, 40]),
    ];
    let opts = PictureOptions { title: Some("Avoid <walls> & co".into()), ..PictureOptions::default() };
    let svg = world_svg(&world, &paths, &opts);
    let doc = parse(&svg);
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert_eq!(doc.root_element().tag_name().namespace(), Some("http://www.w3.org/2000/svg"));
    assert_eq!(count(&doc, "path", "trajectory"), 2);
    assert_eq!(count(&doc, "polygon", "box"), world.boxes.len());
    assert_eq!(count(&doc, "g", "start"), world.starts.len());
    assert_eq!(count(&doc, "circle", "zone"), 0);
    assert_eq!(count(&doc, "path", "hit"), 2);
    assert_eq!(count(&doc, "g", "body-start"), 2);
    assert_eq!(count(&doc, "g", "body-end"), 2);
    assert_eq!(count(&doc, "text", "title"), 1);
    let title = doc.descendants().find(|n| n.attribute("class") == Some("title")).and_then(|n| n.text());
    assert_eq!(title, Some("Avoid <walls> & co"));
    assert!(doc.descendants().any(|n| n.attribute("id") == Some("scale-bar")));
    assert!(svg.contains(">100 mm<"), "scale bar label");
    // Default scale: the 800 mm side is 800 px, so the picture is wider than that.
    let (w, h) = size(&doc);
    assert!(w >= 800.0 && h >= 670.0, "{w} x {h}");
    // The same input gives the same bytes.
    assert_eq!(svg, world_svg(&world, &paths, &opts));
}

#[test]
fn the_maze_picture_has_its_walls_and_one_circle_per_zone() {
    let world = shipped("maze.world");
    let svg = world_svg(&world, &[line_path("a", 100.0, 300.0, 10, &[])], &PictureOptions::default());
    let doc = parse(&svg);
    assert_eq!(count(&doc, "polygon", "wall"), world.walls.len());
    assert_eq!(count(&doc, "circle", "zone"), world.zones.len());
    assert_eq!(world.zones.len(), 2);
    assert_eq!(count(&doc, "g", "start"), 6);
    assert_eq!(count(&doc, "path", "trajectory"), 1);
}

/// The rings of a picture's zone entries: (cx, cy, r) px.
fn entry_rings(doc: &roxmltree::Document<'_>) -> Vec<(f64, f64, f64)> {
    let num = |n: roxmltree::Node<'_, '_>, a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).expect(a);
    doc.descendants()
        .filter(|n| n.has_tag_name("circle") && n.attribute("class") == Some("zone-entry"))
        .map(|n| (num(n, "cx"), num(n, "cy"), num(n, "r")))
        .collect()
}

/// The maze's zones move away when entered: the picture rings each place a zone was
/// entered at (the world's place for a first visit, a relocated one after), from the
/// episode's records (`run --svg`, `best.svg`) and from its trajectory CSV (`render`) alike.
#[test]
fn pictures_ring_the_zones_where_the_robot_entered_them() {
    let world = shipped("maze.world");
    let ir = yaks::sim::sensor::GeometricIr::default();
    let scene = yaks::sim::Scene::new(&world, Body::new(yaks::sim::Model::KheperaII).scene_reach_mm(&ir));
    let config = yaks::sim::SimConfig { relocate_zones: true, ..yaks::sim::SimConfig::default() };
    let start = yaks::sim::StartChoice::Index(0);
    let mut robot = yaks::sim::SimRobot::new(&world, &scene, &ir, config, start, 1).expect("robot");
    let net =
        yaks::controller::NetFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maze-champion.net"))
            .expect("net");
    let mut controller = yaks::controller::NetController::new(net.network).expect("controller");
    let csv = TrajectoryCsv { team: false, zone_entries: true };
    let mut text = format!("{}\n", csv.header());
    let mut records = Vec::new();
    yaks::sim::episode::run_episode(&mut robot, &mut controller, 1000, false, |r| {
        records.push(r.clone());
        text.push_str(&csv.row(0, r));
        text.push('\n');
    });
    let direct = Trajectory::from_records("t", &records);
    let entries = &direct.zone_entries;
    let visits = records.last().map_or(0, |r| r.zone_visits);
    assert_eq!(entries.len(), visits as usize, "one entry per visit");
    let relocated = |e: &yaks::sim::zones::ZoneEntry| {
        let z = world.zones[e.zone].center;
        math::hypot(e.center.x_mm - z.x_mm, e.center.y_mm - z.y_mm) > 1.0
    };
    assert!(entries.iter().any(|(_, e)| relocated(e)), "a zone found again where it moved to: {entries:?}");

    let read = parse_trajectory("t.csv", "t".into(), &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.zone_entries.len(), entries.len());
    for ((s, a), (t, b)) in read.zone_entries.iter().zip(entries) {
        assert_eq!((s, a.zone), (t, b.zone));
        assert!((a.center.x_mm - b.center.x_mm).abs() < 1e-3 && (a.center.y_mm - b.center.y_mm).abs() < 1e-3);
    }
    for t in [direct.clone(), read] {
        let svg = world_svg(&world, std::slice::from_ref(&t), &PictureOptions::default());
        let doc = parse(&svg);
        let arena = doc.descendants().find(|n| n.attribute("class") == Some("arena")).expect("arena");
        let num = |a: &str| arena.attribute(a).and_then(|v| v.parse::<f64>().ok()).expect(a);
        let (left, top, px_per_mm) = (num("x"), num("y"), num("width") / world.arena.width_mm);
        let want: Vec<(f64, f64, f64)> = entries
            .iter()
            .map(|(_, e)| {
                let x = left + e.center.x_mm * px_per_mm;
                let y = top + (world.arena.height_mm - e.center.y_mm) * px_per_mm;
                (x, y, world.zones[e.zone].radius_mm * px_per_mm)
            })
            .collect();
        let got = entry_rings(&doc);
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g.0 - w.0).abs() < 0.01 && (g.1 - w.1).abs() < 0.01 && (g.2 - w.2).abs() < 0.01, "{g:?} {w:?}");
        }
        assert!(svg.contains(">zone entered<"), "the key shows the rings");
    }
    // A path that entered no zone (or whose file does not say) has no rings.
    let none = world_svg(&world, &[line_path("a", 100.0, 300.0, 10, &[])], &PictureOptions::default());
    assert!(entry_rings(&parse(&none)).is_empty() && !none.contains("zone entered"));
}

#[test]
fn y_is_flipped_and_rotations_keep_their_sense() {
    // 100 x 100 mm at 2 px/mm: world (x, y) is pixel (left + 2x, top + 2(100 - y)).
    let mut world = World::empty(100.0, 100.0);
    world.boxes.push(BoxObstacle { center: Point::new(20.0, 80.0), width_mm: 20.0, height_mm: 10.0, angle_deg: 90.0 });
    world.cylinders.push(yaks::world::Cylinder { center: Point::new(80.0, 20.0), radius_mm: 5.0 });
    let opts = PictureOptions { px_per_mm: Some(2.0), ..PictureOptions::default() };
    let svg = world_svg(&world, &[], &opts);
    let doc = parse(&svg);
    let arena = doc.descendants().find(|n| n.attribute("class") == Some("arena")).expect("arena");
    let num = |n: roxmltree::Node<'_, '_>, a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).expect(a);
    let (left, top) = (num(arena, "x"), num(arena, "y"));
    assert_eq!((num(arena, "width"), num(arena, "height")), (200.0, 200.0));
    let cyl = doc.descendants().find(|n| n.attribute("class") == Some("cylinder")).expect("cylinder");
    assert_eq!((num(cyl, "cx"), num(cyl, "cy"), num(cyl, "r")), (left + 160.0, top + 160.0, 10.0));
    // The box turned a quarter: 10 mm wide along x, 20 mm tall along y, centred at (20, 80).
    let b = doc.descendants().find(|n| n.attribute("class") == Some("box")).expect("box");
    let pts: Vec<(f64, f64)> = b
        .attribute("points")
        .expect("points")
        .split(' ')
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().expect("x"), y.parse().expect("y"))
        })
        .collect();
    let (xs, ys): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    let span = |v: &[f64]| (v.iter().copied().fold(f64::MAX, f64::min), v.iter().copied().fold(f64::MIN, f64::max));
    assert_eq!(span(&xs), (left + 30.0, left + 50.0));
    assert_eq!(span(&ys), (top + 20.0, top + 60.0));
}

#[test]
fn a_ksim_world_draws_its_boxes_and_its_object_list_lightly() {
    let mut world = World::empty(1000.0, 1000.0);
    world.boxes = (0..40)
        .map(|i| BoxObstacle {
            center: Point::new(100.0 + 2.0 * f64::from(i), 500.0),
            width_mm: 2.0,
            height_mm: 20.0,
            angle_deg: 0.0,
        })
        .collect();
    world.lights.push(Light { position: Point::new(700.0, 700.0), intensity: 1.0 });
    let object = |kind, x, y| KsimObject { kind, center: Point::new(x, y), angle_deg: 30.0 };
    world.origin = Origin::Ksim {
        objects: vec![
            object(KsimObjectKind::Brick, 140.0, 500.0),
            object(KsimObjectKind::Cork, 300.0, 300.0),
            object(KsimObjectKind::Lamp, 700.0, 700.0),
            object(KsimObjectKind::LampOff, 200.0, 800.0),
        ],
    };
    let svg = world_svg(&world, &[], &PictureOptions::default());
    let doc = parse(&svg);
    assert_eq!(count(&doc, "polygon", "box"), 40);
    // Brick, cork and the lamp that is off; the lamp that is on is drawn as a light.
    let objects = doc.descendants().filter(|n| n.attribute("class") == Some("ksim-object")).count();
    assert_eq!(objects, 3);
    assert_eq!(count(&doc, "g", "light"), 1);
    let without = PictureOptions { ksim_objects: false, ..PictureOptions::default() };
    let svg = world_svg(&world, &[], &without);
    let doc = parse(&svg);
    assert_eq!(doc.descendants().filter(|n| n.attribute("class") == Some("ksim-object")).count(), 0);
}

#[test]
fn every_shipped_and_sample_world_renders_as_xml() {
    let mut files: Vec<std::path::PathBuf> = ["arena.world", "avoid-walls.world", "maze.world"]
        .iter()
        .map(|n| Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(n))
        .collect();
    if let Some(ksim) = data_common::dataset(data_common::Dataset::KsimWorlds) {
        let dir = std::fs::read_dir(&ksim).expect("the KSim worlds' folder");
        files.extend(dir.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension() == Some("world".as_ref())));
    }
    for f in &files {
        let (world, _) = yaks::world::load(f).unwrap_or_else(|e| panic!("{e}"));
        let svg = world_svg(&world, &[], &PictureOptions::default());
        let doc = parse(&svg);
        assert_eq!(count(&doc, "polygon", "box"), world.boxes.len(), "{}", f.display());
    }
}

fn log(label: &str, bests: &[f64]) -> FitnessLog {
    let rows = bests
        .iter()
        .enumerate()
        .map(|(i, &b)| LogRow { generation: i as u32 + 1, best: b, mean: b * 0.6, std: 0.05, min: 0.0 })
        .collect();
    FitnessLog { label: label.into(), rows }
}

#[test]
fn fitness_curves_of_one_run_and_of_several() {
    let one = fitness_svg(&[log("run", &[0.1, 0.3, 0.5, 0.55])], &PlotOptions::default()).expect("plot");
    let doc = parse(&one);
    assert_eq!(count(&doc, "path", "series-best"), 1);
    assert_eq!(count(&doc, "path", "series-mean"), 1);
    assert_eq!(count(&doc, "polygon", "band-mean"), 1);
    assert_eq!(count(&doc, "polygon", "band-best"), 0);
    let best = doc.descendants().find(|n| n.attribute("class") == Some("series-best")).expect("best");
    let d = best.attribute("d").expect("d");
    assert_eq!(d.matches('L').count() + 1, 4, "one point per generation: {d}");
    let labels: Vec<&str> =
        doc.descendants().filter(|n| n.attribute("class") == Some("axis-label")).filter_map(|n| n.text()).collect();
    assert_eq!(labels, ["generation", "fitness"]);
    assert_eq!(count(&doc, "g", "legend-item"), 3);

    let runs = [log("seed-1", &[0.1, 0.3, 0.5]), log("seed-2", &[0.2, 0.2]), log("seed-3", &[0.0, 0.4, 0.6, 0.7])];
    let opts = PlotOptions { title: Some("3 seeds".into()), ..PlotOptions::default() };
    let doc2 = fitness_svg(&runs, &opts).expect("plot");
    let doc = parse(&doc2);
    assert_eq!(count(&doc, "polygon", "band-best"), 1);
    assert_eq!(count(&doc, "polygon", "band-mean"), 1);
    assert_eq!(count(&doc, "g", "legend-item"), 4);
    let best = doc.descendants().find(|n| n.attribute("class") == Some("series-best")).expect("best");
    assert_eq!(best.attribute("d").expect("d").matches('L').count() + 1, 4, "generations 1..=4");
    assert!(doc2.contains("seed-2"));
}

#[test]
fn a_png_decodes_at_the_declared_size_and_shows_text() {
    let world = shipped("avoid-walls.world");
    let svg = world_svg(&world, &[line_path("a", 100.0, 70.0, 30, &[5])], &PictureOptions::default());
    let (w, h) = size(&parse(&svg));
    for scale in [1.0f32, 2.0] {
        let bytes = svg_to_png(&svg, scale).expect("png");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().expect("a PNG");
        let info = reader.info();
        assert_eq!((info.width, info.height), ((w * f64::from(scale)) as u32, (h * f64::from(scale)) as u32));
    }

    // Text only: without a usable font the picture would stay white.
    let text = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"80\" height=\"30\"><text x=\"5\" y=\"20\" font-family=\"sans-serif\" font-size=\"16\">Yaks</text></svg>";
    let bytes = svg_to_png(text, 1.0).expect("png");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let frame = reader.next_frame(&mut buf).expect("pixels");
    let dark = buf[..frame.buffer_size()].chunks(4).filter(|p| p[0] < 128).count();
    assert!(dark > 30, "the text was not drawn ({dark} dark pixels)");
}

/// The inline `<svg>...</svg>` of a page.
fn inline_svg(html: &str) -> &str {
    let a = html.find("<svg").expect("an inline svg");
    let b = html.rfind("</svg>").expect("svg end") + "</svg>".len();
    &html[a..b]
}

#[test]
fn the_replay_embeds_the_trajectory_and_refers_to_nothing_outside() {
    let world = shipped("avoid-walls.world");
    let paths = [line_path("first </script><b>", 100.0, 70.0, 25, &[3]), line_path("second", 100.0, 600.0, 40, &[])];
    let opts = ReplayOptions::for_body(&Body::default(), 50.0, PictureOptions::default());
    let html = replay_html(&world, &paths, &opts).expect("page");

    for bad in ["http:", "https:", "src=", "href", "<link", "@import", "<iframe", "<img", "//cdn"] {
        assert!(!html.contains(bad), "the page contains {bad:?}");
    }
    for (i, _) in html.match_indices("url(") {
        assert!(html[i..].starts_with("url(#"), "external url at {i}: {}", &html[i..i + 30]);
    }
    assert!(!html.contains("</script><b>"), "a label closed the data block");
    assert_eq!(html.matches("<script").count(), 2, "the data and the code, both inline");

    // The data block: both runs, every row.
    let start = html.find("<script type=\"application/json\" id=\"replay-data\">").expect("data block");
    let data = &html[start..html[start..].find("</script>").expect("end") + start];
    let runs: Vec<&str> = data.split("\"steps\":[").skip(1).collect();
    assert_eq!(runs.len(), 2);
    for (run, path) in runs.iter().zip(&paths) {
        let rows = &run[..run.find("]]").expect("end of rows") + 1];
        assert_eq!(rows.matches("],[").count() + 1, path.steps.len());
        assert!(rows.starts_with("[0,0,100,"), "{}", &rows[..40]);
    }
    assert!(data.contains("\"first \\u003c/script\\u003e\\u003cb\\u003e\""));

    // The world and the robots are one well-formed SVG, with 8 rays per robot.
    let doc = parse(inline_svg(&html));
    assert_eq!(count(&doc, "g", "robot"), 2);
    assert_eq!(count(&doc, "line", "ray"), 16);
    assert_eq!(count(&doc, "path", "trajectory"), 2);
    assert_eq!(count(&doc, "polygon", "box"), world.boxes.len());
    for id in ["play", "speed", "slider", "which", "bars"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "no #{id}");
    }
    assert!(replay_html(&world, &[], &opts).is_err());
}

#[test]
fn trajectories_written_by_the_simulator_read_back() {
    let world = shipped("avoid-walls.world");
    let ir = yaks::sim::sensor::GeometricIr::default();
    let scene = yaks::sim::Scene::new(&world, 35.0 + 50.0);
    let mut robot = yaks::sim::SimRobot::new(
        &world,
        &scene,
        &ir,
        yaks::sim::SimConfig::default(),
        yaks::sim::StartChoice::Index(0),
        7,
    )
    .expect("robot");
    let mut records = Vec::new();
    let mut text = format!("{TRAJECTORY_HEADER}\n");
    yaks::sim::episode::run_episode(&mut robot, &mut yaks::controller::Braitenberg::default(), 30, false, |r| {
        records.push(r.clone());
        text.push_str(&trajectory_row(r));
        text.push('\n');
    });
    let read = parse_trajectory("t.csv", "t".into(), &text).unwrap_or_else(|e| panic!("{e}"));
    let direct = Trajectory::from_records("t", &records);
    assert_eq!(read.steps.len(), 31);
    for (a, b) in read.steps.iter().zip(&direct.steps) {
        assert_eq!((a.step, a.ir, a.hit, a.left, a.right), (b.step, b.ir, b.hit, b.left, b.right));
        assert!((a.x_mm - b.x_mm).abs() < 1e-3 && (a.heading_deg - b.heading_deg).abs() < 1e-3);
    }
    assert_eq!(read.steps[0].x_mm, world.starts[0].position.x_mm);
}

#[test]
fn a_truncated_trajectory_is_a_located_error() {
    let full = format!("{TRAJECTORY_HEADER}\n0,0.0,1,2,3,0,0,0,0,0,0,0,0,0,0,0,0\n1,0.1,1,2,3,0,0");
    let e = parse_trajectory("runs/t.csv", "t".into(), &full).expect_err("truncated");
    assert_eq!(e.to_string(), "runs/t.csv:3: 7 fields, but the header has 17");
    let e = parse_trajectory("t.csv", "t".into(), TRAJECTORY_HEADER).expect_err("no rows");
    assert_eq!(e.to_string(), "t.csv:1: the header is not followed by any step");
    let e = parse_log("log.csv", "r".into(), "generation,best,mean,std,min\n1,0.5,nan,0,0\n").expect_err("nan");
    assert_eq!(e.to_string(), "log.csv:2: column `mean`: `nan` is not a finite number");
    let e = yaks::render::read_trajectory(Path::new("/nonexistent/t.csv")).expect_err("missing");
    assert!(e.to_string().starts_with("cannot read /nonexistent/t.csv"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn the_readers_never_panic(body in "[0-9a-z,.\\-\n ]{0,300}", header in 0usize..3) {
        let head = ["", TRAJECTORY_HEADER, "generation,best,mean,std,min"][header];
        let text = format!("{head}\n{body}");
        let _ = parse_trajectory("t.csv", "t".into(), &text);
        let _ = parse_log("log.csv", "l".into(), &text);
    }

    #[test]
    fn any_finite_path_draws_valid_xml(points in prop::collection::vec((-1e4f64..1e4, -1e4f64..1e4, -720f64..720.0, any::<bool>()), 1..40)) {
        let steps = points.iter().enumerate().map(|(i, &(x, y, h, hit))| TrajectoryStep {
            step: i as u64, time_s: i as f64 * 0.1, x_mm: x, y_mm: y, heading_deg: h, ir: [0; 8], left: 0, right: 0, hit, zone_visits: 0,
        }).collect();
        let t = Trajectory::new("p&<q>", steps);
        let svg = world_svg(&World::empty(500.0, 300.0), std::slice::from_ref(&t), &PictureOptions::default());
        prop_assert!(roxmltree::Document::parse(&svg).is_ok());
    }
}

/// A trajectory point far outside any world (1e19 mm once made the PNG rasteriser panic) is
/// drawn at the border of the drawable square, and a corrupt trajectory file is refused.
#[test]
fn wild_trajectory_points_neither_panic_nor_load() {
    let world = shipped("maze.world");
    let mut wild = line_path("wild", 100.0, 500.0, 4, &[2]);
    wild.steps[2].y_mm = 1e19;
    wild.steps[3].x_mm = -1e300;
    for px_per_mm in [None, Some(20.0)] {
        let opts = PictureOptions { px_per_mm, ..PictureOptions::default() };
        let svg = world_svg(&world, std::slice::from_ref(&wild), &opts);
        assert!(!svg.contains("e19") && !svg.contains("e300"), "coordinates are clamped");
        if px_per_mm.is_none() {
            let png = svg_to_png(&svg, 1.0).unwrap_or_else(|e| panic!("{e}"));
            assert!(png.starts_with(b"\x89PNG"));
        }
    }
    let text = format!(
        "{TRAJECTORY_HEADER}\n0,0.0,100,200,90,0,0,0,0,0,0,0,0,0,0,0,0\n1,0.1,100,1e19,90,0,0,0,0,0,0,0,0,0,0,0,0\n"
    );
    let e = parse_trajectory("w.csv", "w".into(), &text).expect_err("refused").to_string();
    assert!(e.starts_with("w.csv:3: column `y_mm`: 1e19 mm is farther than"), "{e}");
}

/// A picture too large for a PNG is refused with a message, not allocated.
#[test]
fn too_large_a_png_is_an_error() {
    let world = World::empty(20_000.0, 20_000.0);
    let opts = PictureOptions { px_per_mm: Some(20.0), ..PictureOptions::default() };
    let e = svg_to_png(&world_svg(&world, &[], &opts), 1.0).expect_err("too large").to_string();
    assert!(e.contains("a PNG has 1 to 64000000 pixels"), "{e}");
}

/// The (x, y) px points of a path's data `M x y L x y ...`.
fn path_points(d: &str) -> Vec<(f64, f64)> {
    let nums: Vec<f64> =
        d.split(|c: char| c == ' ' || c.is_ascii_alphabetic()).filter_map(|t| t.parse().ok()).collect();
    nums.chunks(2).map(|p| (p[0], p[1])).collect()
}

#[test]
fn direction_marks_point_along_each_path_and_the_legend_gives_net_displacement() {
    let world = World::empty(1000.0, 1000.0);
    // East along y = 200 for 600 mm, then back west 300 mm: it ends 300 mm from its start.
    let mut there_and_back = line_path("there and back", 100.0, 200.0, 121, &[]);
    let back = line_path("", 700.0, 200.0, 61, &[]);
    there_and_back.steps.extend(back.steps.iter().skip(1).map(|s| TrajectoryStep {
        x_mm: 1400.0 - s.x_mm,
        step: s.step + 120,
        time_s: s.time_s + 12.0,
        ..*s
    }));
    let svg = world_svg(&world, &[there_and_back], &PictureOptions::default());
    let doc = parse(&svg);
    let path = doc.descendants().find(|n| n.attribute("class") == Some("trajectory")).expect("the path");
    let line = path_points(path.attribute("d").expect("d"));
    let (east_y, x_turn) = (line[0].1, line.iter().map(|p| p.0).fold(f64::MIN, f64::max));
    let marks: Vec<Vec<(f64, f64)>> = doc
        .descendants()
        .filter(|n| n.has_tag_name("path") && n.attribute("class") == Some("direction"))
        .map(|n| path_points(n.attribute("d").expect("d")))
        .collect();
    // 900 mm of path, a mark every 150 mm from 75 mm in: 6 marks, 4 going east and 2 west.
    assert_eq!(marks.len(), 6, "{svg}");
    let mut east = 0;
    for m in &marks {
        let (tip, base) = (m[0], ((m[1].0 + m[2].0) / 2.0, (m[1].1 + m[2].1) / 2.0));
        assert!((tip.1 - east_y).abs() < 1.0 && (base.1 - east_y).abs() < 1.0, "on the path: {m:?}");
        assert!(tip.0 <= x_turn + 5.0, "{m:?}");
        east += usize::from(tip.0 > base.0);
    }
    assert_eq!(east, 4, "the first 600 mm go east, the last 300 mm west: {marks:?}");
    let legend = doc.descendants().find(|n| n.attribute("id") == Some("legend")).expect("legend");
    let text: String = legend.descendants().filter_map(|n| n.text()).collect();
    assert!(text.contains("900 mm travelled, 300 mm net"), "{text}");
}
