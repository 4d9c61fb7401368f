//! A whole evolution: generations of evaluation (in parallel) and breeding (sequential),
//! with per-generation statistics and a resumable state.
//!
//! Reproducibility: an episode's seed is a hash of (run seed, generation, individual, trial),
//! and generation g breeds with a generator seeded from (run seed, g). The run's random
//! state is therefore the pair (seed, generation): a checkpoint that stores the generation
//! and the population resumes exactly, and the thread count changes nothing.

use rand::SeedableRng;
use rayon::prelude::*;

use super::evaluate::{Evaluator, splitmix};
use super::ga::{self, GaError, GaParams};
use crate::sim::{SimRng, StartChoice};

/// Where an evolution stands: the population about to be evaluated, and the best so far.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// The next generation to evaluate (0-based).
    pub generation: u32,
    /// Its population.
    pub population: Vec<Vec<f32>>,
    /// The best individual evaluated so far, with its fitness and generation.
    pub best: Option<Best>,
    /// The best individual of the last generation evaluated in this process (the paper's
    /// "best individual from the last generation"); not checkpointed.
    pub last_best: Option<Best>,
}

/// How each generation's champion is chosen.
///
/// A fitness is one noisy episode (or a few) from a random start, so the individual with
/// the highest fitness is often a lucky one. With `top > 0` the `top` best of each
/// generation are re-evaluated (post-evaluation, standard practice in evolutionary
/// robotics) on every start of the world, `trials` times each, with seeds fixed for the
/// whole run ([`Evaluator::post_episodes`]); the champion is the one with the highest mean.
/// With `top = 0` the champion is simply the highest fitness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Champions {
    /// How many of the best of each generation are re-evaluated (0: none).
    pub top: usize,
    /// Episodes per start in the re-evaluation.
    pub trials: u32,
}

impl Champions {
    /// No post-evaluation: the champion is the highest single fitness.
    pub const NONE: Self = Self { top: 0, trials: 1 };
}

/// The best individual of a run, or of a generation.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// Its weights.
    pub genome: Vec<f32>,
    /// Its score: the post-evaluation mean when champions are post-evaluated, else its
    /// fitness when it was evaluated.
    pub fitness: f64,
    /// The generation it was evaluated in.
    pub generation: u32,
}

/// Statistics of one evaluated generation (a row of `log.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationStats {
    /// Generation number, 0-based.
    pub generation: u32,
    /// Highest fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
    /// Standard deviation of the fitness.
    pub std: f64,
    /// Lowest fitness.
    pub min: f64,
    /// Evaluations so far in the run (population × trials per generation), without the
    /// post-evaluation episodes.
    pub evaluations: u64,
    /// The post-evaluation score of the generation's champion (`None` without post-evaluation).
    pub champion: Option<f64>,
}

/// The `log.csv` header.
pub const LOG_HEADER: &str = "generation,best,mean,std,min,evaluations,seconds,champion";

impl State {
    /// Generation 0: a random population drawn from the run's seed.
    pub fn new(params: &GaParams, genes: usize, seed: u64) -> Result<Self, GaError> {
        let mut rng = SimRng::seed_from_u64(splitmix(seed ^ 0x5EED_0000_0000_0001));
        let population = ga::initial_population(params.population, genes, params.init_range, &mut rng)?;
        Ok(Self { generation: 0, population, best: None, last_best: None })
    }

    /// Evaluate the current generation (on the current rayon pool), choose its champion,
    /// update the best, breed the next one. Returns the generation's statistics.
    pub fn advance(
        &mut self,
        evaluator: &Evaluator<'_>,
        params: &GaParams,
        champions: Champions,
        seed: u64,
    ) -> Result<GenerationStats, GaError> {
        let g = self.generation;
        let fitness: Vec<f64> = self
            .population
            .par_iter()
            .enumerate()
            .map(|(i, genome)| evaluator.evaluate(genome, seed, u64::from(g), i as u64))
            .collect();
        let mut stats = statistics(g, &fitness, evaluator.config.trials.max(1));
        let champion = if champions.top == 0 {
            let top = ga::best(&fitness).unwrap_or(0);
            Best { genome: self.population[top].clone(), fitness: fitness[top], generation: g }
        } else {
            let (i, score) = post_evaluate(&self.population, &fitness, evaluator, champions, seed);
            stats.champion = Some(score);
            Best { genome: self.population[i].clone(), fitness: score, generation: g }
        };
        if self.best.as_ref().is_none_or(|b| champion.fitness > b.fitness) {
            self.best = Some(champion.clone());
        }
        self.last_best = Some(champion);
        let mut rng = SimRng::seed_from_u64(splitmix(seed ^ splitmix(u64::from(g) + 1)));
        self.population = ga::next_generation(&self.population, &fitness, params, &mut rng)?;
        self.generation += 1;
        Ok(stats)
    }
}

/// The index and post-evaluation score of the champion among the `champions.top` fittest
/// (ties: the fitter, then the lower index). Every episode runs on the pool; the sums are
/// sequential, so the result does not depend on the thread count.
fn post_evaluate(
    population: &[Vec<f32>],
    fitness: &[f64],
    evaluator: &Evaluator<'_>,
    champions: Champions,
    seed: u64,
) -> (usize, f64) {
    let mut order: Vec<usize> = (0..population.len()).collect();
    order.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
    order.truncate(champions.top.max(1));
    let episodes = evaluator.post_episodes(seed, champions.trials);
    let jobs: Vec<(usize, StartChoice, u64)> =
        order.iter().flat_map(|&i| episodes.iter().map(move |&(start, s)| (i, start, s))).collect();
    let results: Vec<f64> =
        jobs.par_iter().map(|&(i, start, s)| evaluator.episode(&population[i], start, s).fitness).collect();
    let per = episodes.len().max(1);
    let mut best = (order[0], f64::NEG_INFINITY);
    for (k, &i) in order.iter().enumerate() {
        let score = results[k * per..(k + 1) * per].iter().sum::<f64>() / per as f64;
        if score > best.1 {
            best = (i, score);
        }
    }
    best
}

fn statistics(generation: u32, fitness: &[f64], trials: u32) -> GenerationStats {
    let n = fitness.len().max(1) as f64;
    // Sequential sums in index order: the same bits whatever the thread count.
    let mean = fitness.iter().sum::<f64>() / n;
    let var = fitness.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n;
    GenerationStats {
        generation,
        best: fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        mean,
        std: var.sqrt(),
        min: fitness.iter().copied().fold(f64::INFINITY, f64::min),
        evaluations: (u64::from(generation) + 1) * fitness.len() as u64 * u64::from(trials),
        champion: None,
    }
}

/// A `log.csv` row (no line terminator); generations are numbered from 1 there.
pub fn log_row(s: &GenerationStats, seconds: f64) -> String {
    let champion = s.champion.map_or(String::new(), |c| format!("{c:.6}"));
    format!(
        "{},{:.6},{:.6},{:.6},{:.6},{},{:.3},{champion}",
        s.generation + 1,
        s.best,
        s.mean,
        s.std,
        s.min,
        s.evaluations,
        seconds
    )
}
