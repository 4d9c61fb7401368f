//! The Yaks-style world format: every statement, every error kind with its location,
//! CRLF and tabs, the writer round trip, and no panic on any bytes.

use proptest::prelude::*;
use yaks::world::{
    ALL_AROUND_BEAM_DEG, Arena, BoxObstacle, Cylinder, DEFAULT_LAMP_RANGE_MM, Light, MAX_SHOWN_ERRORS, Origin, Point,
    RobotLamp, Start, Wall, World, Zone, geometry, limits, line_col, parse_bytes, yaks_style,
};

fn parse(text: &str) -> Result<World, yaks::world::Diagnostics> {
    yaks_style::parse("t.world", text)
}

/// (line, column, message) of every error in `text`.
fn errors(text: &str) -> Vec<(usize, usize, String)> {
    let d = parse(text).expect_err("the text should not parse");
    d.items
        .iter()
        .map(|e| {
            let (l, c) = line_col(text, e.offset);
            (l, c, e.message.clone())
        })
        .collect()
}

fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

#[test]
fn every_statement_with_and_without_optional_fields() {
    let w = parse(
        "# a world\nname \"Two \\\"rooms\\\"\"\narena 800 670\nwall 100 0 100 300\nwall 0 400 300 400 thickness 20\n\
         box 500 300 80 40\nbox 600 500 50 20 angle 30\ncylinder 700 100 25\nlight 400 600\nlight 50 50 intensity 2.5\n\
         start 50 200 90\nstart 300 200 -45\nzone 200 600 50\n",
    )
    .expect("valid world");
    assert_eq!(w.name.as_deref(), Some("Two \"rooms\""));
    assert_eq!(w.arena, Arena { width_mm: 800.0, height_mm: 670.0 });
    assert_eq!(
        w.walls,
        [
            Wall { a: p(100.0, 0.0), b: p(100.0, 300.0), thickness_mm: 10.0 },
            Wall { a: p(0.0, 400.0), b: p(300.0, 400.0), thickness_mm: 20.0 }
        ]
    );
    assert_eq!(
        w.boxes,
        [
            BoxObstacle { center: p(500.0, 300.0), width_mm: 80.0, height_mm: 40.0, angle_deg: 0.0 },
            BoxObstacle { center: p(600.0, 500.0), width_mm: 50.0, height_mm: 20.0, angle_deg: 30.0 }
        ]
    );
    assert_eq!(w.cylinders, [Cylinder { center: p(700.0, 100.0), radius_mm: 25.0 }]);
    assert_eq!(
        w.lights,
        [Light { position: p(400.0, 600.0), intensity: 1.0 }, Light { position: p(50.0, 50.0), intensity: 2.5 }]
    );
    assert_eq!(
        w.starts,
        [
            Start { position: p(50.0, 200.0), heading_deg: 90.0 },
            Start { position: p(300.0, 200.0), heading_deg: -45.0 }
        ]
    );
    assert_eq!(w.zones, [Zone { center: p(200.0, 600.0), radius_mm: 50.0 }]);
    assert_eq!(w.origin, Origin::Yaks);
}

#[test]
fn robot_lamp_takes_an_intensity_a_range_and_a_beam() {
    assert_eq!(parse("arena 100 100\n").expect("valid").robot_lamp, None);
    let w = parse("arena 100 100\nrobot-lamp 0.5\n").expect("valid");
    assert_eq!(w.robot_lamp, Some(RobotLamp::new(0.5)));
    assert_eq!(RobotLamp::new(0.5).range_mm, DEFAULT_LAMP_RANGE_MM);
    let w = parse("arena 100 100\nrobot-lamp 2 range 600\n").expect("valid");
    assert_eq!(w.robot_lamp, Some(RobotLamp { intensity: 2.0, range_mm: 600.0, beam_deg: ALL_AROUND_BEAM_DEG }));
    let w = parse("arena 100 100\nrobot-lamp 1 beam 45 range 800\n").expect("valid");
    assert_eq!(w.robot_lamp, Some(RobotLamp { intensity: 1.0, range_mm: 800.0, beam_deg: 45.0 }));
    assert!(w.robot_lamp.is_some_and(|l| l.is_tail_light()) && !RobotLamp::new(1.0).is_tail_light());
    let e = errors("arena 100 100\nrobot-lamp 1 range 800 beam 0\n");
    assert_eq!((e.len(), e[0].0, e[0].1), (1, 2, 29), "{e:?}");
    assert!(e[0].2.contains("the lamp beam must be positive"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp 1 beam 190\n");
    assert_eq!((e.len(), e[0].0, e[0].1), (1, 2, 19), "{e:?}");
    assert!(e[0].2.contains("the lamp beam must be at most 180 degrees, not 190"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp 1 beam\n");
    assert!(e[0].2.contains("beam"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp 1\nrobot-lamp 1\n");
    assert_eq!((e.len(), e[0].0, e[0].1), (1, 3, 1), "{e:?}");
    assert!(e[0].2.contains("a second `robot-lamp`"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp -1\n");
    assert_eq!((e[0].0, e[0].1), (2, 12), "{e:?}");
    assert!(e[0].2.contains("the lamp intensity must be positive"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp 1 range 0\n");
    assert_eq!((e[0].0, e[0].1), (2, 20), "{e:?}");
    assert!(e[0].2.contains("the lamp range must be positive"), "{e:?}");
    let e = errors("arena 100 100\nrobot-lamp 2000\n");
    assert_eq!((e[0].0, e[0].1), (2, 12), "{e:?}");
    assert!(e[0].2.contains("at most 1000"), "{e:?}");
}

#[test]
fn numbers_take_signs_decimals_and_exponents() {
    let w = parse("arena 1e3 +5.5E2\nlight -1.5 .5\nlight 2. 1e-1 intensity 3e0\n").expect("valid");
    assert_eq!(w.arena, Arena { width_mm: 1000.0, height_mm: 550.0 });
    assert_eq!(w.lights[0].position, p(-1.5, 0.5));
    assert_eq!(w.lights[1].position, p(2.0, 0.1));
    assert_eq!(w.lights[1].intensity, 3.0);
}

#[test]
fn megabytes_of_junk_keep_only_the_errors_shown_and_count_the_rest() {
    // 3 MB: a line's comment costs no error.
    let lines = 100_000;
    let junk = format!("lamp 1 2 # {}\n", "-".repeat(20)).repeat(lines);
    let d = parse_bytes("junk.world", junk.as_bytes()).expect_err("junk");
    // One error a line, and the missing arena; only those shown are kept.
    assert_eq!(d.count(), lines + 1);
    assert_eq!(d.items.len(), MAX_SHOWN_ERRORS);
    let shown: Vec<usize> = d.items.iter().map(|e| d.line_col(e.offset).0).collect();
    assert_eq!(shown, [1].into_iter().chain(1..MAX_SHOWN_ERRORS).collect::<Vec<_>>());
    let report = yaks::world::WorldError::Invalid(d).report();
    assert!(
        report.ends_with(&format!("… and {} more errors\n\njunk.world: {} errors found", lines + 1 - 20, lines + 1)),
        "{}",
        &report[report.len() - 200..]
    );
    // The same for a KSim file whose every bitmap word is junk.
    let ksim = format!("0,0\nbrick\n0\nlamp\n0\ncork\n0\n{}", "zz,\n".repeat(8000));
    let d = parse_bytes("junk.world", ksim.as_bytes()).expect_err("junk bitmap");
    assert_eq!((d.count(), d.items.len()), (8000, MAX_SHOWN_ERRORS), "{d}");
}

#[test]
fn a_leading_byte_order_mark_is_skipped() {
    let text = "# a world saved by a Windows editor\narena 500 400\nstart 250 200 0\n";
    let bom = format!("\u{FEFF}{text}");
    assert_eq!(
        parse_bytes("t.world", bom.as_bytes()).expect("with a BOM"),
        parse_bytes("t.world", text.as_bytes()).expect("without")
    );
    // Without a comment first, the mark would sit in front of the first keyword.
    let bare = "\u{FEFF}arena 500 400\nstart 250 200 x\n";
    let d = parse_bytes("t.world", bare.as_bytes()).expect_err("a bad start");
    assert_eq!(d.items.len(), 1, "{d}");
    assert_eq!(line_col(&d.source, d.items[0].offset), (2, 15), "{d}");
}

#[test]
fn crlf_tabs_comments_and_blank_lines_are_accepted() {
    let unix = "arena 500 400\nstart 250 200 0\n";
    let dos = "\r\n# comment\r\n\tarena\t500   400 # size\r\n\r\n  start 250\t200 0\r\n";
    assert_eq!(parse(unix).expect("unix"), parse(dos).expect("dos"));
    // Locations on CRLF lines: the error is on line 3, column 7.
    assert_eq!(errors("arena 500 400\r\n\r\nstart x 1 2\r\n"), [(3, 7, "`x` is not a number".to_string())]);
    // Columns count a tab as one character.
    assert_eq!(errors("arena 500 400\n\tbox 1 2 3 -4\n")[0].0..errors("arena 500 400\n\tbox 1 2 3 -4\n")[0].1, 2..12);
}

#[test]
fn unknown_keyword_lists_the_valid_ones() {
    let d = parse("arena 100 100\nlamp 1 2\n").expect_err("unknown");
    assert_eq!(line_col(&d.source, d.items[0].offset), (2, 1));
    assert_eq!(d.items[0].message, "unknown statement `lamp`");
    let help = d.items[0].help.as_deref().unwrap_or("");
    for k in yaks_style::KEYWORDS {
        assert!(help.contains(k), "help should list `{k}`: {help}");
    }
    let d = parse("ARENA 100 100\n").expect_err("upper case");
    assert!(d.items[0].help.as_deref().is_some_and(|h| h.contains("lower case")));
    let d = parse("arena 100 100\nstrat 1 2 3\n").expect_err("typo");
    assert!(d.items[0].help.as_deref().is_some_and(|h| h.contains("did you mean `start`")));
}

#[test]
fn missing_and_extra_fields_are_located() {
    assert_eq!(errors("arena 100\n"), [(1, 10, "`arena` is missing field H".to_string())]);
    assert_eq!(errors("arena 100 100\nbox 1 2\n"), [(2, 8, "`box` is missing fields W H".to_string())]);
    assert_eq!(errors("arena 100 100\ncylinder 1 2 3 4\n"), [(2, 16, "unexpected `4` in `cylinder`".to_string())]);
    assert_eq!(errors("arena 100 100\nbox 1 2 3 4 angle\n"), [(2, 13, "`angle` needs a value".to_string())]);
    assert_eq!(errors("arena 100 100\nbox 1 2 3 4 angle 1 angle 2\n"), [(2, 21, "`angle` is given twice".to_string())]);
    assert_eq!(errors("arena 100 100\nwall 1 2 3 thickness 4\n"), [(2, 12, "`wall` is missing field Y2".to_string())]);
    assert_eq!(errors("arena 100 100\nname\n"), [(2, 5, "`name` needs a quoted text".to_string())]);
    assert_eq!(errors("arena 100 100\nname \"a\" b\n"), [(2, 10, "unexpected `b` after the name".to_string())]);
    assert_eq!(errors("arena 100 100\nname a\n"), [(2, 6, "the name must be in double quotes".to_string())]);
    assert_eq!(errors("arena 100 100\nname \"a\nx\n")[0], (2, 6, "this string is not closed".to_string()));
}

#[test]
fn experiment_and_scatter_statements() {
    use yaks::experiment::Experiment;
    let w = parse("arena 1500 1500\nexperiment aggregation\nscatter 600\n").expect("valid world");
    assert_eq!((w.experiment, w.scatter_mm), (Some(Experiment::Aggregation), Some(600.0)));
    assert_eq!(w.intended_experiment(), Experiment::Aggregation);
    let w = parse("arena 100 100\nexperiment flock # a comment\nzone 50 50 10\n").expect("valid world");
    assert_eq!(w.intended_experiment(), Experiment::Flock, "the statement wins over the zones");
    let none = parse("arena 100 100\n").expect("valid world");
    assert_eq!((none.experiment, none.scatter_mm), (None, None));
    for e in Experiment::ALL {
        let w = parse(&format!("arena 100 100\nexperiment {}\n", e.name())).expect("every name");
        assert_eq!(w.experiment, Some(e));
    }
    assert_eq!(errors("arena 100 100\nexperiment\n"), [(2, 11, "`experiment` needs a name".to_string())]);
    assert_eq!(errors("arena 100 100\nexperiment herd\n"), [(2, 12, "unknown experiment `herd`".to_string())]);
    let d = parse("arena 100 100\nexperiment herd\n").expect_err("unknown");
    assert!(d.items[0].help.as_deref().is_some_and(|h| h.contains("aggregation, flock")), "{:?}", d.items[0].help);
    assert_eq!(errors("arena 100 100\nexperiment \"maze\"\n"), [(2, 12, "unknown experiment `\"maze\"`".to_string())]);
    assert_eq!(
        errors("arena 100 100\nexperiment maze flock\n"),
        [(2, 17, "unexpected `flock` after the experiment".to_string())]
    );
    assert_eq!(
        errors("arena 100 100\nexperiment maze\nexperiment flock\n"),
        [(3, 1, "a second `experiment` statement".to_string())]
    );
    assert_eq!(errors("arena 100 100\nscatter\n"), [(2, 8, "`scatter` is missing field R".to_string())]);
    assert_eq!(
        errors("arena 100 100\nscatter 0\n"),
        [(2, 9, "the scatter radius must be positive, not 0".to_string())]
    );
    assert_eq!(errors("arena 100 100\nscatter 10\nscatter 20\n"), [(3, 1, "a second `scatter` statement".to_string())]);
}

#[test]
fn halt_statement() {
    use yaks::world::Halt;
    assert_eq!(parse("arena 100 100\n").expect("valid world").halt, Halt::All);
    for halt in Halt::ALL {
        let w = parse(&format!("arena 100 100\nhalt {}\n", halt.name())).expect("every name");
        assert_eq!(w.halt, halt);
        assert_eq!(parse(&yaks_style::write(&w)).expect("round trip").halt, halt);
    }
    for (text, line, column, message) in [
        ("halt", 2, 5, "`halt` needs a name"),
        ("halt robots", 2, 6, "unknown halt rule `robots`"),
        ("halt walls\nhalt all", 3, 1, "a second `halt` statement"),
    ] {
        assert_eq!(errors(&format!("arena 100 100\n{text}\n")), [(line, column, message.to_string())], "{text}");
    }
    let d = parse("arena 100 100\nhalt robots\n").expect_err("unknown");
    assert_eq!(d.items[0].help.as_deref(), Some("the halt rules are: all, walls"));
}

#[test]
fn centre_window_statement() {
    assert_eq!(parse("arena 100 100\n").expect("valid world").centre_window_steps, None);
    for steps in [1, 200, 10_000] {
        let w = parse(&format!("arena 100 100\ncentre-window {steps}\n")).expect("valid world");
        assert_eq!(w.centre_window_steps, Some(steps));
        assert_eq!(parse(&yaks_style::write(&w)).expect("round trip").centre_window_steps, Some(steps));
    }
    for bad in ["0", "2.5", "10001", "-1"] {
        assert_eq!(
            errors(&format!("arena 100 100\ncentre-window {bad}\n")),
            [(2, 15, format!("the centre window must be a whole number from 1 to 10000, not {bad}"))]
        );
    }
    for (text, line, column, message) in [
        ("centre-window", 2, 14, "`centre-window` is missing field STEPS"),
        ("centre-window 200 50", 2, 19, "unexpected `50` in `centre-window`"),
        ("centre-window 200\ncentre-window 100", 3, 1, "a second `centre-window` statement"),
    ] {
        assert_eq!(errors(&format!("arena 100 100\n{text}\n")), [(line, column, message.to_string())], "{text}");
    }
}

#[test]
fn flock_gain_statement() {
    use yaks::experiment::FlockGain;
    let gain_of = |text: &str| parse(&format!("arena 100 100\n{text}")).map(|w| w.flock_gain);
    assert_eq!(gain_of("").expect("valid world"), FlockGain::Speed);
    for gain in FlockGain::ALL {
        let w = parse(&format!("arena 100 100\nflock-gain {}\n", gain.name())).expect("every name");
        assert_eq!(w.flock_gain, gain);
        assert_eq!(parse(&yaks_style::write(&w)).expect("round trip").flock_gain, gain);
    }
    let unknown = gain_of("flock-gain far\n").expect_err("unknown");
    assert_eq!(
        (unknown.items[0].message.as_str(), unknown.items[0].help.as_deref()),
        ("unknown flock gain `far`", Some("the flock gains are: speed, distance"))
    );
    assert_eq!(
        errors("arena 100 100\nflock-gain distance\nflock-gain speed\n"),
        [(3, 1, "a second `flock-gain` statement".to_string())]
    );
}

#[test]
fn champion_score_statement() {
    use yaks::experiment::ChampionScore;
    assert_eq!(parse("arena 100 100\n").expect("valid world").champion_score, ChampionScore::Mean);
    for score in ChampionScore::ALL {
        let w = parse(&format!("arena 100 100\nchampion-score {}\n", score.name())).expect("every name");
        assert_eq!(w.champion_score, score);
    }
    for (text, line, column, message) in [
        ("champion-score", 2, 15, "`champion-score` needs a name"),
        ("champion-score best", 2, 16, "unknown champion score `best`"),
        ("champion-score mean worst-start", 2, 21, "unexpected `worst-start` after the champion score"),
        ("champion-score mean\nchampion-score worst-start", 3, 1, "a second `champion-score` statement"),
    ] {
        assert_eq!(errors(&format!("arena 100 100\n{text}\n")), [(line, column, message.to_string())], "{text}");
    }
    let d = parse("arena 100 100\nchampion-score best\n").expect_err("unknown");
    assert_eq!(d.items[0].help.as_deref(), Some("the champion scores are: mean, worst-start"));
    // The shipped maze with a room judges its champions by their worst start; the others by the mean.
    let shipped = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
        let world = yaks::world::load(&path).expect("shipped world").0;
        (world.champion_score, world.champion_trials)
    };
    assert_eq!(shipped("maze-room.world"), (ChampionScore::WorstStart, Some(5)));
    for other in ["maze.world", "avoid-walls.world"] {
        assert_eq!(shipped(other), (ChampionScore::Mean, None), "{other}");
    }
}

#[test]
fn champion_trials_statement() {
    assert_eq!(parse("arena 100 100\n").expect("valid world").champion_trials, None);
    assert_eq!(parse("arena 100 100\nchampion-trials 5\n").expect("valid world").champion_trials, Some(5));
    assert_eq!(parse("arena 100 100\nchampion-trials 10000\n").expect("valid world").champion_trials, Some(10_000));
    for bad in ["0", "2.5", "10001", "-1"] {
        assert_eq!(
            errors(&format!("arena 100 100\nchampion-trials {bad}\n")),
            [(2, 17, format!("the champion trials must be a whole number from 1 to 10000, not {bad}"))]
        );
    }
    assert_eq!(
        errors("arena 100 100\nchampion-trials 2\nchampion-trials 3\n"),
        [(3, 1, "a second `champion-trials` statement".to_string())]
    );
    assert_eq!(
        errors("arena 100 100\nscatter 10\nstart 50 50 0\n"),
        [(2, 1, "`scatter` places a team in a world without starts, and this world has starts".to_string())]
    );
}

#[test]
fn bad_and_non_finite_numbers() {
    assert_eq!(errors("arena 1x0 100\n"), [(1, 7, "`1x0` is not a number".to_string())]);
    assert_eq!(errors("arena 1e999 100\n"), [(1, 7, "`1e999` is too large: numbers must be finite".to_string())]);
    assert_eq!(errors("arena inf 100\n"), [(1, 7, "`inf` is not a number".to_string())]);
    assert_eq!(errors("arena NaN 100\n"), [(1, 7, "`NaN` is not a number".to_string())]);
    assert_eq!(
        errors("arena 100 100\nlight 1 \"2\"\n"),
        [(2, 9, "expected a number, found the string \"2\"".to_string())]
    );
}

#[test]
fn arena_must_appear_exactly_once() {
    let e = errors("start 1 2 3\n");
    assert_eq!(e, [(1, 1, "the world has no `arena` statement".to_string())]);
    let d = parse("arena 100 100\n\narena 200 200\n").expect_err("twice");
    assert_eq!(line_col(&d.source, d.items[0].offset), (3, 1));
    assert_eq!(d.items[0].message, "a second `arena` statement");
    assert!(d.items[0].help.as_deref().is_some_and(|h| h.contains("line 1")));
    assert_eq!(errors("name \"a\"\nname \"b\"\narena 100 100\n"), [(2, 1, "a second `name` statement".to_string())]);
}

#[test]
fn sizes_and_radii_must_be_positive() {
    assert_eq!(
        errors("arena 0 -5\n"),
        [
            (1, 7, "the arena width must be positive, not 0".to_string()),
            (1, 9, "the arena height must be positive, not -5".to_string())
        ]
    );
    let e = errors(
        "arena 500 500\nbox 1 2 0 4\ncylinder 1 2 -1\nzone 100 100 0\nwall 1 2 3 4 thickness 0\nlight 1 1 intensity -1\n",
    );
    let lines: Vec<usize> = e.iter().map(|x| x.0).collect();
    assert_eq!(lines, [2, 3, 4, 5, 6]);
    assert_eq!(errors("arena 500 500\nwall 10 10 10 10\n"), [(2, 6, "this wall has zero length".to_string())]);
}

#[test]
fn starts_and_zones_must_be_inside_and_starts_free() {
    let e = errors("arena 500 400\nstart 600 100 0\nzone -1 100 20\n");
    assert_eq!(e[0], (2, 7, "this start is outside the arena (0..500 x 0..400 mm)".to_string()));
    assert_eq!(e[1], (3, 6, "this zone is outside the arena (0..500 x 0..400 mm)".to_string()));
    // Too close to the outer wall: 30 mm < 35 mm.
    let e = errors("arena 500 400\nstart 30 200 0\n");
    assert_eq!(e[0].0..e[0].1, 2..7);
    assert!(e[0].2.contains("would overlap"), "{}", e[0].2);
    // Too close to a wall, a box and a cylinder; the obstacle may come after the start.
    let e = errors(
        "arena 1000 1000\nstart 130 500 0\nwall 100 0 100 900\nstart 500 500 0\nbox 540 500 20 20\nstart 800 500 0\ncylinder 800 540 10\n",
    );
    assert_eq!(e.iter().map(|x| x.0).collect::<Vec<_>>(), [2, 4, 6]);
    // 36 mm clear is fine.
    parse("arena 500 400\nstart 36 200 0\nwall 100 0 100 300\nstart 141 200 0\n").expect("free starts");
}

#[test]
fn three_mistakes_get_three_located_errors() {
    let text = "arena 800 600\nbox 100 100 50\ncylinder 300 300 abc\nstart 900 100 0\n";
    let e = errors(text);
    assert_eq!(e.iter().map(|x| (x.0, x.1)).collect::<Vec<_>>(), [(2, 15), (3, 18), (4, 7)]);
}

#[test]
fn rendered_report_has_file_line_col_and_caret() {
    let d = parse("arena 800 600\ncylinder 300 300 abc\n").expect_err("bad");
    let text = d.to_string();
    assert!(text.starts_with("t.world:2:18: error: `abc` is not a number\n"), "{text}");
    assert!(text.contains("2 | cylinder 300 300 abc\n  |                  ^^^\n"), "{text}");
}

#[test]
fn invalid_utf8_is_located_and_the_rest_still_checked() {
    let mut bytes = b"arena 100 100\nname \"caf".to_vec();
    bytes.extend([0xff, b'"', b'\n']);
    bytes.extend(b"box 1 2 3\n");
    let d = parse_bytes("b.world", &bytes).expect_err("bad bytes");
    let where_: Vec<(usize, usize)> = d.items.iter().map(|e| line_col(&d.source, e.offset)).collect();
    assert_eq!(where_, [(2, 10), (3, 10)]);
    assert!(d.items[0].message.contains("UTF-8"));
}

#[test]
fn writer_output_is_readable() {
    let text =
        "name \"x\"\narena 500 400\nwall 100 0 100 300 thickness 12\nbox 300 200 50 20 angle 30\nstart 50 200 90\n";
    let w = parse(text).expect("valid");
    let out = yaks_style::write(&w);
    assert!(out.contains("wall 100 0 100 300 thickness 12\n"), "{out}");
    assert!(out.contains("box 300 200 50 20 angle 30\n"), "{out}");
    assert_eq!(parse(&out).expect("round trip"), w);
}

/// Coordinates: whole and fractional millimetres near a metre-sized arena, and anything up to
/// the largest coordinate the limits allow (an arena side beyond a 20 m arena).
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-200i32..1200).prop_map(f64::from),
        -200.0f64..1200.0,
        -limits::MAX_ARENA_SIDE_MM..2.0 * limits::MAX_ARENA_SIDE_MM,
        Just(-limits::MAX_ARENA_SIDE_MM),
        Just(2.0 * limits::MAX_ARENA_SIDE_MM),
    ]
}

/// Sizes: ordinary ones, and the smallest and largest the limits allow.
fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        (1i32..300).prop_map(f64::from),
        limits::MIN_SIZE_MM..500.0,
        limits::MIN_SIZE_MM..3.0 * limits::MAX_ARENA_SIDE_MM,
        Just(limits::MIN_SIZE_MM),
    ]
}

fn side() -> impl Strategy<Value = f64> {
    prop_oneof![
        (100i32..3000).prop_map(f64::from),
        limits::MIN_ARENA_SIDE_MM..limits::MAX_ARENA_SIDE_MM,
        Just(limits::MIN_ARENA_SIDE_MM),
        Just(limits::MAX_ARENA_SIDE_MM),
    ]
}

fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), -360.0..360.0, -limits::MAX_ANGLE_DEG..=limits::MAX_ANGLE_DEG]
}

fn point() -> impl Strategy<Value = Point> {
    (coord(), coord()).prop_map(|(x, y)| Point::new(x, y))
}

/// A valid world of [`plain_world`]'s objects, with any champion score and trials, any halt
/// rule, any centre window and any flock gain.
fn world() -> impl Strategy<Value = World> {
    let score = proptest::sample::select(yaks::experiment::ChampionScore::ALL.to_vec());
    let halt = proptest::sample::select(yaks::world::Halt::ALL.to_vec());
    let window = proptest::option::of(1..=limits::MAX_CENTRE_WINDOW_STEPS);
    let gain = proptest::sample::select(yaks::experiment::FlockGain::ALL.to_vec());
    (plain_world(), score, proptest::option::of(1..=10_000u32), halt, (window, gain)).prop_map(
        |(w, champion_score, champion_trials, halt, (centre_window_steps, flock_gain))| World {
            champion_score,
            champion_trials,
            halt,
            centre_window_steps,
            flock_gain,
            ..w
        },
    )
}

/// Worlds that `world check` accepts, extremes included: generated freely, then every object
/// that breaks a limit, every start that is not free and every zone outside the arena dropped.
fn plain_world() -> impl Strategy<Value = World> {
    let name = proptest::option::of("[ -~\t\n\"\\\\é]{0,20}");
    let arena = (side(), side()).prop_map(|(w, h)| Arena { width_mm: w, height_mm: h });
    let wall = (point(), point(), prop_oneof![Just(10.0), positive()])
        .prop_filter("non-zero length", |(a, b, _)| a != b)
        .prop_map(|(a, b, thickness_mm)| Wall { a, b, thickness_mm });
    let boxes = (point(), positive(), positive(), angle())
        .prop_map(|(center, width_mm, height_mm, angle_deg)| BoxObstacle { center, width_mm, height_mm, angle_deg });
    let cyl = (point(), positive()).prop_map(|(center, radius_mm)| Cylinder { center, radius_mm });
    let light = (point(), prop_oneof![Just(1.0), 1e-3..=limits::MAX_LIGHT_INTENSITY])
        .prop_map(|(position, intensity)| Light { position, intensity });
    let start = (point(), angle()).prop_map(|(position, heading_deg)| Start { position, heading_deg });
    let lamp = (
        prop_oneof![Just(1.0), 1e-3..=limits::MAX_LIGHT_INTENSITY],
        prop_oneof![Just(DEFAULT_LAMP_RANGE_MM), positive()],
        prop_oneof![Just(ALL_AROUND_BEAM_DEG), 1e-3..ALL_AROUND_BEAM_DEG],
    )
        .prop_map(|(intensity, range_mm, beam_deg)| RobotLamp { intensity, range_mm, beam_deg });
    let zone = (point(), positive()).prop_map(|(center, radius_mm)| Zone { center, radius_mm });
    (
        name,
        arena,
        prop::collection::vec(wall, 0..4),
        prop::collection::vec(boxes, 0..4),
        prop::collection::vec(cyl, 0..4),
        prop::collection::vec(light, 0..3),
        prop::collection::vec(start, 0..6),
        prop::collection::vec(zone, 0..4),
        proptest::option::of(lamp),
        proptest::option::of(proptest::sample::select(yaks::experiment::Experiment::ALL.to_vec())),
        proptest::option::of(positive()),
    )
        .prop_map(
            |(name, arena, walls, boxes, cylinders, lights, starts, zones, robot_lamp, experiment, scatter_mm)| {
                let mut w = World {
                    name,
                    arena,
                    walls,
                    boxes,
                    cylinders,
                    lights,
                    robot_lamp,
                    starts,
                    zones,
                    experiment,
                    scatter_mm,
                    origin: Origin::Yaks,
                    ..World::empty(1.0, 1.0)
                };
                let bad = limits::check(&w);
                let keep = |item: fn(usize) -> limits::Item| {
                    let bad = &bad;
                    move |i: &usize| !bad.iter().any(|v| v.item == item(*i))
                };
                fn retain<T>(v: &mut Vec<T>, keep: impl Fn(&usize) -> bool) {
                    let mut i = 0;
                    v.retain(|_| {
                        i += 1;
                        keep(&(i - 1))
                    });
                }
                retain(&mut w.walls, keep(limits::Item::Wall));
                retain(&mut w.boxes, keep(limits::Item::Box));
                retain(&mut w.cylinders, keep(limits::Item::Cylinder));
                retain(&mut w.lights, keep(limits::Item::Light));
                retain(&mut w.starts, keep(limits::Item::Start));
                retain(&mut w.zones, keep(limits::Item::Zone));
                if bad.iter().any(|v| v.item == limits::Item::RobotLamp) {
                    w.robot_lamp = None;
                }
                // Keep only what a valid world may hold: free starts and zones inside the arena.
                let starts = std::mem::take(&mut w.starts);
                w.starts = starts
                    .into_iter()
                    .filter(|s| w.arena.contains(s.position) && geometry::clearance_mm(&w, s.position) >= 35.0)
                    .collect();
                w.zones.retain(|z| w.arena.contains(z.center));
                // `scatter` is for worlds without starts.
                if !w.starts.is_empty() {
                    w.scatter_mm = None;
                }
                // A world without starts needs room for the robot somewhere.
                if w.starts.is_empty() && limits::free_place(&w).is_none() {
                    w.walls.clear();
                    w.boxes.clear();
                    w.cylinders.clear();
                    w.arena.width_mm = w.arena.width_mm.max(100.0);
                    w.arena.height_mm = w.arena.height_mm.max(100.0);
                }
                w
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn write_then_parse_gives_the_same_world(w in world()) {
        let text = yaks_style::write(&w);
        match parse(&text) {
            Ok(back) => prop_assert_eq!(back, w, "text:\n{}", text),
            Err(d) => prop_assert!(false, "text:\n{}\nerrors:\n{}", text, d),
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_bytes("r.world", &bytes);
    }

    #[test]
    fn random_statement_soup_never_panics(lines in prop::collection::vec(
        prop_oneof![
            Just("arena".to_string()), Just("wall".to_string()), Just("box".to_string()), Just("name".to_string()),
            Just("start".to_string()), Just("zone".to_string()), Just("robot-lamp".to_string()), Just("range".to_string()), Just("beam".to_string()), Just("angle".to_string()), Just("\"".to_string()),
            Just("thickness".to_string()), Just("experiment".to_string()), Just("scatter".to_string()), Just("champion-score".to_string()), Just("champion-trials".to_string()), Just("centre-window".to_string()), Just("flock-gain".to_string()), Just("distance".to_string()),
            Just("flock".to_string()), Just("#".to_string()), Just("\t".to_string()), Just("\r\n".to_string()),
            "[-+0-9.eE]{1,6}", "[ -~é\\\\]{0,5}",
        ], 0..60)) {
        let text = lines.join(" ");
        if let Err(d) = parse(&text) {
            // Rendering must not panic either, and every error is located inside the text.
            let _ = d.to_string();
            for e in &d.items {
                prop_assert!(e.offset <= text.len());
            }
        }
    }
}

/// A few steps of the simulator and both pictures, for a world `world check` accepts.
fn simulate_and_draw(w: &World) -> Result<(), TestCaseError> {
    use yaks::controller::Braitenberg;
    use yaks::render::{PictureOptions, Trajectory, world_svg};
    use yaks::sim::episode::run_episode;
    use yaks::sim::sensor::GeometricIr;
    use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
    let ir = GeometricIr::default();
    let scene = Scene::new(w, Body::default().scene_reach_mm(&ir));
    let (cells, entries) = scene.grid_len();
    prop_assert!(cells <= 20_000_000 && entries <= 50_000_000, "grid of {cells} cells, {entries} entries");
    let mut records = Vec::new();
    let config = SimConfig { motor_noise: 0.05, ..SimConfig::default() };
    // A world without starts may have no room for the robot: an error, not a panic.
    if let Ok(mut robot) = SimRobot::new(w, &scene, &ir, config, StartChoice::Random, 3) {
        run_episode(&mut robot, &mut Braitenberg::default(), 10, false, |r| records.push(r.clone()));
        let p = robot.pose();
        prop_assert!(p.x_mm.is_finite() && p.y_mm.is_finite() && p.heading_rad.is_finite());
    }
    let path = Trajectory::from_records("t", &records);
    let svg = world_svg(w, std::slice::from_ref(&path), &PictureOptions::default());
    prop_assert!(svg.starts_with("<?xml"));
    #[cfg(feature = "png")]
    {
        let png = yaks::render::svg_to_png(&svg, 1.0).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(png.starts_with(b"\x89PNG"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// `world check` ok means every command runs the world: the simulator takes steps and
    /// both pictures draw, in bounded memory, for worlds at the limits too.
    #[test]
    fn accepted_worlds_simulate_and_draw(w in world()) {
        let text = yaks_style::write(&w);
        let back = parse(&text).map_err(|d| TestCaseError::fail(d.to_string()))?;
        simulate_and_draw(&back)?;
    }
}
