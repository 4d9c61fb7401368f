//! The world model: what a world file describes, in one coordinate convention.
//!
//! Conventions, everywhere in yaks-rs:
//! - lengths in millimetres (`_mm`), angles in degrees (`_deg`) in the model and files;
//! - x to the right, y up, origin at the arena's bottom-left corner;
//! - headings and rotations counter-clockwise from +x.
//!
//! The arena's outer walls enclose `0..width_mm x 0..height_mm`; everything else is an
//! explicit obstacle. The model holds no derived geometry: the simulator builds its own
//! acceleration structures from it.

use crate::experiment::{ChampionScore, Experiment, FlockGain};

/// A point or position in world coordinates, millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// x, mm (to the right).
    pub x_mm: f64,
    /// y, mm (up).
    pub y_mm: f64,
}

impl Point {
    /// A point at (`x_mm`, `y_mm`).
    pub const fn new(x_mm: f64, y_mm: f64) -> Self {
        Self { x_mm, y_mm }
    }
}

/// The rectangular arena: outer walls around `0..width_mm x 0..height_mm`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arena {
    /// Inner width, mm.
    pub width_mm: f64,
    /// Inner height, mm.
    pub height_mm: f64,
}

impl Arena {
    /// Whether `p` lies inside the arena (borders included).
    pub fn contains(&self, p: Point) -> bool {
        (0.0..=self.width_mm).contains(&p.x_mm) && (0.0..=self.height_mm).contains(&p.y_mm)
    }
}

/// A straight wall from `a` to `b`: a rectangle `thickness_mm` wide centred on the segment,
/// with square ends at `a` and `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// One end of the centre line.
    pub a: Point,
    /// The other end of the centre line.
    pub b: Point,
    /// Full thickness, mm.
    pub thickness_mm: f64,
}

/// Default wall thickness, mm, when a `wall` statement gives none.
pub const DEFAULT_WALL_THICKNESS_MM: f64 = 10.0;

/// A solid rectangle rotated `angle_deg` (counter-clockwise) about its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// Centre of the rectangle.
    pub center: Point,
    /// Extent along the box's own x axis (before rotation), mm.
    pub width_mm: f64,
    /// Extent along the box's own y axis (before rotation), mm.
    pub height_mm: f64,
    /// Rotation about the centre, degrees counter-clockwise.
    pub angle_deg: f64,
}

/// A solid round post.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Centre of the post.
    pub center: Point,
    /// Radius, mm.
    pub radius_mm: f64,
}

/// A lamp seen by the ambient-light sensors (not an obstacle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Position of the bulb.
    pub position: Point,
    /// Relative intensity, 1 = a standard lamp.
    pub intensity: f64,
}

/// Default light intensity when a `light` statement gives none.
pub const DEFAULT_LIGHT_INTENSITY: f64 = 1.0;

/// How far a lamp lights an ambient sensor by default, mm: Khepera Simulator 2.0's reach
/// (a real Khepera's ambient sensor sees a lamp much farther; KSim's 250 mm approximates it).
pub const DEFAULT_LAMP_RANGE_MM: f64 = 250.0;

/// A robot lamp's beam by default, degrees either side of its rear axis: 180, all around.
pub const ALL_AROUND_BEAM_DEG: f64 = 180.0;

/// The lamp every robot of the world carries on top of its centre (the `robot-lamp`
/// statement): the other robots' ambient-light sensors see it as they see a [`Light`],
/// within `range_mm` instead of 250 mm, and walls and other robots' bodies hide it. With a
/// beam narrower than [`ALL_AROUND_BEAM_DEG`] it is a tail light, an LED on the turret
/// pointing backwards: seen only from within `beam_deg` of the carrier's rear axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotLamp {
    /// Relative intensity, 1 = a standard lamp.
    pub intensity: f64,
    /// How far it lights a sensor, mm ([`DEFAULT_LAMP_RANGE_MM`] unless given).
    pub range_mm: f64,
    /// Half the angle it shines into, degrees about the carrier's rear axis (the heading
    /// plus 180°), in (0, 180]; [`ALL_AROUND_BEAM_DEG`] unless given: a lamp seen from
    /// every side. A hard edge: a sensor within the beam sees the lamp at full intensity,
    /// one outside does not see it.
    pub beam_deg: f64,
}

impl RobotLamp {
    /// A lamp of `intensity` with the default reach, seen all around.
    pub fn new(intensity: f64) -> Self {
        Self { intensity, range_mm: DEFAULT_LAMP_RANGE_MM, beam_deg: ALL_AROUND_BEAM_DEG }
    }

    /// Whether it shines backwards only (a beam narrower than all around).
    pub fn is_tail_light(&self) -> bool {
        self.beam_deg < ALL_AROUND_BEAM_DEG
    }
}

/// What halts a robot of a team in an evaluation (the world's `halt` statement). The
/// paper halts a robot at its first hit; among several robots, a hit may be another robot's
/// body, which the robots cannot always avoid when they must keep together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Halt {
    /// Its first hit, a wall's or another robot's (the paper's; the default).
    #[default]
    All,
    /// Its first hit of the world (a wall, a box, a cylinder): a robot that touches only
    /// another robot is blocked by its body, as always, and goes on.
    Walls,
}

impl Halt {
    /// Every rule, in the order of the world format's list.
    pub const ALL: [Halt; 2] = [Halt::All, Halt::Walls];

    /// The name used in world files.
    pub fn name(self) -> &'static str {
        match self {
            Halt::All => "all",
            Halt::Walls => "walls",
        }
    }

    /// Whether a robot's hit halts it, `at_world` saying whether its body touches the world
    /// (asked only when that matters).
    pub fn halts(self, hit: bool, at_world: impl FnOnce() -> bool) -> bool {
        hit && (self == Halt::All || at_world())
    }
}

/// A start location: where an episode may put the robot's centre, and its heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Robot centre.
    pub position: Point,
    /// Heading, degrees counter-clockwise from +x.
    pub heading_deg: f64,
}

/// A circular zone: invisible to the robot, counted when the robot's centre enters it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zone {
    /// Centre of the zone.
    pub center: Point,
    /// Radius, mm.
    pub radius_mm: f64,
}

/// Kind of an object in a KSim 2.0 object list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum KsimObjectKind {
    /// Type 0: a 50 x 20 mm brick (an obstacle through the bitmap only).
    Brick,
    /// Type 1: a lamp that is on.
    Lamp,
    /// Type 2: a 16 mm cork (an obstacle through the bitmap only).
    Cork,
    /// Type 3: a lamp that is off.
    LampOff,
}

/// One entry of a KSim 2.0 object list, converted to yaks-rs coordinates (y up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KsimObject {
    /// Object type.
    pub kind: KsimObjectKind,
    /// Centre, converted to y-up world coordinates.
    pub center: Point,
    /// Rotation, degrees counter-clockwise in y-up coordinates (KSim's own angle negated).
    pub angle_deg: f64,
}

/// Where a world came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Origin {
    /// A Yaks-style text world (or one built in code).
    #[default]
    Yaks,
    /// A Khepera Simulator 2.0 `.world` file; its object list is kept for counts and drawing.
    Ksim {
        /// The object list as stored in the file, in file order.
        objects: Vec<KsimObject>,
    },
}

/// A whole world: arena, obstacles, lights, start locations and zones.
///
/// Obstacles are `walls`, `boxes` and `cylinders`; lights, starts and zones are not
/// obstacles. Each list keeps file order, which is what `--start K` indexes.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// Optional human-readable name.
    pub name: Option<String>,
    /// The arena and its outer walls.
    pub arena: Arena,
    /// Straight walls.
    pub walls: Vec<Wall>,
    /// Rotated rectangles.
    pub boxes: Vec<BoxObstacle>,
    /// Round posts.
    pub cylinders: Vec<Cylinder>,
    /// Lamps for the ambient-light sensors.
    pub lights: Vec<Light>,
    /// The lamp each robot carries, seen by the other robots (none: robots are dark).
    pub robot_lamp: Option<RobotLamp>,
    /// Start locations, in file order.
    pub starts: Vec<Start>,
    /// Zones, in file order.
    pub zones: Vec<Zone>,
    /// The experiment the world is for (its `experiment` statement), if it names one.
    pub experiment: Option<Experiment>,
    /// The smallest group radius of a team's random start, mm (its `scatter` statement): in
    /// a world without starts, a team is put on random free poses, drawn again until the
    /// robots' farthest centre from their centroid is at least this far.
    pub scatter_mm: Option<f64>,
    /// How evolution judges its champions in this world (its `champion-score` statement; the
    /// mean without one).
    pub champion_score: ChampionScore,
    /// Post-evaluation episodes per start and candidate in this world (its `champion-trials`
    /// statement), 1 to [`MAX_TRIALS`](super::limits::MAX_TRIALS); `None`: the
    /// experiment's default.
    pub champion_trials: Option<u32>,
    /// What halts a team's robot in an evaluation (its `halt` statement; any hit without one).
    pub halt: Halt,
    /// The window of the flock fitness's centre speed S_t, steps (its `centre-window`
    /// statement), 1 to [`MAX_CENTRE_WINDOW_STEPS`](super::limits::MAX_CENTRE_WINDOW_STEPS);
    /// `None`: [`CENTRE_WINDOW_STEPS`](crate::analysis::group::CENTRE_WINDOW_STEPS). A
    /// window longer than a lap pays a group that travels, not one that circles.
    pub centre_window_steps: Option<u32>,
    /// How the flock's fitness pays the group's travel (its `flock-gain` statement; the
    /// centre's speed without one).
    pub flock_gain: FlockGain,
    /// The format the world was read from.
    pub origin: Origin,
}

impl World {
    /// An empty world: an arena of the given size and nothing in it.
    pub fn empty(width_mm: f64, height_mm: f64) -> Self {
        Self {
            name: None,
            arena: Arena { width_mm, height_mm },
            walls: Vec::new(),
            boxes: Vec::new(),
            cylinders: Vec::new(),
            lights: Vec::new(),
            robot_lamp: None,
            starts: Vec::new(),
            zones: Vec::new(),
            experiment: None,
            scatter_mm: None,
            champion_score: ChampionScore::Mean,
            champion_trials: None,
            halt: Halt::All,
            centre_window_steps: None,
            flock_gain: FlockGain::Speed,
            origin: Origin::Yaks,
        }
    }

    /// The experiment this world is for when nothing else says: the one its `experiment`
    /// statement names, else the maze if it has zones (the maze's fitness counts visits to
    /// them), else avoid walls.
    pub fn intended_experiment(&self) -> Experiment {
        match self.experiment {
            Some(e) => e,
            None if self.zones.is_empty() => Experiment::AvoidWalls,
            None => Experiment::Maze,
        }
    }

    /// Number of obstacles (walls, boxes and cylinders; the outer walls not counted).
    pub fn obstacle_count(&self) -> usize {
        self.walls.len() + self.boxes.len() + self.cylinders.len()
    }
}
