//! What the live view shows, as data and as the JSON messages the page reads. Pure.
//!
//! The simulation side hands over plain copies ([`StepRecord`], [`DriveFrame`],
//! [`GenPoint`]); the IR rays are cast here, on the view's thread, from the pose alone, so
//! the simulation does no work for a picture nobody may be looking at.

use serde::Serialize;

use crate::render::replay::script_json;
use crate::robot::IR_COUNT;
use crate::sim::episode::StepRecord;
pub use crate::sim::rays::{DRAWN_RAYS, RayCaster};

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

/// The messages of the WebSocket, each a JSON object whose `type` says which.
#[derive(Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum Message<'a> {
    /// The robot now.
    Live { now: StepJson },
    /// A whole episode to animate.
    Replay { label: &'a str, steps: Vec<StepJson> },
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

/// `{"type":"live", ...}`: the robot now (`sim`, `run`, `fake-khepera`).
pub fn live_json(r: &StepRecord, rays: Option<&RayCaster>) -> String {
    Message::Live { now: StepJson::new(r, rays) }.json()
}

/// `{"type":"replay", ...}`: a whole episode to animate (the current champion of `evolve`).
pub fn replay_json(label: &str, records: &[StepRecord], rays: Option<&RayCaster>) -> String {
    Message::Replay { label, steps: records.iter().map(|r| StepJson::new(r, rays)).collect() }.json()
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
        let j = live_json(&r, None);
        assert_eq!(
            j,
            "{\"type\":\"live\",\"now\":{\"step\":3,\"time_s\":0.3,\"x\":null,\"y\":1.0,\"h\":28.65,\
             \"ir\":[1,2,3,4,5,6,7,8],\"l\":4,\"r\":-4,\"hit\":true,\"zones\":2}}"
        );
        let g = gens_json(&[GenPoint { generation: 1, best: 0.5, mean: 0.123456, champion: None }]);
        assert_eq!(g, "{\"type\":\"gens\",\"rows\":[[1,0.5,0.1235,null]]}");
        assert_eq!(stopping_json(), "{\"type\":\"stopping\"}");
        assert!(replay_json("a</script>", &[r], None).contains("a\\u003c/script\\u003e"));
    }
}
