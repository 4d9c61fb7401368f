//! KSim 2.0 `.world` import: the 19 sample worlds of the KSim 2.0 package (`WORLD/`) against
//! counts measured on them and against their own bitmap words (decoded here,
//! independently of the importer), plus located errors and no panic on any input.
//!
//! Data: `$YAKS_KSIM_WORLDS`, else `../shared/worlds-upstream/ksim2/WORLD` beside the crate.
//! Missing data fails the tests under CI (`CI` set) and skips them otherwise.
#![cfg(feature = "cli")]

mod data_common;

use std::path::{Path, PathBuf};

use yaks::world::{BoxObstacle, Format, KsimObject, KsimObjectKind, Origin, Point, World, ksim, line_col, parse_bytes};

/// One row of the reference's §5 table.
struct Sample {
    name: &'static str,
    bricks: usize,
    lamps: usize,
    corks: usize,
    set_px: usize,
}

const fn s(name: &'static str, bricks: usize, lamps: usize, corks: usize, set_px: usize) -> Sample {
    Sample { name, bricks, lamps, corks, set_px }
}

const SAMPLES: [Sample; 19] = [
    s("chaos", 168, 0, 0, 43762),
    s("circle", 105, 0, 0, 28208),
    s("first", 78, 2, 0, 22950),
    s("home", 107, 0, 0, 29425),
    s("labo", 107, 0, 0, 29425),
    s("lamp", 78, 1, 1, 21511),
    s("lamp2", 78, 1, 0, 22950),
    s("lamps", 78, 0, 13, 22243),
    s("maze", 183, 0, 0, 50064),
    s("maze1", 189, 0, 0, 51141),
    s("snail", 95, 0, 0, 26092),
    s("summer", 100, 0, 0, 27522),
    s("T", 46, 3, 0, 12650),
    s("T2", 94, 0, 0, 25696),
    s("teach", 113, 0, 0, 30987),
    s("test", 107, 0, 0, 29469),
    s("test2", 79, 0, 0, 22950),
    s("test3", 78, 0, 0, 250000),
    s("Y", 39, 2, 3, 10532),
];

const PX: usize = 500;

/// The sample folder, or `None` (after a SKIPPED line) when it is missing outside CI.
fn worlds_dir() -> Option<PathBuf> {
    data_common::dataset(data_common::Dataset::KsimWorlds)
}

/// A sample file's text and its import, through the format detection a user gets.
fn load(dir: &Path, name: &str) -> (String, World) {
    let path = dir.join(format!("{name}.world"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let (world, format) = parse_bytes(&path.display().to_string(), &bytes).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(format, Format::Ksim, "{name}");
    (String::from_utf8(bytes).expect("the samples are ASCII"), world)
}

fn objects(w: &World) -> &[KsimObject] {
    match &w.origin {
        Origin::Ksim { objects } => objects,
        other => panic!("expected a KSim origin, found {other:?}"),
    }
}

fn count(w: &World, kind: KsimObjectKind) -> usize {
    objects(w).iter().filter(|o| o.kind == kind).count()
}

/// The file's fields, split the simple way (newlines as commas, trimmed, empty dropped).
fn fields(text: &str) -> Vec<&str> {
    text.split([',', '\n']).map(str::trim).filter(|t| !t.is_empty()).collect()
}

/// The stored bitmap, decoded straight from the words: `[y][x]`, y down, x < 500 only.
fn stored_bitmap(text: &str) -> Vec<[bool; PX]> {
    let words = &fields(text)[8..8008];
    let mut bitmap = vec![[false; PX]; PX];
    for (k, word) in words.iter().enumerate() {
        let word = u64::from_str_radix(word, 16).expect("hex word") as u32;
        for bit in 0..32 {
            let x = 32 * (k / PX) + bit;
            if x < PX && word >> bit & 1 == 1 {
                bitmap[k % PX][x] = true;
            }
        }
    }
    bitmap
}

/// A box's pixel range `(x0..x1, y0..y1)`, y down; the box must sit on the 2 mm grid.
fn pixel_range(b: &BoxObstacle) -> (usize, usize, usize, usize) {
    assert_eq!(b.angle_deg, 0.0);
    let px = |mm: f64| {
        let p = mm / 2.0;
        assert!(p.fract() == 0.0 && (0.0..=500.0).contains(&p), "box edge {mm} mm is off the pixel grid");
        p as usize
    };
    let (x0, x1) = (px(b.center.x_mm - b.width_mm / 2.0), px(b.center.x_mm + b.width_mm / 2.0));
    // y up in the model: the box's top edge is the smaller y-down pixel row.
    let (y0, y1) = (px(1000.0 - b.center.y_mm - b.height_mm / 2.0), px(1000.0 - b.center.y_mm + b.height_mm / 2.0));
    assert!(x0 < x1 && y0 < y1, "empty box {b:?}");
    (x0, x1, y0, y1)
}

/// Whether a box covers the centre of KSim pixel (px, py) (y down).
fn covered(w: &World, px: usize, py: usize) -> bool {
    let c = Point::new(2.0 * px as f64 + 1.0, 1000.0 - 2.0 * py as f64 - 1.0);
    w.boxes.iter().any(|b| {
        (c.x_mm - b.center.x_mm).abs() < b.width_mm / 2.0 && (c.y_mm - b.center.y_mm).abs() < b.height_mm / 2.0
    })
}

#[test]
fn a_sample_saved_with_a_byte_order_mark_imports_the_same() {
    let Some(dir) = worlds_dir() else { return };
    let (text, world) = load(&dir, "T");
    let bom = format!("\u{FEFF}{text}");
    let (again, format) = parse_bytes("T.world", bom.as_bytes()).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!((again, format), (world, Format::Ksim));
}

#[test]
fn samples_have_the_reference_object_counts() {
    let Some(dir) = worlds_dir() else { return };
    for s in &SAMPLES {
        let (_, w) = load(&dir, s.name);
        let n = s.bricks + s.lamps + s.corks;
        assert_eq!(
            (count(&w, KsimObjectKind::Brick), count(&w, KsimObjectKind::Lamp), count(&w, KsimObjectKind::Cork)),
            (s.bricks, s.lamps, s.corks),
            "{}",
            s.name
        );
        assert_eq!(objects(&w).len(), n, "{}", s.name);
        assert_eq!(w.lights.len(), s.lamps, "{}", s.name);
        assert_eq!((w.arena.width_mm, w.arena.height_mm), (1000.0, 1000.0));
        assert!(w.name.is_none() && w.starts.is_empty() && w.zones.is_empty(), "{}", s.name);
        assert!(w.walls.is_empty() && w.cylinders.is_empty(), "{}", s.name);
    }
}

#[test]
fn objects_keep_file_order_converted_to_y_up() {
    let Some(dir) = worlds_dir() else { return };
    for s in &SAMPLES {
        let (text, w) = load(&dir, s.name);
        let f = fields(&text);
        let records: Vec<&[&str]> = f[8008..].chunks(5).collect();
        assert_eq!(records.len(), objects(&w).len(), "{}", s.name);
        for (r, o) in records.iter().zip(objects(&w)) {
            let n = |i: usize| r[i].parse::<f64>().expect("number");
            assert_eq!(o.center, Point::new(n(1), 1000.0 - n(2)), "{}: {r:?}", s.name);
            assert_eq!(o.angle_deg, -n(3), "{}: {r:?}", s.name);
            let kind = [KsimObjectKind::Brick, KsimObjectKind::Lamp, KsimObjectKind::Cork][n(0) as usize];
            assert_eq!(o.kind, kind, "{}: {r:?}", s.name);
        }
    }
}

#[test]
fn boxes_tile_exactly_the_stored_bitmap() {
    let Some(dir) = worlds_dir() else { return };
    let mut report = Vec::new();
    for s in &SAMPLES {
        let (text, w) = load(&dir, s.name);
        let area_mm2: f64 = w.boxes.iter().map(|b| b.width_mm * b.height_mm).sum();
        assert_eq!(area_mm2 / 4.0, s.set_px as f64, "{}: set pixels from box areas", s.name);

        let mut painted = vec![[0u8; PX]; PX];
        for b in &w.boxes {
            let (x0, x1, y0, y1) = pixel_range(b);
            for row in &mut painted[y0..y1] {
                for p in &mut row[x0..x1] {
                    *p += 1;
                }
            }
        }
        let stored = stored_bitmap(&text);
        for y in 0..PX {
            for x in 0..PX {
                assert!(painted[y][x] <= 1, "{}: boxes overlap at pixel ({x}, {y})", s.name);
                assert_eq!(painted[y][x] == 1, stored[y][x], "{}: pixel ({x}, {y})", s.name);
            }
        }
        report.push(format!("{} {}", s.name, w.boxes.len()));
    }
    eprintln!("boxes per file: {}", report.join(", "));
}

#[test]
fn brick_centres_are_obstacles_except_the_unscanned_brick_of_test2() {
    let Some(dir) = worlds_dir() else { return };
    for s in &SAMPLES {
        let (_, w) = load(&dir, s.name);
        let bricks: Vec<&KsimObject> = objects(&w).iter().filter(|o| o.kind == KsimObjectKind::Brick).collect();
        for (i, b) in bricks.iter().enumerate() {
            let (x, y) = (b.center.x_mm as usize, (1000.0 - b.center.y_mm) as usize);
            let is_unscanned = s.name == "test2" && i == bricks.len() - 1;
            assert_eq!(covered(&w, x / 2, y / 2), !is_unscanned, "{}: brick {i} at ({x}, {y}) y down", s.name);
        }
    }
}

#[test]
fn lamps_are_lights_at_the_converted_positions() {
    let Some(dir) = worlds_dir() else { return };
    // (file, lamp positions in KSim mm, y down), from the reference.
    let cases: [(&str, &[(f64, f64)]); 5] = [
        ("T", &[(526.0, 934.0), (830.0, 558.0), (218.0, 558.0)]),
        ("first", &[(500.0, 800.0), (500.0, 500.0)]),
        ("lamp", &[(500.0, 500.0)]),
        ("lamp2", &[(442.0, 270.0)]),
        ("Y", &[(748.0, 356.0), (502.0, 774.0)]),
    ];
    for (name, lamps) in cases {
        let (_, w) = load(&dir, name);
        let got: Vec<(f64, f64, f64)> =
            w.lights.iter().map(|l| (l.position.x_mm, l.position.y_mm, l.intensity)).collect();
        let want: Vec<(f64, f64, f64)> = lamps.iter().map(|&(x, y)| (x, 1000.0 - y, 1.0)).collect();
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn test3_is_one_box_over_the_whole_arena() {
    let Some(dir) = worlds_dir() else { return };
    let (_, w) = load(&dir, "test3");
    assert_eq!(
        w.boxes,
        [BoxObstacle { center: Point::new(500.0, 500.0), width_mm: 1000.0, height_mm: 1000.0, angle_deg: 0.0 }]
    );
}

/// A world with no room for the robot checks (it can be drawn) with a warning that the
/// simulating commands refuse it; it converts, and the Yaks-style file checks with the same
/// warning and is refused by `sim` the same way.
#[test]
fn test3_checks_with_a_warning_and_converts_to_a_file_that_does_too() {
    let Some(dir) = worlds_dir() else { return };
    let file = dir.join("test3.world").display().to_string();
    let target = std::env::temp_dir().join(format!("yaks-test3-{}.world", std::process::id()));
    let converted = target.display().to_string();
    let yaks = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).output().expect("run yaks-rs")
    };
    let out = yaks(&["world", "convert", &file, "-o", &converted]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (original, _) = yaks::world::load(Path::new(&file)).expect("test3 loads");
    let (back, format) = yaks::world::load(&target).expect("the converted file loads");
    assert_eq!((back.boxes, format), (original.boxes, Format::Yaks));
    for (f, format) in [(&file, "ksim2"), (&converted, "yaks")] {
        let out = yaks(&["world", "check", f]);
        assert!(out.status.success(), "{f}");
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("ok ({format})")), "{f}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.starts_with("warning: ") && stderr.contains("no room for the robot"), "{f}: {stderr}");
        let out = yaks(&["sim", f]);
        assert_eq!(out.status.code(), Some(2), "{f}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("no free place"), "{f}");
    }
    std::fs::remove_file(&target).ok();
}

#[test]
fn labo_and_home_import_the_same() {
    let Some(dir) = worlds_dir() else { return };
    assert_eq!(load(&dir, "labo").1, load(&dir, "home").1);
}

// ---- Synthetic inputs ----

const HEADER: &str = "1,0\nbrick\n0\nlamp\n0\ncork\n0\n";

/// A world text: `HEADER` with HAS_OBJECTS = `has`, `words` bitmap words (all `0` except
/// those in `special`), then `objects` verbatim.
fn synth(has: u8, words: usize, special: &[(usize, &str)], objects: &str) -> String {
    let mut t = format!("{has}{}", &HEADER[1..]);
    for k in 0..words {
        t.push_str(special.iter().find(|(i, _)| *i == k).map_or("0", |(_, w)| w));
        t.push(',');
    }
    t.push('\n');
    t.push_str(objects);
    t
}

/// (line, column, message) of every error in `text`.
fn errors(text: &str) -> Vec<(usize, usize, String)> {
    let d = ksim::parse("t.world", text).expect_err("the text should not parse");
    assert!(!d.items.is_empty());
    d.items
        .iter()
        .map(|e| {
            let (l, c) = line_col(text, e.offset);
            (l, c, e.message.clone())
        })
        .collect()
}

#[test]
fn synthetic_world_converts_objects_lights_and_boxes() {
    // Pixel (1, 0) is bit 1 of word 0; pixel (499, 499) is bit 19 of word (15, 499).
    let text = synth(
        1,
        8000,
        &[(0, "2"), (15 * 500 + 499, "fffffffffff80000")],
        "1,100,200,0,1\n3,300,400,0,1\n0,10,20,45,1\n2,5,6,-7.5,0\n",
    );
    let w = ksim::parse("t.world", &text).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(
        w.boxes,
        [
            BoxObstacle { center: Point::new(3.0, 999.0), width_mm: 2.0, height_mm: 2.0, angle_deg: 0.0 },
            BoxObstacle { center: Point::new(999.0, 1.0), width_mm: 2.0, height_mm: 2.0, angle_deg: 0.0 },
        ]
    );
    assert_eq!(w.lights.len(), 1, "a lamp that is off is no light");
    assert_eq!(w.lights[0].position, Point::new(100.0, 800.0));
    let o = objects(&w);
    let kinds: Vec<_> = o.iter().map(|o| o.kind).collect();
    assert_eq!(kinds, [KsimObjectKind::Lamp, KsimObjectKind::LampOff, KsimObjectKind::Brick, KsimObjectKind::Cork]);
    assert_eq!((o[2].center, o[2].angle_deg), (Point::new(10.0, 980.0), -45.0));
    assert_eq!(o[3].angle_deg, 7.5);
    assert!(o[0].angle_deg.is_sign_positive(), "angle 0 imports as +0");
}

#[test]
fn world_without_objects_ends_after_the_bitmap() {
    let w = ksim::parse("t.world", &synth(0, 8000, &[], "")).unwrap_or_else(|d| panic!("{d}"));
    assert!(objects(&w).is_empty() && w.boxes.is_empty());
    let e = errors(&synth(0, 8000, &[], "0,25,14,0,0\n"));
    assert_eq!(e, [(9, 1, "unexpected `0` after the bitmap".to_string())]);
}

#[test]
fn truncated_bitmap_says_how_many_words_it_found() {
    let e = errors(&synth(0, 7999, &[], ""));
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].2, "the bitmap is truncated: expected 8000 bitmap words, found 7999");
    // After the last word, on the bitmap line (the header is 7 lines, each word is `0,`).
    assert_eq!((e[0].0, e[0].1), (8, 2 * 7998 + 2));
    let e = errors("1,0\nbrick\n0\nlamp\n0\ncork\n0\n");
    assert_eq!(e[0].2, "the bitmap is truncated: expected 8000 bitmap words, found 0");
}

#[test]
fn truncated_header() {
    let e = errors("1,0\nbrick\n0\nlamp\n");
    assert_eq!(e, [(4, 5, "the file ends in the header: expected 8 fields, found 5".to_string())]);
    let e = errors("1,0\nbrick\n0\nlmap\n0\ncork\nx\n");
    assert_eq!(
        e[..2],
        [
            (4, 1, "expected the kit name `lamp`, found `lmap`".to_string()),
            (7, 1, "expected the kit angle of `cork` (a number), found `x`".to_string())
        ]
    );
}

#[test]
fn every_bad_hex_word_is_reported_at_its_line_and_column() {
    let text =
        synth(1, 8000, &[(1234, "zz"), (5000, "12g"), (7000, "0x1f"), (7001, "1ffffffffffffffff")], "0,25,14,0,0\n");
    let e = errors(&text);
    let col = |k: usize| 2 * k + 1; // every word before is `0,`
    assert_eq!(
        e,
        [
            (8, col(1234), "expected a bitmap word (hexadecimal digits), found `zz`".to_string()),
            (8, col(5000) + 1, "expected a bitmap word (hexadecimal digits), found `12g`".to_string()),
            (8, col(7000) + 3, "expected a bitmap word (hexadecimal digits), found `0x1f`".to_string()),
            (8, col(7001) + 6, "bitmap word `1ffffffffffffffff` is longer than 64 bits".to_string()),
        ]
    );
    let d = ksim::parse("t.world", &text).expect_err("bad words");
    assert!(d.to_string().starts_with(&format!("t.world:8:{}: error: expected a bitmap word", col(1234))));
}

#[test]
fn object_list_without_terminator_or_with_a_short_record() {
    let e = errors(&synth(1, 8000, &[], "0,25,14,0,1\n"));
    assert_eq!(e, [(9, 12, "the object list has no end: object 1 has MORE = 1, but the file ends".to_string())]);
    let e = errors(&synth(1, 8000, &[], "0,25,14,0,1\n0,25,987\n"));
    assert_eq!(e, [(10, 1, "object 2 is incomplete: expected 5 fields (TYPE,X,Y,ANGLE,MORE), found 3".to_string())]);
    let e = errors(&synth(1, 8000, &[], ""));
    assert_eq!(e, [(8, 16000, "expected the object list after the bitmap, found the end of the file".to_string())]);
    let e = errors(&synth(1, 8000, &[], "0,25,14,0,0\n0,25,987,0,0\n"));
    assert_eq!(e, [(10, 1, "unexpected `0` after the last object".to_string())]);
}

#[test]
fn unknown_type_and_bad_fields_are_all_reported() {
    let text = synth(1, 8000, &[(3, "q")], "7,25,14,0,1\n0,x,14,0,1\n0,25,14,ninety,1\n1,5,5,0,2\n2,5,5,0,0\n");
    let e = errors(&text);
    assert_eq!(
        e,
        [
            (8, 7, "expected a bitmap word (hexadecimal digits), found `q`".to_string()),
            (9, 1, "unknown object type `7`: expected 0 (brick), 1 (lamp), 2 (cork) or 3 (lamp off)".to_string()),
            (10, 3, "expected the object's X in mm (an integer), found `x`".to_string()),
            (11, 9, "expected the object's angle in degrees (a number), found `ninety`".to_string()),
            (12, 9, "expected MORE 0 or 1, found `2`".to_string()),
        ]
    );
}

/// xorshift64*: a fixed-seed generator, so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Parse, and render any errors: neither may panic, and every error must lie in the text.
fn parse_anything(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    if let Err(d) = ksim::parse("fuzz.world", &text) {
        assert!(!d.items.is_empty());
        for e in &d.items {
            assert!(e.offset + e.len <= text.len(), "error outside the text: {e:?}");
        }
        let _ = d.to_string();
    }
    let _ = parse_bytes("fuzz.world", bytes);
}

#[test]
fn random_bytes_and_garbage_never_panic() {
    let mut rng = Rng(0x5eed_1995);
    let alphabet = b"0123456789abcdefFx-+.,,,,\n\n \t\r\xc3\xa9";
    for _ in 0..3000 {
        let len = rng.below(300);
        let bytes: Vec<u8> = if rng.below(2) == 0 {
            (0..len).map(|_| rng.next() as u8).collect()
        } else {
            (0..len).map(|_| alphabet[rng.below(alphabet.len())]).collect()
        };
        parse_anything(&bytes);
        // The same behind a valid header, so that the bitmap and object code sees it.
        parse_anything(&[HEADER.as_bytes(), &bytes].concat());
    }
}

#[test]
fn mutated_worlds_never_panic() {
    let mut rng = Rng(42);
    let base =
        synth(1, 8000, &[(17, "ffffffffff000000"), (600, "7ff")], "1,500,500,0,1\n0,25,14,90,1\n2,500,500,0,0\n");
    let pieces: [&[u8]; 8] = [b",", b"\n", b"", b"zz", b"1", b"-1", b"ffffffffffffffffff", b"\xff"];
    for _ in 0..200 {
        let mut bytes = base.as_bytes().to_vec();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(bytes.len() + 1);
            let cut = rng.below(4).min(bytes.len() - at);
            let piece = pieces[rng.below(pieces.len())];
            bytes.splice(at..at + cut, piece.iter().copied());
        }
        if rng.below(8) == 0 {
            bytes.truncate(rng.below(bytes.len() + 1));
        }
        parse_anything(&bytes);
    }
}
