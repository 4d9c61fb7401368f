//! A real robot's steps as step records, so that [`super::EpisodeMeter`] measures them as it
//! measures the simulator's. A Khepera reports neither its pose nor its contacts over the
//! serial line; what it does report stands in for them:
//!
//! - **pose:** dead reckoning from the position counters (`H`, encoder pulses of 1/12 mm):
//!   each step's wheel travel drives the exact arc of the differential-drive kinematics from
//!   the last pose, starting at the pose the robot was put at. Wheel slip is not counted by
//!   the encoders, so the estimate drifts; a robot pressing against a wall whose wheels go
//!   on turning (as the fake robot's do) is estimated to move on.
//! - **hit:** a step is a hit when a reading is saturated (≥ [`SATURATED_RAW`]: something
//!   is touching, or all but touching, that sensor) or a wheel is stalled against its
//!   command ([`stalled`]).

use crate::robot::{IR_RAW_MAX, PULSE_MM, ProximityRaw, UNIT_MM_PER_S};
use crate::sim::Pose;
use crate::sim::episode::StepRecord;
use crate::sim::kinematics::DeadReckoning;

/// A reading this high is saturated: the sensor's 10-bit maximum.
pub const SATURATED_RAW: u16 = IR_RAW_MAX;

/// A wheel is stalled when, in a step, it turned less than this share of what its command
/// asks for.
pub const STALL_SHARE: f64 = 0.25;

/// Encoder pulses a wheel turns per second at one pulse unit of speed (1 pulse per 10 ms).
const PULSES_PER_UNIT_S: f64 = UNIT_MM_PER_S / PULSE_MM;

/// Why a step counts as a hit on the robot (both may hold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HitSigns {
    /// A reading was saturated.
    pub saturated: bool,
    /// A wheel was stalled against its command.
    pub stalled: bool,
}

impl HitSigns {
    /// The signs of a step whose readings were `raw`, whose wheels were commanded `units`
    /// (pulse units, left and right) after `before` the step before, and turned
    /// `turned_pulses` during the step of `step_s` seconds.
    pub fn of(
        raw: &ProximityRaw,
        units: (i32, i32),
        before: (i32, i32),
        turned_pulses: (f64, f64),
        step_s: f64,
    ) -> Self {
        Self {
            saturated: raw.iter().any(|&r| r >= SATURATED_RAW),
            stalled: stalled(units.0, before.0, turned_pulses.0, step_s)
                || stalled(units.1, before.1, turned_pulses.1, step_s),
        }
    }

    /// Whether the step counts as a hit.
    pub fn hit(self) -> bool {
        self.saturated || self.stalled
    }
}

/// Whether a wheel commanded `command` pulse units in a step (and `before` in the step
/// before) stalled: it turned, in the command's direction, less than [`STALL_SHARE`] of what
/// the smaller of the two commands would turn it in `step_s`. Only a wheel commanded the
/// same way two steps running is judged, so the motor's start-up from rest or a reversal
/// (the motors' lag) is not taken for a stall.
pub fn stalled(command: i32, before: i32, turned_pulses: f64, step_s: f64) -> bool {
    if command == 0 || command.signum() != before.signum() {
        return false;
    }
    let expected = f64::from(command.unsigned_abs().min(before.unsigned_abs())) * PULSES_PER_UNIT_S * step_s;
    turned_pulses * f64::from(command.signum()) < STALL_SHARE * expected
}

/// A real robot's steps from its position counters ([`DeadReckoning`]) and readings.
#[derive(Debug, Clone)]
pub struct Odometry {
    reckoning: DeadReckoning,
    units: (i32, i32),
    step: u64,
    step_s: f64,
}

/// One real-robot step: its record and why it is a hit, if it is one.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotStep {
    /// The record: the estimated pose, the readings, the speeds sent, `hit` from the signs.
    pub record: StepRecord,
    /// The hit's signs.
    pub signs: HitSigns,
}

impl Odometry {
    /// Start at `start` (where the robot was put), wheels `wheel_base_mm` apart, the
    /// counters reading `counters` before any motion; each step lasts `step_s` seconds.
    pub fn new(start: Pose, wheel_base_mm: f64, counters: (i32, i32), step_s: f64) -> Self {
        Self { reckoning: DeadReckoning::new(start, wheel_base_mm, Some(counters)), units: (0, 0), step: 0, step_s }
    }

    /// The start's record (step 0, before any motion; no readings).
    pub fn start_record(&self) -> StepRecord {
        StepRecord::start(self.reckoning.pose(), [0; 8])
    }

    /// The next step: the readings `raw` it began with, the speeds `units` sent, and the
    /// counters `counters` read at its end. The counters wrap as the robot's 32-bit ones do.
    pub fn step(&mut self, raw: ProximityRaw, units: (i32, i32), counters: (i32, i32)) -> RobotStep {
        let turned = self.reckoning.update(counters);
        let signs = HitSigns::of(&raw, units, self.units, turned, self.step_s);
        self.units = units;
        self.step += 1;
        let record = StepRecord {
            step: self.step,
            time_s: self.step as f64 * self.step_s,
            pose: self.reckoning.pose(),
            proximity: raw,
            units,
            hit: signs.hit(),
            zone_visits: 0,
            zones_entered: Vec::new(),
        };
        RobotStep { record, signs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::STEP_S;

    const START: Pose = Pose { x_mm: 100.0, y_mm: 200.0, heading_rad: 0.0 };

    #[test]
    fn counters_drive_the_pose() {
        let mut o = Odometry::new(START, 53.0, (1000, -5), STEP_S);
        assert_eq!(o.start_record().pose, START);
        // 10 units for 100 ms: 100 pulses, 8.33 mm straight ahead.
        let s = o.step([0; 8], (10, 10), (1100, 95));
        assert!((s.record.pose.x_mm - 100.0 - 100.0 * PULSE_MM).abs() < 1e-9, "{s:?}");
        assert!((s.record.pose.y_mm - 200.0).abs() < 1e-9 && s.record.pose.heading_rad == 0.0);
        assert_eq!((s.record.step, s.record.units, s.record.hit), (1, (10, 10), false));
        // Opposite wheels: a turn on the spot, counter-clockwise for right ahead.
        let s = o.step([0; 8], (-5, 5), (1050, 145));
        let turn = 2.0 * 50.0 * PULSE_MM / 53.0;
        assert!((s.record.pose.heading_rad - turn).abs() < 1e-9, "{s:?}");
        assert!((s.record.pose.x_mm - 100.0 - 100.0 * PULSE_MM).abs() < 1e-9, "the centre stays");
        // The counters wrap past i32::MAX as the robot's do.
        let mut w = Odometry::new(START, 53.0, (i32::MAX - 40, 0), STEP_S);
        let s = w.step([0; 8], (10, 0), (i32::MIN + 59, 0));
        assert!(s.record.pose.heading_rad < 0.0 && s.record.pose.x_mm > START.x_mm, "{s:?}");
    }

    #[test]
    fn a_saturated_reading_or_a_stalled_wheel_is_a_hit() {
        let mut o = Odometry::new(START, 53.0, (0, 0), STEP_S);
        let mut raw = [0u16; 8];
        raw[2] = 1023;
        assert_eq!(o.step(raw, (10, 10), (100, 100)).signs, HitSigns { saturated: true, stalled: false });
        // Commanded ahead two steps running, the left wheel turns 20 of 100 pulses: stalled.
        let s = o.step([0; 8], (10, 10), (120, 200));
        assert_eq!(s.signs, HitSigns { saturated: false, stalled: true });
        assert!(s.record.hit);
        // Turning backwards against a forward command is stalled too; 30 of 100 is not.
        assert!(stalled(10, 10, -40.0, STEP_S));
        assert!(!stalled(10, 10, 30.0, STEP_S));
        // Starting from rest, reversing or standing is never a stall (the motors' lag).
        assert!(!stalled(10, 0, 0.0, STEP_S) && !stalled(10, -10, 0.0, STEP_S) && !stalled(0, 10, 0.0, STEP_S));
        // Speeding up is judged against the smaller command: 5 units, 50 pulses.
        assert!(!stalled(10, 5, 13.0, STEP_S) && stalled(10, 5, 12.0, STEP_S));
        // Backwards works alike.
        assert!(stalled(-10, -10, -10.0, STEP_S) && !stalled(-10, -10, -90.0, STEP_S));
    }
}
