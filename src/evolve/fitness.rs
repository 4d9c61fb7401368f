//! The paper's two fitness functions (§4.1 and §4.2), accumulated step by step.
//!
//! Speeds enter as the robot drives them: pulse units divided by twice the full speed, so
//! in [-0.5, 0.5] like the network's outputs, but quantised as on the real robot. The
//! sensor term `i` is the most active proximity sensor in [0, 1] during the step.

use crate::robot::{IR_RAW_MAX, Proximity, ProximityRaw};

pub use crate::experiment::Experiment;

impl Experiment {
    /// What `yaks-rs evolve` does for this experiment unless told otherwise.
    pub fn defaults(self) -> ExperimentDefaults {
        match self {
            Experiment::AvoidWalls => ExperimentDefaults::AVOID_WALLS,
            Experiment::Maze => ExperimentDefaults::MAZE,
        }
    }
}

/// The paper's step limit of an evaluation (§4: "at most 200 steps").
pub const PAPER_STEPS: u64 = 200;

/// The settings the paper leaves open, or that had to differ from its text for its result
/// to emerge, per experiment: the defaults of `yaks-rs evolve`, each chosen by the sweeps in
/// EXPERIMENTS.md (on seeds other than those the results are reported for).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentDefaults {
    /// Step limit of an evaluation (100 ms steps).
    pub steps: u64,
    /// Episodes per evaluation, each from a random start.
    pub trials: u32,
    /// Standard deviation of the mutation noise.
    pub mutation_sigma: f32,
    /// Champions re-evaluated per generation (post-evaluation).
    pub champions: usize,
    /// Post-evaluation episodes per start and champion.
    pub champion_trials: u32,
}

impl ExperimentDefaults {
    /// Avoid walls: the paper's 200 steps and one episode; mutation noise 0.75 (with 0.5 one
    /// run in ten stays on robots that drive straight into the first wall; two episodes per
    /// evaluation do less at twice the cost); 10 champions post-evaluated 5 times from each
    /// start (cheap at 200 steps, and fewer lucky ones).
    pub const AVOID_WALLS: Self =
        Self { steps: PAPER_STEPS, trials: 1, mutation_sigma: 0.75, champions: 10, champion_trials: 5 };

    /// Maze: 1000 steps, the mean of 2 episodes, mutation noise 1.5. In 200 steps a robot
    /// that explores meets a zone too rarely for eq. 4.6 to reward it, and one episode from
    /// one random start is so noisy that lucky individuals win; then evolution settles on
    /// turning in place, a plateau that mutation noise 0.5 leaves late or never. 5 champions
    /// post-evaluated twice from each start.
    pub const MAZE: Self = Self { steps: 1000, trials: 2, mutation_sigma: 1.5, champions: 5, champion_trials: 2 };
}

/// What the paper's "divided by the number of steps n" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Normalize {
    /// n = the steps actually taken (a hit ends the evaluation early).
    Taken,
    /// n = the step limit: an early hit forfeits the steps not lived.
    Max,
}

impl Normalize {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Normalize::Taken => "taken",
            Normalize::Max => "max",
        }
    }

    /// The reading of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Normalize::Taken, Normalize::Max].into_iter().find(|n| n.name() == name)
    }
}

/// A running fitness: feed it every step, then [`Fitness::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fitness {
    experiment: Experiment,
    sum: f64,
    steps: u64,
}

impl Fitness {
    /// Nothing accumulated yet.
    pub fn new(experiment: Experiment) -> Self {
        Self { experiment, sum: 0.0, steps: 0 }
    }

    /// The fitness gain of one step: `proximity` as the controller saw it, `left`/`right`
    /// the wheel speeds in [-0.5, 0.5].
    pub fn gain(experiment: Experiment, proximity: &Proximity, left: f64, right: f64) -> f64 {
        Self::gain_of_most_active(experiment, f64::from(proximity.iter().copied().fold(0.0f32, f32::max)), left, right)
    }

    /// [`Fitness::gain`] given `i`, the most active sensor's normalised reading.
    fn gain_of_most_active(experiment: Experiment, i: f64, left: f64, right: f64) -> f64 {
        match experiment {
            Experiment::AvoidWalls => {
                let v = left.abs() + right.abs();
                let dv = (left - right).abs().min(1.0);
                v * (1.0 - dv.sqrt()) * (1.0 - i)
            }
            Experiment::Maze => 1.0 - i,
        }
    }

    /// Add one step.
    pub fn step(&mut self, proximity: &Proximity, left: f64, right: f64) {
        self.sum += Self::gain(self.experiment, proximity, left, right);
        self.steps += 1;
    }

    /// Add one step with the wheel speeds as the robot drove them, in pulse units, full
    /// speed `max_speed` units (= 0.5): the inverse of [`crate::robot::speed_to_units`].
    pub fn step_units(&mut self, proximity: &Proximity, units: (i32, i32), max_speed: i32) {
        let full = 2.0 * f64::from(max_speed);
        self.step(proximity, f64::from(units.0) / full, f64::from(units.1) / full);
    }

    /// [`Fitness::step_units`] given the raw readings (what [`crate::robot::normalise`] turns into the
    /// controller's): the same sums with one division instead of eight, since the most
    /// active sensor is the normalised largest raw value (a division by a positive
    /// constant keeps the order of its operands).
    pub fn step_raw_units(&mut self, raw: &ProximityRaw, units: (i32, i32), max_speed: i32) {
        let most = raw.iter().copied().max().unwrap_or(0);
        let i = f64::from(f32::from(most.min(IR_RAW_MAX)) / f32::from(IR_RAW_MAX));
        let full = 2.0 * f64::from(max_speed);
        self.sum += Self::gain_of_most_active(self.experiment, i, f64::from(units.0) / full, f64::from(units.1) / full);
        self.steps += 1;
    }

    /// The least and the most an episode's fitness can be, whatever the robot does, when it
    /// is bounded: avoid walls, whose every step gains V(1 − √Δv)(1 − i) in [0, 1] (V ≤ 1,
    /// the wheels clamped to full speed; i in [0, 1]) and whose average divides the sum by
    /// n ≥ the steps taken, lies in [0, 1] (so does a team's mean); the maze's zone visits
    /// have no bound (a moved zone may land anywhere), so `None`.
    pub fn range(experiment: Experiment) -> Option<(f64, f64)> {
        match experiment {
            Experiment::AvoidWalls => Some((0.0, 1.0)),
            Experiment::Maze => None,
        }
    }

    /// The fitness of the evaluation: the average gain over n steps (see [`Normalize`]), plus
    /// the zone visits for the maze.
    pub fn finish(&self, normalize: Normalize, max_steps: u64, zone_visits: u32) -> f64 {
        let n = match normalize {
            Normalize::Taken => self.steps,
            Normalize::Max => max_steps,
        };
        let average = if n == 0 { 0.0 } else { self.sum / n as f64 };
        match self.experiment {
            Experiment::AvoidWalls => average,
            Experiment::Maze => average + f64::from(zone_visits),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{IR_COUNT, normalise};

    #[test]
    fn avoid_walls_gain_by_hand() {
        let clear = [0.0; 8];
        // Full speed straight, nothing seen: 1.
        assert_eq!(Fitness::gain(Experiment::AvoidWalls, &clear, 0.5, 0.5), 1.0);
        // Turning in place: Δv = 1, no gain.
        assert_eq!(Fitness::gain(Experiment::AvoidWalls, &clear, 0.5, -0.5), 0.0);
        // V = 0.6, Δv = 0.2, i = 0.5: 0.6 · (1 − √0.2) · 0.5.
        let mut p = clear;
        p[3] = 0.5;
        p[1] = 0.25;
        let g = Fitness::gain(Experiment::AvoidWalls, &p, 0.4, 0.2);
        assert!((g - 0.6 * (1.0 - 0.2f64.sqrt()) * 0.5).abs() < 1e-7, "{g}");
        assert!((Fitness::gain(Experiment::Maze, &p, 0.0, 0.0) - 0.5).abs() < 1e-7);
    }

    #[test]
    fn normalisation_and_zones() {
        let mut f = Fitness::new(Experiment::AvoidWalls);
        f.step(&[0.0; 8], 0.5, 0.5);
        f.step(&[0.0; 8], 0.25, 0.25);
        assert_eq!(f.finish(Normalize::Taken, 200, 0), 0.75);
        assert_eq!(f.finish(Normalize::Max, 200, 0), 1.5 / 200.0);
        let mut u = Fitness::new(Experiment::AvoidWalls);
        u.step_units(&[0.0; 8], (10, 10), 10);
        u.step_units(&[0.0; 8], (5, 5), 10);
        assert_eq!(u, f);
        let mut m = Fitness::new(Experiment::Maze);
        m.step(&[0.2; 8], 0.0, 0.0);
        m.step(&[0.0; 8], 0.0, 0.0);
        assert!((m.finish(Normalize::Taken, 2, 3) - (0.9 + 3.0)).abs() < 1e-7);
        assert_eq!(Fitness::new(Experiment::Maze).finish(Normalize::Taken, 200, 0), 0.0);
    }

    #[test]
    fn raw_readings_sum_as_the_normalised_ones() {
        use rand::{RngExt, SeedableRng};
        let mut rng = crate::sim::SimRng::seed_from_u64(3);
        for experiment in [Experiment::AvoidWalls, Experiment::Maze] {
            let (mut normalised, mut raw) = (Fitness::new(experiment), Fitness::new(experiment));
            for _ in 0..2000 {
                // Beyond 1023 too: normalise clamps, so must the shortcut.
                let r: ProximityRaw = std::array::from_fn(|_| rng.random_range(0..1200));
                let units = (rng.random_range(-10..=10), rng.random_range(-10..=10));
                normalised.step_units(&normalise(&r), units, 10);
                raw.step_raw_units(&r, units, 10);
            }
            assert_eq!(raw.sum.to_bits(), normalised.sum.to_bits());
            assert_eq!(raw, normalised);
        }
    }

    #[test]
    fn every_avoid_walls_step_gains_within_the_range() {
        let (least, most) = Fitness::range(Experiment::AvoidWalls).expect("bounded");
        for units in [(-10, -10), (-10, 10), (10, 10), (10, 9), (0, 10), (3, -7)] {
            for raw in [0, 1, 500, 1023, 1500] {
                let mut f = Fitness::new(Experiment::AvoidWalls);
                f.step_raw_units(&[raw; IR_COUNT], units, 10);
                let fitness = f.finish(Normalize::Taken, 1, 0);
                assert!((least..=most).contains(&fitness), "{units:?} {raw}: {fitness}");
            }
        }
        assert_eq!(Fitness::range(Experiment::Maze), None, "zone visits have no bound");
    }
}
