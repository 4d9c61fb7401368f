//! Yaks-style world parser: statements into a [`World`], then whole-world checks.
//!
//! Every problem is collected and reported with its location; parsing goes on after an
//! error so that a file with three mistakes gets three messages.

use nom::{Parser, combinator::all_consuming, number::complete::recognize_float};

use super::lex::{Token, lex_line};
use crate::experiment::{ChampionScore, Experiment, FlockGain};
use crate::world::diagnostic::{Collected, clip_text};
use crate::world::geometry::clearance_mm;
use crate::world::limits::{self, Item, MAX_CENTRE_WINDOW_STEPS, MAX_TRIALS, Violation};
use crate::world::{
    ALL_AROUND_BEAM_DEG, Arena, BoxObstacle, Cylinder, DEFAULT_LAMP_RANGE_MM, DEFAULT_LIGHT_INTENSITY,
    DEFAULT_WALL_THICKNESS_MM, Diagnostic, Diagnostics, Halt, KHEPERA_II_DIAMETER_MM, Light, Point, RobotLamp, Start,
    Wall, World, Zone,
};

/// The statements of the format: keyword, positional fields, optional `key value` fields.
struct Spec {
    keyword: &'static str,
    positional: &'static [&'static str],
    optional: &'static [(&'static str, f64)],
}

const SPECS: &[Spec] = &[
    Spec { keyword: "name", positional: &["\"TEXT\""], optional: &[] },
    Spec { keyword: "arena", positional: &["W", "H"], optional: &[] },
    Spec {
        keyword: "wall",
        positional: &["X1", "Y1", "X2", "Y2"],
        optional: &[("thickness", DEFAULT_WALL_THICKNESS_MM)],
    },
    Spec { keyword: "box", positional: &["CX", "CY", "W", "H"], optional: &[("angle", 0.0)] },
    Spec { keyword: "cylinder", positional: &["CX", "CY", "R"], optional: &[] },
    Spec { keyword: "light", positional: &["X", "Y"], optional: &[("intensity", DEFAULT_LIGHT_INTENSITY)] },
    Spec {
        keyword: "robot-lamp",
        positional: &["INTENSITY"],
        optional: &[("range", DEFAULT_LAMP_RANGE_MM), ("beam", ALL_AROUND_BEAM_DEG)],
    },
    Spec { keyword: "start", positional: &["X", "Y", "HEADING"], optional: &[] },
    Spec { keyword: "zone", positional: &["X", "Y", "R"], optional: &[] },
    Spec { keyword: "experiment", positional: &["NAME"], optional: &[] },
    Spec { keyword: "scatter", positional: &["R"], optional: &[] },
    Spec { keyword: "champion-score", positional: &["NAME"], optional: &[] },
    Spec { keyword: "champion-trials", positional: &["N"], optional: &[] },
    Spec { keyword: "halt", positional: &["NAME"], optional: &[] },
    Spec { keyword: "centre-window", positional: &["STEPS"], optional: &[] },
    Spec { keyword: "flock-gain", positional: &["NAME"], optional: &[] },
];

/// The keywords, for messages.
pub const KEYWORDS: &[&str] = &[
    "name",
    "arena",
    "wall",
    "box",
    "cylinder",
    "light",
    "robot-lamp",
    "start",
    "zone",
    "experiment",
    "scatter",
    "champion-score",
    "champion-trials",
    "halt",
    "centre-window",
    "flock-gain",
];

impl Spec {
    fn usage(&self) -> String {
        let mut s = self.keyword.to_string();
        for p in self.positional {
            s.push(' ');
            s.push_str(p);
        }
        for (k, _) in self.optional {
            s.push_str(&format!(" [{k} {}]", k.chars().next().unwrap_or('V').to_ascii_uppercase()));
        }
        s
    }
}

/// A number field with where it was written, for later checks.
#[derive(Clone, Copy)]
struct Num {
    value: f64,
    offset: usize,
    len: usize,
}

impl Num {
    fn error(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(self.offset, self.len, message)
    }
}

/// Where an object's statement was written, so the whole-world checks can point at it.
struct Placed {
    /// Offset of the keyword.
    start: usize,
    /// Offset of the end of the line.
    end: usize,
    /// 1-based line.
    line: usize,
    /// The numeric fields, positional then optional (a defaulted one points at the keyword).
    values: Vec<Num>,
}

impl Placed {
    /// A diagnostic over field `field`, or over the whole statement.
    fn error(&self, field: Option<usize>, message: impl Into<String>) -> Diagnostic {
        match field.and_then(|f| self.values.get(f)) {
            Some(n) => n.error(message),
            None => Diagnostic::new(self.start, self.end - self.start, message),
        }
    }

    /// A diagnostic over the `X Y` fields.
    fn position_error(&self, message: impl Into<String>) -> Diagnostic {
        match self.values.get(..2) {
            Some([x, y]) => Diagnostic::new(x.offset, span(x, y), message),
            _ => self.error(None, message),
        }
    }
}

/// Where every object of the world was written, list by list.
#[derive(Default)]
struct Places {
    arena: Option<Placed>,
    walls: Vec<Placed>,
    boxes: Vec<Placed>,
    cylinders: Vec<Placed>,
    lights: Vec<Placed>,
    robot_lamp: Option<Placed>,
    starts: Vec<Placed>,
    zones: Vec<Placed>,
    /// The `scatter` statement, and its line.
    scatter: Option<(Placed, usize)>,
    /// Line of the `experiment` statement.
    experiment_at: Option<usize>,
    /// Line of the `champion-score` statement.
    champion_score_at: Option<usize>,
    /// Line of the `halt` statement.
    halt_at: Option<usize>,
    /// Line of the `champion-trials` statement.
    champion_trials_at: Option<usize>,
    /// Line of the `centre-window` statement.
    centre_window_at: Option<usize>,
    /// Line of the `flock-gain` statement.
    flock_gain_at: Option<usize>,
    /// Keyword offsets of the obstacle statements, in file order.
    obstacles: Vec<usize>,
}

/// Parse a Yaks-style world file. `file` names the source in messages.
///
/// A world that parses is then held to the [`limits`], each violation
/// located at the statement (or field) that breaks it.
pub fn parse(file: &str, text: &str) -> Result<World, Diagnostics> {
    let mut errors = Collected::default();
    let mut world = World::empty(0.0, 0.0);
    let mut arena_at: Option<usize> = None;
    let mut name_at: Option<usize> = None;
    let mut places = Places::default();

    let mut base = 0;
    for (line_index, raw_line) in text.split_inclusive('\n').enumerate() {
        let line = raw_line.trim_end_matches('\n').trim_end_matches('\r');
        let (tokens, lex_error) = lex_line(line, base);
        errors.extend(lex_error);
        if let Some((keyword, fields)) = tokens.split_first() {
            statement(
                keyword,
                fields,
                base + line.len(),
                line_index + 1,
                &mut world,
                &mut Ctx { errors: &mut errors, arena_at: &mut arena_at, name_at: &mut name_at, places: &mut places },
            );
        }
        base += raw_line.len();
    }

    if arena_at.is_none() {
        errors.push(
            Diagnostic::new(0, 0, "the world has no `arena` statement")
                .with_help("add a line `arena W H` with the arena's width and height in mm"),
        );
    } else if world.arena.width_mm > 0.0 && world.arena.height_mm > 0.0 {
        let violations = limits::check(&world);
        let arena_ok = !violations.iter().any(|v| v.item == Item::Arena && v.field.is_some());
        for v in violations {
            errors.push(locate(v, &places));
        }
        if arena_ok {
            check_placements(&world, &places, &mut errors);
        }
    }

    if errors.is_empty() { Ok(world) } else { Err(errors.into_diagnostics(file, text)) }
}

/// Where a limit's violation was written.
fn locate(v: Violation, places: &Places) -> Diagnostic {
    let place = match v.item {
        Item::Arena => places.arena.as_ref(),
        Item::Wall(i) => places.walls.get(i),
        Item::Box(i) => places.boxes.get(i),
        Item::Cylinder(i) => places.cylinders.get(i),
        Item::Light(i) => places.lights.get(i),
        Item::RobotLamp => places.robot_lamp.as_ref(),
        Item::Start(i) => places.starts.get(i),
        Item::Zone(i) => places.zones.get(i),
        Item::KsimObject(_) => None,
        Item::TooManyObstacles => {
            let at = places.obstacles.get(limits::MAX_OBSTACLES).copied().unwrap_or(0);
            return Diagnostic::new(at, 0, v.message).with_help(v.help);
        }
    };
    match place {
        Some(p) => p.error(v.field, v.message).with_help(v.help),
        None => Diagnostic::new(0, 0, v.message).with_help(v.help),
    }
}

struct Ctx<'e> {
    errors: &'e mut Collected,
    /// Line of the first `arena`, once seen.
    arena_at: &'e mut Option<usize>,
    /// Line of the first `name`, once seen.
    name_at: &'e mut Option<usize>,
    places: &'e mut Places,
}

fn statement(keyword: &Token, fields: &[Token], line_end: usize, line_no: usize, world: &mut World, ctx: &mut Ctx) {
    let Some(spec) = SPECS.iter().find(|s| s.keyword == keyword.raw) else {
        ctx.errors.push(unknown_keyword(keyword));
        return;
    };
    if spec.keyword == "name" {
        name_statement(keyword, fields, line_end, line_no, world, ctx);
        return;
    }
    // The statements of one name: `experiment` (the experiment the world is for),
    // `champion-score` (how evolution judges its champions), `halt` (what halts a team's robot
    // in an evaluation), `flock-gain` (how the flock's fitness pays travel).
    let places = &mut *ctx.places;
    let mut named = |names: &[&'static str], what: &str, at: &mut Option<usize>| {
        one_name(keyword, fields, line_end, line_no, what, names, at, ctx.errors)
    };
    match spec.keyword {
        "experiment" => {
            if let Some(k) = named(&Experiment::ALL.map(Experiment::name), "experiment", &mut places.experiment_at) {
                world.experiment = Some(Experiment::ALL[k]);
            }
        }
        "champion-score" => {
            let names = ChampionScore::ALL.map(ChampionScore::name);
            if let Some(k) = named(&names, "champion score", &mut places.champion_score_at) {
                world.champion_score = ChampionScore::ALL[k];
            }
        }
        "halt" => {
            if let Some(k) = named(&Halt::ALL.map(Halt::name), "halt rule", &mut places.halt_at) {
                world.halt = Halt::ALL[k];
            }
        }
        "flock-gain" => {
            if let Some(k) = named(&FlockGain::ALL.map(FlockGain::name), "flock gain", &mut places.flock_gain_at) {
                world.flock_gain = FlockGain::ALL[k];
            }
        }
        // The statements of numbers, below.
        _ => numeric_statement(spec, keyword, fields, line_end, line_no, world, ctx),
    }
}

/// A statement of numbers (`spec`, every statement but the name and the one-name ones):
/// its fields read and checked, then put into `world`.
fn numeric_statement(
    spec: &Spec,
    keyword: &Token,
    fields: &[Token],
    line_end: usize,
    line_no: usize,
    world: &mut World,
    ctx: &mut Ctx<'_>,
) {
    if spec.keyword == "arena" {
        // Counted even when its fields are bad, so a broken arena is not also "missing".
        if let Some(first) = *ctx.arena_at {
            ctx.errors.push(second_statement(keyword, first, Some("a world has exactly one arena")));
            return;
        }
        *ctx.arena_at = Some(line_no);
    }
    let Some(values) = numeric_fields(spec, keyword, fields, line_end, ctx.errors) else {
        return;
    };
    let v = |i: usize| values[i].value;
    let positive = |i: usize, what: &str, errors: &mut Collected| {
        let ok = values[i].value > 0.0;
        if !ok {
            errors.push(values[i].error(format!("{what} must be positive, not {}", values[i].value)));
        }
        ok
    };
    let values = values.clone();
    let placed = Placed { start: keyword.offset, end: line_end, line: line_no, values };
    let values = &placed.values;
    let places = &mut *ctx.places;
    match spec.keyword {
        "arena" => {
            let ok_w = positive(0, "the arena width", ctx.errors);
            let ok_h = positive(1, "the arena height", ctx.errors);
            if ok_w && ok_h {
                world.arena = Arena { width_mm: v(0), height_mm: v(1) };
                places.arena = Some(placed);
            }
        }
        "wall" => {
            let (a, b) = (Point::new(v(0), v(1)), Point::new(v(2), v(3)));
            let mut ok = positive(4, "the wall thickness", ctx.errors);
            if a == b {
                ctx.errors.push(
                    Diagnostic::new(values[0].offset, span(&values[0], &values[3]), "this wall has zero length")
                        .with_help("a wall goes from (X1, Y1) to a different (X2, Y2); use `cylinder` for a post"),
                );
                ok = false;
            }
            if ok {
                world.walls.push(Wall { a, b, thickness_mm: v(4) });
                places.walls.push(placed);
                places.obstacles.push(keyword.offset);
            }
        }
        "box" => {
            let ok_w = positive(2, "the box width", ctx.errors);
            let ok_h = positive(3, "the box height", ctx.errors);
            if ok_w && ok_h {
                world.boxes.push(BoxObstacle {
                    center: Point::new(v(0), v(1)),
                    width_mm: v(2),
                    height_mm: v(3),
                    angle_deg: v(4),
                });
                places.boxes.push(placed);
                places.obstacles.push(keyword.offset);
            }
        }
        "cylinder" => {
            if positive(2, "the cylinder radius", ctx.errors) {
                world.cylinders.push(Cylinder { center: Point::new(v(0), v(1)), radius_mm: v(2) });
                places.cylinders.push(placed);
                places.obstacles.push(keyword.offset);
            }
        }
        "light" => {
            if positive(2, "the light intensity", ctx.errors) {
                world.lights.push(Light { position: Point::new(v(0), v(1)), intensity: v(2) });
                places.lights.push(placed);
            }
        }
        "robot-lamp" => {
            if let Some(first) = &places.robot_lamp {
                ctx.errors.push(second_statement(keyword, first.line, Some("every robot carries the same lamp")));
            } else if positive(0, "the lamp intensity", ctx.errors)
                & positive(1, "the lamp range", ctx.errors)
                & positive(2, "the lamp beam", ctx.errors)
            {
                world.robot_lamp = Some(RobotLamp { intensity: v(0), range_mm: v(1), beam_deg: v(2) });
                places.robot_lamp = Some(placed);
            }
        }
        "start" => {
            world.starts.push(Start { position: Point::new(v(0), v(1)), heading_deg: v(2) });
            places.starts.push(placed);
        }
        "zone" => {
            if positive(2, "the zone radius", ctx.errors) {
                world.zones.push(Zone { center: Point::new(v(0), v(1)), radius_mm: v(2) });
                places.zones.push(placed);
            }
        }
        "scatter" => {
            if let Some((_, line)) = &places.scatter {
                ctx.errors.push(second_statement(keyword, *line, None));
            } else if positive(0, "the scatter radius", ctx.errors) {
                world.scatter_mm = Some(v(0));
                places.scatter = Some((placed, line_no));
            }
        }
        "champion-trials" => {
            let at = &mut places.champion_trials_at;
            if let Some(n) = one_whole(keyword, &values[0], line_no, "the champion trials", MAX_TRIALS, at, ctx.errors)
            {
                world.champion_trials = Some(n);
            }
        }
        "centre-window" => {
            let (at, max) = (&mut places.centre_window_at, MAX_CENTRE_WINDOW_STEPS);
            if let Some(n) = one_whole(keyword, &values[0], line_no, "the centre window", max, at, ctx.errors) {
                world.centre_window_steps = Some(n);
            }
        }
        _ => unreachable!("every keyword in SPECS is handled"),
    }
}

/// The error for a statement a world may hold once, met again (`keyword` the second's), the
/// first on `first_line`; `why` says why there is only one, where that is not plain.
fn second_statement(keyword: &Token, first_line: usize, why: Option<&str>) -> Diagnostic {
    let first = format!("the first is on line {first_line}");
    keyword.error(format!("a second `{}` statement", keyword.raw)).with_help(match why {
        Some(why) => format!("{why}; {first}"),
        None => first,
    })
}

/// The whole number `n` from 1 to `max` of a statement a world may hold once (`what`, in
/// messages: "the champion trials"; `at`: the line of the first, set here). `None`, the error
/// pushed, when it is not that.
fn one_whole(
    keyword: &Token,
    n: &Num,
    line_no: usize,
    what: &str,
    max: u32,
    at: &mut Option<usize>,
    errors: &mut Collected,
) -> Option<u32> {
    if let Some(line) = *at {
        errors.push(second_statement(keyword, line, None));
        return None;
    }
    if n.value.fract() != 0.0 || !(1.0..=f64::from(max)).contains(&n.value) {
        errors.push(n.error(format!("{what} must be a whole number from 1 to {max}, not {}", n.value)));
        return None;
    }
    *at = Some(line_no);
    Some(n.value as u32)
}

fn span(first: &Num, last: &Num) -> usize {
    last.offset + last.len - first.offset
}

fn name_statement(
    keyword: &Token,
    fields: &[Token],
    line_end: usize,
    line_no: usize,
    world: &mut World,
    ctx: &mut Ctx,
) {
    let Some(first) = fields.first() else {
        ctx.errors.push(
            Diagnostic::new(line_end, 0, "`name` needs a quoted text").with_help("write it as `name \"My world\"`"),
        );
        return;
    };
    let Some(text) = &first.string else {
        ctx.errors.push(
            first
                .error("the name must be in double quotes")
                .with_help(format!("write `name \"{}\"`", clip_text(first.raw))),
        );
        return;
    };
    if let Some(extra) = fields.get(1) {
        ctx.errors.push(
            extra
                .error(format!("unexpected `{}` after the name", clip_text(extra.raw)))
                .with_help("`name` takes one quoted text"),
        );
        return;
    }
    if let Some(line) = *ctx.name_at {
        ctx.errors.push(second_statement(keyword, line, None));
        return;
    }
    *ctx.name_at = Some(line_no);
    world.name = Some(text.clone());
}

/// Which of `names` a statement names (its index: `names` is a type's `ALL` by name), the
/// statement at most once (`what`, in messages: the `experiment` statement's "experiment";
/// `at`: the line of the first, set here). `None`, the error pushed, when the statement is
/// not that.
#[allow(clippy::too_many_arguments)]
fn one_name(
    keyword: &Token,
    fields: &[Token],
    line_end: usize,
    line_no: usize,
    what: &str,
    names: &[&'static str],
    at: &mut Option<usize>,
    errors: &mut Collected,
) -> Option<usize> {
    let list = names.join(", ");
    let Some(first) = fields.first() else {
        errors.push(
            Diagnostic::new(line_end, 0, format!("`{}` needs a name", keyword.raw))
                .with_help(format!("write it as `{} NAME`, NAME one of: {list}", keyword.raw)),
        );
        return None;
    };
    let Some(k) = names.iter().position(|&n| n == first.raw).filter(|_| first.string.is_none()) else {
        errors.push(
            first
                .error(format!("unknown {what} `{}`", clip_text(first.raw)))
                .with_help(format!("the {what}s are: {list}")),
        );
        return None;
    };
    if let Some(extra) = fields.get(1) {
        errors.push(
            extra
                .error(format!("unexpected `{}` after the {what}", clip_text(extra.raw)))
                .with_help(format!("`{}` takes one name", keyword.raw)),
        );
        return None;
    }
    if let Some(line) = *at {
        errors.push(second_statement(keyword, line, None));
        return None;
    }
    *at = Some(line_no);
    Some(k)
}

/// Parse the positional numbers and the optional `key value` pairs of a statement, in the
/// order positional..., then one value per optional key (default when absent).
fn numeric_fields(
    spec: &Spec,
    keyword: &Token,
    fields: &[Token],
    line_end: usize,
    errors: &mut Collected,
) -> Option<Vec<Num>> {
    let n = spec.positional.len();
    let before = errors.len();
    let mut values: Vec<Num> = Vec::with_capacity(n + spec.optional.len());
    for i in 0..n {
        match fields.get(i) {
            Some(t) if !is_key(spec, t) => values.extend(number(t, errors)),
            other => {
                let (at, len) = other.map_or((line_end, 0), |t| (t.offset, t.raw.len()));
                let missing = spec.positional[i..].join(" ");
                let what = if missing.contains(' ') { "fields" } else { "field" };
                errors.push(
                    Diagnostic::new(at, len, format!("`{}` is missing {what} {missing}", clip_text(keyword.raw)))
                        .with_help(format!("write it as `{}`", spec.usage())),
                );
                return None;
            }
        }
    }
    let mut optional: Vec<Option<Num>> = vec![None; spec.optional.len()];
    let mut rest = fields[n..].iter();
    while let Some(t) = rest.next() {
        let Some(k) = spec.optional.iter().position(|(k, _)| *k == t.raw) else {
            let help = if spec.optional.is_empty() {
                format!("`{}` takes exactly: {}", clip_text(keyword.raw), spec.usage())
            } else {
                format!("after the positional fields, `{}` accepts only: {}", clip_text(keyword.raw), spec.usage())
            };
            errors.push(
                t.error(format!("unexpected `{}` in `{}`", clip_text(t.raw), clip_text(keyword.raw))).with_help(help),
            );
            return None;
        };
        let Some(value) = rest.next() else {
            errors.push(
                t.error(format!("`{}` needs a value", clip_text(t.raw)))
                    .with_help(format!("write `{} VALUE`", clip_text(t.raw))),
            );
            return None;
        };
        if optional[k].is_some() {
            errors.push(t.error(format!("`{}` is given twice", clip_text(t.raw))));
            return None;
        }
        optional[k] = number(value, errors);
    }
    if errors.len() > before {
        return None;
    }
    for (slot, (_, default)) in optional.into_iter().zip(spec.optional) {
        values.push(slot.unwrap_or(Num { value: *default, offset: keyword.offset, len: keyword.raw.len() }));
    }
    Some(values)
}

fn is_key(spec: &Spec, t: &Token) -> bool {
    spec.optional.iter().any(|(k, _)| *k == t.raw)
}

/// A number: optional sign, digits with an optional decimal point, optional exponent.
fn number(t: &Token, errors: &mut Collected) -> Option<Num> {
    let bad = |errors: &mut Collected, message: String| {
        errors.push(t.error(message).with_help("numbers look like 120, -3.5 or 1e3 (mm or degrees)"));
        None
    };
    if t.string.is_some() {
        return bad(errors, format!("expected a number, found the string {}", clip_text(t.raw)));
    }
    if all_consuming(recognize_float::<&str, ()>).parse(t.raw).is_err() {
        return bad(errors, format!("`{}` is not a number", clip_text(t.raw)));
    }
    match t.raw.parse::<f64>() {
        Ok(v) if v.is_finite() => Some(Num { value: v, offset: t.offset, len: t.raw.len() }),
        Ok(_) => bad(errors, format!("`{}` is too large: numbers must be finite", clip_text(t.raw))),
        Err(_) => bad(errors, format!("`{}` is not a number", clip_text(t.raw))),
    }
}

fn unknown_keyword(t: &Token) -> Diagnostic {
    let lower = t.raw.to_lowercase();
    let message = format!("unknown statement `{}`", clip_text(t.raw));
    let list = KEYWORDS.join(", ");
    if KEYWORDS.contains(&lower.as_str()) {
        t.error(message).with_help(format!("keywords are lower case: write `{lower}`"))
    } else if let Some(near) = KEYWORDS.iter().find(|k| edit_distance(k, &lower) <= 2) {
        t.error(message).with_help(format!("did you mean `{near}`? The statements are: {list}"))
    } else {
        t.error(message).with_help(format!("the statements are: {list}"))
    }
}

/// Levenshtein distance, for "did you mean" hints on short keywords.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Starts and zones must lie in the arena; a robot at a start must not touch anything. A
/// world without starts and without room for the robot is not refused here, in either format:
/// it can be drawn and converted, `world check` warns, and the simulating commands refuse it.
fn check_placements(world: &World, places: &Places, errors: &mut Collected) {
    let arena = world.arena;
    let size = format!("0..{} x 0..{}", arena.width_mm, arena.height_mm);
    let radius = KHEPERA_II_DIAMETER_MM / 2.0;
    for (s, at) in world.starts.iter().zip(&places.starts) {
        if !arena.contains(s.position) {
            errors.push(at.position_error(format!("this start is outside the arena ({size} mm)")));
            continue;
        }
        let clearance = clearance_mm(world, s.position);
        if clearance < radius {
            errors.push(
                at.position_error(format!(
                    "a {KHEPERA_II_DIAMETER_MM} mm Khepera II at this start would overlap an obstacle or the outer wall"
                ))
                .with_help(if clearance <= 0.0 {
                    "the start's centre is inside an obstacle or on the outer wall".to_string()
                } else {
                    format!("the nearest surface is {clearance:.1} mm from the centre; it must be at least {radius} mm")
                }),
            );
        }
    }
    for (z, at) in world.zones.iter().zip(&places.zones) {
        if !arena.contains(z.center) {
            errors.push(at.position_error(format!("this zone is outside the arena ({size} mm)")));
        }
    }
    if let (Some((at, _)), false) = (&places.scatter, world.starts.is_empty()) {
        errors.push(
            at.error(None, "`scatter` places a team in a world without starts, and this world has starts").with_help(
                "remove the `start` statements (robots then start on random free poses) or the `scatter` statement",
            ),
        );
    }
}
