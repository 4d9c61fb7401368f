//! The fit: from a [`Recording`] to the robot's own sensor units, wheel gains and lag.
//!
//! **Sensors.** The wall's prediction for each recorded pose comes from the simulator
//! itself: a world with one long flat wall, the base robot's ideal sensor model (its curve,
//! no noise, [`SensorUnits::IDEAL`](crate::sim::sensor::SensorUnits::IDEAL)) read at the
//! pose the counters give (dead reckoning from the start, [`DeadReckoning`]). The start's
//! gap to the wall ("about 1 cm") and heading error are unknown, and so is the heading each
//! full turn drifted by (the wheels slip, and the counters do not see it): they are found
//! by a small search (a grid, then a pattern search), each candidate scored by the
//! residuals of the best per-sensor lines through it. For each sensor,
//! `reading = gain · prediction + offset` by least squares, first unweighted, then each
//! reading weighted by its noise (the floor's, plus a part growing with the signal, both
//! measured); readings near the 10-bit ceiling are left out (their noise may be clipped),
//! as are predictions the model itself saturates.
//!
//! **Wheels.** In steady state (at least [`SETTLE_S`] after a speed change) a wheel at
//! speed `v` turns `gain · v` pulses per 10 ms: the gain is the least-squares ratio of the
//! counted pulses to the commanded ones over every steady interval.
//!
//! **Lag.** After a speed change from `v₀` to `u` (pulse units) a first-order wheel (see
//! [`crate::sim::motors::respond`]) has, once settled, counted `gain · (u − v₀) · τ / 10 ms`
//! pulses fewer than an instant one: τ is the least-squares ratio of the counted deficit to
//! `gain · (u − v₀) / 10 ms`, over every change with [`SETTLE_S`] of steady speed before and
//! after it. It is measured if it is well below [`SETTLE_S`] (a Khepera's is tens of ms).

use rand::SeedableRng;

use super::procedure::{Recording, Sample, SpeedCommand, Stage};
use crate::math;
use crate::robot::{IR_COUNT, IR_RAW_MAX, ProximityRaw, SPEED_UNIT_S};
use crate::sim::kinematics::DeadReckoning;
use crate::sim::kinematics::{Pose, wrap_angle};
use crate::sim::motors::Motors;
use crate::sim::sensor::{GeometricIr, IrNoise, SensorModel};
use crate::sim::{Body, IrSpec, RobotSpec, Scene, SimRng};
use crate::world::{Point, Wall, World};

/// Time after a speed change before a wheel counts as steady, s (ten time constants of a
/// 40 ms motor).
pub const SETTLE_S: f64 = 0.4;

/// Readings at or above this (raw) are left out of the first fit: near the ceiling the
/// noise may have been clipped. The second fit leaves out those the first one places there.
pub const NEAR_CEILING_RAW: f64 = 900.0;

/// A sensor needs at least this many readings where the model predicts at least
/// [`SIGNAL_RAW`], else it did not see the wall.
pub const MIN_WALL_READINGS: usize = 10;

/// A prediction this high (raw) counts as the wall seen.
pub const SIGNAL_RAW: f64 = 20.0;

/// The search's range of start gaps (mm between the body and the wall).
pub const GAP_RANGE_MM: (f64, f64) = (0.0, 50.0);

/// The search's range of start heading errors, degrees.
pub const HEADING_RANGE_DEG: (f64, f64) = (-15.0, 15.0);

/// The search's range of each full turn's heading drift, degrees.
pub const TURN_DRIFT_DEG: f64 = 8.0;

/// A point of a sensor's plot: within this of facing the wall, degrees.
pub const FACING_DEG: f64 = 10.0;

/// Where the fit's wall is: its face along y = this, mm, the robot below it.
const WALL_FACE_Y_MM: f64 = 1000.0;

/// The start's x, mm: far from the wall's ends.
const START_X_MM: f64 = 2000.0;

/// One sensor's fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFit {
    /// `reading = gain · model + offset`: the gain.
    pub gain: f64,
    /// The offset, raw.
    pub offset_raw: f64,
    /// RMS of the fit's residuals, raw.
    pub rms_raw: f64,
    /// Readings fitted.
    pub readings: usize,
    /// Mean reading in open space, raw.
    pub floor_raw: f64,
    /// Standard deviation of the readings in open space, raw.
    pub floor_noise_raw: f64,
}

/// One sensor's readings against distance, for a picture: the readings taken with the
/// sensor within [`FACING_DEG`] of facing the wall, and the fitted model of a sensor facing
/// it squarely.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorPlot {
    /// (distance from the sensor to the wall, mm; reading, raw).
    pub readings: Vec<(f64, f64)>,
    /// (distance, mm; fitted model, raw), every millimetre.
    pub model: Vec<(f64, f64)>,
}

/// What the fit found.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Each sensor's fit, Khepera order.
    pub sensors: [SensorFit; IR_COUNT],
    /// Wheel gains (left, right): counted pulses per commanded pulse in steady state.
    pub wheel_gain: [f64; 2],
    /// The motors' time constant, s.
    pub time_constant_s: f64,
    /// The gap between the body and the wall at the start, mm (found by the search).
    pub start_gap_mm: f64,
    /// How far the start heading was from facing the wall squarely, degrees (counter-clockwise).
    pub start_heading_deg: f64,
    /// Steps the procedure took.
    pub steps: usize,
    /// Seconds it took, on the robot's clock.
    pub duration_s: f64,
    /// Readings against distance, Khepera order.
    pub plots: [SensorPlot; IR_COUNT],
}

/// Why the recording cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The base robot reads tables, not a curve.
    #[error(
        "the base robot's sensors follow sampled tables: calibrate fits a geometric curve's units; \
         use a robot file with `ir geometric` as --base"
    )]
    NotGeometric,
    /// The recording lacks what the fit needs (it was cut short).
    #[error("the recording is incomplete: {0}")]
    Incomplete(&'static str),
    /// A sensor's readings do not follow the wall.
    #[error(
        "sensor {sensor} does not respond to the wall ({readings} readings where the model sees it, gain {gain:.3}): \
         it may be covered, dirty or broken; clean it and start again"
    )]
    Blind {
        /// The sensor, Khepera order.
        sensor: usize,
        /// Readings where the model sees the wall.
        readings: usize,
        /// The gain its fit gave.
        gain: f64,
    },
}

impl Calibration {
    /// `base` with the measured sensor gains, offsets and noise scales, wheel gains and time
    /// constant (rounded to what the measurement resolves: gains to 0.001, offsets to 0.1 raw,
    /// noise scales to 0.01, wheel gains to 0.0001, the time constant to 1 ms).
    /// A sensor's noise scale is [`noise_scale`] (without noise in the base, the scales stay).
    pub fn apply(&self, base: &RobotSpec) -> RobotSpec {
        // Rounded through their decimal text, so the file says 0.97, not 0.9700000000000001.
        let round = |v: f64, decimals: usize| format!("{v:.decimals$}").parse::<f64>().unwrap_or(v);
        let mut spec = base.clone();
        for (s, fit) in self.sensors.iter().enumerate() {
            spec.sensors.gain[s] = round(fit.gain, 3) as f32;
            spec.sensors.offset_raw[s] = round(fit.offset_raw, 1) as f32;
            if let Some(k) = noise_scale(fit.floor_raw, fit.floor_noise_raw, &base.ir_noise) {
                spec.sensors.noise[s] = round(k, 2) as f32;
            }
        }
        spec.motors =
            Motors { gain: self.wheel_gain.map(|g| round(g, 4)), time_constant_s: round(self.time_constant_s, 3) };
        spec
    }
}

/// The scale of `noise` (the model's) that gives a sensor reading `floor_raw` in open space the
/// standard deviation `floor_sd_raw` measured there: the sd of `o · (1 + k·r·u) + k·a`, with u
/// uniform in ±1 and a in [lo, hi], is k · √(r²o²/3 + (hi − lo)²/12). `None` when the model has
/// no noise or the measurement is not a number; at most 10.
pub fn noise_scale(floor_raw: f64, floor_sd_raw: f64, noise: &IrNoise) -> Option<f64> {
    let (r, width) = (f64::from(noise.relative), f64::from(noise.additive_max_raw - noise.additive_min_raw));
    let model_sd = (r * r * floor_raw * floor_raw / 3.0 + width * width / 12.0).sqrt();
    (model_sd > 0.0 && floor_sd_raw.is_finite()).then(|| (floor_sd_raw / model_sd).clamp(0.0, 10.0))
}

/// Fit `recording`, made on a robot whose sensors and body `base` describes.
///
/// # Errors
/// See [`FitError`].
pub fn fit(recording: &Recording, base: &RobotSpec) -> Result<Calibration, FitError> {
    let IrSpec::Geometric(curve) = base.ir else { return Err(FitError::NotGeometric) };
    let samples = &recording.samples;
    if samples.len() < 2 || recording.commands.is_empty() {
        return Err(FitError::Incomplete("no motion recorded"));
    }
    let floor: Vec<&Sample> = samples.iter().filter(|s| s.stage == Stage::Floor).collect();
    if floor.len() < 2 {
        return Err(FitError::Incomplete("no readings in open space"));
    }
    let body = Body::new(base.model);
    let wall = WallModel::new(body, GeometricIr::new(curve, IrNoise::NONE));
    let track = Track::new(samples, f64::from(wall.body.wheel_base_mm));
    let raws: Vec<ProximityRaw> = samples.iter().map(|s| s.raw).collect();
    let predict = |p: &[f64]| wall.predictions(&track.poses(&wall, p));

    let floor_stats: [(f64, f64); IR_COUNT] = std::array::from_fn(|s| {
        let values: Vec<f64> = floor.iter().map(|f| f64::from(f.raw[s])).collect();
        mean_sd(&values)
    });
    // First an unweighted fit, leaving out what reads near the ceiling.
    let unweighted = |s: usize| {
        let raws = &raws;
        move |i: usize| if f64::from(raws[i][s]) < NEAR_CEILING_RAW { 1.0 } else { 0.0 }
    };
    let score = |p: &[f64]| {
        let predictions = predict(p);
        (0..IR_COUNT).map(|s| line(&predictions, &raws, s, unweighted(s)).sse).sum::<f64>()
    };
    let first = search(&score, track.parameters(), None);
    // Then each reading weighted by its noise: the floor's, plus a part that grows with the
    // signal (measured from the first fit's residuals), so the many quiet readings far from
    // the wall count for what they are worth. What the first fit places near the ceiling is
    // left out, rather than what reads near it: chosen by the noisy reading, the readings
    // kept near the ceiling are those whose noise was negative, which would pull the fit.
    let first_predictions = predict(&first);
    let noise: [Noise; IR_COUNT] = std::array::from_fn(|s| {
        let l = line(&first_predictions, &raws, s, unweighted(s));
        Noise::measure(&first_predictions, &raws, s, l, floor_stats[s].1, unweighted(s))
    });
    // Each reading's weight is fixed by the first fit, so that no candidate of the search
    // gains by predicting noisier readings.
    let weights: Vec<[f64; IR_COUNT]> = first_predictions
        .iter()
        .zip(&raws)
        .map(|(p, r)| std::array::from_fn(|s| noise[s].weight(r[s], p[s])))
        .collect();
    let weighted = |s: usize| {
        let weights = &weights;
        move |i: usize| weights[i][s]
    };
    let score = |p: &[f64]| {
        let predictions = predict(p);
        (0..IR_COUNT).map(|s| line(&predictions, &raws, s, weighted(s)).sse).sum::<f64>()
    };
    let best = search(&score, track.parameters(), Some(&first));
    let (start_gap_mm, start_heading_deg) = (best[0], best[1]);
    let poses = track.poses(&wall, &best);
    let predictions = wall.predictions(&poses);
    let mut sensors =
        [SensorFit { gain: 0.0, offset_raw: 0.0, rms_raw: 0.0, readings: 0, floor_raw: 0.0, floor_noise_raw: 0.0 };
            IR_COUNT];
    for (s, fit) in sensors.iter_mut().enumerate() {
        let l = line(&predictions, &raws, s, weighted(s));
        let seen = predictions
            .iter()
            .zip(&raws)
            .filter(|(p, r)| f64::from(p[s]) >= SIGNAL_RAW && r[s] < IR_RAW_MAX && p[s] < IR_RAW_MAX)
            .count();
        if seen < MIN_WALL_READINGS || !(l.gain.is_finite() && l.gain > 0.05) {
            return Err(FitError::Blind { sensor: s, readings: seen, gain: l.gain });
        }
        let (floor_raw, floor_noise_raw) = floor_stats[s];
        *fit = SensorFit {
            gain: l.gain,
            offset_raw: l.offset,
            rms_raw: rms(&predictions, &raws, s, l, weighted(s)),
            readings: l.n,
            floor_raw,
            floor_noise_raw,
        };
    }

    let (wheel_gain, time_constant_s) = motors(samples, &recording.commands)?;
    let plots = std::array::from_fn(|s| wall.plot(s, &sensors[s], &poses, &raws));
    Ok(Calibration {
        sensors,
        wheel_gain,
        time_constant_s,
        start_gap_mm,
        start_heading_deg,
        steps: recording.steps(),
        duration_s: samples[samples.len() - 1].time_s - samples[0].time_s,
        plots,
    })
}

/// The ideal sensor model before one long flat wall.
struct WallModel {
    body: Body,
    ir: GeometricIr,
    scene: Scene,
    /// The model's own random generator: noise-free, it draws nothing.
    rng: std::cell::RefCell<SimRng>,
}

impl WallModel {
    fn new(body: Body, ir: GeometricIr) -> Self {
        let mut world = World::empty(2.0 * START_X_MM, WALL_FACE_Y_MM + 200.0);
        world.walls.push(Wall {
            a: Point::new(0.0, WALL_FACE_Y_MM + 10.0),
            b: Point::new(2.0 * START_X_MM, WALL_FACE_Y_MM + 10.0),
            thickness_mm: 20.0,
        });
        let scene = Scene::new(&world, body.scene_reach_mm(&ir));
        Self { body, ir, scene, rng: std::cell::RefCell::new(SimRng::seed_from_u64(0)) }
    }

    /// The start pose for a gap and a heading error.
    fn start(&self, gap_mm: f64, heading_deg: f64) -> Pose {
        Pose {
            x_mm: START_X_MM,
            y_mm: WALL_FACE_Y_MM - f64::from(self.body.radius_mm()) - gap_mm,
            heading_rad: std::f64::consts::FRAC_PI_2 + heading_deg.to_radians(),
        }
    }

    /// The world pose of `relative` (to the start) from `start`.
    fn place(start: &Pose, relative: &Pose) -> Pose {
        let (s, c) = math::sin_cos(start.heading_rad);
        Pose {
            x_mm: start.x_mm + c * relative.x_mm - s * relative.y_mm,
            y_mm: start.y_mm + s * relative.x_mm + c * relative.y_mm,
            heading_rad: wrap_angle(start.heading_rad + relative.heading_rad),
        }
    }

    /// The ideal readings at `pose`.
    fn predict(&self, pose: &Pose) -> ProximityRaw {
        let mut out = [0; IR_COUNT];
        // Beyond the range from the body's edge the model sees nothing.
        let clearance = WALL_FACE_Y_MM - pose.y_mm - f64::from(self.body.radius_mm());
        if clearance > f64::from(self.ir.range_mm()) + 1.0 {
            return out;
        }
        let mut rng = self.rng.borrow_mut();
        self.ir.proximity(&self.scene, &self.body, pose, &mut rng, &mut out);
        out
    }

    /// The ideal readings at every pose.
    fn predictions(&self, poses: &[Pose]) -> Vec<ProximityRaw> {
        poses.iter().map(|p| self.predict(p)).collect()
    }

    /// Sensor `s`'s position (world, mm) and facing (radians) at `pose`.
    fn sensor(&self, s: usize, pose: &Pose) -> (f64, f64, f64) {
        let sensor = &self.body.sensors[s];
        let (sin, cos) = math::sin_cos(pose.heading_rad);
        let (px, py) = (f64::from(sensor.position.x), f64::from(sensor.position.y));
        (
            pose.x_mm + cos * px - sin * py,
            pose.y_mm + sin * px + cos * py,
            pose.heading_rad + f64::from(sensor.direction_rad),
        )
    }

    /// Sensor `s`'s plot.
    fn plot(&self, s: usize, fit: &SensorFit, poses: &[Pose], raws: &[ProximityRaw]) -> SensorPlot {
        let reach = f64::from(self.ir.range_mm()) * 1.25;
        let readings = poses
            .iter()
            .zip(raws)
            .filter_map(|(pose, raw)| {
                let (_, y, facing) = self.sensor(s, pose);
                let off = wrap_angle(facing - std::f64::consts::FRAC_PI_2).to_degrees().abs();
                let distance = WALL_FACE_Y_MM - y;
                (off <= FACING_DEG && distance <= reach).then_some((distance, f64::from(raw[s])))
            })
            .collect();
        // The robot turned so that sensor `s` faces the wall (+y), moved so it is `d` away.
        let heading_rad = std::f64::consts::FRAC_PI_2 - f64::from(self.body.sensors[s].direction_rad);
        let model = (0..=reach as i32)
            .map(|d| {
                let d = f64::from(d);
                let at = Pose { x_mm: START_X_MM, y_mm: 0.0, heading_rad };
                let (_, y0, _) = self.sensor(s, &at);
                let pose = Pose { y_mm: WALL_FACE_Y_MM - d - y0, ..at };
                let v = fit.gain * f64::from(self.predict(&pose)[s]) + fit.offset_raw;
                (d, v.clamp(0.0, f64::from(IR_RAW_MAX)))
            })
            .collect();
        SensorPlot { readings, model }
    }
}

/// A weighted least-squares line `reading = gain · prediction + offset`.
#[derive(Debug, Clone, Copy)]
struct Line {
    gain: f64,
    offset: f64,
    /// Weighted sum of squared residuals.
    sse: f64,
    /// Readings used (weight above 0).
    n: usize,
}

/// The line through sensor `s`'s (prediction, reading) pairs, the i-th weighted by
/// `weight(i)` (0: left out), leaving out predictions the model itself saturated.
fn line(predictions: &[ProximityRaw], raws: &[ProximityRaw], s: usize, weight: impl Fn(usize) -> f64) -> Line {
    let (mut n, mut sw, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, (p, r)) in predictions.iter().zip(raws).enumerate() {
        let (x, y) = (f64::from(p[s]), f64::from(r[s]));
        let w = if p[s] >= IR_RAW_MAX { 0.0 } else { weight(i) };
        if w <= 0.0 {
            continue;
        }
        n += 1;
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
        syy += w * y * y;
    }
    if n == 0 {
        return Line { gain: f64::NAN, offset: f64::NAN, sse: 0.0, n };
    }
    let (vx, vxy, vy) = (sxx - sx * sx / sw, sxy - sx * sy / sw, syy - sy * sy / sw);
    if vx <= 1e-9 * sw {
        // Nothing but one prediction: no gain to fit; the scatter around the mean remains.
        return Line { gain: f64::NAN, offset: sy / sw, sse: vy.max(0.0), n };
    }
    let gain = vxy / vx;
    Line { gain, offset: (sy - gain * sx) / sw, sse: (vy - gain * vxy).max(0.0), n }
}

/// The RMS residual (raw, unweighted) of sensor `s`'s readings that `weight` keeps about `l`.
fn rms(predictions: &[ProximityRaw], raws: &[ProximityRaw], s: usize, l: Line, weight: impl Fn(usize) -> f64) -> f64 {
    let (mut n, mut sum) = (0usize, 0.0);
    for (i, (p, r)) in predictions.iter().zip(raws).enumerate() {
        let x = f64::from(p[s]);
        if p[s] < IR_RAW_MAX && weight(i) > 0.0 {
            n += 1;
            sum += (f64::from(r[s]) - l.gain * x - l.offset).powi(2);
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// A sensor's noise: the floor's variance, and the variance per squared raw of signal above
/// it, `var(reading) = floor_var + relative_var · signal²`.
#[derive(Debug, Clone, Copy)]
struct Noise {
    /// The line the signal is measured by.
    line: Line,
    floor_var: f64,
    relative_var: f64,
}

impl Noise {
    /// Measured from the residuals of `line` over the readings `keep` keeps, with the floor's
    /// standard deviation `floor_sd` (raw; at least 1, the readings' resolution).
    fn measure(
        predictions: &[ProximityRaw],
        raws: &[ProximityRaw],
        s: usize,
        line: Line,
        floor_sd: f64,
        keep: impl Fn(usize) -> f64,
    ) -> Self {
        let floor_var = floor_sd.max(1.0).powi(2);
        let (mut num, mut den) = (0.0, 0.0);
        for (i, (p, r)) in predictions.iter().zip(raws).enumerate() {
            let x = f64::from(p[s]);
            if p[s] >= IR_RAW_MAX || keep(i) <= 0.0 {
                continue;
            }
            let signal2 = (line.gain * x).powi(2);
            let e2 = (f64::from(r[s]) - line.gain * x - line.offset).powi(2);
            num += (e2 - floor_var) * signal2;
            den += signal2 * signal2;
        }
        let relative_var = if den > 0.0 { (num / den).clamp(1e-6, 1.0) } else { 1e-6 };
        let line = if line.gain.is_finite() { line } else { Line { gain: 1.0, offset: 0.0, ..line } };
        Self { line, floor_var, relative_var }
    }

    /// The weight of `raw` where the model predicts `prediction`: the inverse of its
    /// variance; 0 (left out) at the ceiling or where this line places it near there.
    fn weight(&self, raw: u16, prediction: u16) -> f64 {
        let signal = self.line.gain * f64::from(prediction);
        if raw >= IR_RAW_MAX || prediction >= IR_RAW_MAX || signal + self.line.offset >= NEAR_CEILING_RAW {
            0.0
        } else {
            1.0 / (self.floor_var + self.relative_var * signal * signal)
        }
    }
}

/// The parameters that minimise `score`, each within its bounds: from `from`, or from the
/// best point of a grid over the start's gap and heading (the others 0), a pattern search
/// (one parameter at a time, the steps halved when nothing improves) down to a fiftieth of
/// the first steps.
fn search(score: &impl Fn(&[f64]) -> f64, bounds: Vec<Bound>, from: Option<&[f64]>) -> Vec<f64> {
    let mut at: Vec<f64> = vec![0.0; bounds.len()];
    let mut best = f64::INFINITY;
    let mut scale = 1.0;
    if let Some(from) = from {
        at.copy_from_slice(from);
        best = score(&at);
        scale = 0.2;
    } else {
        let (lo, hi) = (bounds[0].lo, bounds[0].hi);
        let mut gap = lo;
        while gap <= hi {
            for heading in [-10.0, -5.0, 0.0, 5.0, 10.0] {
                let mut p = vec![0.0; bounds.len()];
                p[0] = gap;
                p[1] = heading;
                let v = score(&p);
                if v < best {
                    (best, at) = (v, p);
                }
            }
            gap += 2.5;
        }
    }
    while scale > 0.02 {
        let before = best;
        for (k, b) in bounds.iter().enumerate() {
            for sign in [1.0, -1.0] {
                let mut p = at.clone();
                p[k] = (p[k] + sign * scale * b.step).clamp(b.lo, b.hi);
                if p[k] == at[k] {
                    continue;
                }
                let v = score(&p);
                if v < best {
                    (best, at) = (v, p);
                    break;
                }
            }
        }
        if best >= before {
            scale /= 2.0;
        }
    }
    at
}

/// A parameter's range and first step.
#[derive(Debug, Clone, Copy)]
struct Bound {
    lo: f64,
    hi: f64,
    step: f64,
}

/// The robot's path from the counters, with what the counters cannot see: where it started
/// (the gap to the wall, the heading error) and how much each full turn's heading drifted
/// (the wheels slip a little, and a turn is long: a degree or two over a turn is usual). A
/// turn's drift grows through it and stays after it; with a turn's samples every 2°, every
/// sensor's sweep past the wall shows it.
struct Track {
    /// Dead-reckoned poses relative to the start.
    odometry: Vec<Pose>,
    /// For each sample, how far (0 to 1) through each turn it is.
    through: Vec<Vec<f64>>,
    turns: usize,
}

impl Track {
    fn new(samples: &[Sample], wheel_base_mm: f64) -> Self {
        let origin = Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 };
        let mut reckoning = DeadReckoning::new(origin, wheel_base_mm, None);
        let odometry: Vec<Pose> = samples
            .iter()
            .map(|s| {
                reckoning.update(s.counters);
                reckoning.pose()
            })
            .collect();
        // The turns: runs of Turn samples, each with its first and last index.
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for (i, s) in samples.iter().enumerate() {
            if s.stage != Stage::Turn {
                continue;
            }
            match runs.last_mut() {
                Some(run) if run.1 + 1 == i => run.1 = i,
                _ => runs.push((i, i)),
            }
        }
        let through = (0..samples.len())
            .map(|i| {
                runs.iter().map(|&(a, b)| ((i as f64 - a as f64 + 1.0) / (b - a + 1) as f64).clamp(0.0, 1.0)).collect()
            })
            .collect();
        Self { odometry, through, turns: runs.len() }
    }

    /// The parameters: the start's gap (mm) and heading error (degrees), then each turn's
    /// drift (degrees).
    fn parameters(&self) -> Vec<Bound> {
        let mut b = vec![
            Bound { lo: GAP_RANGE_MM.0, hi: GAP_RANGE_MM.1, step: 1.25 },
            Bound { lo: HEADING_RANGE_DEG.0, hi: HEADING_RANGE_DEG.1, step: 2.5 },
        ];
        b.extend((0..self.turns).map(|_| Bound { lo: -TURN_DRIFT_DEG, hi: TURN_DRIFT_DEG, step: 1.0 }));
        b
    }

    /// The world poses the parameters `p` give: each step's motion turned by the drift so
    /// far, from the start they place.
    fn poses(&self, wall: &WallModel, p: &[f64]) -> Vec<Pose> {
        let start = wall.start(p[0], p[1]);
        let mut out = Vec::with_capacity(self.odometry.len());
        let mut at = Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 };
        let mut previous = at;
        for (o, through) in self.odometry.iter().zip(&self.through) {
            let drift: f64 = through.iter().zip(&p[2..]).map(|(t, d)| t * d).sum::<f64>().to_radians();
            let (dx, dy) = (o.x_mm - previous.x_mm, o.y_mm - previous.y_mm);
            let (s, c) = math::sin_cos(drift);
            at = Pose {
                x_mm: at.x_mm + c * dx - s * dy,
                y_mm: at.y_mm + s * dx + c * dy,
                heading_rad: o.heading_rad + drift,
            };
            previous = *o;
            out.push(WallModel::place(&start, &at));
        }
        out
    }
}

/// Mean and standard deviation.
fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// A wheel's speed in a command.
fn speed(c: &SpeedCommand, wheel: usize) -> i32 {
    if wheel == 0 { c.left } else { c.right }
}

/// Pulses an instant wheel with gain 1 turns from `from_s` to `to_s` under `commands`.
fn commanded_pulses(commands: &[SpeedCommand], wheel: usize, from_s: f64, to_s: f64) -> f64 {
    let first = commands.partition_point(|c| c.time_s <= from_s);
    let mut at = from_s;
    let mut v = first.checked_sub(1).map_or(0, |i| speed(&commands[i], wheel));
    let mut pulses = 0.0;
    for c in commands[first..].iter().take_while(|c| c.time_s < to_s) {
        pulses += f64::from(v) * (c.time_s - at) / SPEED_UNIT_S;
        at = c.time_s;
        v = speed(c, wheel);
    }
    pulses + f64::from(v) * (to_s - at) / SPEED_UNIT_S
}

/// A wheel's counter in a sample.
fn counter(s: &Sample, wheel: usize) -> i32 {
    if wheel == 0 { s.counters.0 } else { s.counters.1 }
}

/// Wheel gains and the time constant (see the module documentation).
fn motors(samples: &[Sample], commands: &[SpeedCommand]) -> Result<([f64; 2], f64), FitError> {
    let mut gains = [0.0; 2];
    let (mut lag_num, mut lag_den) = (0.0, 0.0);
    for (wheel, wheel_gain) in gains.iter_mut().enumerate() {
        // (time, speed before, speed after) of every change of this wheel's command.
        let mut changes: Vec<(f64, i32, i32)> = Vec::new();
        let mut v = 0;
        for c in commands {
            if speed(c, wheel) != v {
                changes.push((c.time_s, v, speed(c, wheel)));
                v = speed(c, wheel);
            }
        }
        let last_change_before = |t: f64| changes.iter().rev().find(|c| c.0 < t).map(|c| c.0);
        let (mut num, mut den) = (0.0, 0.0);
        for pair in samples.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if last_change_before(b.time_s).is_some_and(|t| t > a.time_s - SETTLE_S) {
                continue;
            }
            let expected = commanded_pulses(commands, wheel, a.time_s, b.time_s);
            let counted = f64::from(counter(b, wheel).wrapping_sub(counter(a, wheel)));
            num += counted * expected;
            den += expected * expected;
        }
        if den <= 0.0 {
            return Err(FitError::Incomplete("no steady motion"));
        }
        let gain = num / den;
        *wheel_gain = gain;
        for (i, &(t, v0, u)) in changes.iter().enumerate() {
            let steady_before = i == 0 || changes[i - 1].0 <= t - SETTLE_S;
            let next = changes.get(i + 1).map_or(f64::INFINITY, |c| c.0);
            let Some(j) = samples.iter().rposition(|s| s.time_s <= t) else { continue };
            if !steady_before || t - samples[j].time_s > SETTLE_S {
                continue;
            }
            let slope = gain * f64::from(u - v0) / SPEED_UNIT_S;
            for m in samples[j..].iter().filter(|m| m.time_s >= t + SETTLE_S && m.time_s <= next) {
                let instant = gain * commanded_pulses(commands, wheel, samples[j].time_s, m.time_s);
                let counted = f64::from(counter(m, wheel).wrapping_sub(counter(&samples[j], wheel)));
                lag_num += (instant - counted) * slope;
                lag_den += slope * slope;
            }
        }
    }
    if lag_den <= 0.0 {
        return Err(FitError::Incomplete("no settled speed change"));
    }
    Ok((gains, (lag_num / lag_den).clamp(0.0, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_scale_inverts_the_models_floor_noise() {
        // The calibrated noise at a floor of 80: √(0.01 · 6400 / 3 + 22² / 12) = 7.84 raw.
        let n = IrNoise::CALIBRATED;
        let sd = (0.01 * 6400.0 / 3.0 + 22.0f64 * 22.0 / 12.0).sqrt();
        assert!((noise_scale(80.0, sd, &n).expect("noisy") - 1.0).abs() < 1e-6);
        assert!((noise_scale(80.0, 1.5 * sd, &n).expect("noisy") - 1.5).abs() < 1e-6);
        assert_eq!(noise_scale(80.0, 3.0, &IrNoise::NONE), None);
        assert_eq!(noise_scale(0.0, 1e9, &n), Some(10.0));
        // Sampling the model's own noise at scale 1.5 measures 1.5 (within sampling error).
        let mut rng = <crate::sim::SimRng as rand::SeedableRng>::seed_from_u64(3);
        let scaled = IrNoise { relative: 0.15, additive_min_raw: -15.0, additive_max_raw: 18.0 };
        let xs: Vec<f64> = (0..20_000).map(|_| f64::from(scaled.apply(80.0, rand::Rng::next_u64(&mut rng)))).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
        let k = noise_scale(80.0, sd, &n).expect("noisy");
        assert!((k - 1.5).abs() < 0.03, "{k}");
    }

    #[test]
    fn a_line_through_exact_points_is_exact() {
        let predictions: Vec<ProximityRaw> = (0..20u16).map(|i| [i * 40; IR_COUNT]).collect();
        let raws: Vec<ProximityRaw> = predictions.iter().map(|p| p.map(|x| (x as f64 * 0.9 + 77.0) as u16)).collect();
        let l = line(&predictions, &raws, 3, |_| 1.0);
        assert!((l.gain - 0.9).abs() < 1e-3 && (l.offset - 77.0).abs() < 0.5 && l.n == 20, "{l:?}");
        // Weights change nothing on exact points; readings weighted 0 are left out.
        let w = line(&predictions, &raws, 3, |i| if raws[i][3] < 500 { 1.0 / f64::from(raws[i][3]) } else { 0.0 });
        assert!((w.gain - 0.9).abs() < 1e-3 && (w.offset - 77.0).abs() < 0.5, "{w:?}");
        let l = w;
        assert!(l.n < 20);
    }

    #[test]
    fn the_search_finds_a_smooth_minimum() {
        let bounds = vec![Bound { lo: 0.0, hi: 50.0, step: 1.25 }, Bound { lo: -15.0, hi: 15.0, step: 2.5 }];
        let p = search(&|p: &[f64]| (p[0] - 12.3).powi(2) + 0.5 * (p[1] + 2.7).powi(2), bounds, None);
        let (g, h) = (p[0], p[1]);
        assert!((g - 12.3).abs() < 0.05 && (h + 2.7).abs() < 0.05, "{g} {h}");
    }

    #[test]
    fn commanded_pulses_integrate_piecewise_speeds() {
        let c = |t: f64, l: i32| SpeedCommand { time_s: t, left: l, right: -l };
        let commands = [c(0.0, 2), c(0.1, 2), c(0.25, 5)];
        // 2 units for 0.25 s is 50 pulses, then 5 units for 0.05 s is 25.
        assert!((commanded_pulses(&commands, 0, 0.0, 0.3) - 75.0).abs() < 1e-9);
        assert!((commanded_pulses(&commands, 1, 0.05, 0.3) + 65.0).abs() < 1e-9);
        assert_eq!(commanded_pulses(&commands, 0, -1.0, 0.0), 0.0);
    }
}
