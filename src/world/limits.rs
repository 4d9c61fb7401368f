//! What a world may hold: the limits that make "`world check` says ok" mean "every command
//! runs it". Both loaders (the Yaks-style parser and the KSim importer) end with [`check`],
//! and each locates what it reports in its own file.
//!
//! The limits come from what the simulator can represent and from what a user can mean.
//! A Khepera is 55 or 70 mm across and senses 3 to 5 cm; its worlds are centimetres to a few
//! metres. The simulator keeps geometry in f32 and a grid over the arena of cells of about a
//! third of the sensing reach (10 to 30 mm), each listing the obstacles near it, so its memory
//! grows with the arena's area and with the area the obstacles cover. The limits keep the
//! biggest accepted world to some hundred megabytes and an f32 resolution of a few
//! micrometres, far beyond any real arena, and refuse what can only be a mistake (a length in
//! metres read as millimetres, a stray exponent).

use super::KHEPERA_II_DIAMETER_MM;
use super::geometry::{clearance_mm, wall_as_box};
use super::model::{ALL_AROUND_BEAM_DEG, BoxObstacle, DEFAULT_LAMP_RANGE_MM, Origin, Point, RobotLamp, World};
use crate::math;

/// Longest side of an arena, mm (20 m): ten times the largest real Khepera arena. It keeps
/// the simulator's grid to a few million cells and `analyze`'s 10 mm coverage grid within
/// its 4 million cells, and every coordinate (see [`margin_mm`]) below 40 m, where f32 still
/// resolves 4 µm.
pub const MAX_ARENA_SIDE_MM: f64 = 20_000.0;

/// Shortest side of an arena, mm: lengths are millimetres, so anything smaller is surely a
/// unit mistake (and an f32 arena must not round to zero).
pub const MIN_ARENA_SIDE_MM: f64 = 1.0;

/// Smallest size of anything (a thickness, width, height, radius, or a wall's length), mm:
/// ten micrometres, far below what the robot's sensors resolve; smaller sizes round badly
/// in f32 and are surely a mistake.
pub const MIN_SIZE_MM: f64 = 0.01;

/// Largest angle or heading, in magnitude, degrees: ten turns, for files that count turns;
/// beyond it an angle loses precision in f32 and is surely a typo.
pub const MAX_ANGLE_DEG: f64 = 3600.0;

/// Brightest light, relative to a standard lamp (1): the ambient sensors saturate long before.
pub const MAX_LIGHT_INTENSITY: f64 = 1000.0;

/// Most obstacles (walls, boxes and cylinders together): a KSim bitmap gives at most 125,000
/// boxes (a checkerboard), and 200,000 small obstacles take the simulator's grid about 60 MB.
pub const MAX_OBSTACLES: usize = 200_000;

/// Most lights: every ambient reading looks at every light.
pub const MAX_LIGHTS: usize = 1000;

/// Most starts: `analyze` runs trials from every start, and the check measures every
/// start's clearance to every obstacle.
pub const MAX_STARTS: usize = 1000;

/// Most zones: every step looks at every zone.
pub const MAX_ZONES: usize = 1000;

/// Most episodes per evaluation and per start and champion: a world's `champion-trials` and
/// `yaks-rs evolve`'s `--trials` and `--champion-trials` (evolve's limits take it from here).
pub const MAX_TRIALS: u32 = 10_000;

/// The longest window of the flock fitness's centre speed, steps (1000 s): a world's
/// `centre-window`. The fitness keeps the window's centres, 16 bytes a step.
pub const MAX_CENTRE_WINDOW_STEPS: u32 = 10_000;

/// Most objects in a KSim object list (drawn, counted): as many as obstacles.
pub const MAX_KSIM_OBJECTS: usize = MAX_OBSTACLES;

/// The margin around an obstacle's bounding box that the cover counts, mm: the simulator's
/// grid lists an obstacle in every cell within sensing reach (up to about 100 mm) of it.
pub const COVER_MARGIN_MM: f64 = 100.0;

/// Largest obstacle cover, mm² (10,000 m²): the sum over the obstacles of their bounding boxes
/// grown by [`COVER_MARGIN_MM`] on every side and cut to the arena grown the same way. The
/// simulator's grid holds about one entry per 400 to 800 mm² of cover (4 bytes each), so this
/// bounds it to about 100 MB: 100,000 boxes of 20 mm cover 4,840 m², and a 20 x 20 m arena
/// can be covered 25 times over.
pub const MAX_COVER_MM2: f64 = 1e10;

/// How far outside the arena anything may reach, mm: one arena size (its longer side). The
/// outer walls hide whatever lies beyond them, so farther out nothing can matter, and a
/// picture of the world stays a bounded size.
pub fn margin_mm(world: &World) -> f64 {
    world.arena.width_mm.max(world.arena.height_mm)
}

/// What is wrong with a robot lamp beyond its numbers being positive: (its field, 0 the
/// intensity, 1 the range and 2 the beam; the message; why the limit is there).
fn lamp_problems(lamp: &RobotLamp) -> Vec<(usize, String, &'static str)> {
    let mut out = Vec::new();
    if lamp.intensity > MAX_LIGHT_INTENSITY {
        let message =
            format!("the lamp intensity must be at most {MAX_LIGHT_INTENSITY}, not {}", short(lamp.intensity));
        out.push((0, message, INTENSITY_HELP));
    }
    if lamp.range_mm > MAX_ARENA_SIDE_MM {
        let message = format!("the lamp range must be at most {MAX_ARENA_SIDE_MM} mm, not {}", short(lamp.range_mm));
        out.push((1, message, "no arena is longer; lengths are in millimetres"));
    }
    if lamp.beam_deg > ALL_AROUND_BEAM_DEG {
        let message =
            format!("the lamp beam must be at most {ALL_AROUND_BEAM_DEG} degrees, not {}", short(lamp.beam_deg));
        out.push((2, message, "the beam is degrees either side of the robot's rear axis: 180 is all around"));
    }
    out
}

/// Why a light's intensity is bounded.
const INTENSITY_HELP: &str =
    "intensities are relative to a standard lamp (1); the ambient sensors saturate long before";

/// `lamp` if a world may hold it: intensity, range and beam positive and within the limits; the
/// one check of the world file's `robot-lamp`, the `--robot-lamp` flags and Python's.
///
/// # Errors
/// What is wrong, one line.
pub fn check_robot_lamp(lamp: RobotLamp) -> Result<RobotLamp, String> {
    if !(lamp.intensity.is_finite() && lamp.intensity > 0.0) {
        return Err(format!("the lamp intensity must be positive, not {}", lamp.intensity));
    }
    if !(lamp.range_mm.is_finite() && lamp.range_mm > 0.0) {
        return Err(format!("the lamp range must be positive, not {}", lamp.range_mm));
    }
    if !(lamp.beam_deg.is_finite() && lamp.beam_deg > 0.0) {
        return Err(format!("the lamp beam must be positive, not {}", lamp.beam_deg));
    }
    match lamp_problems(&lamp).into_iter().next() {
        Some((_, message, _)) => Err(message),
        None => Ok(lamp),
    }
}

/// The lamp every robot carries when `intensity` or `range_mm` is given (`--robot-lamp`,
/// `--robot-lamp-range`, Python's `robot_lamp=`, `robot_lamp_range=`), what is not given
/// taken from `world`'s own `robot-lamp` (else a range of [`DEFAULT_LAMP_RANGE_MM`]), and
/// its beam always from the world's (else all around); `None` when neither is given.
///
/// # Errors
/// A range without any intensity (none given, and the world has no lamp), or a lamp
/// [`check_robot_lamp`] refuses.
pub fn robot_lamp_with(
    world: &World,
    intensity: Option<f64>,
    range_mm: Option<f64>,
) -> Result<Option<RobotLamp>, String> {
    if intensity.is_none() && range_mm.is_none() {
        return Ok(None);
    }
    let own = world.robot_lamp;
    let intensity = intensity
        .or(own.map(|l| l.intensity))
        .ok_or("a lamp range needs a lamp: an intensity, or a world with `robot-lamp`")?;
    let range_mm = range_mm.or(own.map(|l| l.range_mm)).unwrap_or(DEFAULT_LAMP_RANGE_MM);
    let beam_deg = own.map_or(ALL_AROUND_BEAM_DEG, |l| l.beam_deg);
    check_robot_lamp(RobotLamp { intensity, range_mm, beam_deg }).map(Some)
}

/// What a limit is about, by the world's lists (indices are list positions, which are file
/// order within each kind).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// The arena.
    Arena,
    /// `walls[i]`.
    Wall(usize),
    /// `boxes[i]`.
    Box(usize),
    /// `cylinders[i]`.
    Cylinder(usize),
    /// `lights[i]`.
    Light(usize),
    /// The `robot-lamp`.
    RobotLamp,
    /// `starts[i]`.
    Start(usize),
    /// `zones[i]`.
    Zone(usize),
    /// Entry `i` of a KSim object list.
    KsimObject(usize),
    /// Too many obstacles: the loader points at the first one past [`MAX_OBSTACLES`] in
    /// file order (the lists do not keep the order across kinds).
    TooManyObstacles,
}

/// One limit a world breaks.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// What breaks it.
    pub item: Item,
    /// Which field of the statement, in the order of the Yaks-style format (positional
    /// fields, then optional ones); `None`: the whole statement.
    pub field: Option<usize>,
    /// What is wrong, one line.
    pub message: String,
    /// Why the limit is there, or what to do.
    pub help: String,
}

/// Every limit `world` breaks; empty when it is within all of them. Sizes must already be
/// positive and numbers finite (the loaders check that first); anything else is checked here.
pub fn check(world: &World) -> Vec<Violation> {
    let mut out = Vec::new();
    let a = world.arena;
    let mut arena_ok = true;
    for (field, side, name) in [(0, a.width_mm, "width"), (1, a.height_mm, "height")] {
        if !(MIN_ARENA_SIDE_MM..=MAX_ARENA_SIDE_MM).contains(&side) {
            arena_ok = false;
            out.push(Violation {
                item: Item::Arena,
                field: Some(field),
                message: format!(
                    "the arena {name} must be {MIN_ARENA_SIDE_MM} to {MAX_ARENA_SIDE_MM} mm, not {}",
                    short(side)
                ),
                help: "lengths are in millimetres; a Khepera arena is centimetres to a few metres, and the \
                       simulator's grid over the arena grows with its area"
                    .into(),
            });
        }
    }
    if !arena_ok {
        return out; // Every other limit is relative to the arena.
    }
    let m = margin_mm(world);
    let bounds = Bounds { x0: -m, y0: -m, x1: a.width_mm + m, y1: a.height_mm + m };
    let mut v = |item, field, message: String, help: String| out.push(Violation { item, field, message, help });

    for (i, w) in world.walls.iter().enumerate() {
        let item = Item::Wall(i);
        size(&mut v, item, 4, "wall thickness", w.thickness_mm);
        let length = math::hypot(w.b.x_mm - w.a.x_mm, w.b.y_mm - w.a.y_mm);
        if length < MIN_SIZE_MM {
            v(item, None, format!("this wall is only {} mm long", short(length)), min_size_help());
        }
        extent(&mut v, item, "wall", &bounds, rect_bounds(&wall_as_box(w.a, w.b, w.thickness_mm)));
    }
    for (i, b) in world.boxes.iter().enumerate() {
        let item = Item::Box(i);
        size(&mut v, item, 2, "box width", b.width_mm);
        size(&mut v, item, 3, "box height", b.height_mm);
        angle(&mut v, item, 4, "box angle", b.angle_deg);
        extent(&mut v, item, "box", &bounds, rect_bounds(b));
    }
    for (i, c) in world.cylinders.iter().enumerate() {
        let item = Item::Cylinder(i);
        size(&mut v, item, 2, "cylinder radius", c.radius_mm);
        extent(&mut v, item, "cylinder", &bounds, disc_bounds(c.center, c.radius_mm));
    }
    for (i, l) in world.lights.iter().enumerate() {
        let item = Item::Light(i);
        if l.intensity > MAX_LIGHT_INTENSITY {
            v(
                item,
                Some(2),
                format!("the light intensity must be at most {MAX_LIGHT_INTENSITY}, not {}", short(l.intensity)),
                INTENSITY_HELP.into(),
            );
        }
        extent(&mut v, item, "light", &bounds, disc_bounds(l.position, 0.0));
    }
    if let Some(lamp) = &world.robot_lamp {
        for (field, message, help) in lamp_problems(lamp) {
            v(Item::RobotLamp, Some(field), message, help.into());
        }
    }
    for (i, s) in world.starts.iter().enumerate() {
        let item = Item::Start(i);
        angle(&mut v, item, 2, "start heading", s.heading_deg);
        extent(&mut v, item, "start", &bounds, disc_bounds(s.position, 0.0));
    }
    for (i, z) in world.zones.iter().enumerate() {
        let item = Item::Zone(i);
        size(&mut v, item, 2, "zone radius", z.radius_mm);
        extent(&mut v, item, "zone", &bounds, disc_bounds(z.center, z.radius_mm));
    }
    if let Origin::Ksim { objects } = &world.origin {
        for (i, o) in objects.iter().enumerate() {
            let item = Item::KsimObject(i);
            angle(&mut v, item, 3, "object angle", o.angle_deg);
            extent(&mut v, item, "object", &bounds, disc_bounds(o.center, 0.0));
        }
        if objects.len() > MAX_KSIM_OBJECTS {
            v(
                Item::KsimObject(MAX_KSIM_OBJECTS),
                None,
                format!("the object list has {} objects, more than {MAX_KSIM_OBJECTS}", objects.len()),
                "KSim's own worlds have a few dozen".into(),
            );
        }
    }

    let obstacles = world.obstacle_count();
    if obstacles > MAX_OBSTACLES {
        v(
            Item::TooManyObstacles,
            None,
            format!("the world has {obstacles} obstacles, more than {MAX_OBSTACLES}"),
            "the simulator lists every obstacle in the grid cells near it; merge small obstacles into bigger ones"
                .into(),
        );
    }
    let counted = [
        (
            world.lights.len(),
            MAX_LIGHTS,
            "lights",
            Item::Light(MAX_LIGHTS),
            "every ambient reading looks at every light",
        ),
        (world.starts.len(), MAX_STARTS, "starts", Item::Start(MAX_STARTS), "`analyze` runs trials from every start"),
        (world.zones.len(), MAX_ZONES, "zones", Item::Zone(MAX_ZONES), "every step looks at every zone"),
    ];
    for (n, max, what, item, why) in counted {
        if n > max {
            v(item, None, format!("the world has {n} {what}, more than {max}"), why.into());
        }
    }
    if obstacles <= MAX_OBSTACLES {
        cover(world, &mut v);
    }
    out
}

/// Points per side of the grid a world without starts is searched on for room.
pub const FREE_GRID: usize = 64;

/// A point of a `FREE_GRID` x `FREE_GRID` grid over the arena where a Khepera II fits with
/// a millimetre to spare (the simulator's own test is in f32), if there is one.
pub fn free_place(world: &World) -> Option<Point> {
    let a = world.arena;
    let need = KHEPERA_II_DIAMETER_MM / 2.0 + 1.0;
    let at = |i: usize, side: f64| (i as f64 + 0.5) * side / FREE_GRID as f64;
    (0..FREE_GRID * FREE_GRID)
        .map(|k| Point::new(at(k % FREE_GRID, a.width_mm), at(k / FREE_GRID, a.height_mm)))
        .find(|&p| clearance_mm(world, p) >= need)
}

/// An axis-aligned rectangle, mm.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

fn rect_bounds(b: &BoxObstacle) -> Bounds {
    let (s, c) = math::sin_cos(b.angle_deg.to_radians());
    let (hw, hh) = (b.width_mm / 2.0, b.height_mm / 2.0);
    let (ex, ey) = ((c * hw).abs() + (s * hh).abs(), (s * hw).abs() + (c * hh).abs());
    Bounds { x0: b.center.x_mm - ex, y0: b.center.y_mm - ey, x1: b.center.x_mm + ex, y1: b.center.y_mm + ey }
}

fn disc_bounds(c: Point, r: f64) -> Bounds {
    Bounds { x0: c.x_mm - r, y0: c.y_mm - r, x1: c.x_mm + r, y1: c.y_mm + r }
}

/// A number for a message: short, whatever its size.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e7).contains(&v.abs()) {
        format!("{v:.3e}")
    } else {
        format!("{}", (v * 1e3).round() / 1e3)
    }
}

fn min_size_help() -> String {
    format!("sizes must be at least {MIN_SIZE_MM} mm (10 µm), far below what the robot senses")
}

fn size(v: &mut impl FnMut(Item, Option<usize>, String, String), item: Item, field: usize, what: &str, mm: f64) {
    if mm < MIN_SIZE_MM {
        v(item, Some(field), format!("the {what} is only {} mm", short(mm)), min_size_help());
    }
}

fn angle(v: &mut impl FnMut(Item, Option<usize>, String, String), item: Item, field: usize, what: &str, deg: f64) {
    if deg.abs() > MAX_ANGLE_DEG {
        v(
            item,
            Some(field),
            format!("the {what} must be within ±{MAX_ANGLE_DEG} degrees, not {}", short(deg)),
            "angles are in degrees; ten turns either way are allowed".into(),
        );
    }
}

fn extent(v: &mut impl FnMut(Item, Option<usize>, String, String), item: Item, what: &str, world: &Bounds, b: Bounds) {
    if b.x0 >= world.x0 && b.y0 >= world.y0 && b.x1 <= world.x1 && b.y1 <= world.y1 {
        return;
    }
    let far = if b.x0 < world.x0 {
        format!("x = {} mm", short(b.x0))
    } else if b.x1 > world.x1 {
        format!("x = {} mm", short(b.x1))
    } else if b.y0 < world.y0 {
        format!("y = {} mm", short(b.y0))
    } else {
        format!("y = {} mm", short(b.y1))
    };
    let margin = -world.x0;
    v(
        item,
        None,
        format!("this {what} reaches {far}, more than one arena size ({} mm) outside the arena", short(margin)),
        format!(
            "everything must lie within {} .. {} x {} .. {} mm: the outer walls hide whatever lies beyond \
             (lengths are in millimetres)",
            short(world.x0),
            short(world.x1),
            short(world.y0),
            short(world.y1)
        ),
    );
}

/// The obstacle cover (see [`MAX_COVER_MM2`]); reported at the obstacle that covers most.
fn cover(world: &World, v: &mut impl FnMut(Item, Option<usize>, String, String)) {
    let g = COVER_MARGIN_MM;
    let a = world.arena;
    let area = |b: Bounds| {
        let w = (b.x1 + g).min(a.width_mm + g) - (b.x0 - g).max(-g);
        let h = (b.y1 + g).min(a.height_mm + g) - (b.y0 - g).max(-g);
        w.max(0.0) * h.max(0.0)
    };
    let walls = world
        .walls
        .iter()
        .enumerate()
        .map(|(i, w)| (Item::Wall(i), rect_bounds(&wall_as_box(w.a, w.b, w.thickness_mm))));
    let boxes = world.boxes.iter().enumerate().map(|(i, b)| (Item::Box(i), rect_bounds(b)));
    let cylinders =
        world.cylinders.iter().enumerate().map(|(i, c)| (Item::Cylinder(i), disc_bounds(c.center, c.radius_mm)));
    let mut total = 0.0;
    let mut biggest = (Item::Arena, 0.0);
    for (item, b) in walls.chain(boxes).chain(cylinders) {
        let c = area(b);
        total += c;
        if c > biggest.1 {
            biggest = (item, c);
        }
    }
    if total > MAX_COVER_MM2 {
        let m2 = |mm2: f64| format!("{:.0} m²", mm2 / 1e6);
        v(
            biggest.0,
            None,
            format!(
                "the obstacles cover {} in all, more than {} (this one covers {})",
                m2(total),
                m2(MAX_COVER_MM2),
                m2(biggest.1)
            ),
            format!(
                "an obstacle's cover is its bounding box grown by {g} mm and cut to the arena grown as much; the \
                 simulator lists each obstacle in every grid cell it covers, so the total bounds its memory"
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Cylinder, Wall, Zone};

    #[test]
    fn a_plain_world_is_within_the_limits() {
        let mut w = World::empty(1000.0, 600.0);
        w.walls.push(Wall { a: Point::new(-900.0, 10.0), b: Point::new(500.0, 10.0), thickness_mm: 10.0 });
        w.zones.push(Zone { center: Point::new(500.0, 300.0), radius_mm: 900.0 });
        assert_eq!(check(&w), vec![]);
    }

    #[test]
    fn arena_coordinates_and_sizes_are_bounded() {
        let items = |w: &World| check(w).into_iter().map(|v| (v.item, v.field)).collect::<Vec<_>>();
        assert_eq!(items(&World::empty(99_999_999_999.0, 600.0)), [(Item::Arena, Some(0))]);
        assert_eq!(items(&World::empty(600.0, 0.5)), [(Item::Arena, Some(1))]);
        let mut w = World::empty(1000.0, 1000.0);
        w.walls.push(Wall { a: Point::new(600.0, 600.0), b: Point::new(1e39, 600.0), thickness_mm: 10.0 });
        w.cylinders.push(Cylinder { center: Point::new(10.0, 10.0), radius_mm: 0.001 });
        w.zones.push(Zone { center: Point::new(10.0, 10.0), radius_mm: 1.8e19 });
        let v = check(&w);
        assert_eq!(items(&w), [(Item::Wall(0), None), (Item::Cylinder(0), Some(2)), (Item::Zone(0), None)]);
        assert!(v[0].message.contains("x = 1.000e39 mm"), "{}", v[0].message);
    }

    #[test]
    fn the_cover_is_bounded() {
        let mut w = World::empty(20_000.0, 20_000.0);
        for i in 0..30 {
            w.boxes.push(BoxObstacle {
                center: Point::new(10_000.0, 10_000.0),
                width_mm: 20_000.0 - f64::from(i),
                height_mm: 20_000.0,
                angle_deg: 0.0,
            });
        }
        let cover = |w: &World| check(w).into_iter().filter(|v| v.message.contains("cover")).collect::<Vec<_>>();
        let v = cover(&w);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].item, Item::Box(0));
        w.boxes.truncate(20);
        assert_eq!(cover(&w), vec![]);
        // Covered wall to wall, it has no room for a robot either.
        assert_eq!(free_place(&w), None);
        w.boxes.clear();
        assert_eq!(free_place(&w), Some(Point::new(156.25, 156.25)));
        assert_eq!(check(&w), vec![]);
    }

    #[test]
    fn a_lamp_from_flags_keeps_the_worlds_beam() {
        let mut w = World::empty(1000.0, 1000.0);
        let all_around = robot_lamp_with(&w, Some(2.0), None);
        assert_eq!(all_around, Ok(Some(RobotLamp::new(2.0))));
        w.robot_lamp = Some(RobotLamp { intensity: 1.0, range_mm: 800.0, beam_deg: 60.0 });
        let lamp = robot_lamp_with(&w, Some(0.0001), None);
        assert_eq!(lamp, Ok(Some(RobotLamp { intensity: 0.0001, range_mm: 800.0, beam_deg: 60.0 })));
        let wide = check_robot_lamp(RobotLamp { beam_deg: 181.0, ..RobotLamp::new(1.0) });
        assert_eq!(wide, Err("the lamp beam must be at most 180 degrees, not 181".into()));
        let none = check_robot_lamp(RobotLamp { beam_deg: 0.0, ..RobotLamp::new(1.0) });
        assert_eq!(none, Err("the lamp beam must be positive, not 0".into()));
    }
}
