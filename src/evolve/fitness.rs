//! The fitness functions, accumulated step by step: the paper's two (§4.1 and §4.2, a
//! robot's own, [`Fitness`]) and the two collective ones (a team's, of the group's poses,
//! [`GroupFitness`]).
//!
//! Speeds enter as the robot drives them: pulse units divided by twice the full speed, so
//! in [-0.5, 0.5] like the network's outputs, but quantised as on the real robot. The
//! sensor term `i` is the most active proximity sensor in [0, 1] during the step.
//!
//! # The collective fitness functions
//!
//! A team of N robots, each running a clone of the network; after step t (t = 1..n) the
//! robots' centres p_k and the group's measures of [`GroupState::of`]: its centre c_t and
//! its radius R_t (the farthest centre from the centroid, mm). R_0 is the radius of the
//! start. Per step, with a_k = 1 while robot k has not been halted (0 from the step of its
//! halting hit on: a robot is halted at its first hit, a wall's or another robot's, or in a
//! world that says `halt walls` at its first hit against the world,
//! [`World::halt`](crate::world::World::halt)) and i_k its sensor term:
//!
//! - cohesion C_t: for aggregation max(0, 1 − R_t / R_0) (1 when R_0 = 0: one robot is a
//!   group of radius 0), 0 while the group is as spread as it started and 1 when every robot
//!   is at the centre; for the flock max(0, 1 − R_t / R_F) with R_F = [`FLOCK_RADIUS_MM`],
//!   so that a group that starts together and stays together keeps its cohesion;
//! - the share of robots alive A_t = (1/N) Σ_k a_k, and alive and clear of obstacles
//!   Q_t = (1/N) Σ_k a_k (1 − i_k);
//! - the centre's speed S_t = min(1, ‖c_t − c_{t−w}‖ / (w · v · Δt)), w = min(t, W) with
//!   W = [`CENTRE_WINDOW_STEPS`](crate::analysis::group::CENTRE_WINDOW_STEPS) (5 s) unless the world's `centre-window` says otherwise
//!   ([`World::centre_window_steps`](crate::world::World::centre_window_steps)), v the full
//!   speed (mm/s) and Δt the step (0.1 s): 1 when the group's centre has travelled at full
//!   speed over the last w steps ([`CentreTravel`], the speed `analyze` reports); robots
//!   circling in place move their centroid back and forth, which earns nothing over W steps
//!   when W is a whole number of laps, and at most a circle's diameter over W when W is longer
//!   than a lap.
//!
//! Aggregation gains g_t = C_t · A_t, the flock g_t = C_t · S_t · Q_t; the fitness is
//! F = (1/n) Σ_t g_t, n as [`Normalize`] says (with [`Normalize::Max`], an episode that
//! ends early, every robot having hit, forfeits its other steps). Both lie in [0, 1].
//!
//! In a world that says `flock-gain distance` ([`FlockGain::Distance`]) the flock's fitness
//! is instead compactness times distance (Baldassarre, Nolfi and Parisi 2003):
//! F = ((1/n) Σ_t C_t · Q_t) · D with D = min(1, ‖c_t − c_0‖ / (n · v · Δt)) at the episode's
//! last step t, the centre's distance from its start as a share of the episode at full
//! speed; also in [0, 1].

use crate::analysis::group::{CentreTravel, GroupState};
use crate::controller::{Inputs, NetworkKind};
use crate::math;
use crate::robot::{IR_RAW_MAX, Proximity, ProximityRaw};
use crate::sim::Pose;

pub use crate::experiment::{Experiment, FlockGain};

impl Experiment {
    /// What `yaks-rs evolve` does for this experiment unless told otherwise.
    pub fn defaults(self) -> ExperimentDefaults {
        match self {
            Experiment::AvoidWalls => ExperimentDefaults::AVOID_WALLS,
            Experiment::Maze => ExperimentDefaults::MAZE,
            Experiment::Aggregation => ExperimentDefaults::AGGREGATION,
            Experiment::Flock => ExperimentDefaults::FLOCK,
        }
    }
}

/// The paper's step limit of an evaluation (§4: "at most 200 steps").
pub const PAPER_STEPS: u64 = 200;

/// The paper's generations of a run (§4: 150 generations).
pub const PAPER_GENERATIONS: u32 = 150;

/// The settings the paper leaves open, or that had to differ from its text for its result
/// to emerge, per experiment: the defaults of `yaks-rs evolve`, each chosen by the sweeps in
/// EXPERIMENTS.md (on seeds other than those the results are reported for).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentDefaults {
    /// Step limit of an evaluation (100 ms steps).
    pub steps: u64,
    /// Episodes per evaluation, each from a random start.
    pub trials: u32,
    /// Standard deviation of the mutation noise (of a feed-forward network's genes).
    pub mutation_sigma: f32,
    /// Standard deviation of the mutation noise of a recurrent network's genes (`elman`,
    /// `ctrnn`: 62 and 66 genes for 8-4-2, against 46).
    pub recurrent_mutation_sigma: f32,
    /// Champions re-evaluated per generation (post-evaluation).
    pub champions: usize,
    /// Post-evaluation episodes per start and champion.
    pub champion_trials: u32,
    /// What the network reads.
    pub inputs: Inputs,
    /// Generations of a run.
    pub generations: u32,
}

impl ExperimentDefaults {
    /// The default standard deviation of the mutation noise for a network of `kind`.
    pub fn mutation_sigma_of(&self, kind: NetworkKind) -> f32 {
        if kind.is_recurrent() { self.recurrent_mutation_sigma } else { self.mutation_sigma }
    }

    /// Avoid walls: the paper's 200 steps and one episode; mutation noise 0.75 (with 0.5 one
    /// run in ten stays on robots that drive straight into the first wall; two episodes per
    /// evaluation do less at twice the cost); 10 champions post-evaluated 5 times from each
    /// start (cheap at 200 steps, and fewer lucky ones). Recurrent networks: the same noise
    /// (not measured).
    pub const AVOID_WALLS: Self = Self {
        steps: PAPER_STEPS,
        trials: 1,
        mutation_sigma: 0.75,
        recurrent_mutation_sigma: 0.75,
        champions: 10,
        champion_trials: 5,
        inputs: Inputs::Ir,
        generations: PAPER_GENERATIONS,
    };

    /// Maze: 1000 steps, the mean of 2 episodes, mutation noise 1.5. In 200 steps a robot
    /// that explores meets a zone too rarely for eq. 4.6 to reward it, and one episode from
    /// one random start is so noisy that lucky individuals win; then evolution settles on
    /// turning in place, a plateau that mutation noise 0.5 leaves late or never. 5 champions
    /// post-evaluated twice from each start (`maze-room.world` asks for 5, by its worst start:
    /// its `champion-trials` and `champion-score`). A recurrent network's longer genome gets
    /// mutation noise 1.0: with 1.5 or 0.5, fewer Elman runs leave the open room of
    /// `maze-room.world` (EXPERIMENTS.md, "Memory").
    pub const MAZE: Self = Self {
        steps: 1000,
        trials: 2,
        mutation_sigma: 1.5,
        recurrent_mutation_sigma: 1.0,
        champions: 5,
        champion_trials: 2,
        inputs: Inputs::Ir,
        generations: PAPER_GENERATIONS,
    };

    /// Aggregation: 400 steps (40 s: a robot at full speed crosses the 1.5 m hall in 18 s),
    /// one episode, mutation noise 1.0, the 16 inputs (IR to avoid, light to find the others'
    /// lamps: light alone bumps and stops, see EXPERIMENTS.md), 60 generations (the run's
    /// CPU time is about 40 s); 5 champions post-evaluated once from each of 6 random
    /// placements. Recurrent networks: the same noise (not measured).
    pub const AGGREGATION: Self = Self {
        steps: 400,
        trials: 1,
        mutation_sigma: 1.0,
        recurrent_mutation_sigma: 1.0,
        champions: 5,
        champion_trials: 1,
        inputs: Inputs::Both,
        generations: 60,
    };

    /// Flock: as aggregation, on 1500 steps (150 s, half the 3000 steps its champions are
    /// measured on: shorter episodes leave the bumps of a longer journey unseen). The
    /// setting that makes a team travel is the world's: `worlds/flock.world`'s open field,
    /// spread headings, tail lights and 200-step centre window (EXPERIMENTS.md).
    pub const FLOCK: Self = Self { steps: 1500, ..Self::AGGREGATION };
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
        Self::gain_of_most_active(experiment, sensor_term(proximity), left, right)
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
            // A lone robot's share of the collective fitness: a group of one (cohesion 1)
            // alive, for aggregation; for the flock its own speed, the centre's forward
            // motion |V_L + V_R| (1 at full speed straight), times (1 − i). A team's comes
            // from its poses: [`GroupFitness`].
            Experiment::Aggregation => 1.0,
            Experiment::Flock => (left + right).abs().min(1.0) * (1.0 - i),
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
    /// controller's): the same sums with one division instead of eight ([`sensor_term_raw`]).
    pub fn step_raw_units(&mut self, raw: &ProximityRaw, units: (i32, i32), max_speed: i32) {
        let i = sensor_term_raw(raw);
        let full = 2.0 * f64::from(max_speed);
        self.sum += Self::gain_of_most_active(self.experiment, i, f64::from(units.0) / full, f64::from(units.1) / full);
        self.steps += 1;
    }

    /// The least and the most an episode's fitness can be, whatever the robot does, when it
    /// is bounded: avoid walls, whose every step gains V(1 − √Δv)(1 − i) in [0, 1] (V ≤ 1,
    /// the wheels clamped to full speed; i in [0, 1]) and whose average divides the sum by
    /// n ≥ the steps taken, lies in [0, 1] (so does a team's mean); the maze's zone visits
    /// have no bound (a moved zone may land anywhere), so `None`. The collective
    /// experiments' gains are products of shares in [0, 1] (a lone robot's too), so their
    /// fitness lies in [0, 1] as well.
    pub fn range(experiment: Experiment) -> Option<(f64, f64)> {
        match experiment {
            Experiment::AvoidWalls | Experiment::Aggregation | Experiment::Flock => Some((0.0, 1.0)),
            Experiment::Maze => None,
        }
    }

    /// The fitness of the evaluation: the average gain over n steps (see [`Normalize`]), plus
    /// the zone visits for the maze.
    pub fn finish(&self, normalize: Normalize, max_steps: u64, zone_visits: u32) -> f64 {
        let average = average(self.sum, normalize, self.steps, max_steps);
        match self.experiment {
            Experiment::Maze => average + f64::from(zone_visits),
            _ => average,
        }
    }
}

/// The sensor term `i` of a step: the most active proximity sensor, in [0, 1].
pub fn sensor_term(proximity: &Proximity) -> f64 {
    f64::from(proximity.iter().copied().fold(0.0f32, f32::max))
}

/// [`sensor_term`] of the readings [`crate::robot::normalise`] makes of `raw`, the same
/// number from one division instead of eight: the most active sensor is the normalised
/// largest raw value (a division by a positive constant keeps the order of its operands).
pub fn sensor_term_raw(raw: &ProximityRaw) -> f64 {
    let most = raw.iter().copied().max().unwrap_or(0);
    f64::from(f32::from(most.min(IR_RAW_MAX)) / f32::from(IR_RAW_MAX))
}

/// The n of `normalize`: the steps taken or the step limit.
fn n_of(normalize: Normalize, steps: u64, max_steps: u64) -> u64 {
    match normalize {
        Normalize::Taken => steps,
        Normalize::Max => max_steps,
    }
}

/// The average of `sum` over the n of `normalize`.
fn average(sum: f64, normalize: Normalize, steps: u64, max_steps: u64) -> f64 {
    let n = n_of(normalize, steps, max_steps);
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// R_F of the flock's cohesion, mm: a group this spread or more has none. 600 mm, the
/// radius from which aggregation starts.
pub const FLOCK_RADIUS_MM: f64 = 600.0;

/// One robot of a team in a step of [`GroupFitness::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// Its pose after the step.
    pub pose: Pose,
    /// It has not hit yet, this step included (a_k).
    pub alive: bool,
    /// Its sensor term i_k in [0, 1]: its most active proximity sensor during the step.
    pub i: f64,
}

/// A team's running collective fitness (aggregation, flock; see the module documentation):
/// feed it every step's robots, then [`GroupFitness::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct GroupFitness {
    experiment: Experiment,
    /// R_0, the start's group radius, mm.
    start_radius_mm: f64,
    /// The centre's travel: S_t, stepped by the flock only (aggregation does not use it).
    travel: CentreTravel,
    /// How the flock pays the travel.
    flock_gain: FlockGain,
    /// c_0 and the last step's c_t, mm.
    centres_mm: [(f64, f64); 2],
    /// v · Δt, mm.
    full_step_mm: f64,
    sum: f64,
    steps: u64,
}

impl GroupFitness {
    /// Nothing accumulated yet: the team at its start `start` (at least one robot), full speed
    /// `full_step_mm` per step, the flock's centre speed S_t taken over windows of
    /// `window_steps` steps (W; e.g.
    /// [`CENTRE_WINDOW_STEPS`](crate::analysis::group::CENTRE_WINDOW_STEPS)), the travel paid
    /// as `flock_gain` says.
    pub fn new(
        experiment: Experiment,
        start: &[Pose],
        full_step_mm: f64,
        window_steps: usize,
        flock_gain: FlockGain,
    ) -> Self {
        let g = GroupState::of(start);
        let centre_mm = g.map_or((0.0, 0.0), |g| g.centre_mm);
        Self {
            experiment,
            start_radius_mm: g.map_or(0.0, |g| g.radius_mm),
            travel: CentreTravel::new(centre_mm, full_step_mm, window_steps),
            flock_gain,
            centres_mm: [centre_mm; 2],
            full_step_mm,
            sum: 0.0,
            steps: 0,
        }
    }

    /// The gain g_t of a step whose robots ended as `robots` (as many as the start had),
    /// the centre's travel taking the step; 0 for no robots.
    fn gain(&mut self, robots: &[Member]) -> f64 {
        let poses: Vec<Pose> = robots.iter().map(|m| m.pose).collect();
        let Some(g) = GroupState::of(&poses) else {
            return 0.0;
        };
        let scale_mm = if self.experiment == Experiment::Flock { FLOCK_RADIUS_MM } else { self.start_radius_mm };
        let cohesion = if scale_mm > 0.0 { (1.0 - g.radius_mm / scale_mm).max(0.0) } else { 1.0 };
        let n = robots.len() as f64;
        match self.experiment {
            Experiment::Flock => {
                self.centres_mm[1] = g.centre_mm;
                let speed = match self.flock_gain {
                    FlockGain::Speed => self.travel.step(g.centre_mm).min(1.0),
                    FlockGain::Distance => 1.0,
                };
                let clear: f64 = robots.iter().filter(|m| m.alive).map(|m| 1.0 - m.i).sum();
                cohesion * speed * clear / n
            }
            _ => cohesion * robots.iter().filter(|m| m.alive).count() as f64 / n,
        }
    }

    /// Add one step.
    pub fn step(&mut self, robots: &[Member]) {
        self.sum += self.gain(robots);
        self.steps += 1;
    }

    /// The fitness of the episode: the average gain over n steps (see [`Normalize`]), times
    /// the distance D for the flock's [`FlockGain::Distance`].
    pub fn finish(&self, normalize: Normalize, max_steps: u64) -> f64 {
        let mean = average(self.sum, normalize, self.steps, max_steps);
        if self.experiment != Experiment::Flock || self.flock_gain == FlockGain::Speed {
            return mean;
        }
        let [(x0, y0), (x, y)] = self.centres_mm;
        let full_mm = self.full_step_mm * n_of(normalize, self.steps, max_steps) as f64;
        mean * if full_mm > 0.0 { (math::hypot(x - x0, y - y0) / full_mm).min(1.0) } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::group::{CENTRE_WINDOW_STEPS, LONG_CENTRE_WINDOW_STEPS};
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
    fn recurrent_maze_networks_default_to_a_smaller_mutation_noise() {
        let maze = Experiment::Maze.defaults();
        assert_eq!(maze.mutation_sigma_of(NetworkKind::Feedforward), 1.5);
        for kind in [NetworkKind::Elman, NetworkKind::Ctrnn] {
            assert_eq!(maze.mutation_sigma_of(kind), 1.0, "{kind:?}");
        }
        let walls = Experiment::AvoidWalls.defaults();
        assert_eq!(walls.mutation_sigma_of(NetworkKind::Elman), walls.mutation_sigma);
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

    fn at(x_mm: f64, y_mm: f64, alive: bool, i: f64) -> Member {
        Member { pose: Pose { x_mm, y_mm, heading_rad: 0.0 }, alive, i }
    }

    #[test]
    fn aggregation_gain_by_hand() {
        // Start: two robots 400 mm apart, R_0 = 200.
        let start = [at(0.0, 0.0, true, 0.0).pose, at(400.0, 0.0, true, 0.0).pose];
        let mut f = GroupFitness::new(Experiment::Aggregation, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        // 100 mm apart: R = 50, C = 1 − 50/200 = 0.75; both alive, IR ignored.
        f.step(&[at(150.0, 0.0, true, 0.9), at(250.0, 0.0, true, 0.0)]);
        // Then one has hit: A = 1/2, R = 25: 0.875 / 2.
        f.step(&[at(175.0, 0.0, false, 0.0), at(225.0, 0.0, true, 0.0)]);
        // Spread wider than at the start: no cohesion, not negative.
        f.step(&[at(-100.0, 0.0, true, 0.0), at(500.0, 0.0, true, 0.0)]);
        assert!((f.finish(Normalize::Taken, 10) - (0.75 + 0.4375 + 0.0) / 3.0).abs() < 1e-12);
        assert!((f.finish(Normalize::Max, 10) - (0.75 + 0.4375) / 10.0).abs() < 1e-12);
        // One robot is a group of radius 0: cohesion 1, so its share alive.
        let mut one =
            GroupFitness::new(Experiment::Aggregation, &[start[0]], 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        one.step(&[at(3.0, 0.0, true, 0.5)]);
        one.step(&[at(3.0, 0.0, false, 0.0)]);
        assert_eq!(one.finish(Normalize::Taken, 2), 0.5);
        assert_eq!(
            GroupFitness::new(Experiment::Aggregation, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed)
                .finish(Normalize::Taken, 5),
            0.0
        );
    }

    #[test]
    fn flock_gain_by_hand() {
        // Two robots 200 mm apart, centre at (100, 0); full speed 8 mm per step.
        let start = [at(0.0, 0.0, true, 0.0).pose, at(200.0, 0.0, true, 0.0).pose];
        let mut f = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        // Both 4 mm up: the centre moves half the full step; R = 100, C = 1 − 100/600;
        // i = 0.5 and 0: Q = (0.5 + 1)/2.
        f.step(&[at(0.0, 4.0, true, 0.5), at(200.0, 4.0, true, 0.0)]);
        let first = (1.0 - 100.0 / 600.0) * 0.5 * 0.75;
        // Then 12 mm on (faster than full speed: S = 1), one has hit: Q = 1/2.
        f.step(&[at(0.0, 16.0, false, 0.0), at(200.0, 16.0, true, 0.0)]);
        let second = (1.0 - 100.0 / 600.0) * 1.0 * 0.5;
        assert!((f.finish(Normalize::Taken, 4) - (first + second) / 2.0).abs() < 1e-12);
        // Standing still, or spread beyond R_F, gains nothing.
        let mut still = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        still.step(&[at(0.0, 0.0, true, 0.0), at(200.0, 0.0, true, 0.0)]);
        still.step(&[at(-700.0, 50.0, true, 0.0), at(700.0, 50.0, true, 0.0)]);
        assert_eq!(still.finish(Normalize::Taken, 2), 0.0);
        // The speed is the centre's displacement over the last 50 steps: a centre that jumps
        // a full step back and forth earns S_t = 1/t at odd t ≤ 50 and nothing after.
        let mut jitter = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        let mut expected = 0.0;
        for t in 1..=200 {
            let y_mm = if t % 2 == 1 { 8.0 } else { 0.0 };
            jitter.step(&[at(0.0, y_mm, true, 0.0), at(200.0, y_mm, true, 0.0)]);
            if t % 2 == 1 && t <= 50 {
                expected += (1.0 - 100.0 / 600.0) / f64::from(t);
            }
        }
        assert!((jitter.finish(Normalize::Taken, 200) - expected / 200.0).abs() < 1e-12);
        // A lone robot's share: its own forward speed |V_L + V_R| times (1 − i).
        let mut p = [0.0; 8];
        p[2] = 0.25;
        assert!((Fitness::gain(Experiment::Flock, &p, 0.5, 0.25) - 0.75 * 0.75).abs() < 1e-12);
        assert_eq!(Fitness::gain(Experiment::Aggregation, &p, 0.0, 0.0), 1.0);
    }

    #[test]
    fn a_window_of_two_laps_pays_a_circling_group_nothing() {
        // Two robots 200 mm apart (R = 100, C = 5/6, nothing seen) whose centre drives a
        // circle at full speed, 8 mm a step: a lap of 100 steps, radius 800 / 2π mm.
        use std::f64::consts::{PI, TAU};
        let pair = |t: u32, lap_steps: f64| {
            let a = TAU * f64::from(t) / lap_steps;
            let (x, y) = (8.0 * lap_steps / TAU * math::cos(a), 8.0 * lap_steps / TAU * math::sin(a));
            [at(x - 100.0, y, true, 0.0), at(x + 100.0, y, true, 0.0)]
        };
        let start = pair(0, 100.0).map(|m| m.pose);
        let mut short = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        let mut long = GroupFitness::new(Experiment::Flock, &start, 8.0, LONG_CENTRE_WINDOW_STEPS, FlockGain::Speed);
        let cohesion = 1.0 - 100.0 / 600.0;
        for t in 1..=400 {
            let (s, l) = (short.gain(&pair(t, 100.0)), long.gain(&pair(t, 100.0)));
            // 50 steps are half a lap: the centre crosses a diameter, 1600 / 2π mm in the
            // 400 mm of 50 full steps, S = 2/π; 200 steps are two laps: it is back, S = 0.
            if t >= 50 {
                assert!((s - cohesion * 2.0 / PI).abs() < 1e-9, "t {t}: {s}");
            }
            if t >= 200 {
                assert!(l.abs() < 1e-9, "t {t}: {l}");
            }
        }
        // On a circle as large as the window (a lap of 200 steps, nearly straight over 50) the
        // short window pays S = sin(π/4) / (π/4) = 0.90 after 50 steps, the long one still 0.
        let start = pair(0, 200.0).map(|m| m.pose);
        let mut short = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Speed);
        let mut long = GroupFitness::new(Experiment::Flock, &start, 8.0, LONG_CENTRE_WINDOW_STEPS, FlockGain::Speed);
        for t in 1..=200 {
            let (s, l) = (short.gain(&pair(t, 200.0)), long.gain(&pair(t, 200.0)));
            if t >= 50 {
                assert!((s - cohesion * math::sin(PI / 4.0) / (PI / 4.0)).abs() < 1e-9, "t {t}: {s}");
            }
            if t == 200 {
                assert!(l.abs() < 1e-9, "{l}");
            }
        }
        // A pair that drives straight at full speed earns C over either window.
        let line = |t: u32| [at(-100.0, 8.0 * f64::from(t), true, 0.0), at(100.0, 8.0 * f64::from(t), true, 0.0)];
        let mut long = GroupFitness::new(
            Experiment::Flock,
            &line(0).map(|m| m.pose),
            8.0,
            LONG_CENTRE_WINDOW_STEPS,
            FlockGain::Speed,
        );
        for t in 1..=300 {
            long.step(&line(t));
        }
        assert!((long.finish(Normalize::Taken, 300) - cohesion).abs() < 1e-12);
    }

    #[test]
    fn flock_distance_gain_by_hand() {
        // Two robots 200 mm apart (R = 100, C = 5/6), full speed 8 mm a step, drive 4 mm up
        // a step for 10 steps, i = 0.5 and 0 (Q = 3/4), then stand 10 steps, the first halted
        // (Q = 1/2): mean(C · Q) = 5/6 · (10 · 3/4 + 10 · 1/2) / 20, D = 40 / (20 · 8).
        let start = [at(0.0, 0.0, true, 0.0).pose, at(200.0, 0.0, true, 0.0).pose];
        let mut f = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Distance);
        for t in 1..=20 {
            let y_mm = 4.0 * f64::from(t.min(10));
            f.step(&[at(0.0, y_mm, t <= 10, 0.5), at(200.0, y_mm, true, 0.0)]);
        }
        let cq = 5.0 / 6.0 * (10.0 * 0.75 + 10.0 * 0.5);
        assert!((f.finish(Normalize::Taken, 20) - cq / 20.0 * (40.0 / 160.0)).abs() < 1e-12);
        // Over a limit of 40 steps: both means over 40.
        assert!((f.finish(Normalize::Max, 40) - cq / 40.0 * (40.0 / 320.0)).abs() < 1e-12);
        // Back where it started: no distance, no fitness; faster than full speed: D = 1.
        let mut back = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Distance);
        back.step(&[at(0.0, 8.0, true, 0.0), at(200.0, 8.0, true, 0.0)]);
        back.step(&[at(0.0, 0.0, true, 0.0), at(200.0, 0.0, true, 0.0)]);
        assert_eq!(back.finish(Normalize::Taken, 2), 0.0);
        let mut fast = GroupFitness::new(Experiment::Flock, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Distance);
        fast.step(&[at(0.0, 20.0, true, 0.0), at(200.0, 20.0, true, 0.0)]);
        assert!((fast.finish(Normalize::Taken, 1) - 5.0 / 6.0).abs() < 1e-12);
        // Aggregation ignores it: R = 50 of R_0 = 100, C · A = 0.5.
        let mut agg = GroupFitness::new(Experiment::Aggregation, &start, 8.0, CENTRE_WINDOW_STEPS, FlockGain::Distance);
        agg.step(&[at(50.0, 0.0, true, 0.0), at(150.0, 0.0, true, 0.0)]);
        assert_eq!(agg.finish(Normalize::Taken, 1), 0.5);
    }
}
