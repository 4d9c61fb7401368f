//! Episodes: a controller drives a simulated robot for a number of steps.

use super::zones::ZoneEntry;
use super::{Pose, SimRobot};
use crate::controller::{ControlStep, Controller, Senses, act, brightness, sense_and_act};
use crate::robot::{ProximityRaw, Robot, STEP_S};

/// One step of an episode, as the trajectory CSV records it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step number: 0 is the start (before any motion), then 1, 2, ...
    pub step: u64,
    /// Time at the end of the step, seconds.
    pub time_s: f64,
    /// Pose at the end of the step.
    pub pose: Pose,
    /// The proximity readings the controller saw during the step (raw 0..=1023).
    pub proximity: ProximityRaw,
    /// Wheel speeds set during the step, pulse units.
    pub units: (i32, i32),
    /// Whether the step ended in contact.
    pub hit: bool,
    /// Zone visits so far, all zones together.
    pub zone_visits: u32,
    /// The zones this robot entered in the step, with where each was then (a relocated
    /// zone moves away at once); empty in most steps.
    pub zones_entered: Vec<ZoneEntry>,
}

impl StepRecord {
    /// Step `step` of `robot` (1, 2, ...) as the control step `s` (its readings, speeds and
    /// outcome) left it.
    pub fn after(step: u64, robot: &SimRobot<'_>, s: &ControlStep) -> Self {
        Self {
            step,
            time_s: step as f64 * STEP_S,
            pose: robot.pose(),
            proximity: s.raw,
            units: s.units,
            hit: s.outcome.hit,
            zone_visits: robot.zones().total_visits(),
            zones_entered: robot.zones().entered(0).to_vec(),
        }
    }

    /// The start of an episode (step 0, before any motion): the pose and the first readings.
    pub fn start(pose: Pose, proximity: ProximityRaw) -> Self {
        Self {
            step: 0,
            time_s: 0.0,
            pose,
            proximity,
            units: (0, 0),
            hit: false,
            zone_visits: 0,
            zones_entered: Vec::new(),
        }
    }
}

/// How an episode went.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeSummary {
    /// Steps taken.
    pub steps: u64,
    /// Steps that ended in contact.
    pub hits: u64,
    /// The first step that ended in contact.
    pub first_hit: Option<u64>,
    /// Distance travelled by the centre, mm.
    pub distance_mm: f64,
    /// Visits per zone, world order.
    pub zone_visits: Vec<u32>,
}

/// Run `controller` on `robot` for up to `steps` steps, stopping at the first hit when
/// `stop_on_hit`. `observe` sees the start (step 0) and every step.
pub fn run_episode<C: Controller + ?Sized>(
    robot: &mut SimRobot<'_>,
    controller: &mut C,
    steps: u64,
    stop_on_hit: bool,
    mut observe: impl FnMut(&StepRecord),
) -> EpisodeSummary {
    begin(robot, &mut observe);
    let mut first_hit = None;
    for step in 1..=steps {
        let Ok(s) = sense_and_act(robot, controller);
        if end_step(robot, s, step, &mut first_hit, &mut observe) && stop_on_hit {
            break;
        }
    }
    summary(robot, first_hit)
}

/// One episode for [`run_episodes_together`]: its robot and controller, as they start, and
/// what the caller keeps of it (`tag`), handed back when it ends.
#[derive(Debug)]
pub struct Episode<'w, C, T> {
    /// The robot at its start.
    pub robot: SimRobot<'w>,
    /// Its controller.
    pub controller: C,
    /// The caller's: shown with each of the episode's steps and its end.
    pub tag: T,
}

/// Run every episode `next` hands out, `width` at a time, each exactly as [`run_episode`]
/// runs it with `steps` and `stop_on_hit`: `observe` sees each one's start and steps in
/// order, with its tag, and `end` gets its tag and summary when it ends. A new episode takes
/// the place of one that ends, so the order among episodes is not their order in `next`.
///
/// Why together: one robot's step is a chain of dependent work (pose, readings, network,
/// speeds, pose), and alone it leaves the CPU waiting on each link; the steps of the other
/// episodes fill those waits. Stage by stage: every robot's controller decides
/// ([`Controller::speeds_of_each`], the networks four at a time), then every robot moves and
/// reads. The robots share nothing that changes (the scene and the sensor model are
/// read-only, each robot's noise is its own), so each episode's results are those it has
/// alone, bit for bit.
pub fn run_episodes_together<'w, C: Controller, T>(
    width: usize,
    steps: u64,
    stop_on_hit: bool,
    mut next: impl FnMut() -> Option<Episode<'w, C, T>>,
    mut observe: impl FnMut(&mut T, &StepRecord),
    mut end: impl FnMut(T, EpisodeSummary),
) {
    struct Running<'w, T> {
        robot: SimRobot<'w>,
        tag: T,
        step: u64,
        first_hit: Option<u64>,
    }
    let width = width.max(1);
    // Lane by lane; the controllers side by side, for `Controller::speeds_of_each`.
    let mut lanes: Vec<Running<'w, T>> = Vec::with_capacity(width);
    let mut controllers: Vec<C> = Vec::with_capacity(width);
    let (mut acted, mut raws, mut proximity, mut speeds) =
        (Vec::with_capacity(width), Vec::with_capacity(width), Vec::with_capacity(width), Vec::with_capacity(width));
    let mut open = true;
    loop {
        while open && lanes.len() < width {
            let Some(Episode { mut robot, controller, mut tag }) = next() else {
                open = false;
                break;
            };
            begin(&mut robot, &mut |r| observe(&mut tag, r));
            if steps == 0 {
                end(tag, summary(&robot, None));
            } else {
                lanes.push(Running { robot, tag, step: 0, first_hit: None });
                controllers.push(controller);
            }
        }
        if lanes.is_empty() {
            return;
        }
        // Every robot reads and decides, then every robot moves: each one's network has the
        // others' beside it. A controller that reads the ambient sensors decides as
        // `sense_and_act` has it; the others all at once, as `sense_and_act` would each.
        acted.clear();
        if controllers.iter().any(|c| c.inputs().ambient()) {
            for (lane, c) in lanes.iter_mut().zip(&mut controllers) {
                let Ok(s) = sense_and_act(&mut lane.robot, c);
                acted.push(s);
            }
        } else {
            raws.clear();
            proximity.clear();
            for lane in &mut lanes {
                let Ok(raw) = lane.robot.proximity_raw();
                raws.push(raw);
                proximity.push(crate::robot::normalise(&raw));
            }
            speeds.clear();
            speeds.resize(lanes.len(), (0.0, 0.0));
            C::speeds_of_each(&mut controllers, &proximity, &mut speeds);
            for (((lane, &raw), &proximity), &speeds) in lanes.iter_mut().zip(&raws).zip(&proximity).zip(&speeds) {
                let Ok(s) = act(&mut lane.robot, (raw, proximity, None), speeds);
                acted.push(s);
            }
        }
        let mut k = 0;
        for s in acted.drain(..) {
            let lane = &mut lanes[k];
            lane.step += 1;
            let Running { robot, tag, step, first_hit } = lane;
            let hit = end_step(robot, s, *step, first_hit, &mut |r| observe(tag, r));
            if lane.step == steps || (hit && stop_on_hit) {
                let done = lanes.remove(k);
                controllers.remove(k);
                end(done.tag, summary(&done.robot, done.first_hit));
            } else {
                k += 1;
            }
        }
    }
}

/// An episode's start: its first readings, shown to `observe` as step 0.
fn begin(robot: &mut SimRobot<'_>, observe: &mut impl FnMut(&StepRecord)) {
    let Ok(proximity) = robot.proximity_raw();
    observe(&StepRecord::start(robot.pose(), proximity));
}

/// The rest of step `step` after `s` (the readings taken and the speeds set): the robot
/// moves, `observe` sees the step. Whether it ended in contact.
#[inline(always)]
fn end_step(
    robot: &mut SimRobot<'_>,
    mut s: ControlStep,
    step: u64,
    first_hit: &mut Option<u64>,
    observe: &mut impl FnMut(&StepRecord),
) -> bool {
    let Ok(outcome) = robot.step();
    s.outcome = outcome;
    if s.outcome.hit && first_hit.is_none() {
        *first_hit = Some(step);
    }
    observe(&StepRecord::after(step, robot, &s));
    s.outcome.hit
}

/// How the episode of `robot` went.
fn summary(robot: &SimRobot<'_>, first_hit: Option<u64>) -> EpisodeSummary {
    EpisodeSummary {
        steps: robot.steps(),
        hits: robot.hits(),
        first_hit,
        distance_mm: robot.distance_mm(),
        zone_visits: robot.zones().states().iter().map(|z| z.visits).collect(),
    }
}

/// The trajectory CSV header.
pub const TRAJECTORY_HEADER: &str =
    "step,time_s,x_mm,y_mm,heading_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right,hit,zone_visits";

/// One trajectory CSV row (no line terminator); fixed decimals so equal runs are equal bytes.
pub fn trajectory_row(r: &StepRecord) -> String {
    let p = &r.proximity;
    format!(
        "{},{:.1},{:.3},{:.3},{:.3},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.step,
        r.time_s,
        r.pose.x_mm,
        r.pose.y_mm,
        r.pose.heading_rad.to_degrees(),
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        r.units.0,
        r.units.1,
        u8::from(r.hit),
        r.zone_visits
    )
}

/// The trajectory CSV header of a team: the lone robot's columns, then `robot`, the robot's
/// number (0-based); one row per robot and step, robots in order within a step.
pub const TEAM_TRAJECTORY_HEADER: &str =
    "step,time_s,x_mm,y_mm,heading_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right,hit,zone_visits,robot";

/// One team trajectory CSV row: [`trajectory_row`] and the robot's number.
pub fn team_trajectory_row(robot: usize, r: &StepRecord) -> String {
    format!("{},{robot}", trajectory_row(r))
}

/// The optional last column of a trajectory CSV, written when the episode's zones move
/// (the maze): the zones the step entered, each `zone:x_mm:y_mm` (its index in world order
/// and where it was when entered, 3 decimals), `;` between two, empty for none. Without it
/// a zone was always where the world file puts it.
pub const ZONE_ENTRIES_COLUMN: &str = "zone_entries";

/// Which columns a trajectory CSV has: a team's (`robot`) or not, and [`ZONE_ENTRIES_COLUMN`]
/// or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrajectoryCsv {
    /// A team's file: the `robot` column.
    pub team: bool,
    /// The episode's zones move: the [`ZONE_ENTRIES_COLUMN`].
    pub zone_entries: bool,
}

impl TrajectoryCsv {
    /// The header line (no terminator).
    pub fn header(&self) -> String {
        let base = if self.team { TEAM_TRAJECTORY_HEADER } else { TRAJECTORY_HEADER };
        if self.zone_entries { format!("{base},{ZONE_ENTRIES_COLUMN}") } else { base.to_string() }
    }

    /// Robot `robot`'s row of `r` (no terminator; `robot` is written for a team only).
    pub fn row(&self, robot: usize, r: &StepRecord) -> String {
        let mut row = if self.team { team_trajectory_row(robot, r) } else { trajectory_row(r) };
        if self.zone_entries {
            row.push(',');
            let entries: Vec<String> = r
                .zones_entered
                .iter()
                .map(|e| format!("{}:{:.3}:{:.3}", e.zone, e.center.x_mm, e.center.y_mm))
                .collect();
            row.push_str(&entries.join(";"));
        }
        row
    }
}

/// How a team's episode went, per robot.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamSummary {
    /// Steps the team took (the longest any robot lived).
    pub steps: u64,
    /// Each robot's steps that ended in contact.
    pub hits: Vec<u64>,
    /// Each robot's first step that ended in contact.
    pub first_hits: Vec<Option<u64>>,
    /// Each robot's distance travelled, mm.
    pub distances_mm: Vec<f64>,
    /// The team's visits per zone, world order.
    pub zone_visits: Vec<u32>,
}

/// Run a team: robot `i` is driven by `controllers[i]` (there must be one per robot, each
/// reading the ambient sensors, before any robot moves, if it asks: [`Controller::inputs`]), for
/// up to `steps` steps. With `stop_on_hit` a robot is halted at its first hit (and shows no
/// more steps), or at its first hit against the world in a world that says `halt walls`
/// ([`Team::hit_halts`](super::Team::hit_halts)), and the episode ends when every robot is.
/// `observe` sees every robot's start (step 0) and every step of a robot not halted before
/// it, with the robot's number.
pub fn run_team_episode<C: Controller>(
    team: &mut super::Team<'_>,
    controllers: &mut [C],
    steps: u64,
    stop_on_hit: bool,
    mut observe: impl FnMut(usize, &StepRecord),
) -> TeamSummary {
    let n = team.len();
    assert_eq!(controllers.len(), n, "one controller per robot");
    for i in 0..n {
        let proximity = team.proximity(i);
        observe(i, &StepRecord::start(team.pose(i), proximity));
    }
    let mut first_hits = vec![None; n];
    let mut raws = vec![[0u16; 8]; n];
    let (mut active, mut hits) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut taken = 0;
    let max_speed = team.max_speed();
    for step in 1..=steps {
        for (i, c) in controllers.iter_mut().enumerate() {
            if team.halted(i) {
                continue;
            }
            raws[i] = team.proximity(i);
            let proximity = crate::robot::normalise(&raws[i]);
            let (l, r) = if c.inputs().ambient() {
                c.sensed_speeds(&Senses { proximity, ambient: Some(brightness(&team.ambient_raw(i))) })
            } else {
                c.speeds(&proximity)
            };
            let (l, r) = (crate::robot::speed_to_units(l, max_speed), crate::robot::speed_to_units(r, max_speed));
            team.set_speed_units(i, l, r);
        }
        active.clear();
        active.extend((0..n).map(|i| !team.halted(i)));
        hits.clear();
        hits.extend_from_slice(team.step());
        taken = step;
        let visits = team.zone_visits();
        for i in (0..n).filter(|&i| active[i]) {
            if hits[i] && first_hits[i].is_none() {
                first_hits[i] = Some(step);
            }
            observe(
                i,
                &StepRecord {
                    step,
                    time_s: step as f64 * STEP_S,
                    pose: team.pose(i),
                    proximity: raws[i],
                    units: team.speed_units(i),
                    hit: hits[i],
                    zone_visits: visits,
                    zones_entered: team.zones().entered(i).to_vec(),
                },
            );
            if stop_on_hit && team.hit_halts(i) {
                team.halt(i);
            }
        }
        if (0..n).all(|i| team.halted(i)) {
            break;
        }
    }
    TeamSummary {
        steps: taken,
        hits: (0..n).map(|i| team.hits(i)).collect(),
        first_hits,
        distances_mm: (0..n).map(|i| team.distance_mm(i)).collect(),
        zone_visits: team.zones().states().iter().map(|z| z.visits).collect(),
    }
}
