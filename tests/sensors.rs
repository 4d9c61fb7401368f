//! IR proximity models against the real Khepera: the sampled model reads the Evorobot tables
//! as recorded, with the bearing convention pinned; the geometric model rises as walls
//! approach, saturates at contact, sits at the noise floor beyond 5 cm, is seeded, and stays
//! within a committed mean absolute error of the real wall table.
//!
//! The tables come from `$YAKS_EVOROBOT_SAMPLES`, else
//! `$CARGO_MANIFEST_DIR/../shared/worlds-upstream/evorobot-samples`. Without them the tests
//! that need them print a note and pass, unless `CI` is set, where they fail.

mod data_common;

use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;

use proptest::prelude::*;
use rand::SeedableRng;
use yaks::math;
use yaks::robot::{IR_COUNT, ProximityRaw};
use yaks::sim::sensor::{GeometricIr, IrNoise, SampleError, SampleTable, SampledIr, SensorModel};
use yaks::sim::{Body, Model, Pose, Scene, SimRng};
use yaks::world::{BoxObstacle, Cylinder, Point, Wall, World};

// ---------------------------------------------------------------------------------------
// Helpers

fn samples_dir() -> Option<PathBuf> {
    data_common::dataset(data_common::Dataset::EvorobotSamples)
}

fn sampled() -> Option<SampledIr> {
    let dir = samples_dir()?;
    Some(SampledIr::load(dir.join("khepera-wall.sample"), dir.join("khepera-cylinder.sample")).expect("tables load"))
}

/// Raw value (0..=1023) of a table cell.
fn raw(t: &SampleTable, row: usize, orientation: usize, sensor: usize) -> u16 {
    (t.activations(row, orientation).expect("in the table")[sensor] * 1023.0).round() as u16
}

/// A 1000 x 1000 mm arena, empty: the bottom outer wall (y = 0) is the wall under test.
fn arena() -> World {
    World::empty(1000.0, 1000.0)
}

/// The pose whose body edge is `gap` mm above the arena's bottom wall, with that wall at
/// `bearing_deg` clockwise from the heading.
fn over_bottom_wall(body: &Body, gap: f64, bearing_deg: f64) -> Pose {
    Pose { x_mm: 500.0, y_mm: f64::from(body.radius_mm()) + gap, heading_rad: (bearing_deg - 90.0).to_radians() }
}

fn read(model: &dyn SensorModel, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng) -> ProximityRaw {
    let mut out = [0; IR_COUNT];
    model.proximity(scene, body, pose, rng, &mut out);
    out
}

fn scene_for(world: &World, body: &Body, model: &dyn SensorModel) -> Scene {
    Scene::new(world, body.scene_reach_mm(model))
}

/// Mean absolute error (raw units) of `model` against the wall table over every
/// (orientation i, row k): the body edge at gap 5 + 2k mm from a long straight wall at
/// 2i° clockwise from the heading. Per sensor, Khepera order.
fn wall_table_mae(model: &dyn SensorModel, body: &Body, table: &SampleTable) -> [f64; IR_COUNT] {
    let scene = scene_for(&arena(), body, model);
    let mut rng = SimRng::seed_from_u64(0);
    let mut err = [0.0; IR_COUNT];
    for k in 0..table.distances() {
        for i in 0..table.angles() {
            let pose = over_bottom_wall(body, 5.0 + 2.0 * k as f64, 2.0 * i as f64);
            let r = read(model, &scene, body, &pose, &mut rng);
            for (s, e) in err.iter_mut().enumerate() {
                *e += f64::from(r[s].abs_diff(raw(table, k, i, s)));
            }
        }
    }
    err.map(|e| e / (table.distances() * table.angles()) as f64)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

// ---------------------------------------------------------------------------------------
// Sampled model

#[test]
fn sampled_tables_hold_the_recorded_values() {
    let Some(m) = sampled() else { return };
    let (w, c) = (m.wall(), m.cylinder());
    for t in [w, c] {
        assert_eq!((t.angles(), t.distances(), t.first_mm(), t.step_mm()), (180, 20, 5.0, 2.0));
    }
    // Sensors facing the wall (orientation 0) in evorobotpy2's khepera-wall.sample, row k = gap 5 + 2k mm.
    assert_eq!(raw(w, 7, 0, 2), 868, "sensor 2, orientation 0, gap 19");
    assert_eq!(raw(w, 6, 0, 3), 829, "sensor 3, orientation 0, gap 17");
    assert_eq!(raw(w, 8, 135, 0), 572, "sensor 0, orientation 135, gap 21");
    assert_eq!(raw(w, 9, 45, 5), 796, "sensor 5, orientation 45, gap 23");
    assert_eq!(raw(w, 0, 0, 2), 1023, "sensor 2 saturates at 5 mm");
    assert_eq!(raw(c, 5, 0, 2), 553, "cylinder: sensor 2, orientation 0, gap 15");
    assert_eq!(raw(c, 8, 0, 2), 132, "cylinder: sensor 2, orientation 0, gap 21");
    // The first value of the file.
    assert!((w.activations(0, 0).unwrap()[0] - 0.001955).abs() < 1e-7);
}

#[test]
fn sampled_model_reads_every_cell_of_the_wall_table() {
    let Some(m) = sampled() else { return };
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    for k in 0..20 {
        for i in 0..180 {
            let r = read(&m, &scene, &body, &over_bottom_wall(&body, 5.0 + 2.0 * k as f64, 2.0 * i as f64), &mut rng);
            let want: Vec<u16> = (0..IR_COUNT).map(|s| raw(m.wall(), k, i, s)).collect();
            assert_eq!(r.as_slice(), want, "row {k}, orientation {i}");
        }
    }
    // Gaps round to the nearest row; beyond the last row + half a step nothing is seen.
    let r = read(&m, &scene, &body, &over_bottom_wall(&body, 19.9, 0.0), &mut rng);
    assert_eq!(r[2], raw(m.wall(), 7, 0, 2));
    let r = read(&m, &scene, &body, &over_bottom_wall(&body, 43.9, 90.0), &mut rng);
    assert_eq!(r[5], raw(m.wall(), 19, 45, 5));
    assert_eq!(read(&m, &scene, &body, &over_bottom_wall(&body, 44.1, 90.0), &mut rng), [0; IR_COUNT]);
    // Touching (gap below row 0) reads row 0.
    let r = read(&m, &scene, &body, &over_bottom_wall(&body, 0.5, 0.0), &mut rng);
    assert_eq!(r[2], 1023);
    assert_eq!(m.range_mm(), 44.0);
}

#[test]
fn sampled_wall_on_the_right_activates_sensors_4_and_5() {
    let Some(m) = sampled() else { return };
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    // Heading +x with the bottom wall 7 mm below: the wall is on the robot's right.
    let right = read(&m, &scene, &body, &Pose { x_mm: 500.0, y_mm: 42.0, heading_rad: 0.0 }, &mut rng);
    assert!(right[4] > 300 && right[5] > 500, "{right:?}");
    assert!(right[0] < 50 && right[1] < 50 && right[2] < 50, "{right:?}");
    // Heading -x: on its left.
    let left = read(&m, &scene, &body, &Pose { x_mm: 500.0, y_mm: 42.0, heading_rad: std::f64::consts::PI }, &mut rng);
    assert!(left[0] > 500 && left[1] > 300, "{left:?}");
    assert!(left[3] < 50 && left[4] < 50 && left[5] < 50, "{left:?}");
}

#[test]
fn sampled_sums_obstacles_and_clips_each_sensor() {
    let Some(m) = sampled() else { return };
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    // In the bottom-left corner, heading +y: the left wall at 270° (i = 135) and the bottom
    // wall at 180° (i = 90), both at gap 21 (row 8).
    let pose = Pose { x_mm: 56.0, y_mm: 56.0, heading_rad: std::f64::consts::FRAC_PI_2 };
    let r = read(&m, &scene, &body, &pose, &mut rng);
    let (a, b) = (m.wall().activations(8, 135).unwrap(), m.wall().activations(8, 90).unwrap());
    for s in 0..IR_COUNT {
        let want = ((a[s] + b[s]).min(1.0) * 1023.0).round() as u16;
        assert_eq!(r[s], want, "sensor {s}: {r:?}");
    }
    assert!(a.iter().zip(b).any(|(x, y)| x + y > 1.0), "the corner tests the clip");
}

#[test]
fn sampled_posts_use_the_cylinder_table() {
    let Some(m) = sampled() else { return };
    let body = Body::default();
    let mut world = arena();
    world.cylinders.push(Cylinder { center: Point::new(500.0, 500.0), radius_mm: 20.0 });
    let scene = scene_for(&world, &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    // Post straight ahead (heading +x), its surface 15 mm from the body: row 5, orientation 0.
    let pose = Pose { x_mm: 500.0 - 20.0 - 15.0 - f64::from(body.radius_mm()), y_mm: 500.0, heading_rad: 0.0 };
    let r = read(&m, &scene, &body, &pose, &mut rng);
    let want: Vec<u16> = (0..IR_COUNT).map(|s| raw(m.cylinder(), 5, 0, s)).collect();
    assert_eq!(r.as_slice(), want);
}

#[test]
fn sampled_noise_is_off_by_default_and_seeded_when_on() {
    let Some(m) = sampled() else { return };
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let pose = over_bottom_wall(&body, 25.0, 0.0);
    let quiet = read(&m, &scene, &body, &pose, &mut SimRng::seed_from_u64(1));
    assert_eq!(quiet, read(&m, &scene, &body, &pose, &mut SimRng::seed_from_u64(2)));
    let noisy = m.with_noise(IrNoise::CALIBRATED);
    let (mut a, mut b, mut c) = (SimRng::seed_from_u64(7), SimRng::seed_from_u64(7), SimRng::seed_from_u64(8));
    let ra: Vec<_> = (0..20).map(|_| read(&noisy, &scene, &body, &pose, &mut a)).collect();
    let rb: Vec<_> = (0..20).map(|_| read(&noisy, &scene, &body, &pose, &mut b)).collect();
    let rc: Vec<_> = (0..20).map(|_| read(&noisy, &scene, &body, &pose, &mut c)).collect();
    assert_eq!(ra, rb);
    assert_ne!(ra, rc);
}

// ---------------------------------------------------------------------------------------
// Sample file errors

/// A valid table of 2 orientations x 2 rows; line numbers: 1 header, 2 TURN 0, 3-4 data,
/// 5 TURN 1, 6-7 data, 8 END.
const SMALL: &str = "8 2 2 5 2 \r\nTURN 0\r\n1 1 1 1 0 0 0 0 \r\n0 0 0 0 1 1 1 1 \r\nTURN 1\r\n\
                     0.5 0.5 0 0 0 0 0 0 \r\n0 0 0 0 0 0 0.25 0.25 \r\nEND\r\n";

fn syntax(text: &str) -> (usize, String, String) {
    match SampleTable::parse("t.sample", text) {
        Err(SampleError::Syntax { file, line, expected, found }) => {
            assert_eq!(file, "t.sample");
            (line, expected, found)
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn small_tables_parse_with_crlf_and_trailing_spaces() {
    let t = SampleTable::parse("t.sample", SMALL).expect("valid");
    assert_eq!((t.angles(), t.distances()), (2, 2));
    assert_eq!(t.activations(1, 1).unwrap(), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25, 0.25]);
    assert_eq!(t.activations(2, 0), None);
    assert_eq!(t.reach_mm(), 8.0);
    // LF only, blank lines, trailing blank lines: the same table.
    let lf = SMALL.replace("\r\n", "\n\n") + "\n\n";
    assert_eq!(SampleTable::parse("t.sample", &lf).unwrap(), t);
}

#[test]
fn sample_errors_name_the_line_and_what_was_expected() {
    let replace = |line: usize, with: &str| -> String {
        SMALL.lines().enumerate().map(|(i, l)| if i + 1 == line { with } else { l }).collect::<Vec<_>>().join("\n")
    };
    // Bad float.
    let (line, expected, found) = syntax(&replace(6, "0.5 0.5 0 0 x 0 0 0"));
    assert_eq!(line, 6);
    assert!(expected.contains("activation") && expected.contains("sensor 4"), "{expected}");
    assert_eq!(found, "`x`");
    // Out of range, NaN.
    assert_eq!(syntax(&replace(3, "1 1 1 1.5 0 0 0 0")).0, 3);
    assert_eq!(syntax(&replace(3, "1 1 1 NaN 0 0 0 0")).0, 3);
    // Wrong count.
    let (line, expected, found) = syntax(&replace(4, "0 0 0 0 1 1 1"));
    assert_eq!(line, 4);
    assert!(expected.contains("8 activations") && expected.contains("orientation 1 of `TURN 0`"), "{expected}");
    assert!(found.starts_with("7 fields"), "{found}");
    // Missing TURN: the data line where `TURN 1` should be.
    let no_turn: String = SMALL.lines().filter(|l| *l != "TURN 1").collect::<Vec<_>>().join("\n");
    let (line, expected, _) = syntax(&no_turn);
    assert_eq!((line, expected.as_str()), (5, "`TURN 1`"));
    // Out-of-order TURN.
    let (line, _, found) = syntax(&replace(5, "TURN 7"));
    assert_eq!((line, found.as_str()), (5, "`TURN 7`"));
    // Missing END: one past the last line.
    let (line, expected, found) = syntax(&SMALL.replace("END\r\n", ""));
    assert_eq!((line, expected.as_str(), found.as_str()), (8, "`END`", "the end of the file"));
    // Truncated data.
    let (line, expected, _) = syntax("8 2 2 5 2\nTURN 0\n1 1 1 1 0 0 0 0\n");
    assert!(line == 4 && expected.contains("orientation 1"), "{line} {expected}");
    // Text after END.
    assert_eq!(syntax(&format!("{SMALL}more\n")).0, 9);
    // Header: wrong field count, not the Khepera's 8 sensors, bad numbers, empty file.
    assert_eq!(syntax(&replace(1, "8 2 2 5")).0, 1);
    let (_, expected, found) = syntax(&replace(1, "6 2 2 5 2"));
    assert!(expected.contains("8 sensors") && found == "6", "{expected} {found}");
    assert_eq!(syntax(&replace(1, "8 2 2 5 0")).0, 1);
    assert_eq!(syntax(&replace(1, "8 -2 2 5 2")).0, 1);
    assert_eq!(syntax("").0, 1);
    // Messages are `file:line: expected …, found …`.
    let e = SampleTable::parse("t.sample", &replace(6, "0.5 0.5 0 0 x 0 0 0")).unwrap_err();
    assert!(e.to_string().starts_with("t.sample:6: expected an activation"), "{e}");
}

#[test]
fn missing_sample_files_are_reported_with_their_name() {
    let e = SampledIr::load("/nonexistent/khepera-wall.sample", "/nonexistent/c.sample").unwrap_err();
    assert!(matches!(e, SampleError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/khepera-wall.sample"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Any text, valid-looking or not, parses or fails with an error; never a panic.
    #[test]
    fn sample_parsing_never_panics(text in "(8 |2 |1 |0 |5 |-1 |1e9 |NaN |0.5 |TURN |END|\r\n|\n| ){0,80}") {
        let _ = SampleTable::parse("p.sample", &text);
    }

    /// Cutting the valid table anywhere gives a located error, not a panic.
    #[test]
    fn truncated_tables_fail_cleanly(cut in 0usize..SMALL.len()) {
        let r = SampleTable::parse("p.sample", &SMALL[..cut]);
        prop_assert!(r.is_err() || SMALL[cut..].trim().is_empty() || SMALL[..cut].ends_with("END"));
    }
}

// ---------------------------------------------------------------------------------------
// Geometric model

#[test]
fn geometric_rises_monotonically_as_a_wall_approaches_each_sensor() {
    for model in [Model::KheperaI, Model::KheperaII] {
        rises_monotonically(model);
    }
}

fn rises_monotonically(model: Model) {
    let m = GeometricIr::for_model(model).with_noise(IrNoise::NONE);
    let body = Body::new(model);
    let range = f64::from(m.range_mm());
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    for (s, sensor) in body.sensors.iter().enumerate() {
        // Heading such that sensor s faces the bottom wall squarely.
        let heading = -std::f64::consts::FRAC_PI_2 - f64::from(sensor.direction_rad);
        let (sin, cos) = math::sin_cos(heading);
        let p = sensor.position;
        // Height of the sensor above the robot's centre, so the gap is the sensor's own.
        let sensor_dy = sin * f64::from(p.x) + cos * f64::from(p.y);
        let mut last = 0;
        for step in 0..=2 * (range as u32 + 20) {
            let gap = range + 20.0 - 0.5 * f64::from(step);
            let pose = Pose { x_mm: 500.0, y_mm: gap - sensor_dy, heading_rad: heading };
            let v = read(&m, &scene, &body, &pose, &mut rng)[s];
            assert!(v >= last, "{model:?} sensor {s}: {v} at {gap} mm after {last}");
            if gap >= range {
                assert_eq!(v, 0, "{model:?} sensor {s} at {gap} mm");
            }
            last = v;
        }
        assert_eq!(last, 1023, "sensor {s} in contact");
        // Saturated within 8 mm, as the real sensors are.
        let pose = Pose { x_mm: 500.0, y_mm: 7.0 - sensor_dy, heading_rad: heading };
        assert_eq!(read(&m, &scene, &body, &pose, &mut rng)[s], 1023, "{model:?} sensor {s} at 7 mm");
    }
}

#[test]
fn geometric_sits_at_the_noise_floor_beyond_its_range() {
    let m = GeometricIr::default();
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(3);
    let (mut n, mut sum, mut zeros) = (0u32, 0u32, 0u32);
    for j in 0..400 {
        let pose = over_bottom_wall(&body, f64::from(m.range_mm()) + f64::from(j % 100), f64::from(j) * 7.0);
        for v in read(&m, &scene, &body, &pose, &mut rng) {
            assert!(v <= 12, "{v}");
            n += 1;
            sum += u32::from(v);
            zeros += u32::from(v == 0);
        }
    }
    let (avg, zero_share) = (f64::from(sum) / f64::from(n), f64::from(zeros) / f64::from(n));
    // The real table beyond 37 mm: about half zeros, the rest 1..12 (mean of the noise ≈ 3.5).
    assert!((2.5..4.5).contains(&avg) && (0.35..0.6).contains(&zero_share), "mean {avg}, zeros {zero_share}");
}

#[test]
fn geometric_wall_on_the_left_activates_0_and_1_not_4_and_5() {
    let m = GeometricIr::khepera1().with_noise(IrNoise::NONE);
    let body = Body::new(Model::KheperaI);
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    let left = Pose { x_mm: 500.0, y_mm: 37.5, heading_rad: std::f64::consts::PI };
    let r = read(&m, &scene, &body, &left, &mut rng);
    assert!(r[0] > 500 && r[1] > 200, "{r:?}");
    assert_eq!([r[3], r[4], r[5]], [0, 0, 0], "{r:?}");
    let right = Pose { heading_rad: 0.0, ..left };
    let r = read(&m, &scene, &body, &right, &mut rng);
    assert!(r[5] > 500 && r[4] > 200, "{r:?}");
    assert_eq!([r[0], r[1], r[2]], [0, 0, 0], "{r:?}");
}

#[test]
fn geometric_noise_is_seeded() {
    let m = GeometricIr::default();
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let pose = over_bottom_wall(&body, 20.0, 0.0);
    let reads = |seed: u64| -> Vec<ProximityRaw> {
        let mut rng = SimRng::seed_from_u64(seed);
        (0..50).map(|_| read(&m, &scene, &body, &pose, &mut rng)).collect()
    };
    assert_eq!(reads(11), reads(11));
    assert_ne!(reads(11), reads(12));
    // The noise is about ±10 %: the mean of many reads stays near the noise-free value.
    let clean = read(&GeometricIr::noise_free(), &scene, &body, &pose, &mut SimRng::seed_from_u64(0))[2];
    assert!((200..1000).contains(&clean), "{clean}");
    let noisy = reads(13);
    let avg = noisy.iter().map(|r| f64::from(r[2])).sum::<f64>() / noisy.len() as f64;
    assert!((avg - f64::from(clean)).abs() < 0.05 * f64::from(clean), "{avg} vs {clean}");
    assert!(noisy.iter().any(|r| r[2] != clean));
}

#[test]
fn geometric_contact_and_overlap_are_safe() {
    let m = GeometricIr::khepera1().with_noise(IrNoise::NONE);
    let body = Body::new(Model::KheperaI);
    let mut world = arena();
    world.boxes.push(BoxObstacle {
        center: Point::new(500.0, 500.0),
        width_mm: 100.0,
        height_mm: 100.0,
        angle_deg: 30.0,
    });
    world.cylinders.push(Cylinder { center: Point::new(200.0, 200.0), radius_mm: 15.0 });
    world.walls.push(Wall { a: Point::new(700.0, 100.0), b: Point::new(900.0, 300.0), thickness_mm: 10.0 });
    let scene = scene_for(&world, &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    // Centre inside a box, straddling a wall, outside the arena, in a corner: some sensor
    // is in or at an obstacle and saturates.
    for (x, y) in [(500.0, 500.0), (800.0, 200.0), (-10.0, 500.0), (20.0, 20.0)] {
        for h in 0..8 {
            let r = read(&m, &scene, &body, &Pose { x_mm: x, y_mm: y, heading_rad: f64::from(h) }, &mut rng);
            assert!(r.iter().all(|&v| v <= 1023) && r.contains(&1023), "({x}, {y}): {r:?}");
        }
    }
    // The body touching a post between two sensors may read little (a blind spot), but
    // turning brings a sensor onto it.
    let touching: Vec<_> = (0..16)
        .map(|h| read(&m, &scene, &body, &Pose { x_mm: 200.0, y_mm: 250.0, heading_rad: f64::from(h) * 0.4 }, &mut rng))
        .collect();
    assert!(touching.iter().any(|r| r.contains(&1023)), "{touching:?}");
}

/// The Khepera I model (noise off) against every cell of the real wall table, recorded on
/// a Khepera I.
#[test]
fn geometric_matches_the_real_wall_table() {
    let Some(m) = sampled() else { return };
    let body = Body::new(Model::KheperaI);
    let k1 = GeometricIr::khepera1().with_noise(IrNoise::NONE);
    let per = wall_table_mae(&k1, &body, m.wall());
    let mae = mean(&per);
    println!("Khepera I model vs wall table: MAE {mae:.3} raw; per sensor {per:.1?}");
    // tools/fit-ir.py: 26.174; per sensor 24.1 12.4 18.4 37.9 10.7 43.7 13.6 48.6 — sensors
    // 3, 5 and 7 of the recorded robot are unusually weak or strong.
    assert!(mae < 26.4, "MAE {mae}");
    assert!(per.iter().all(|&e| e < 49.0), "{per:?}");

    let gains = GeometricIr::evorobot_unit().with_noise(IrNoise::NONE);
    let per = wall_table_mae(&gains, &body, m.wall());
    println!("with the recorded robot's sensor gains: MAE {:.3}; per sensor {per:.1?}", mean(&per));
    assert!(mean(&per) < 15.1, "{per:?}");

    // The Khepera II sees much further than the robot that recorded this table.
    let per = wall_table_mae(&GeometricIr::noise_free(), &Body::default(), m.wall());
    println!("Khepera II model vs the Khepera I table: MAE {:.3}", mean(&per));
    assert!(mean(&per) > 40.0, "{per:?}");
}

/// The Khepera II model against the RoadNarrows Khepera II calibration (a sensor squarely
/// facing a white wall; the table less its 80 raw far-field floor).
#[test]
fn khepera2_model_follows_the_roadnarrows_calibration() {
    let m = GeometricIr::noise_free();
    let body = Body::default();
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    let table = [(10.0, 1000), (20.0, 450), (30.0, 275), (40.0, 190), (50.0, 150), (60.0, 125)];
    let table = table.iter().chain(&[(70.0, 110), (80.0, 100), (90.0, 90), (100.0, 80)]);
    let mut err = 0.0;
    for (n, &(d, v)) in table.enumerate() {
        // Sensor 2 (facing forward) at d mm from the bottom wall, facing it.
        let pose = Pose { x_mm: 500.0, y_mm: d + f64::from(body.sensors[2].position.x), heading_rad: -FRAC_PI_2 };
        let got = f64::from(read(&m, &scene, &body, &pose, &mut rng)[2]);
        let want = f64::from(v - 80);
        println!("{d:5.0} mm: RoadNarrows - 80 = {want:4.0}, model {got:4.0}");
        assert!((got - want).abs() <= 12.0, "{d} mm: {got} vs {want}");
        err += ((got - want).abs() - err) / (n + 1) as f64;
    }
    // tools/fit-ir.py: MAE 1.1 over these points and saturation.
    assert!(err < 3.0, "MAE {err}");
}

/// Facing a wall, the model follows the mean over the 8 real sensors.
#[test]
fn geometric_facing_curve_follows_the_mean_real_sensor() {
    let Some(sm) = sampled() else { return };
    let m = GeometricIr::khepera1().with_noise(IrNoise::NONE);
    let body = Body::new(Model::KheperaI);
    let scene = scene_for(&arena(), &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    // The orientation each sensor's axis faces (2° steps, clockwise).
    let face = [135, 158, 0, 0, 22, 45, 90, 90];
    let (mut worst, mut total) = (0.0f64, 0.0);
    for k in 0..20 {
        let (mut model, mut table) = (0.0, 0.0);
        for (s, &i) in face.iter().enumerate() {
            let pose = over_bottom_wall(&body, 5.0 + 2.0 * k as f64, 2.0 * f64::from(i));
            model += f64::from(read(&m, &scene, &body, &pose, &mut rng)[s]) / 8.0;
            table += f64::from(raw(sm.wall(), k, i as usize, s)) / 8.0;
        }
        println!("gap {:2} mm: table mean {table:6.1}, model {model:6.1}", 5 + 2 * k);
        worst = worst.max((model - table).abs());
        total += (model - table).abs() / 20.0;
    }
    println!("facing: mean |model - table mean| {total:.1}, worst {worst:.1}");
    assert!(total < 30.0 && worst < 120.0, "mean {total}, worst {worst}");
}

/// Posts, though the curve was fitted on walls only: a sanity check against the cylinder
/// table (post radius unknown; 20 mm assumed; wall distance convention).
#[test]
fn geometric_sees_posts_like_the_cylinder_table() {
    let Some(sm) = sampled() else { return };
    let m = GeometricIr::khepera1().with_noise(IrNoise::NONE);
    let body = Body::new(Model::KheperaI);
    let mut world = arena();
    world.cylinders.push(Cylinder { center: Point::new(500.0, 500.0), radius_mm: 20.0 });
    let scene = scene_for(&world, &body, &m);
    let mut rng = SimRng::seed_from_u64(0);
    let t = sm.cylinder();
    let mut err = 0.0;
    for k in 0..20 {
        for i in 0..180 {
            // The post at 2i° clockwise from the heading, its surface at gap 5 + 2k.
            let d = f64::from(body.radius_mm()) + 20.0 + 5.0 + 2.0 * k as f64;
            let heading = std::f64::consts::FRAC_PI_2 + (2.0 * i as f64).to_radians();
            let pose = Pose { x_mm: 500.0, y_mm: 500.0 - d, heading_rad: heading };
            let r = read(&m, &scene, &body, &pose, &mut rng);
            err += (0..IR_COUNT).map(|s| f64::from(r[s].abs_diff(raw(t, k, i, s)))).sum::<f64>();
        }
    }
    let mae = err / (20.0 * 180.0 * 8.0);
    println!("geometric vs cylinder table (post radius 20 mm): MAE {mae:.2}");
    assert!(mae < 16.0, "{mae}");
}

/// Release-mode timing: `cargo test --release --test sensors -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_an_8_sensor_read() {
    for file in ["avoid-walls.world", "arena.world"] {
        let world =
            yaks::world::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(file)).expect("world").0;
        println!("{file}:");
        time_reads(&world);
    }
}

fn time_reads(world: &World) {
    let body = Body::default();
    let models: [(&str, Box<dyn SensorModel>); 3] = [
        ("geometric", Box::new(GeometricIr::default())),
        ("geometric, no noise", Box::new(GeometricIr::noise_free())),
        (
            "sampled",
            match sampled() {
                Some(s) => Box::new(s),
                None => return,
            },
        ),
    ];
    for (name, m) in &models {
        let scene = scene_for(world, &body, m.as_ref());
        // A wandering robot: 8 mm steps (full speed for 100 ms), small random turns, a big
        // turn instead of a step that would overlap a wall. Successive reads are alike, as
        // in a simulation.
        let mut rng = SimRng::seed_from_u64(5);
        use rand::RngExt;
        let clear = |x: f64, y: f64| scene.clearance_mm(parry2d::math::Vector::new(x as f32, y as f32));
        let mut pose = Pose { x_mm: 530.0, y_mm: 70.0, heading_rad: 0.0 };
        let mut poses = Vec::new();
        while poses.len() < 100_000 {
            let h = pose.heading_rad + rng.random_range(-0.15..0.15);
            let (x, y) = (pose.x_mm + 8.0 * math::cos(h), pose.y_mm + 8.0 * math::sin(h));
            if clear(x, y) > body.radius_mm() + 2.0 {
                pose = Pose { x_mm: x, y_mm: y, heading_rad: h };
            } else {
                pose.heading_rad += rng.random_range(0.5..2.5);
            }
            poses.push(pose);
        }
        let share = poses.iter().filter(|p| clear(p.x_mm, p.y_mm) < body.scene_reach_mm(&**m)).count() as f64
            / poses.len() as f64;
        // The fastest of 25 batches: the machine is shared, the minimum is the model's cost.
        let mut out = [0u16; IR_COUNT];
        let mut check = 0u64;
        let mut ns = f64::INFINITY;
        for _ in 0..25 {
            let t = std::time::Instant::now();
            for p in &poses {
                m.proximity(&scene, &body, p, &mut rng, &mut out);
                check += u64::from(out[0]);
            }
            ns = ns.min(t.elapsed().as_nanos() as f64 / poses.len() as f64);
        }
        println!(
            "  {name}: {ns:.0} ns per 8-sensor read ({:.0} % of poses with a wall in range; {check})",
            share * 100.0
        );
    }
}
