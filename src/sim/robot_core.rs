//! One simulated Khepera's own state and the pieces of its step, written once for the lone
//! robot ([`SimRobot`]) and every robot of a team ([`Team`]): the wheel speeds and their
//! motor noise, the motion and its contacts, the distance, step and hit counts, the
//! clearance to the world, and the three sensor readings with their generators. What
//! differs between the two lies around this core: a lone robot moves against the world
//! alone, a team's robots also against each other's bodies, which they sense as discs.
//!
//! The episode's generator draws, in a step's order, the motor noise, a visited zone's new
//! place and the sensor noise; the ambient and on-demand proximity readings have streams of
//! their own, so a step is the same whether or not anybody reads them.

use parry2d::math::Vector;
use rand::{RngExt, SeedableRng};

use super::collision::move_body_among;
use super::motors::{Motors, respond};
use super::scene::Obstacle;
use super::sensor::{Lamps, SensorModel, SensorUnits, ambient};
use super::{Body, Pose, Scene, SimConfig, SimRng, StartError};
#[cfg(doc)]
use super::{SimRobot, Team};
use crate::math;
use crate::robot::{ProximityRaw, SPEED_UNIT_S, UNIT_MM_PER_S};
use crate::seed::{Stream, stream_seed};

/// Margin of the clearance's lower bound, mm: far above the rounding of a clearance and of a
/// centre at arena coordinates (≈ 10⁻⁴ mm).
const CLEARANCE_BOUND_MARGIN_MM: f32 = 0.05;

/// One robot's state in an episode (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct RobotCore {
    /// The pose now.
    pub(super) pose: Pose,
    /// A heading and its sine and cosine, the last a motion computed (exactly
    /// `heading.sin_cos()`): the next motion, which starts at that heading, takes them
    /// instead of evaluating them again.
    heading_sin_cos: (f64, (f64, f64)),
    /// `pose`'s centre, f32 (the scene's precision).
    pub(super) centre: Vector,
    /// Clearance of `pose` to the world's obstacles (not other robots), mm, capped at the
    /// scene's reach; when not `clearance_exact`, only a lower bound of it (see
    /// [`RobotCore::arrive`]).
    clearance_mm: f32,
    /// Whether `clearance_mm` is the clearance itself.
    clearance_exact: bool,
    /// Wheel speeds set, pulse units (left, right).
    pub(super) speed_units: (i32, i32),
    /// The readings of the step, raw.
    pub(super) proximity: ProximityRaw,
    /// The episode's generator: motor noise, zone moves, sensor noise.
    pub(super) rng: SimRng,
    /// Noise of the ambient readings.
    ambient_rng: SimRng,
    /// Noise of the on-demand proximity readings ([`RobotCore::read_proximity`]).
    read_rng: SimRng,
    /// Distance the centre has travelled, mm.
    pub(super) distance_mm: f64,
    /// Steps taken.
    pub(super) steps: u64,
    /// Steps that ended in contact.
    pub(super) hits: u64,
    /// The world start the episode began at (`None`: a random free pose).
    pub(super) start_index: Option<usize>,
    /// This robot's sensor units (the config's, varied for the episode).
    pub(super) units: SensorUnits,
    /// This robot's motors (the config's, varied for the episode).
    pub(super) motors: Motors,
    /// The wheels' speeds now, pulse units (left, right), before slip: the motors' lag state.
    wheel_now: (f64, f64),
    /// What the wheels have turned, encoder pulses (left, right): what the robot's position
    /// counters count.
    pub(super) travel_pulses: (f64, f64),
}

impl RobotCore {
    /// A robot with `seed`, its sensors and motors those of `config` (varied for the
    /// episode as its variation says), placed by `place` (which draws from the episode's
    /// generator and gives the pose and the start it is); no readings yet.
    pub(super) fn new(
        seed: u64,
        config: &SimConfig,
        scene: &Scene,
        place: impl FnOnce(&mut SimRng) -> Result<(Pose, Option<usize>), StartError>,
    ) -> Result<Self, StartError> {
        let (units, motors) = config.variation.draw(&config.sensors, &config.motors, seed);
        let mut rng = SimRng::seed_from_u64(seed);
        let ambient_rng = SimRng::seed_from_u64(stream_seed(seed, Stream::Ambient));
        let read_rng = SimRng::seed_from_u64(stream_seed(seed, Stream::Readings));
        let (pose, start_index) = place(&mut rng)?;
        let centre = centre(&pose);
        Ok(Self {
            pose,
            heading_sin_cos: (pose.heading_rad, math::sin_cos(pose.heading_rad)),
            centre,
            clearance_mm: scene.clearance_mm(centre),
            clearance_exact: true,
            speed_units: (0, 0),
            proximity: [0; 8],
            rng,
            ambient_rng,
            read_rng,
            distance_mm: 0.0,
            steps: 0,
            hits: 0,
            start_index,
            units,
            motors,
            wheel_now: (0.0, 0.0),
            travel_pulses: (0.0, 0.0),
        })
    }

    /// Set the wheel speeds, pulse units, clamped to ±`max_speed`.
    pub(super) fn set_speed_units(&mut self, left: i32, right: i32, max_speed: i32) {
        self.speed_units = (left.clamp(-max_speed, max_speed), right.clamp(-max_speed, max_speed));
    }

    /// The wheels' speeds for the next motion of `dt_s` seconds, mm/s (left, right): each
    /// wheel's mean speed over the span as its motor follows the command (gain and lag, see
    /// [`super::motors`]), counted by the encoders, then scaled by 1 + u, u drawn uniform in
    /// ±`motor_noise` (left first; no draw without noise): the slip.
    pub(super) fn wheels_mm_s(&mut self, motor_noise: f64, dt_s: f64) -> (f64, f64) {
        let (l, r) = self.speed_units;
        let tau = self.motors.time_constant_s;
        // In pulse units (pulses per 10 ms), as the encoders count.
        let (ml, el) = respond(self.wheel_now.0, f64::from(l) * self.motors.gain[0], tau, dt_s);
        let (mr, er) = respond(self.wheel_now.1, f64::from(r) * self.motors.gain[1], tau, dt_s);
        self.wheel_now = (el, er);
        let slices = dt_s / SPEED_UNIT_S;
        self.travel_pulses.0 += ml * slices;
        self.travel_pulses.1 += mr * slices;
        (slip(ml * UNIT_MM_PER_S, motor_noise, &mut self.rng), slip(mr * UNIT_MM_PER_S, motor_noise, &mut self.rng))
    }

    /// Where driving `wheels_mm_s` for `dt_s` from the pose now takes the body, against the
    /// world and other robots' bodies centred at `others`; whether the motion ended in
    /// contact. Does not move the robot (it keeps the end heading's sine and cosine for the
    /// next motion). `others` must hold every robot whose centre comes within the scene's
    /// reach plus a radius of the path; more change nothing (their bodies lie beyond the
    /// reach, at which the world's clearance is capped).
    pub(super) fn motion(
        &mut self,
        scene: &Scene,
        others: &[Vector],
        wheels_mm_s: (f64, f64),
        body: &Body,
        dt_s: f64,
    ) -> (Pose, bool) {
        let radius_mm = body.radius_mm();
        let (l, r) = wheels_mm_s;
        let wheel_base_mm = f64::from(body.wheel_base_mm);
        let (h, sin_cos) = self.heading_sin_cos;
        let sin_cos = if h == self.pose.heading_rad { sin_cos } else { math::sin_cos(self.pose.heading_rad) };
        // The least gap through a select rather than `f32::min` (whose NaN rule costs more):
        // the same number, a NaN gap passed over by both, and a gap never −0 (a root less
        // the radius).
        let robots = |p: Vector| {
            others.iter().map(|o| p.distance(*o) - radius_mm).fold(f32::INFINITY, |m, d| if d < m { d } else { m })
        };
        let near = robots(self.centre);
        // A motion whose path fits in the gap to the nearest obstacle is free, and only that
        // test reads the clearance: a lower bound that passes it passes for the clearance too
        // (the same test, on a number no larger), which is needed only when it does not.
        let path_mm = (l + r).abs() / 2.0 * dt_s;
        let free = path_mm <= f64::from(self.clearance_mm.min(near) - radius_mm);
        if !self.clearance_exact && !free {
            (self.clearance_mm, self.clearance_exact) = (scene.clearance_mm(self.centre), true);
        }
        let start = self.clearance_mm.min(near);
        let clearance = |p: &Pose| {
            let c = centre(p);
            let world = scene.clearance_mm(c);
            if others.is_empty() { world } else { world.min(robots(c)) }
        };
        let moved = move_body_among(clearance, self.pose, sin_cos, start, l, r, wheel_base_mm, radius_mm, dt_s);
        self.heading_sin_cos = match moved.to_sin_cos {
            Some(end) => (moved.to.heading_rad, end),
            None => (self.pose.heading_rad, sin_cos),
        };
        (moved.to, moved.hit)
    }

    /// Move the robot to `to` (a motion's end): distance and pose updated, and the clearance
    /// lowered by the distance moved (and a margin), a lower bound of the new one (a distance
    /// to a set changes no faster than the point moves), which the next motion measures only
    /// if it needs the clearance itself.
    pub(super) fn arrive(&mut self, to: Pose) {
        let (dx, dy) = (to.x_mm - self.pose.x_mm, to.y_mm - self.pose.y_mm);
        // Steps are millimetres: no overflow for `hypot` to guard against, at a tenth of its cost.
        let moved_mm = (dx * dx + dy * dy).sqrt();
        self.distance_mm += moved_mm;
        self.pose = to;
        self.centre = centre(&to);
        self.clearance_mm -= moved_mm as f32 + CLEARANCE_BOUND_MARGIN_MM;
        self.clearance_exact = false;
    }

    /// Count a step, and a hit if it ended in contact.
    pub(super) fn count_step(&mut self, hit: bool) {
        self.steps += 1;
        self.hits += u64::from(hit);
    }

    /// Take the readings of the step, with the episode's generator; `others`: the discs of
    /// the other robots within the body's radius plus the model's range ([`SensorModel::proximity_among`]).
    pub(super) fn sense(&mut self, ir: &dyn SensorModel, scene: &Scene, others: &[Obstacle], body: &Body) {
        ir.proximity_among(scene, others, body, &self.pose, &self.units, &mut self.rng, &mut self.proximity);
    }

    /// A proximity reading taken now, with noise of its own stream: every call draws fresh
    /// noise, and the n-th reading's noise depends on the seed and n only.
    pub(super) fn read_proximity(
        &mut self,
        ir: &dyn SensorModel,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
    ) -> ProximityRaw {
        let mut out = [0; 8];
        ir.proximity_among(scene, others, body, &self.pose, &self.units, &mut self.read_rng, &mut out);
        out
    }

    /// The ambient-light readings now, in `scene` lit by `lamps`.
    pub(super) fn ambient(&mut self, scene: &Scene, lamps: &Lamps<'_>, body: &Body) -> ProximityRaw {
        ambient(scene, lamps, body, &self.pose, &mut self.ambient_rng)
    }
}

/// A wheel's speed `v` (mm/s) with the motion's motor noise.
fn slip(mut v: f64, noise: f64, rng: &mut SimRng) -> f64 {
    if noise > 0.0 {
        v *= 1.0 + rng.random_range(-noise..=noise);
    }
    v
}

/// A pose's centre at the scene's precision.
#[inline]
pub(super) fn centre(p: &Pose) -> Vector {
    Vector::new(p.x_mm as f32, p.y_mm as f32)
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::sim::collision::move_body_among;

    #[test]
    fn a_motion_on_the_lower_bound_is_the_motion_on_the_clearance() {
        // Random wheel speeds, into the walls too, in the avoid-walls and maze worlds: the
        // clearance kept is never above the clearance of the pose, equal to it once measured,
        // and every motion is the one that measures the clearance at every step.
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let (mut refreshed, mut kept) = (0, 0);
        for name in ["avoid-walls", "maze"] {
            let (world, _) = crate::world::load(&root.join(format!("worlds/{name}.world"))).expect("a shipped world");
            let body = Body::default();
            let scene = Scene::new(&world, body.radius_mm() + 120.0);
            let config = SimConfig { motor_noise: 0.05, ..SimConfig::default() };
            let start = world.starts[0];
            let pose = Pose { x_mm: start.position.x_mm, y_mm: start.position.y_mm, heading_rad: 0.0 };
            let mut core = RobotCore::new(7, &config, &scene, |_| Ok((pose, Some(0)))).expect("a start");
            let mut rng = SimRng::seed_from_u64(3);
            for step in 0..4000 {
                if step % 20 == 0 {
                    let top = config.max_speed;
                    core.set_speed_units(rng.random_range(-top..=top), rng.random_range(-top..=top), top);
                }
                let wheels = core.wheels_mm_s(config.motor_noise, 0.1);
                let (from, exact) = (core.pose, scene.clearance_mm(core.centre));
                assert!(core.clearance_mm <= exact, "{name} step {step}");
                let was_exact = core.clearance_exact;
                let mut reference = core.clone();
                let (to, hit) = core.motion(&scene, &[], wheels, &body, 0.1);
                let (h, sin_cos) = reference.heading_sin_cos;
                let moved = move_body_among(
                    |p: &Pose| scene.clearance_mm(centre(p)),
                    from,
                    if h == from.heading_rad { sin_cos } else { math::sin_cos(from.heading_rad) },
                    exact,
                    wheels.0,
                    wheels.1,
                    f64::from(body.wheel_base_mm),
                    body.radius_mm(),
                    0.1,
                );
                assert_eq!((to, hit), (moved.to, moved.hit), "{name} step {step}");
                assert_eq!((to, hit), reference.motion(&scene, &[], wheels, &body, 0.1));
                if core.clearance_exact && !was_exact {
                    refreshed += 1;
                    assert_eq!(core.clearance_mm, exact);
                } else if !was_exact {
                    kept += 1;
                }
                core.arrive(to);
            }
        }
        assert!(refreshed > 500 && kept > 500, "measured {refreshed}, bound enough {kept}");
    }
}
