//! What the live view shows, as data and as the JSON messages the page reads. Pure.
//!
//! The simulation side hands over plain copies ([`StepRecord`], [`DriveFrame`],
//! [`GenPoint`]); the IR rays are cast here, on the view's thread, from the pose alone, so
//! the simulation does no work for a picture nobody may be looking at.
//!
//! A frame is every robot at one step, robot 0 first. Robot 0's step is the `now` (or
//! `steps`) object, as for a lone robot; a team adds `team`: every robot, robot 0 too, as
//! the page draws it (see [`live_json`]). A lone robot's frame has no `team`.

use serde::Serialize;
use serde::ser::SerializeSeq;

use crate::math;
use crate::render::replay::script_json;
use crate::robot::IR_COUNT;
use crate::sim::Pose;
use crate::sim::episode::StepRecord;
pub use crate::sim::rays::{DRAWN_RAYS, RayCaster};

/// Robots of a team whose rays a frame carries: the first this many. A robot's rays are
/// [`DRAWN_RAYS`] lines to draw (and to cast); a swarm of a thousand would make a frame
/// ten times larger and slower to draw for a tangle no one can read.
pub const RAYED_ROBOTS: usize = 100;

/// One step of the real robot (`drive`), as it happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveFrame {
    /// Steps done, from 1.
    pub step: u64,
    /// When the step's sensors were read, seconds from the start.
    pub time_s: f64,
    /// The raw proximity readings (0..=1023, Khepera order).
    pub proximity: [u16; IR_COUNT],
    /// The speeds sent, pulse units.
    pub units: (i32, i32),
    /// Retries of commands so far.
    pub retries: u64,
    /// Replies that timed out so far.
    pub timeouts: u64,
    /// Ticks whose deadline had passed when the step's work was done.
    pub late_ticks: u64,
    /// Ticks waited for.
    pub ticks: u64,
    /// Ticks skipped to catch up.
    pub skipped_ticks: u64,
    /// The worst lateness of a tick so far, milliseconds.
    pub worst_jitter_ms: f64,
}

/// One generation of an evolution, for the fitness curves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenPoint {
    /// Generation, from 1 (as `log.csv` counts).
    pub generation: u32,
    /// Highest fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
    /// The post-evaluation score of the generation's champion, if any.
    pub champion: Option<f64>,
}

/// `v` rounded to `decimals` places, so the frames carry no more digits than the page shows
/// (NaN and infinities stay, and are written `null`: JSON has not them).
fn round(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    if v.is_finite() { (v * scale).round() / scale } else { v }
}

/// One simulated step as the page reads it: pose (mm, degrees), readings, wheels, contact,
/// zone visits and, with a caster, the ray lengths (mm, sensor by sensor).
#[derive(Debug, Serialize)]
struct StepJson {
    step: u64,
    time_s: f64,
    x: f64,
    y: f64,
    h: f64,
    ir: [u16; IR_COUNT],
    l: i32,
    r: i32,
    hit: bool,
    zones: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    rays: Option<Vec<f32>>,
}

impl StepJson {
    fn new(r: &StepRecord, rays: Option<&RayCaster>) -> Self {
        Self {
            step: r.step,
            time_s: round(r.time_s, 1),
            x: round(r.pose.x_mm, 2),
            y: round(r.pose.y_mm, 2),
            h: round(r.pose.heading_rad.to_degrees(), 2),
            ir: r.proximity,
            l: r.units.0,
            r: r.units.1,
            hit: r.hit,
            zones: r.zone_visits,
            rays: rays.map(|c| c.lengths_mm(&r.pose).iter().map(|&l| round(f64::from(l), 1) as f32).collect()),
        }
    }
}

/// One robot of a team as the page draws it, a JSON array: `[x_mm, y_mm, heading_deg, hit]`
/// (hit: 1 in contact, else 0; 1 decimal), then, for the first [`RAYED_ROBOTS`], its ray
/// lengths (mm, sensor by sensor, cut by the world and by the other robots' bodies) and its
/// 8 readings.
#[derive(Debug)]
struct MemberJson {
    pose: [f64; 3],
    hit: bool,
    rays: Option<(Vec<f32>, [u16; IR_COUNT])>,
}

impl Serialize for MemberJson {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(if self.rays.is_some() { 6 } else { 4 }))?;
        for v in self.pose {
            seq.serialize_element(&v)?;
        }
        seq.serialize_element(&u8::from(self.hit))?;
        if let Some((rays, ir)) = &self.rays {
            seq.serialize_element(rays)?;
            seq.serialize_element(ir)?;
        }
        seq.end()
    }
}

/// A team at one step: the step (the latest of its robots': a halted robot keeps its last)
/// and every robot, robot 0 first.
#[derive(Debug, Serialize)]
struct TeamJson {
    step: u64,
    robots: Vec<MemberJson>,
}

impl TeamJson {
    fn new(robots: &[StepRecord], rays: Option<&RayCaster>) -> Self {
        let poses: Vec<Pose> = robots.iter().map(|r| r.pose).collect();
        let members = robots
            .iter()
            .enumerate()
            .map(|(i, r)| MemberJson {
                pose: [round(r.pose.x_mm, 1), round(r.pose.y_mm, 1), round(r.pose.heading_rad.to_degrees(), 1)],
                hit: r.hit,
                rays: rays.filter(|_| i < RAYED_ROBOTS).map(|c| (rays_among(c, &poses, i), r.proximity)),
            })
            .collect();
        Self { step: robots.iter().map(|r| r.step).max().unwrap_or(0), robots: members }
    }
}

/// Robot `i`'s ray lengths among `poses` (mm, 1 decimal, sensor by sensor): each cut by the
/// world (the caster's), then by the nearest other robot's body in its way, a disc as the
/// team's sensors see it.
fn rays_among(caster: &RayCaster, poses: &[Pose], i: usize) -> Vec<f32> {
    let segments = caster.segments_mm(&poses[i]);
    if segments.is_empty() {
        return caster.lengths_mm(&poses[i]).to_vec();
    }
    let radius_mm = f64::from(caster.body().radius_mm());
    let reach_mm = 2.0 * radius_mm + f64::from(caster.range_mm());
    let me = poses[i];
    let near: Vec<(f64, f64)> = poses
        .iter()
        .enumerate()
        .filter(|&(k, p)| k != i && math::hypot(p.x_mm - me.x_mm, p.y_mm - me.y_mm) < reach_mm)
        .map(|(_, p)| (p.x_mm, p.y_mm))
        .collect();
    segments
        .iter()
        .map(|&[x0, y0, x1, y1]| {
            let (x0, y0) = (f64::from(x0), f64::from(y0));
            let (dx, dy) = (f64::from(x1) - x0, f64::from(y1) - y0);
            let length = math::hypot(dx, dy);
            let mut cut = length;
            if length > 0.0 {
                let (ux, uy) = (dx / length, dy / length);
                for &(cx, cy) in &near {
                    cut = cut.min(ray_to_disc(x0 - cx, y0 - cy, ux, uy, radius_mm).unwrap_or(cut));
                }
            }
            round(cut, 1) as f32
        })
        .collect()
}

/// How far a ray from `(ox, oy)` (relative to a disc's centre) along the unit `(ux, uy)`
/// goes before it meets the disc of `radius`: 0 from inside it, `None` if it misses.
fn ray_to_disc(ox: f64, oy: f64, ux: f64, uy: f64, radius: f64) -> Option<f64> {
    let c = ox * ox + oy * oy - radius * radius;
    if c <= 0.0 {
        return Some(0.0);
    }
    let b = ox * ux + oy * uy;
    let d = b * b - c;
    (b < 0.0 && d >= 0.0).then(|| -b - d.sqrt())
}

/// The messages of the WebSocket, each a JSON object whose `type` says which.
#[derive(Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum Message<'a> {
    /// The robot now (robot 0 of a team), and a team's every robot.
    Live {
        now: StepJson,
        #[serde(skip_serializing_if = "Option::is_none")]
        team: Option<TeamJson>,
    },
    /// A whole episode to animate: robot 0's steps, and a team's every robot step by step.
    Replay {
        label: &'a str,
        steps: Vec<StepJson>,
        #[serde(skip_serializing_if = "Option::is_none")]
        team: Option<Vec<TeamJson>>,
    },
    /// The fitness curves: `[generation, best, mean, champion]` per generation.
    Gens { rows: Vec<(u32, f64, f64, Option<f64>)> },
    /// The real robot's step.
    Drive {
        step: u64,
        time_s: f64,
        ir: [u16; IR_COUNT],
        l: i32,
        r: i32,
        retries: u64,
        timeouts: u64,
        late: u64,
        ticks: u64,
        skipped: u64,
        jitter_ms: f64,
    },
    /// STOP was received.
    Stopping,
}

impl Message<'_> {
    fn json(&self) -> String {
        script_json(self)
    }
}

/// `{"type":"live","now":{...}}`: the robots now (`sim`, `run`, `fake-khepera`), robot 0
/// first: `now` is robot 0's step (pose, readings, wheels, contact, zone visits, rays); with
/// more than one robot, `"team":{"step":S,"robots":[[x,y,h,hit(,rays,ir)],...]}` too (see
/// [`RAYED_ROBOTS`]). Nothing to show (no robot): `None`.
pub fn live_json(robots: &[StepRecord], rays: Option<&RayCaster>) -> Option<String> {
    let first = robots.first()?;
    Some(Message::Live { now: StepJson::new(first, rays), team: team_json(robots, rays) }.json())
}

/// The `team` of a frame of more than one robot.
fn team_json(robots: &[StepRecord], rays: Option<&RayCaster>) -> Option<TeamJson> {
    (robots.len() > 1).then(|| TeamJson::new(robots, rays))
}

/// `{"type":"replay", ...}`: a whole episode to animate (the current champion of `evolve`),
/// one frame a step, each every robot robot 0 first: `steps` are robot 0's, and a team's
/// frames are in `team`, one per step (as in [`live_json`]).
pub fn replay_json(label: &str, frames: &[Vec<StepRecord>], rays: Option<&RayCaster>) -> String {
    let steps = frames.iter().filter_map(|f| f.first()).map(|r| StepJson::new(r, rays)).collect();
    let team = frames.iter().any(|f| f.len() > 1).then(|| frames.iter().map(|f| TeamJson::new(f, rays)).collect());
    Message::Replay { label, steps, team }.json()
}

/// `{"type":"gens", ...}`: the fitness curves so far, one `[generation, best, mean,
/// champion]` per generation (4 decimals; `null` for no champion).
pub fn gens_json(points: &[GenPoint]) -> String {
    let rows = points
        .iter()
        .map(|p| (p.generation, round(p.best, 4), round(p.mean, 4), p.champion.map(|c| round(c, 4))))
        .collect();
    Message::Gens { rows }.json()
}

/// `{"type":"drive", ...}`: the real robot's step.
pub fn drive_json(d: &DriveFrame) -> String {
    Message::Drive {
        step: d.step,
        time_s: round(d.time_s, 3),
        ir: d.proximity,
        l: d.units.0,
        r: d.units.1,
        retries: d.retries,
        timeouts: d.timeouts,
        late: d.late_ticks,
        ticks: d.ticks,
        skipped: d.skipped_ticks,
        jitter_ms: round(d.worst_jitter_ms, 1),
    }
    .json()
}

/// `{"type":"stopping"}`: the answer to STOP on the WebSocket.
pub fn stopping_json() -> String {
    Message::Stopping.json()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Pose;

    #[test]
    fn frames_are_json_without_nan() {
        let r = StepRecord {
            step: 3,
            time_s: 0.3,
            pose: Pose { x_mm: f64::NAN, y_mm: 1.0, heading_rad: 0.5 },
            proximity: [1, 2, 3, 4, 5, 6, 7, 8],
            units: (4, -4),
            hit: true,
            zone_visits: 2,
            zones_entered: Vec::new(),
        };
        let j = live_json(std::slice::from_ref(&r), None);
        assert_eq!(
            j.as_deref().expect("a frame"),
            "{\"type\":\"live\",\"now\":{\"step\":3,\"time_s\":0.3,\"x\":null,\"y\":1.0,\"h\":28.65,\
             \"ir\":[1,2,3,4,5,6,7,8],\"l\":4,\"r\":-4,\"hit\":true,\"zones\":2}}"
        );
        let g = gens_json(&[GenPoint { generation: 1, best: 0.5, mean: 0.123456, champion: None }]);
        assert_eq!(g, "{\"type\":\"gens\",\"rows\":[[1,0.5,0.1235,null]]}");
        assert_eq!(stopping_json(), "{\"type\":\"stopping\"}");
        assert!(replay_json("a</script>", &[vec![r]], None).contains("a\\u003c/script\\u003e"));
    }

    fn at(x_mm: f64, hit: bool) -> StepRecord {
        StepRecord {
            step: 4,
            hit,
            zone_visits: 1,
            ..StepRecord::start(Pose { x_mm, y_mm: 500.0, heading_rad: 0.0 }, [0, 0, 900, 0, 0, 0, 0, 0])
        }
    }

    #[test]
    fn a_team_frame_carries_every_robot_and_robot_0_as_a_lone_frame_does() {
        let world = crate::world::parse_bytes("t.world", b"arena 1000 1000\n").expect("world").0;
        let body = crate::sim::Body::new(crate::sim::Model::KheperaII);
        let gap_mm = 20.0;
        let ahead = 300.0 + 2.0 * f64::from(body.radius_mm()) + gap_mm;
        let caster = RayCaster::new(&world, body, 50.0);
        // Robot 1 right ahead of robot 0, robot 2 far off and in contact.
        let team = [at(300.0, false), at(ahead, false), at(800.0, true)];
        let parse = |j: Option<String>| serde_json::from_str::<serde_json::Value>(&j.expect("a frame")).expect("JSON");
        let frame = parse(live_json(&team, Some(&caster)));
        let lone = parse(live_json(&team[..1], Some(&caster)));
        assert_eq!(frame["now"], lone["now"], "robot 0 as alone");
        assert!(lone.get("team").is_none(), "a lone robot's frame is unchanged");
        assert_eq!(frame["team"]["step"], 4);
        let robots = frame["team"]["robots"].as_array().expect("robots");
        assert_eq!(robots.len(), 3);
        assert_eq!(robots[2].as_array().expect("robot 2")[..4], [800.0, 500.0, 0.0, 1.0]);
        assert_eq!(robots[0][3], 0);
        for r in robots {
            assert_eq!(r[4].as_array().expect("rays").len(), DRAWN_RAYS);
            assert_eq!(r[5], serde_json::json!([0, 0, 900, 0, 0, 0, 0, 0]));
        }
        // Robot 0's front rays stop at robot 1's body, which the world's caster alone
        // does not see; its back rays and robot 2's reach the full 50 mm.
        let middle = crate::sim::sensor::RAYS / 2;
        let ray =
            |robot: usize, k: usize| robots[robot][4][k * crate::sim::sensor::RAYS + middle].as_f64().expect("ray");
        for k in [2, 3] {
            assert!(ray(0, k) > gap_mm - 5.0 && ray(0, k) < gap_mm + 5.0, "sensor {k}: {}", ray(0, k));
            assert_eq!(lone["now"]["rays"][k * crate::sim::sensor::RAYS + middle], 50.0);
        }
        assert_eq!((ray(0, 6), ray(2, 2)), (50.0, 50.0));
        // Robot 1 sees robot 0 behind it.
        assert!(ray(1, 6) < 30.0, "{}", ray(1, 6));
    }

    #[test]
    fn a_swarm_frame_carries_rays_for_its_first_robots_only() {
        let swarm: Vec<StepRecord> = (0..RAYED_ROBOTS + 2).map(|i| at(i as f64, false)).collect();
        let world = crate::world::parse_bytes("t.world", b"arena 1000 1000\n").expect("world").0;
        let caster = RayCaster::new(&world, crate::sim::Body::new(crate::sim::Model::KheperaII), 50.0);
        let frame: serde_json::Value =
            serde_json::from_str(&live_json(&swarm, Some(&caster)).expect("a frame")).expect("JSON");
        let lengths: Vec<usize> = frame["team"]["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| r.as_array().expect("robot").len())
            .collect();
        assert_eq!(lengths, [[6].repeat(RAYED_ROBOTS), vec![4, 4]].concat());
        let replay: serde_json::Value =
            serde_json::from_str(&replay_json("t", &[swarm[..2].to_vec(), swarm[..2].to_vec()], None)).expect("JSON");
        assert_eq!(
            (replay["steps"].as_array().map(Vec::len), replay["team"].as_array().map(Vec::len)),
            (Some(2), Some(2))
        );
        assert_eq!(replay["team"][1]["robots"][1].as_array().map(Vec::len), Some(4), "no caster, no rays");
    }
}
