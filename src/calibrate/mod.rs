//! Measure a real Khepera so that evolution sees its own raw scale: `yaks-rs calibrate`.
//!
//! A Khepera's sensors differ from the model's ideal sensor, each its own way: a gain of
//! ±10–20 % and a floor of tens of raw units far from anything; its wheels differ a little
//! and follow a new speed with a lag. This module measures those on the robot and writes
//! them into a robot file ([`RobotSpec`](crate::sim::RobotSpec)), the base robot's with the
//! measured `sensor-gain`, `sensor-offset-raw`, `sensor-noise`, `wheel-gain` and
//! `motor-time-constant-s`.
//!
//! # The procedure, for the user
//!
//! 1. Put the robot on a flat floor facing a flat, matte white wall (white paper or card,
//!    at least 40 cm long), about **1 cm** from it, with at least **25 cm free behind** it
//!    and 15 cm on each side. Nothing else should be within 15 cm of its path.
//! 2. Run `yaks-rs calibrate --port PORT -o my-khepera.robot` and keep away from the robot
//!    for about 90 seconds (at most two minutes).
//! 3. The robot checks that it sees the wall, then backs away slowly in a straight line
//!    (1 speed unit, 8 mm/s) to 4 cm from where it started, checking on the way that its
//!    front sensors leave saturation. It comes back toward the wall (never closer than it
//!    started) and at 14, 7 and 2 mm from its start turns a full turn in place, slowly, so
//!    every sensor, the side and back ones too, faces the wall close up. Then it backs away
//!    to 15 cm, beyond the IR range, stands there for 4 s (each sensor's floor and noise in
//!    open space), and spins in place at 5 units each way (wheel gains and the motors' lag).
//!
//! Every speed is at most [`MAX_SPEED`] units (42 mm/s). Ctrl-C, an error or a panic stops
//! the motors. The procedure refuses, saying what to do, when the robot does not see the
//! wall at the start, when its front sensors are still saturated 2 cm back (a glossy wall, or
//! the robot pressed against it) and when its wheels do not turn.
//!
//! # What is measured and how
//!
//! Only speed commands (`D`), position reads (`H`) and proximity reads (`N`) are used, one
//! of each a 100 ms step ([`procedure`]), and the poses come from the counters alone (dead
//! reckoning, [`DeadReckoning`](crate::sim::kinematics::DeadReckoning)). The fit ([`mod@fit`]) predicts every reading with the simulator's
//! own noise-free sensor model before one flat wall, finds the start's gap and heading (and
//! the heading each turn's wheel slip added) by a small search, and fits each sensor's gain
//! and offset by weighted least squares; wheel gains and the time constant come from
//! commanded against counted pulses. The fit's residuals (RMS, raw) say how well the model
//! with these units explains the robot's readings.
//!
//! **How exact.** With noise-free readings and wheels that do not slip the robot comes back
//! to the rounding of the readings (tested). The common scale of the gains rests on the
//! start's gap, which only the curve's shape tells: 1 mm of gap is about 6 % of gain. On the
//! fake robot's defaults (±10 % reading noise, ±5 % wheel slip every step, which the counters
//! do not see) the gains come out within about 4 % on most runs, and the sensors' gains
//! relative to each other within about 1 %.
//!
//! Pure: the robot is reached through a [`Rig`], which the command line implements over the
//! serial driver (and the tests over a simulated robot).

pub mod fit;
pub mod procedure;

pub use fit::{Calibration, FitError, SensorFit, SensorPlot, fit};
pub use procedure::{MAX_SPEED, MAX_STEPS, ProcedureError, Recording, Rig, Sample, SpeedCommand, Stage, run};

#[cfg(test)]
mod tests {
    use std::convert::Infallible;

    use super::*;
    use crate::robot::{ProximityRaw, Robot, STEP_S};
    use crate::sim::sensor::IrNoise;
    use crate::sim::{Body, Motors, RobotSpec, Scene, SimRobot, StartChoice, Variation};
    use crate::world::{Point, Start, Wall, World};

    /// A simulated robot as the procedure sees a lockstep fake: a step at each drive, the
    /// counters what the wheels turned, rounded as the robot prints them.
    struct SimRig<'a> {
        robot: SimRobot<'a>,
        steps: u64,
    }

    impl Rig for SimRig<'_> {
        type Error = Infallible;

        fn sense(&mut self) -> Result<(ProximityRaw, (i32, i32)), Infallible> {
            let (l, r) = self.robot.wheel_travel_pulses();
            Ok((self.robot.proximity(), (l.round() as i32, r.round() as i32)))
        }

        fn drive(&mut self, left: i32, right: i32) -> Result<(), Infallible> {
            self.robot.set_speed_units(left, right)?;
            self.robot.step()?;
            self.steps += 1;
            Ok(())
        }

        fn wait(&mut self) -> Result<(), Infallible> {
            Ok(())
        }

        fn now_s(&self) -> f64 {
            self.steps as f64 * STEP_S
        }
    }

    /// A long wall along y = 700 (its face at 690) and a robot facing it `gap_mm` away,
    /// `heading_deg` off square.
    fn wall_world(gap_mm: f64, heading_deg: f64) -> World {
        let mut w = World::empty(1200.0, 800.0);
        w.walls.push(Wall { a: Point::new(100.0, 700.0), b: Point::new(1100.0, 700.0), thickness_mm: 20.0 });
        w.starts.push(Start { position: Point::new(600.0, 690.0 - 35.0 - gap_mm), heading_deg: 90.0 + heading_deg });
        w
    }

    /// Run the procedure on a simulated `spec` placed `gap_mm` from the wall.
    fn record(spec: &RobotSpec, gap_mm: f64, heading_deg: f64) -> Result<Recording, ProcedureError<Infallible>> {
        let world = wall_world(gap_mm, heading_deg);
        let ir = spec.sensor_model().expect("geometric");
        let scene = Scene::new(&world, Body::new(spec.model).scene_reach_mm(&*ir));
        let config = spec.sim_config(false, Variation::NONE);
        let robot = SimRobot::new(&world, &scene, ir.as_ref(), config, StartChoice::Index(0), 7).expect("start");
        run(&mut SimRig { robot, steps: 0 }, 53.0)
    }

    /// A robot unlike the model's: unequal sensors and wheels, a lag; no noise.
    fn odd_robot() -> RobotSpec {
        let mut spec = RobotSpec::khepera2();
        spec.sensors.gain = [0.85, 1.15, 1.0, 0.92, 1.08, 1.12, 0.88, 1.03];
        spec.sensors.offset_raw = [80.0, 65.0, 95.0, 72.0, 88.0, 79.0, 91.0, 70.0];
        spec.motors = Motors { gain: [0.97, 1.02], time_constant_s: 0.04 };
        spec.ir_noise = IrNoise::NONE;
        spec.motor_noise = 0.0;
        spec
    }

    /// Noise-free readings and no slip: the units, the wheels, the lag and the start come
    /// back to the rounding of the raw readings and the counters.
    #[test]
    fn noise_free_readings_give_back_the_robot_exactly() {
        let spec = odd_robot();
        for (gap_mm, heading_deg) in [(9.0, 0.0), (13.5, -4.0)] {
            let recording = record(&spec, gap_mm, heading_deg).expect("the procedure runs");
            assert!(recording.steps() <= MAX_STEPS, "{} steps", recording.steps());
            let c = fit(&recording, &RobotSpec::khepera2()).expect("fit");
            assert!((c.start_gap_mm - gap_mm).abs() < 0.1, "gap {} for {gap_mm}", c.start_gap_mm);
            // Before the first turn only the front sensors tell the heading, and weakly.
            assert!((c.start_heading_deg - heading_deg).abs() < 1.0, "heading {}", c.start_heading_deg);
            for (s, f) in c.sensors.iter().enumerate() {
                let (g, o) = (f64::from(spec.sensors.gain[s]), f64::from(spec.sensors.offset_raw[s]));
                assert!((f.gain / g - 1.0).abs() < 0.005, "sensor {s}: gain {} for {g}", f.gain);
                assert!((f.offset_raw - o).abs() < 0.5, "sensor {s}: offset {} for {o}", f.offset_raw);
                assert!(f.rms_raw < 1.0, "sensor {s}: rms {}", f.rms_raw);
                assert!(f.floor_raw == o && f.floor_noise_raw == 0.0, "{f:?}");
            }
            for (w, g) in c.wheel_gain.iter().zip(spec.motors.gain) {
                assert!((w - g).abs() < 1e-3, "wheel gain {w} for {g}");
            }
            assert!((c.time_constant_s - 0.04).abs() < 2e-3, "time constant {}", c.time_constant_s);
            // The robot file written from it reads back as the measured robot.
            let written = c.apply(&RobotSpec::khepera2());
            let text = written.to_text(&["measured".into()]);
            assert_eq!(RobotSpec::from_text(&text, std::path::Path::new(".")), Ok(written.clone()));
            assert_eq!(written.ir, RobotSpec::khepera2().ir, "the curve is the base's");
        }
    }

    /// A robot with ideal units measures as ideal: gains 1, no offset (the model's own
    /// robot is its fixed point).
    #[test]
    fn the_model_robot_measures_as_itself() {
        let spec = RobotSpec { ir_noise: IrNoise::NONE, motor_noise: 0.0, ..RobotSpec::khepera2() };
        let c = fit(&record(&spec, 10.0, 0.0).expect("runs"), &spec).expect("fit");
        for f in &c.sensors {
            assert!((f.gain - 1.0).abs() < 0.005 && f.offset_raw.abs() < 0.5, "{f:?}");
        }
        assert!(c.wheel_gain.iter().all(|g| (g - 1.0).abs() < 1e-3) && c.time_constant_s < 1e-3, "{c:?}");
    }
}
