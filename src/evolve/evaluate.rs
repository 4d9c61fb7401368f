//! Evaluating one genome: build its network, run episodes in the simulator, score them.

use super::fitness::{Experiment, Fitness, GroupFitness, Member, Normalize, sensor_term_raw};
use super::limits::{InvalidRun, MAX_HIDDEN, MAX_TRIALS};
use crate::analysis::group::CENTRE_WINDOW_STEPS;
use crate::controller::{Inputs, NetController, Network, NetworkError, NetworkKind};
use crate::experiment::ChampionScore;
use crate::robot::{Robot, STEP_S, UNIT_MM_PER_S};
use crate::seed::{Stream, stream_seed};
use crate::sim::episode::{Episode, EpisodeSummary, StepRecord, run_episode, run_episodes_together, run_team_episode};
use crate::sim::sensor::SensorModel;
use crate::sim::team::{check_robots, touches_world};
use crate::sim::{Scene, SimConfig, SimRobot, StartChoice, StartError, Team};
use crate::world::World;

/// How many of a lone robot's episodes [`Evaluator::episodes`] runs together on one thread.
pub const EPISODES_TOGETHER: usize = 4;

/// Everything an evaluation depends on besides the genome and its seed.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// Which fitness.
    pub experiment: Experiment,
    /// Step limit of an episode (100 ms each).
    pub steps: u64,
    /// Episodes averaged per evaluation, each from a start drawn at random.
    pub trials: u32,
    /// What n is in the paper's average.
    pub normalize: Normalize,
    /// Layer sizes, inputs ([`Inputs::count`] of `inputs`) first, outputs (2) last.
    pub layers: Vec<usize>,
    /// What the network reads.
    pub inputs: Inputs,
    /// Sigmoid steepness.
    pub steepness: f32,
    /// The kind of network the genome is (feed-forward, the paper's, or recurrent).
    pub network: NetworkKind,
    /// The simulated robot.
    pub sim: SimConfig,
    /// Robots in the world (1: the paper's lone robot). More make a homogeneous team: every
    /// robot runs a clone of the genome, and the fitness is the team's
    /// ([`Evaluator::team_episode_with`]).
    pub robots: usize,
}

impl EvalConfig {
    /// Whether these settings are ones `yaks-rs evolve` accepts, the one check of the CLI's
    /// runs and of Python's `yaks.evaluate`: step and trial counts at least 1, `trials` at
    /// most [`MAX_TRIALS`], a positive finite steepness, hidden layers of at most
    /// [`MAX_HIDDEN`] neurons, 1 to [`MAX_ROBOTS`](crate::sim::team::MAX_ROBOTS) robots.
    ///
    /// # Errors
    /// The first setting out of range, named by its `evolve` flag.
    pub fn validate(&self) -> Result<(), InvalidRun> {
        if self.steps == 0 || self.trials == 0 {
            return Err(InvalidRun::Zero);
        }
        InvalidRun::check_size("trials", self.trials.into(), MAX_TRIALS.into())?;
        if !(self.steepness.is_finite() && self.steepness > 0.0) {
            return Err(InvalidRun::Steepness(self.steepness));
        }
        let hidden = self.layers.get(1..self.layers.len().saturating_sub(1)).unwrap_or_default();
        for &h in hidden {
            InvalidRun::check_size("hidden", h as u64, MAX_HIDDEN as u64)?;
        }
        check_robots(self.robots)?;
        Ok(())
    }
}

impl EvalConfig {
    /// The network of `genome`: these layers, steepness and kind.
    ///
    /// # Errors
    /// The genome does not fit them.
    pub fn build_network(&self, genome: &[f32]) -> Result<Network, NetworkError> {
        Network::with_kind(self.network, self.layers.clone(), self.steepness, genome.to_vec())
    }
}

/// A world ready for evaluations: shared, read-only, by every thread.
#[derive(Debug)]
pub struct Evaluator<'a> {
    /// The world.
    pub world: &'a World,
    /// Its scene.
    pub scene: &'a Scene,
    /// The IR model.
    pub ir: &'a dyn SensorModel,
    /// The settings.
    pub config: EvalConfig,
}

/// One episode's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Fitness of the episode.
    pub fitness: f64,
    /// Steps lived.
    pub steps: u64,
    /// Whether it ended on a hit.
    pub hit: bool,
    /// Zone visits.
    pub zone_visits: u32,
}

impl Evaluation {
    /// The score of an episode that could not run (its genome fits no network, its start
    /// is blocked): nothing.
    const NONE: Self = Self { fitness: 0.0, steps: 0, hit: false, zone_visits: 0 };
}

/// A lone robot's fitness as its episode goes: the paper's, step by step.
#[derive(Debug)]
struct LoneScore {
    fitness: Fitness,
    /// The robot's full speed, pulse units.
    max_speed: i32,
}

impl LoneScore {
    /// Count step `r` (not the start).
    fn step(&mut self, r: &StepRecord) {
        if r.step > 0 {
            self.fitness.step_raw_units(&r.proximity, r.units, self.max_speed);
        }
    }

    /// The episode's result, from how it went.
    fn evaluation(&self, config: &EvalConfig, summary: &EpisodeSummary) -> Evaluation {
        let zone_visits = summary.zone_visits.iter().sum();
        Evaluation {
            fitness: self.fitness.finish(config.normalize, config.steps, zone_visits),
            steps: summary.steps,
            hit: summary.first_hit.is_some(),
            zone_visits,
        }
    }
}

impl Evaluator<'_> {
    /// The mean fitness of `genome` over the configured trials.
    pub fn evaluate(&self, genome: &[f32], seed: u64, generation: u64, individual: u64) -> f64 {
        let trials = self.config.trials.max(1);
        let total: f64 = self
            .evaluation_seeds(seed, generation, individual)
            .map(|s| self.episode(genome, StartChoice::Random, s).fitness)
            .sum();
        total / f64::from(trials)
    }

    /// The episode seeds of [`Evaluator::evaluate`], one per trial, in order (each episode
    /// from a random start).
    pub fn evaluation_seeds(&self, seed: u64, generation: u64, individual: u64) -> impl Iterator<Item = u64> {
        (0..self.config.trials.max(1))
            .map(move |t| stream_seed(seed, Stream::Evolution { generation, individual, trial: u64::from(t) }))
    }

    /// The (start, episode seed) of every post-evaluation episode of run `seed`: one episode
    /// from every start of the world (six random starts in a world without any), `trials`
    /// times each. The seeds depend on (run seed, start, trial) only, so every champion of a
    /// run is judged on exactly the same episodes, whatever its generation.
    pub fn post_episodes(&self, seed: u64, trials: u32) -> Vec<(StartChoice, u64)> {
        let choice: fn(usize) -> StartChoice =
            if self.world.starts.is_empty() { |_| StartChoice::Random } else { StartChoice::Index };
        (0..self.post_starts())
            .flat_map(|k| {
                (0..trials.max(1)).map(move |t| {
                    (choice(k), stream_seed(seed, Stream::PostEvaluation { start: k as u64, trial: u64::from(t) }))
                })
            })
            .collect()
    }

    /// The starts of [`Evaluator::post_episodes`]: the world's, or six random ones.
    fn post_starts(&self) -> usize {
        match self.world.starts.len() {
            0 => 6,
            n => n,
        }
    }

    /// A candidate's post-evaluation score from its fitness in each episode of
    /// [`Evaluator::post_episodes`], in their order: the mean of them all, or, in a world
    /// whose [`ChampionScore`] is the worst start's, the mean of its episodes from the start
    /// where that mean is lowest. Summed in order, so the same bits whatever the thread count.
    pub fn post_score_of(&self, results: &[f64]) -> f64 {
        let mean = |r: &[f64]| r.iter().sum::<f64>() / r.len().max(1) as f64;
        match self.world.champion_score {
            ChampionScore::Mean => mean(results),
            ChampionScore::WorstStart => {
                let per_start = (results.len() / self.post_starts()).max(1);
                results.chunks(per_start).map(mean).reduce(f64::min).unwrap_or(0.0)
            }
        }
    }

    /// The result of each of `jobs` (genome, start, episode seed), in their order: what
    /// [`Evaluator::episode`] gives for each. A lone robot's episodes run
    /// [`EPISODES_TOGETHER`] at a time ([`run_episodes_together`]), which changes nothing
    /// but the time they take; a team's run one after another.
    pub fn episodes(&self, jobs: &[(&[f32], StartChoice, u64)]) -> Vec<Evaluation> {
        if self.is_team() || jobs.len() < 2 {
            return jobs.iter().map(|&(genome, start, seed)| self.episode(genome, start, seed)).collect();
        }
        let mut results = vec![Evaluation::NONE; jobs.len()];
        let mut pending = jobs.iter().enumerate();
        let next = || {
            // A job that cannot start scores as in `episode`: nothing.
            pending.find_map(|(k, &(genome, start, seed))| {
                let Episode { robot, controller, tag } = self.lone_start(genome, start, seed).ok()?;
                Some(Episode { robot, controller, tag: (k, tag) })
            })
        };
        run_episodes_together(
            EPISODES_TOGETHER,
            self.config.steps,
            true,
            next,
            |(_, score), r| score.step(r),
            |(k, score), summary| results[k] = score.evaluation(&self.config, &summary),
        );
        results
    }

    /// Whether an episode is a team's ([`Evaluator::team_episode_with`]): more than one
    /// robot, or a collective experiment.
    fn is_team(&self) -> bool {
        self.config.robots > 1 || self.config.experiment.is_collective()
    }

    /// A lone robot's episode of `genome` from `start` with `seed`, as it begins: the robot
    /// (zones that move in the maze), the network's controller and the fitness to come.
    fn lone_start(
        &self,
        genome: &[f32],
        start: StartChoice,
        seed: u64,
    ) -> Result<Episode<'_, NetController, LoneScore>, EvalError> {
        let net = self.config.build_network(genome)?;
        let controller = NetController::with_inputs(net, self.config.inputs)?;
        let sim = SimConfig { relocate_zones: self.config.experiment == Experiment::Maze, ..self.config.sim.clone() };
        let robot = SimRobot::new(self.world, self.scene, self.ir, sim, start, seed)?;
        let tag = LoneScore { fitness: Fitness::new(self.config.experiment), max_speed: robot.max_speed() };
        Ok(Episode { robot, controller, tag })
    }

    /// One evaluation episode: stops at the step limit or the first hit (a team's, when
    /// every robot has hit). A collective experiment's is always a team's, of one robot or
    /// more (a team of one is the lone robot, step by step).
    pub fn episode(&self, genome: &[f32], start: StartChoice, seed: u64) -> Evaluation {
        let result = if self.is_team() {
            self.team_episode_with(genome, start, seed, |_, _| {})
        } else {
            self.episode_with(genome, start, seed, |_| {})
        };
        result.unwrap_or(Evaluation::NONE)
    }

    /// [`Evaluator::episode`], showing every step to `observe` (step 0 is the start).
    pub fn episode_with(
        &self,
        genome: &[f32],
        start: StartChoice,
        seed: u64,
        mut observe: impl FnMut(&StepRecord),
    ) -> Result<Evaluation, EvalError> {
        let Episode { mut robot, mut controller, tag: mut score } = self.lone_start(genome, start, seed)?;
        let summary = run_episode(&mut robot, &mut controller, self.config.steps, true, |r| {
            score.step(r);
            observe(r);
        });
        Ok(score.evaluation(&self.config, &summary))
    }
}

impl Evaluator<'_> {
    /// A team's evaluation episode: [`EvalConfig::robots`] robots ([`Team`]) each driven by
    /// a clone of `genome`'s network, each halted at its own first hit (its first against the
    /// world where the world says `halt walls`: [`Team::hit_halts`]); the episode ends at
    /// the step limit or when every robot is halted. Zones are the team's: a zone found by any
    /// robot counts for all (and moves, in the maze). Each robot's fitness is the paper's,
    /// over its own steps, with the team's zone visits; the team's fitness is their mean.
    /// In a collective experiment the team's fitness is instead its [`GroupFitness`], of
    /// every robot's pose after each step (a halted robot stays where it stopped).
    /// `observe` sees each robot's steps with its number (step 0 is the start).
    pub fn team_episode_with(
        &self,
        genome: &[f32],
        start: StartChoice,
        seed: u64,
        mut observe: impl FnMut(usize, &StepRecord),
    ) -> Result<Evaluation, EvalError> {
        let net = self.config.build_network(genome)?;
        let controller = NetController::with_inputs(net, self.config.inputs)?;
        let n = self.config.robots.max(1);
        let mut controllers = vec![controller; n];
        let sim = SimConfig { relocate_zones: self.config.experiment == Experiment::Maze, ..self.config.sim.clone() };
        let mut team = Team::new(self.world, self.scene, self.ir, sim, n, start, seed)?;
        let max_speed = team.max_speed();
        let body = team.body().clone();
        // Whether a robot's hit halts it, as the team decides it (the world's `halt`).
        let halts = |r: &StepRecord| self.world.halt.halts(r.hit, || touches_world(self.scene, &body, &r.pose));
        let mut fitness = vec![Fitness::new(self.config.experiment); n];
        let collective = self.config.experiment.is_collective();
        // The robots as the last step left them; a step is complete when the next one begins
        // (robots are shown in order, step by step) or the episode ends.
        let mut members: Vec<Member> = (0..n).map(|i| Member { pose: team.pose(i), alive: true, i: 0.0 }).collect();
        let start: Vec<_> = members.iter().map(|m| m.pose).collect();
        let full_step_mm = f64::from(max_speed) * UNIT_MM_PER_S * STEP_S;
        let window_steps = self.world.centre_window_steps.map_or(CENTRE_WINDOW_STEPS, |w| w as usize);
        let mut group =
            GroupFitness::new(self.config.experiment, &start, full_step_mm, window_steps, self.world.flock_gain);
        let mut step = 0;
        let summary = run_team_episode(&mut team, &mut controllers, self.config.steps, true, |i, r| {
            if r.step > 0 {
                if collective {
                    if r.step != step && step > 0 {
                        group.step(&members);
                    }
                    step = r.step;
                    members[i] =
                        Member { pose: r.pose, alive: members[i].alive && !halts(r), i: sensor_term_raw(&r.proximity) };
                } else {
                    fitness[i].step_raw_units(&r.proximity, r.units, max_speed);
                }
            }
            observe(i, r);
        });
        if step > 0 {
            group.step(&members);
        }
        let zone_visits = summary.zone_visits.iter().sum();
        let total: f64 = fitness.iter().map(|f| f.finish(self.config.normalize, self.config.steps, zone_visits)).sum();
        Ok(Evaluation {
            fitness: if collective { group.finish(self.config.normalize, self.config.steps) } else { total / n as f64 },
            steps: summary.steps,
            hit: summary.first_hits.iter().any(Option::is_some),
            zone_visits,
        })
    }
}

/// Why an episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The genome does not fit the layers.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The start is not usable.
    #[error(transparent)]
    Start(#[from] StartError),
}
