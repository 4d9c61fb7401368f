//! Episodes: a controller drives a simulated robot for a number of steps.

use super::{Pose, SimRobot};
use crate::controller::{Controller, control_step};
use crate::robot::{ProximityRaw, Robot, STEP_S};

/// One step of an episode, as the trajectory CSV records it.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    let Ok(proximity) = robot.proximity_raw();
    observe(&StepRecord {
        step: 0,
        time_s: 0.0,
        pose: robot.pose(),
        proximity,
        units: (0, 0),
        hit: false,
        zone_visits: 0,
    });
    let mut first_hit = None;
    for step in 1..=steps {
        let Ok(s) = control_step(robot, controller);
        if s.outcome.hit && first_hit.is_none() {
            first_hit = Some(step);
        }
        observe(&StepRecord {
            step,
            time_s: step as f64 * STEP_S,
            pose: robot.pose(),
            proximity: s.raw,
            units: s.units,
            hit: s.outcome.hit,
            zone_visits: robot.zones().total_visits(),
        });
        if s.outcome.hit && stop_on_hit {
            break;
        }
    }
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
