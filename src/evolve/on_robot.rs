//! Evaluating a genome on a robot instead of in the simulator (paper Fig. 4.1: "each
//! individual can be tested in simulated or real environment"): the same network, the same
//! fitness, computed from what the robot reports, on any [`Robot`] (the serial Khepera, its
//! fake, or the simulator itself).
//!
//! A real robot is not reset between evaluations: each one starts where the last left it.
//! So every evaluation begins with a built-in obstacle avoider ([`Braitenberg`]) driving
//! [`REPOSITION_STEPS`] steps, which takes the robot away from the wall the last individual
//! may have left it against, to a fresh position. Time is the robot's business: the serial
//! robot waits for its control period in [`Robot::step`].
//!
//! What the robot cannot tell changes two things from the simulator's episode:
//! * a hit does not end an episode (a Khepera does not report contacts): it runs its full
//!   step count, and a robot pressed against a wall earns nearly nothing through the
//!   fitness' (1 − i) term;
//! * zones are not seen, so the maze's zone visits count 0 (`evolve` refuses the maze on a
//!   robot for that reason).

use super::evaluate::EvalConfig;
use super::fitness::Fitness;
use crate::controller::{Braitenberg, NetController, Network, NetworkError, control_step};
use crate::robot::{Robot, UNIT_MM_PER_S};

/// Steps the avoider drives before every evaluation on a robot: 3 s at the 100 ms step.
pub const REPOSITION_STEPS: u64 = 30;

/// What an evaluation on a robot measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotEvaluation {
    /// The experiment's fitness: the mean over the trials' episodes.
    pub fitness: f64,
    /// Control steps the network drove, over every episode (the avoider's not counted).
    pub steps: u64,
    /// The mean wheel speed sent, |left| and |right| averaged over the steps, mm/s.
    pub mean_speed_mm_s: f64,
    /// The most active sensor's highest reading over the steps, in [0, 1] (the fitness'
    /// `i`; 1 is touching).
    pub max_activity: f64,
}

/// Why an evaluation on a robot did not finish.
#[derive(Debug, thiserror::Error)]
pub enum RobotEvalError<E: std::error::Error + 'static> {
    /// The genome does not fit the network's layers.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The robot failed (the link, a signal).
    #[error(transparent)]
    Robot(E),
}

/// Evaluates genomes on a robot, as [`super::evaluate::Evaluator`] does in the simulator.
#[derive(Debug, Clone)]
pub struct RobotEvaluator {
    /// The run's settings; the robot's episodes use its experiment, step count, trials,
    /// normalisation, layers and steepness (the simulated robot's part is not used).
    pub config: EvalConfig,
    /// Steps of the avoider before each episode ([`REPOSITION_STEPS`] by default).
    pub reposition_steps: u64,
}

impl RobotEvaluator {
    /// An evaluator with the run's settings and the default repositioning.
    pub fn new(config: EvalConfig) -> Self {
        Self { config, reposition_steps: REPOSITION_STEPS }
    }

    /// Drive the avoider for [`RobotEvaluator::reposition_steps`] steps.
    ///
    /// # Errors
    /// The robot failed.
    pub fn reposition<R: Robot + ?Sized>(&self, robot: &mut R) -> Result<(), R::Error> {
        let mut avoider = Braitenberg::default();
        for _ in 0..self.reposition_steps {
            control_step(robot, &mut avoider)?;
        }
        Ok(())
    }

    /// Evaluate `genome`: for each of the trials, the avoider's repositioning, then one
    /// episode of the configured step count; the fitness is the mean of the episodes'.
    /// The motors are left running: whoever drives next takes over (stopping is the
    /// caller's, at the end).
    ///
    /// # Errors
    /// The genome does not fit the layers, or the robot failed: the evaluation is lost.
    pub fn evaluate<R: Robot + ?Sized>(
        &self,
        robot: &mut R,
        genome: &[f32],
    ) -> Result<RobotEvaluation, RobotEvalError<R::Error>> {
        let net = Network::new(self.config.layers.clone(), self.config.steepness, genome.to_vec())?;
        let trials = self.config.trials.max(1);
        let max_speed = robot.max_speed();
        let (mut total, mut steps, mut speed_sum, mut max_activity) = (0.0, 0u64, 0.0, 0.0f64);
        for _ in 0..trials {
            self.reposition(robot).map_err(RobotEvalError::Robot)?;
            let mut controller = NetController::with_inputs(net.clone(), self.config.inputs)?;
            let mut fitness = Fitness::new(self.config.experiment);
            for _ in 0..self.config.steps {
                let s = control_step(robot, &mut controller).map_err(RobotEvalError::Robot)?;
                fitness.step_units(&s.proximity, s.units, max_speed);
                speed_sum += f64::from(s.units.0.abs() + s.units.1.abs()) / 2.0 * UNIT_MM_PER_S;
                max_activity = max_activity.max(f64::from(s.proximity.iter().copied().fold(0.0f32, f32::max)));
                steps += 1;
            }
            total += fitness.finish(self.config.normalize, self.config.steps, 0);
        }
        Ok(RobotEvaluation {
            fitness: total / f64::from(trials),
            steps,
            mean_speed_mm_s: if steps == 0 { 0.0 } else { speed_sum / steps as f64 },
            max_activity,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evolve::fitness::{Experiment, Normalize};
    use crate::robot::{ProximityRaw, StepOutcome};
    use crate::sim::SimConfig;

    /// A robot in front of a wall that comes nearer with every step: readings rise by 10 a
    /// step on the front sensors; it records the speeds it was given.
    struct Wall {
        step: u16,
        sent: Vec<(i32, i32)>,
    }

    impl Robot for Wall {
        type Error = std::convert::Infallible;
        fn proximity_raw(&mut self) -> Result<ProximityRaw, Self::Error> {
            let r = (self.step * 10).min(1023);
            Ok([0, 0, r, r, 0, 0, 0, 0])
        }
        fn ambient_raw(&mut self) -> Result<ProximityRaw, Self::Error> {
            Ok([500; 8])
        }
        fn set_speed_units(&mut self, left: i32, right: i32) -> Result<(), Self::Error> {
            self.sent.push((left, right));
            Ok(())
        }
        fn max_speed(&self) -> i32 {
            10
        }
        fn step(&mut self) -> Result<StepOutcome, Self::Error> {
            self.step += 1;
            Ok(StepOutcome::default())
        }
    }

    /// A network without hidden layer whose outputs are the sigmoid of its biases alone.
    fn constant(layers: &[usize]) -> Vec<f32> {
        // 8-2: each output has its bias then 8 weights; bias 10 -> output ~1 -> speed ~0.5.
        assert_eq!(layers, [8, 2]);
        let mut g = vec![0.0; 18];
        g[0] = 10.0;
        g[9] = 10.0;
        g
    }

    fn config(steps: u64, trials: u32) -> EvalConfig {
        EvalConfig {
            experiment: Experiment::AvoidWalls,
            steps,
            trials,
            normalize: Normalize::Max,
            layers: vec![8, 2],
            inputs: crate::controller::Inputs::Ir,
            steepness: 1.0,
            sim: SimConfig::default(),
            robots: 1,
        }
    }

    #[test]
    fn the_avoider_repositions_then_the_network_drives_and_is_scored() {
        let evaluator = RobotEvaluator { reposition_steps: 5, ..RobotEvaluator::new(config(4, 1)) };
        let mut robot = Wall { step: 0, sent: Vec::new() };
        let e = evaluator.evaluate(&mut robot, &constant(&[8, 2])).expect("evaluates");
        assert_eq!(robot.sent.len(), 9, "5 avoider steps, then 4 of the network");
        assert_eq!(&robot.sent[5..], [(10, 10); 4], "full speed straight");
        // Steps 6..9 read 50..80 on the front sensors: the fitness is the mean of 1 · (1 - i).
        let expected = (50..=80).step_by(10).map(|r| 1.0 - f64::from(r as f32 / 1023.0)).sum::<f64>() / 4.0;
        assert!((e.fitness - expected).abs() < 1e-12, "{} vs {expected}", e.fitness);
        assert_eq!(e.steps, 4);
        assert!((e.mean_speed_mm_s - 10.0 * UNIT_MM_PER_S).abs() < 1e-12);
        assert!((e.max_activity - f64::from(80.0f32 / 1023.0)).abs() < 1e-7, "{}", e.max_activity);
    }

    #[test]
    fn trials_each_reposition_and_average() {
        let evaluator = RobotEvaluator { reposition_steps: 2, ..RobotEvaluator::new(config(3, 2)) };
        let mut robot = Wall { step: 0, sent: Vec::new() };
        let e = evaluator.evaluate(&mut robot, &constant(&[8, 2])).expect("evaluates");
        assert_eq!(robot.sent.len(), 10);
        assert_eq!(e.steps, 6);
        let episode =
            |from: u16| (from..from + 3).map(|s| 1.0 - f64::from((s * 10) as f32 / 1023.0)).sum::<f64>() / 3.0;
        assert!((e.fitness - (episode(2) + episode(7)) / 2.0).abs() < 1e-12);
        let short = evaluator.evaluate(&mut robot, &[0.0; 3]);
        assert!(matches!(short, Err(RobotEvalError::Network(_))), "{short:?}");
    }
}
