//! Behaviour measures: what an evolved robot *does*, not how fit it is.
//!
//! Fitness mixes speed, straightness, sensor activity and zone visits into one number, and
//! the maze experiment's claim ("the evolved strategy follows the right-hand wall") is about
//! behaviour that no fitness value shows. [`analyze`] runs a network from each start for a
//! long episode that goes on after contacts (the simulator keeps the robot at the wall; it
//! may turn away) and measures, per episode:
//!
//! - survival: steps until the first contact, and how many separate contacts there were;
//! - activity: the share of steps with a wall in sensor range;
//! - speed: how hard the wheels turn, and how fast the centre actually moves forward;
//! - wall side: how often a wall is right beside the body on its right, and on its left,
//!   measured from the geometry ([`side`]) so the sensor model cannot bias it, and a
//!   classification ([`WallSide`]) of the side the robot follows;
//! - zone visits, distance travelled, and net displacement: how far from its start the
//!   robot ended and got at most. A robot that never gets a body diameter away from its
//!   start *stays in place* whatever its wheels do (a robot that vibrates back and forth
//!   travels a distance and shows wheel speed, yet goes nowhere), and follows no wall; nor
//!   does a robot that *shuttles*, whose forward progress is less than
//!   [`MIN_PROGRESS_SHARE`] of its path (one that drives to a wall and vibrates there, or
//!   vibrates with a drift: it gets away from its start, yet most of its odometer is back
//!   and forth);
//! - coverage: the share of the space the robot could reach that its path came near
//!   ([`coverage`]).
//!
//! [`team`] measures a team of clones the same way, robot by robot, and as a group
//! ([`group`]: its spread, clusters, alignment, the centre's speed, contacts between robots).
//!
//! Pure: no I/O. Every episode is a function of the options' seed, the start and the trial,
//! so a report is reproducible, and each episode's seed is reported so that one can be
//! replayed alone.

pub mod coverage;
pub mod group;
pub mod odometry;
pub mod side;
pub mod team;

use rand::{RngExt, SeedableRng};

use crate::controller::{Controller, NetController, Network, NetworkError};
use crate::math;
use crate::robot::{Robot, STEP_S, UNIT_MM_PER_S};
use crate::seed::{Stream, stream_seed};
use crate::sim::collision::is_free;
use crate::sim::episode::{StepRecord, run_episode};
use crate::sim::kinematics::wrap_angle;
use crate::sim::sensor::SensorModel;
use crate::sim::{Body, Pose, Scene, SimConfig, SimRng, SimRobot, StartChoice, StartError};
use crate::world::{Point, Start, World};
use coverage::{Coverage, FreeGrid, MAX_CELLS, Reachable};
use side::SideProbe;

/// A side is *followed* when the body is within the contact distance of a wall on that side
/// for at least this share of the steps: most of the time, so a robot that only brushes
/// walls now and then follows none.
pub const FOLLOW_SHARE: f64 = 0.5;

/// A wall is followed only by a robot whose forward progress (the path's steps projected on
/// the heading, signed, summed, in magnitude) is at least this share of its path's length:
/// a robot driving along a wall, straight or turning, makes all of its path forward
/// progress; one shuttling back and forth makes almost none, however far it drifts.
pub const MIN_PROGRESS_SHARE: f64 = 0.5;

/// ... and on the other side for at most this share: a robot in a corridor barely wider
/// than itself touches both sides and follows neither in particular.
pub const OTHER_SIDE_MAX_SHARE: f64 = 0.2;

/// Default coverage radius, mm: one Khepera II body diameter. A path then covers a band two
/// bodies wide centred on it: the strip the body swept plus half a body on each side, a
/// little less than the side sensors see (about 5 cm beyond the body). A place that close
/// to the path is one the robot has explored, not just passed by at a distance.
pub const DEFAULT_COVERAGE_MM: f64 = 70.0;

/// Most episodes per start (`trials`): far more than any statistics needs (each episode is
/// thousands of steps), and few enough that the report's rows fit in memory.
pub const MAX_TRIALS: u32 = 10_000;

/// Most tries at a random free start pose in a world without starts.
const START_TRIES: u32 = 100_000;

/// What to run and how to measure it. The defaults are those of `yaks-rs analyze`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// Steps per episode (100 ms each).
    pub steps: u64,
    /// Episodes per start, each with its own seed: 1 to [`MAX_TRIALS`].
    pub trials: u32,
    /// Master seed: every episode's seed is a hash of (this, start, trial).
    pub seed: u64,
    /// Which starts (0-based, world order); `None`: all. Repeated indices count once.
    pub starts: Option<Vec<usize>>,
    /// For a world without starts: how many random free start poses to draw (by `seed`).
    pub random_starts: usize,
    /// Move a zone to a random free place when it is visited (the maze experiment, as in
    /// evaluation). Overrides the `SimConfig`'s own flag.
    pub relocate_zones: bool,
    /// A step is *active* when its strongest raw proximity reading (0..=1023) exceeds this.
    pub active_threshold_raw: u16,
    /// A side is in contact when an obstacle is within this distance of the body's edge
    /// there, mm ([`DEFAULT_CONTACT_MM`]).
    pub contact_mm: f64,
    /// A cell is covered when its centre came within this distance of the robot's centre, mm.
    pub coverage_mm: f64,
    /// Side of the coverage grid's square cells, mm.
    pub grid_mm: f64,
}

/// The default contact distance, mm: a Khepera II's side sensor reads about 110 raw (of
/// 1023) at 40 mm, clearly sensed, and a robot centred in a 160 mm corridor (45 mm each
/// side) touches neither wall by this measure. The paper's maze robot "does not lose contact
/// with the wall on its right side" at this sort of distance, not touching it.
pub const DEFAULT_CONTACT_MM: f64 = 40.0;

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            steps: 3000,
            trials: 1,
            seed: 1,
            starts: None,
            random_starts: 6,
            relocate_zones: false,
            active_threshold_raw: 50,
            contact_mm: DEFAULT_CONTACT_MM,
            coverage_mm: DEFAULT_COVERAGE_MM,
            grid_mm: 10.0,
        }
    }
}

/// Why an analysis cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// An option is out of its range.
    #[error("{0}")]
    Option(String),
    /// A start index beyond the world's starts.
    #[error("start {index} does not exist ({})", crate::sim::starts_numbered(*.count))]
    NoSuchStart {
        /// The index asked for.
        index: usize,
        /// How many starts there are.
        count: usize,
    },
    /// The network does not fit the robot (8 inputs, 2 outputs).
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// A start is not usable (blocked for this body), or no free place was found.
    #[error(transparent)]
    Start(#[from] StartError),
    /// No place in the arena is free for the body, so nothing is reachable.
    #[error("no place in the arena is free for the robot's body")]
    NoFreeSpace,
}

/// Which wall the robot keeps beside it: see [`WallSide::classify`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallSide {
    /// Neither side is followed.
    None,
    /// A wall on the right most of the time, rarely one on the left.
    Right,
    /// A wall on the left most of the time, rarely one on the right.
    Left,
    /// Walls on both sides most of the time (a tight corridor).
    Both,
}

impl WallSide {
    /// The classification of contact shares (in [0, 1]): `Right` when the right share is at
    /// least [`FOLLOW_SHARE`] and the left one at most [`OTHER_SIDE_MAX_SHARE`], `Left`
    /// likewise, `Both` when both reach [`FOLLOW_SHARE`], else `None`.
    pub fn classify(right_share: f64, left_share: f64) -> Self {
        match (right_share >= FOLLOW_SHARE, left_share >= FOLLOW_SHARE) {
            (true, true) => WallSide::Both,
            (true, false) if left_share <= OTHER_SIDE_MAX_SHARE => WallSide::Right,
            (false, true) if right_share <= OTHER_SIDE_MAX_SHARE => WallSide::Left,
            _ => WallSide::None,
        }
    }

    /// The name reports use: `none`, `right`, `left`, `both`.
    pub fn name(self) -> &'static str {
        match self {
            WallSide::None => "none",
            WallSide::Right => "right",
            WallSide::Left => "left",
            WallSide::Both => "both",
        }
    }
}

/// What one episode's robot did. Shares are fractions of the steps run, in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeMeasures {
    /// The start's index: the world's start, or the random one drawn for a world without
    /// starts.
    pub start: usize,
    /// The trial, 0-based.
    pub trial: u32,
    /// The episode's seed (of the simulator's noise and zone moves).
    pub seed: u64,
    /// Steps run.
    pub steps: u64,
    /// The step that first ended in contact, or `steps` if none did: the steps an
    /// evaluation (which stops at the first hit) would have run.
    pub steps_lived: u64,
    /// Contact events: steps that ended in contact after one that did not.
    pub hits: u64,
    /// Steps that ended in contact (a robot pressing against a wall counts every step).
    pub contact_steps: u64,
    /// Share of steps whose strongest raw proximity reading exceeded the active threshold.
    pub active_share: f64,
    /// The strongest raw proximity reading of any sensor in any step (0..=1023).
    pub max_reading_raw: u16,
    /// Mean over steps of (|left| + |right|) / (2 · full speed), wheel speeds in pulse units:
    /// 1 is both wheels at full speed, either way.
    pub mean_wheel_speed: f64,
    /// Share of steps with both wheels at full speed forward: the robot "moving at full
    /// speed" of the paper's §4.1, which a robot that turns on the spot at full wheel speed
    /// is not.
    pub full_speed_share: f64,
    /// Mean over steps of the centre's displacement along the heading (the heading halfway
    /// through the step, which is the chord's direction on an arc) divided by the distance
    /// full speed covers in a step: 1 is full speed straight ahead, negative is backwards,
    /// 0 is turning on the spot or pressing against a wall.
    pub forward_speed: f64,
    /// Mean over steps of the length of the centre's displacement divided by the distance
    /// full speed covers in a step: how fast the robot moves, whichever way (1 is full
    /// speed; a robot that vibrates back and forth has it and no forward speed).
    pub path_speed: f64,
    /// Mean turning rate, degrees per second, positive counter-clockwise (to the left).
    pub turn_deg_s: f64,
    /// Mean of the turning rate's magnitude, degrees per second.
    pub abs_turn_deg_s: f64,
    /// Share of steps with an obstacle within the contact distance of the body's right side.
    pub right_contact_share: f64,
    /// Share of steps with an obstacle within the contact distance of the body's left side.
    pub left_contact_share: f64,
    /// The side followed, from the two shares ([`WallSide::classify`]); [`WallSide::None`]
    /// for a robot that stays in place or shuttles (forward progress below
    /// [`MIN_PROGRESS_SHARE`] of its path), which follows nothing whatever walls it stays by.
    pub wall_side: WallSide,
    /// Zone visits, all zones together.
    pub zone_visits: u32,
    /// Covered reachable cells / reachable cells from the start, in [0, 1].
    pub coverage: f64,
    /// Reachable cells covered.
    pub covered_cells: usize,
    /// Distance travelled by the centre, mm.
    pub distance_mm: f64,
    /// Net displacement: the straight-line distance from the start to where the episode
    /// ended, mm.
    pub net_displacement_mm: f64,
    /// The farthest the centre got from the start during the episode, mm.
    pub farthest_from_start_mm: f64,
    /// The robot never got a body diameter away from its start
    /// (`farthest_from_start_mm` below it): it stays in place, however much its wheels turn.
    pub stays_in_place: bool,
}

/// Episodes summed up: sums for counts, means for shares and speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    /// Episodes.
    pub episodes: usize,
    /// Steps run, all episodes.
    pub steps: u64,
    /// Mean [`EpisodeMeasures::steps_lived`].
    pub mean_steps_lived: f64,
    /// Contact events, all episodes.
    pub hits: u64,
    /// Steps that ended in contact, all episodes.
    pub contact_steps: u64,
    /// Episodes without any contact.
    pub episodes_without_hit: usize,
    /// Mean active share.
    pub active_share: f64,
    /// Mean wheel speed (fraction of full).
    pub mean_wheel_speed: f64,
    /// Mean share of steps with both wheels at full speed forward.
    pub full_speed_share: f64,
    /// Mean forward speed (fraction of full).
    pub forward_speed: f64,
    /// Mean right contact share.
    pub right_contact_share: f64,
    /// Mean left contact share.
    pub left_contact_share: f64,
    /// The side more than half of the episodes follow ([`WallSide::None`] if none is): a
    /// majority, not the class of the mean shares, which would call half right followers
    /// and half left followers `Both`.
    pub wall_side: WallSide,
    /// Episodes whose wall side is [`WallSide::Right`].
    pub right_followers: usize,
    /// Episodes whose wall side is [`WallSide::Left`].
    pub left_followers: usize,
    /// Zone visits, all episodes.
    pub zone_visits: u64,
    /// Mean coverage, in [0, 1].
    pub mean_coverage: f64,
    /// Smallest coverage of an episode, in [0, 1].
    pub min_coverage: f64,
    /// Distance travelled, all episodes, mm.
    pub distance_mm: f64,
    /// Mean net displacement (start to end), mm.
    pub mean_net_displacement_mm: f64,
    /// Mean of the episodes' farthest distances from their starts, mm.
    pub mean_farthest_from_start_mm: f64,
    /// Episodes whose robot stays in place ([`EpisodeMeasures::stays_in_place`]).
    pub episodes_in_place: usize,
}

impl Aggregate {
    /// The aggregate of `episodes` (all zeros for none).
    pub fn of<'e>(episodes: impl IntoIterator<Item = &'e EpisodeMeasures>) -> Self {
        let list: Vec<&EpisodeMeasures> = episodes.into_iter().collect();
        let n = list.len();
        let mean = |f: fn(&EpisodeMeasures) -> f64| mean_of(&list, f);
        let (right_contact_share, left_contact_share) =
            (mean(|e| e.right_contact_share), mean(|e| e.left_contact_share));
        Self {
            episodes: n,
            steps: list.iter().map(|e| e.steps).sum(),
            mean_steps_lived: mean(|e| e.steps_lived as f64),
            hits: list.iter().map(|e| e.hits).sum(),
            contact_steps: list.iter().map(|e| e.contact_steps).sum(),
            episodes_without_hit: list.iter().filter(|e| e.hits == 0).count(),
            active_share: mean(|e| e.active_share),
            mean_wheel_speed: mean(|e| e.mean_wheel_speed),
            full_speed_share: mean(|e| e.full_speed_share),
            forward_speed: mean(|e| e.forward_speed),
            right_contact_share,
            left_contact_share,
            wall_side: [WallSide::Right, WallSide::Left, WallSide::Both]
                .into_iter()
                .find(|&side| 2 * list.iter().filter(|e| e.wall_side == side).count() > n)
                .unwrap_or(WallSide::None),
            right_followers: list.iter().filter(|e| e.wall_side == WallSide::Right).count(),
            left_followers: list.iter().filter(|e| e.wall_side == WallSide::Left).count(),
            zone_visits: list.iter().map(|e| u64::from(e.zone_visits)).sum(),
            mean_coverage: mean(|e| e.coverage),
            min_coverage: if n == 0 { 0.0 } else { list.iter().map(|e| e.coverage).fold(f64::INFINITY, f64::min) },
            distance_mm: list.iter().map(|e| e.distance_mm).sum(),
            mean_net_displacement_mm: mean(|e| e.net_displacement_mm),
            mean_farthest_from_start_mm: mean(|e| e.farthest_from_start_mm),
            episodes_in_place: list.iter().filter(|e| e.stays_in_place).count(),
        }
    }
}

/// The mean of `f` over `items`; 0 for none.
fn mean_of<T>(items: &[&T], f: impl Fn(&T) -> f64) -> f64 {
    if items.is_empty() { 0.0 } else { items.iter().map(|x| f(x)).sum::<f64>() / items.len() as f64 }
}

/// One start's place and its episodes summed up.
#[derive(Debug, Clone, PartialEq)]
pub struct StartReport {
    /// The start's index.
    pub index: usize,
    /// Where it is and its heading.
    pub start: Start,
    /// Free cells reachable from it: coverage's denominator.
    pub reachable_cells: usize,
    /// Its episodes.
    pub summary: Aggregate,
}

/// The coverage grid, for the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridInfo {
    /// Cell side, mm.
    pub cell_mm: f64,
    /// Columns (along x).
    pub cols: usize,
    /// Rows (along y).
    pub rows: usize,
    /// Cells where the body fits.
    pub free_cells: usize,
}

impl GridInfo {
    /// The record of `grid`.
    pub fn of(grid: &FreeGrid) -> Self {
        let (cols, rows) = grid.size();
        Self { cell_mm: grid.cell_mm(), cols, rows, free_cells: grid.free_count() }
    }
}

/// Everything [`analyze`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// One row per (start, trial), start by start in the order asked, trials in order.
    pub episodes: Vec<EpisodeMeasures>,
    /// One entry per start analysed, in the order asked.
    pub starts: Vec<StartReport>,
    /// All episodes.
    pub total: Aggregate,
    /// The coverage grid.
    pub grid: GridInfo,
    /// Whether the starts were drawn at random (the world has none).
    pub random_starts: bool,
}

/// Run `network` on a simulated robot (`sim`, in `world` with its `scene` and IR model
/// `ir`) from each start of `opts` for `opts.trials` episodes of `opts.steps` steps, going
/// on after contacts, and measure what it did. The scene must be built as the simulator
/// needs it (reach at least body radius + `ir.range_mm()`); the side measure works for any
/// contact distance.
pub fn analyze(
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    sim: SimConfig,
    network: &Network,
    opts: &AnalysisOptions,
) -> Result<Report, AnalysisError> {
    let controller = NetController::new(network.clone())?;
    analyze_controller(world, scene, ir, sim, &controller, opts)
}

/// [`analyze`] for any controller: each episode drives a fresh clone of `controller` (so a
/// controller with a state starts every episode from the state it is given).
pub fn analyze_controller<C: Controller + Clone>(
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    sim: SimConfig,
    controller: &C,
    opts: &AnalysisOptions,
) -> Result<Report, AnalysisError> {
    let sim = SimConfig { relocate_zones: opts.relocate_zones, ..sim };
    let Setup { grid, world, chosen, random_starts, radius_mm } = Setup::new(world, scene, &sim, opts)?;
    let world = &*world;
    let mut episodes = Vec::with_capacity(chosen.len() * opts.trials as usize);
    let mut starts = Vec::with_capacity(chosen.len());
    for &index in &chosen {
        let start = world.starts[index];
        let reachable =
            grid.reachable_from(start.position.x_mm, start.position.y_mm).ok_or(AnalysisError::NoFreeSpace)?;
        let first = episodes.len();
        for trial in 0..opts.trials {
            let seed = stream_seed(opts.seed, Stream::Analysis { start: index as u64, trial: u64::from(trial) });
            let mut robot = SimRobot::new(world, scene, ir, sim.clone(), StartChoice::Index(index), seed)?;
            let mut meter = EpisodeMeter::new(scene, &grid, &reachable, radius_mm, robot.max_speed(), opts);
            let summary = run_episode(&mut robot, &mut controller.clone(), opts.steps, false, |r| meter.observe(r));
            episodes.push(meter.finish(index, trial, seed, summary.zone_visits.iter().sum(), summary.distance_mm));
        }
        let summary = Aggregate::of(&episodes[first..]);
        starts.push(StartReport { index, start, reachable_cells: reachable.count(), summary });
    }
    let total = Aggregate::of(&episodes);
    let grid = GridInfo::of(&grid);
    Ok(Report { episodes, starts, total, grid, random_starts })
}

/// What every analysis sets up before its episodes: the coverage grid, the world with its
/// starts (drawn at random for a world without any), and the starts chosen, in order.
struct Setup<'w> {
    grid: FreeGrid,
    world: std::borrow::Cow<'w, World>,
    chosen: Vec<usize>,
    random_starts: bool,
    radius_mm: f32,
}

impl<'w> Setup<'w> {
    /// The setup of `opts` (checked) for a body of `sim`'s model in `world` and its `scene`.
    fn new(world: &'w World, scene: &Scene, sim: &SimConfig, opts: &AnalysisOptions) -> Result<Self, AnalysisError> {
        check_options(opts)?;
        let radius_mm = Body::new(sim.model).radius_mm();
        let (cols, rows) = FreeGrid::cells_for(scene, opts.grid_mm);
        if cols.saturating_mul(rows) > MAX_CELLS {
            return Err(AnalysisError::Option(format!(
                "a {} mm grid over this arena has {cols} x {rows} cells, more than {MAX_CELLS}: choose a coarser grid",
                opts.grid_mm
            )));
        }
        let grid = FreeGrid::new(scene, radius_mm, opts.grid_mm);
        let random_starts = world.starts.is_empty();
        let world = if random_starts {
            let mut with_starts = world.clone();
            with_starts.starts = draw_starts(scene, radius_mm, opts.random_starts, opts.seed)?;
            std::borrow::Cow::Owned(with_starts)
        } else {
            std::borrow::Cow::Borrowed(world)
        };
        let count = world.starts.len();
        let mut chosen: Vec<usize> = Vec::new();
        for &index in opts.starts.as_deref().unwrap_or(&(0..count).collect::<Vec<_>>()) {
            if index >= count {
                return Err(AnalysisError::NoSuchStart { index, count });
            }
            if !chosen.contains(&index) {
                chosen.push(index);
            }
        }
        Ok(Self { grid, world, chosen, random_starts, radius_mm })
    }
}

fn check_options(opts: &AnalysisOptions) -> Result<(), AnalysisError> {
    let bad = |m: String| Err(AnalysisError::Option(m));
    if opts.steps == 0 {
        return bad("the episodes need at least 1 step".into());
    }
    if opts.trials == 0 {
        return bad("at least 1 trial per start is needed".into());
    }
    if opts.trials > MAX_TRIALS {
        return bad(format!("{} trials per start are more than the limit of {MAX_TRIALS}", opts.trials));
    }
    if opts.random_starts == 0 {
        return bad("at least 1 random start is needed for a world without starts".into());
    }
    if !(opts.contact_mm.is_finite() && opts.contact_mm >= 0.0) {
        return bad(format!("the contact distance must be a finite number of mm, 0 or more, not {}", opts.contact_mm));
    }
    if !(opts.coverage_mm.is_finite() && opts.coverage_mm >= 0.0) {
        return bad(format!("the coverage radius must be a finite number of mm, 0 or more, not {}", opts.coverage_mm));
    }
    if !(opts.grid_mm.is_finite() && opts.grid_mm >= 0.1) {
        return bad(format!("the grid cell must be a finite number of mm, at least 0.1, not {}", opts.grid_mm));
    }
    Ok(())
}

/// `count` random poses where the body fits, for a world without starts: the same for the
/// same seed, whichever starts or trials are then analysed.
fn draw_starts(scene: &Scene, radius_mm: f32, count: usize, seed: u64) -> Result<Vec<Start>, StartError> {
    let mut rng = SimRng::seed_from_u64(stream_seed(seed, Stream::AnalysisStarts));
    let (w, h) = scene.size_mm();
    (0..count)
        .map(|_| {
            (0..START_TRIES)
                .find_map(|_| {
                    let pose = Pose {
                        x_mm: rng.random_range(0.0..f64::from(w)),
                        y_mm: rng.random_range(0.0..f64::from(h)),
                        heading_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                    };
                    is_free(scene, &pose, radius_mm).then(|| Start {
                        position: Point::new(pose.x_mm, pose.y_mm),
                        heading_deg: pose.heading_rad.to_degrees(),
                    })
                })
                .ok_or(StartError::NoFreePlace)
        })
        .collect()
}

/// The running measures of one episode: fed its step records in order (step 0, the start,
/// first), it gives the episode's [`EpisodeMeasures`]. [`analyze`] feeds it the simulator's
/// steps; any other source of step records (a real robot's, with its poses estimated) is
/// measured the same way.
#[derive(Debug)]
pub struct EpisodeMeter<'a> {
    probe: SideProbe<'a>,
    coverage: Coverage<'a>,
    active_threshold_raw: u16,
    /// Distance full speed covers in one step, mm.
    full_step_mm: f64,
    max_speed: f64,
    /// The body's diameter, mm: a robot never farther than this from its start stays in place.
    diameter_mm: f64,
    origin: Option<Pose>,
    last: Option<Pose>,
    last_hit: bool,
    steps: u64,
    first_hit: Option<u64>,
    hits: u64,
    contact_steps: u64,
    active_steps: u64,
    right_steps: u64,
    left_steps: u64,
    wheel_sum: f64,
    full_speed_steps: u64,
    forward_sum_mm: f64,
    path_sum_mm: f64,
    turn_sum_rad: f64,
    abs_turn_sum_rad: f64,
    max_reading_raw: u16,
    farthest_mm: f64,
}

impl<'a> EpisodeMeter<'a> {
    /// A meter for a body of `radius_mm` in `scene`, coverage on `grid` over the cells
    /// `reachable` from the start, full speed `max_speed` pulse units, thresholds of `opts`.
    pub fn new(
        scene: &'a Scene,
        grid: &'a FreeGrid,
        reachable: &'a Reachable,
        radius_mm: f32,
        max_speed: i32,
        opts: &AnalysisOptions,
    ) -> Self {
        Self {
            probe: SideProbe::new(scene, radius_mm, opts.contact_mm),
            coverage: Coverage::new(grid, reachable, opts.coverage_mm),
            active_threshold_raw: opts.active_threshold_raw,
            full_step_mm: f64::from(max_speed) * UNIT_MM_PER_S * STEP_S,
            max_speed: f64::from(max_speed),
            diameter_mm: 2.0 * f64::from(radius_mm),
            origin: None,
            last: None,
            last_hit: false,
            steps: 0,
            first_hit: None,
            hits: 0,
            contact_steps: 0,
            active_steps: 0,
            right_steps: 0,
            left_steps: 0,
            wheel_sum: 0.0,
            full_speed_steps: 0,
            forward_sum_mm: 0.0,
            path_sum_mm: 0.0,
            turn_sum_rad: 0.0,
            abs_turn_sum_rad: 0.0,
            max_reading_raw: 0,
            farthest_mm: 0.0,
        }
    }

    /// Take the next step's record (the first one is the start, before any motion).
    pub fn observe(&mut self, r: &StepRecord) {
        let pose = r.pose;
        self.coverage.add_point(pose.x_mm, pose.y_mm);
        let origin = *self.origin.get_or_insert(pose);
        let Some(from) = self.last.replace(pose) else {
            return; // step 0: the start, before any motion
        };
        self.steps += 1;
        self.farthest_mm = self.farthest_mm.max(distance(&origin, &pose));
        if r.hit {
            self.contact_steps += 1;
            self.first_hit.get_or_insert(r.step);
            self.hits += u64::from(!self.last_hit);
        }
        self.last_hit = r.hit;
        let strongest = r.proximity.iter().copied().max().unwrap_or(0);
        self.active_steps += u64::from(strongest > self.active_threshold_raw);
        self.max_reading_raw = self.max_reading_raw.max(strongest);
        let sides = self.probe.contact(&pose);
        self.right_steps += u64::from(sides.right);
        self.left_steps += u64::from(sides.left);
        self.wheel_sum += f64::from(r.units.0.unsigned_abs() + r.units.1.unsigned_abs()) / (2.0 * self.max_speed);
        self.full_speed_steps += u64::from(f64::from(r.units.0.min(r.units.1)) >= self.max_speed);
        let turn_rad = wrap_angle(pose.heading_rad - from.heading_rad);
        self.turn_sum_rad += turn_rad;
        self.abs_turn_sum_rad += turn_rad.abs();
        let mid = from.heading_rad + turn_rad / 2.0;
        self.forward_sum_mm += (pose.x_mm - from.x_mm) * math::cos(mid) + (pose.y_mm - from.y_mm) * math::sin(mid);
        self.path_sum_mm += distance(&from, &pose);
    }

    /// The length of the path so far, step by step (each step's straight chord), mm: what
    /// the simulator counts as the distance travelled.
    pub fn path_mm(&self) -> f64 {
        self.path_sum_mm
    }

    /// The episode's measures; `start`, `trial` and `seed` name it, `zone_visits` and
    /// `distance_mm` (travelled by the centre) come from its source.
    pub fn finish(self, start: usize, trial: u32, seed: u64, zone_visits: u32, distance_mm: f64) -> EpisodeMeasures {
        let n = self.steps.max(1) as f64;
        let share = |k: u64| k as f64 / n;
        let (right_contact_share, left_contact_share) = (share(self.right_steps), share(self.left_steps));
        let stays_in_place = self.farthest_mm < self.diameter_mm;
        let shuttles = self.forward_sum_mm.abs() < MIN_PROGRESS_SHARE * self.path_sum_mm;
        EpisodeMeasures {
            start,
            trial,
            seed,
            steps: self.steps,
            steps_lived: self.first_hit.unwrap_or(self.steps),
            hits: self.hits,
            contact_steps: self.contact_steps,
            active_share: share(self.active_steps),
            max_reading_raw: self.max_reading_raw,
            mean_wheel_speed: self.wheel_sum / n,
            full_speed_share: share(self.full_speed_steps),
            forward_speed: self.forward_sum_mm / (n * self.full_step_mm),
            path_speed: self.path_sum_mm / (n * self.full_step_mm),
            turn_deg_s: self.turn_sum_rad.to_degrees() / (n * STEP_S),
            abs_turn_deg_s: self.abs_turn_sum_rad.to_degrees() / (n * STEP_S),
            right_contact_share,
            left_contact_share,
            wall_side: if stays_in_place || shuttles {
                WallSide::None
            } else {
                WallSide::classify(right_contact_share, left_contact_share)
            },
            zone_visits,
            coverage: self.coverage.share(),
            covered_cells: self.coverage.covered_count(),
            distance_mm,
            net_displacement_mm: match (self.origin, self.last) {
                (Some(a), Some(b)) => distance(&a, &b),
                _ => 0.0,
            },
            farthest_from_start_mm: self.farthest_mm,
            stays_in_place,
        }
    }
}

/// The straight-line distance between two poses' centres, mm.
fn distance(a: &Pose, b: &Pose) -> f64 {
    math::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sensor::GeometricIr;
    use crate::world::Wall;

    /// An 8-4-2 network whose outputs ignore the sensors: σ(bias) on each wheel (bias 0 stands
    /// still, large is full speed ahead).
    fn fixed_speed(left_bias: f32, right_bias: f32) -> Network {
        let mut w = vec![0.0; Network::weight_count(&[8, 4, 2])];
        w[36] = left_bias;
        w[41] = right_bias;
        Network::new(vec![8, 4, 2], 1.0, w).expect("network")
    }

    fn corridor_world() -> World {
        // A corridor along x: the outer wall at y = 0 below, a wall at y 120..130 above.
        let mut w = World::empty(2000.0, 400.0);
        w.walls.push(Wall { a: Point::new(0.0, 125.0), b: Point::new(2000.0, 125.0), thickness_mm: 10.0 });
        w.starts.push(Start { position: Point::new(100.0, 60.0), heading_deg: 0.0 });
        w.starts.push(Start { position: Point::new(1900.0, 60.0), heading_deg: 180.0 });
        w
    }

    fn run(world: &World, net: &Network, opts: &AnalysisOptions) -> Report {
        let ir = GeometricIr::default();
        let scene = Scene::new(world, crate::sim::Body::default().scene_reach_mm(&ir));
        let sim = SimConfig { motor_noise: 0.0, ..SimConfig::default() };
        analyze(world, &scene, &ir, sim, net, opts).expect("analysis")
    }

    #[test]
    fn driving_straight_along_a_wall_is_right_or_left_following() {
        // Centre at y 60, the wall above moved up to 170: only the outer wall below is within
        // 30 mm (25 mm; the other is 75 mm away), on the right heading east (start 0) and on
        // the left heading west (start 1).
        let mut w = corridor_world();
        w.walls[0] = Wall { a: Point::new(0.0, 175.0), b: Point::new(2000.0, 175.0), thickness_mm: 10.0 };
        let opts = AnalysisOptions { steps: 150, contact_mm: 30.0, ..AnalysisOptions::default() };
        let r = run(&w, &fixed_speed(20.0, 20.0), &opts);
        assert_eq!(r.episodes.len(), 2);
        let (east, west) = (&r.episodes[0], &r.episodes[1]);
        assert_eq!(east.hits, 0);
        assert_eq!(east.steps_lived, 150);
        assert!(east.right_contact_share > 0.99 && east.left_contact_share == 0.0, "{east:?}");
        assert_eq!(east.wall_side, WallSide::Right);
        assert_eq!(west.wall_side, WallSide::Left);
        assert!((east.mean_wheel_speed - 1.0).abs() < 1e-9);
        assert_eq!(east.full_speed_share, 1.0);
        assert!((east.forward_speed - 1.0).abs() < 1e-3, "{}", east.forward_speed);
        assert!((east.path_speed - 1.0).abs() < 1e-3 && east.abs_turn_deg_s < 1e-6, "{east:?}");
        assert!((east.distance_mm - 150.0 * 10.0 * UNIT_MM_PER_S * STEP_S).abs() < 0.1);
        assert_eq!(r.total.right_followers, 1);
        assert_eq!(r.total.left_followers, 1);
        assert_eq!(r.total.wall_side, WallSide::None);
        assert_eq!(r.total.episodes_without_hit, 2);
    }

    #[test]
    fn standing_still_covers_little_and_driving_into_a_wall_is_one_hit() {
        let w = corridor_world();
        let opts = AnalysisOptions { steps: 100, starts: Some(vec![1, 1]), ..AnalysisOptions::default() };
        let still = run(&w, &fixed_speed(0.0, 0.0), &opts);
        assert_eq!(still.episodes.len(), 1);
        let e = &still.episodes[0];
        assert_eq!((e.start, e.hits, e.steps_lived, e.distance_mm), (1, 0, 100, 0.0));
        assert_eq!((e.mean_wheel_speed, e.forward_speed), (0.0, 0.0));
        // Both walls are beside it all the time, but a robot that goes nowhere follows none.
        assert!(e.right_contact_share > 0.99 && e.left_contact_share > 0.99, "{e:?}");
        assert!(e.stays_in_place && e.farthest_from_start_mm == 0.0 && e.net_displacement_mm == 0.0);
        assert_eq!(e.wall_side, WallSide::None);
        assert!(e.coverage > 0.0 && e.coverage < 0.1, "{}", e.coverage);
        // Left wheel at full speed, right at 4 units: a tight clockwise circle from heading
        // west, which meets the wall above and presses on against it.
        let into = run(&w, &fixed_speed(20.0, 0.8), &opts);
        let e = &into.episodes[0];
        // Clockwise: turning to the right, negative; at the wall its sensors read it.
        assert!(e.turn_deg_s < -1.0 && e.abs_turn_deg_s >= -e.turn_deg_s - 1e-9, "{e:?}");
        assert!(e.max_reading_raw > 500, "{e:?}");
        assert_eq!(e.hits, 1, "{e:?}");
        assert_eq!(e.full_speed_share, 0.0, "one wheel at 4 units is not full speed");
        assert!(e.steps_lived < 100 && e.contact_steps >= 100 - e.steps_lived);
    }

    /// Full speed forward one step, `back` (0.5: full speed) backward the next: the wheels
    /// always turn hard; with full speed back the robot goes nowhere.
    #[derive(Debug, Clone)]
    struct Vibrator {
        backward: bool,
        back: f32,
    }

    impl Controller for Vibrator {
        fn speeds(&mut self, _: &crate::robot::Proximity) -> (f32, f32) {
            self.backward = !self.backward;
            if self.backward { (-self.back, -self.back) } else { (0.5, 0.5) }
        }
    }

    /// The corridor with its outer wall alone within the contact distance on the right (as
    /// in the wall-following test, where a robot driving ahead is a right-wall follower), the
    /// options of 150 steps from start 0, and the analysis of a [`Vibrator`] going `back`.
    fn vibrating_by_the_wall(back: f32) -> (World, AnalysisOptions, Report) {
        let mut w = corridor_world();
        w.walls[0] = Wall { a: Point::new(0.0, 175.0), b: Point::new(2000.0, 175.0), thickness_mm: 10.0 };
        let opts =
            AnalysisOptions { steps: 150, contact_mm: 30.0, starts: Some(vec![0]), ..AnalysisOptions::default() };
        let ir = GeometricIr::default();
        let scene = Scene::new(&w, crate::sim::Body::default().scene_reach_mm(&ir));
        let sim = SimConfig { motor_noise: 0.0, ..SimConfig::default() };
        let vibrator = Vibrator { backward: false, back };
        let r = analyze_controller(&w, &scene, &ir, sim, &vibrator, &opts).expect("analysis");
        (w, opts, r)
    }

    #[test]
    fn a_robot_that_vibrates_in_place_stays_in_place_and_follows_no_wall() {
        let (w, opts, r) = vibrating_by_the_wall(0.5);
        let e = &r.episodes[0];
        // The wheels turn at full speed every step and the centre covers 150 steps' worth of
        // distance, yet it never gets farther than one step's travel from the start.
        let step_mm = 10.0 * UNIT_MM_PER_S * STEP_S;
        assert!((e.mean_wheel_speed - 1.0).abs() < 1e-9, "{e:?}");
        assert!((e.distance_mm - 150.0 * step_mm).abs() < 0.1, "{e:?}");
        assert!((e.path_speed - 1.0).abs() < 1e-3 && e.forward_speed.abs() < 0.01, "{e:?}");
        assert!(e.farthest_from_start_mm <= step_mm + 1e-6 && e.net_displacement_mm < 1e-6, "{e:?}");
        assert!(e.right_contact_share > 0.99 && e.left_contact_share == 0.0, "{e:?}");
        assert!(e.stays_in_place);
        assert_eq!(e.wall_side, WallSide::None, "stays by the wall, follows nothing");
        assert_eq!((r.total.right_followers, r.total.episodes_in_place), (0, 1));
        // Driving ahead from the same start, by contrast, is a right-wall follower that gets away.
        let ahead = run(&w, &fixed_speed(20.0, 20.0), &opts);
        let a = &ahead.episodes[0];
        assert_eq!(a.wall_side, WallSide::Right);
        assert!(!a.stays_in_place && (a.net_displacement_mm - 150.0 * step_mm).abs() < 0.1, "{a:?}");
        assert_eq!(a.farthest_from_start_mm, a.net_displacement_mm);
        assert_eq!(ahead.total.episodes_in_place, 0);
    }

    #[test]
    fn a_robot_that_vibrates_along_a_wall_follows_no_wall_though_it_drifts_away() {
        // Back at 80 % of full speed: it drifts ahead.
        let (_, _, r) = vibrating_by_the_wall(0.4);
        let e = &r.episodes[0];
        // It gets more than a body diameter away, along the wall on its right all the time,
        // but nine tenths of its odometer is back and forth.
        assert!(!e.stays_in_place && e.net_displacement_mm > 100.0, "{e:?}");
        assert!(e.distance_mm > 8.0 * e.net_displacement_mm, "{e:?}");
        assert!(e.right_contact_share > 0.99 && e.left_contact_share == 0.0, "{e:?}");
        assert_eq!(e.wall_side, WallSide::None, "it shuttles by the wall, follows nothing");
    }

    #[test]
    fn the_same_seed_gives_the_same_report_and_trials_differ() {
        let w = corridor_world();
        let opts = AnalysisOptions { steps: 50, trials: 2, ..AnalysisOptions::default() };
        let net = fixed_speed(3.0, 2.0);
        let ir = GeometricIr::default();
        let scene = Scene::new(&w, crate::sim::Body::default().scene_reach_mm(&ir));
        let a = analyze(&w, &scene, &ir, SimConfig::default(), &net, &opts).expect("a");
        let b = analyze(&w, &scene, &ir, SimConfig::default(), &net, &opts).expect("b");
        assert_eq!(a, b);
        assert_ne!(a.episodes[0].seed, a.episodes[1].seed);
        assert_eq!(a.starts.len(), 2);
        assert_eq!(a.starts[0].summary.episodes, 2);
    }

    #[test]
    fn a_world_without_starts_gets_random_ones_and_bad_input_is_an_error() {
        let w = World::empty(600.0, 600.0);
        let opts = AnalysisOptions { steps: 20, random_starts: 3, ..AnalysisOptions::default() };
        let r = run(&w, &fixed_speed(1.0, 1.0), &opts);
        assert!(r.random_starts);
        assert_eq!(r.starts.len(), 3);
        let ir = GeometricIr::default();
        let scene = Scene::new(&w, 85.0);
        let net = fixed_speed(0.0, 0.0);
        let go = |o: AnalysisOptions| analyze(&w, &scene, &ir, SimConfig::default(), &net, &o);
        let e = go(AnalysisOptions { starts: Some(vec![3]), random_starts: 3, ..AnalysisOptions::default() });
        assert_eq!(e, Err(AnalysisError::NoSuchStart { index: 3, count: 3 }));
        assert!(matches!(
            go(AnalysisOptions { grid_mm: 0.0, ..AnalysisOptions::default() }),
            Err(AnalysisError::Option(_))
        ));
        assert!(matches!(
            go(AnalysisOptions { steps: 0, ..AnalysisOptions::default() }),
            Err(AnalysisError::Option(_))
        ));
        let wrong = Network::new(vec![4, 2], 1.0, vec![0.0; 10]).expect("net");
        assert!(matches!(
            analyze(&w, &scene, &ir, SimConfig::default(), &wrong, &AnalysisOptions::default()),
            Err(AnalysisError::Network(_))
        ));
    }

    #[test]
    fn wall_sides_classify_by_the_named_thresholds() {
        assert_eq!(WallSide::classify(0.5, 0.2), WallSide::Right);
        assert_eq!(WallSide::classify(0.2, 0.9), WallSide::Left);
        assert_eq!(WallSide::classify(0.6, 0.5), WallSide::Both);
        assert_eq!(WallSide::classify(0.6, 0.3), WallSide::None);
        assert_eq!(WallSide::classify(0.0, 0.0), WallSide::None);
    }
}
