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
    ///
    /// The same as [`State::finish`] given the population's fitness (each individual `i`
    /// scored by `evaluator.evaluate(genome, seed, generation, i)`) and, with post-evaluation,
    /// the [`post_score`] of each of the [`candidates`]: that is how evaluation can be done
    /// elsewhere (the Python package spreads it over Ray) with the same result.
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
        let scores = (champions.top > 0).then(|| post_evaluate(&self.population, &fitness, evaluator, champions, seed));
        self.finish(&fitness, scores.as_deref(), evaluator.config.trials, params, champions, seed)
    }

    /// End the current generation from its fitness (one per individual, in order) and, with
    /// post-evaluation (`champions.top > 0`), the post-evaluation score of each of the
    /// [`candidates`] (in their order): choose its champion, update the best, breed the next
    /// generation. `trials` is the episodes per evaluation (for the evaluation count).
    ///
    /// # Errors
    /// The population is empty, the fitness or scores do not match the population or the
    /// candidates, or breeding fails ([`GaError`]).
    pub fn finish(
        &mut self,
        fitness: &[f64],
        scores: Option<&[f64]>,
        trials: u32,
        params: &GaParams,
        champions: Champions,
        seed: u64,
    ) -> Result<GenerationStats, GaError> {
        let g = self.generation;
        let n = self.population.len();
        if n == 0 {
            return Err(GaError::EmptyPopulation);
        }
        if fitness.len() != n {
            return Err(GaError::FitnessCount { population: n, fitness: fitness.len() });
        }
        let mut stats = statistics(g, fitness, trials.max(1));
        let champion = match (champions.top, scores) {
            (0, _) => {
                let top = ga::best(fitness).unwrap_or(0);
                Best { genome: self.population[top].clone(), fitness: fitness[top], generation: g }
            }
            (_, Some(scores)) => {
                let order = candidates(fitness, champions.top);
                if scores.len() != order.len() {
                    return Err(GaError::FitnessCount { population: order.len(), fitness: scores.len() });
                }
                let (i, score) = choose(&order, scores);
                stats.champion = Some(score);
                Best { genome: self.population[i].clone(), fitness: score, generation: g }
            }
            (_, None) => return Err(GaError::FitnessCount { population: champions.top.min(n), fitness: 0 }),
        };
        if self.best.as_ref().is_none_or(|b| champion.fitness > b.fitness) {
            self.best = Some(champion.clone());
        }
        self.last_best = Some(champion);
        let mut rng = SimRng::seed_from_u64(splitmix(seed ^ splitmix(u64::from(g) + 1)));
        self.population = ga::next_generation(&self.population, fitness, params, &mut rng)?;
        self.generation += 1;
        Ok(stats)
    }
}

/// The individuals post-evaluated for the champion: the `top` fittest (at least one), the
/// fitter first, ties by the lower index.
pub fn candidates(fitness: &[f64], top: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
    order.truncate(top.max(1));
    order
}

/// A candidate's post-evaluation score: its mean fitness over `episodes` (from
/// [`Evaluator::post_episodes`]), summed in their order.
pub fn post_score(evaluator: &Evaluator<'_>, genome: &[f32], episodes: &[(StartChoice, u64)]) -> f64 {
    let results: Vec<f64> = episodes.iter().map(|&(start, s)| evaluator.episode(genome, start, s).fitness).collect();
    mean_score(&results)
}

/// The mean of one candidate's post-evaluation episodes, summed in order.
fn mean_score(results: &[f64]) -> f64 {
    results.iter().sum::<f64>() / results.len().max(1) as f64
}

/// The champion among the candidates: the first with the highest score.
fn choose(order: &[usize], scores: &[f64]) -> (usize, f64) {
    let mut best = (order[0], f64::NEG_INFINITY);
    for (&i, &score) in order.iter().zip(scores) {
        if score > best.1 {
            best = (i, score);
        }
    }
    best
}

/// The post-evaluation score of each of the [`candidates`]. Every episode runs on the pool;
/// the sums are sequential, so the result does not depend on the thread count.
fn post_evaluate(
    population: &[Vec<f32>],
    fitness: &[f64],
    evaluator: &Evaluator<'_>,
    champions: Champions,
    seed: u64,
) -> Vec<f64> {
    let order = candidates(fitness, champions.top);
    let episodes = evaluator.post_episodes(seed, champions.trials);
    let jobs: Vec<(usize, StartChoice, u64)> =
        order.iter().flat_map(|&i| episodes.iter().map(move |&(start, s)| (i, start, s))).collect();
    let results: Vec<f64> =
        jobs.par_iter().map(|&(i, start, s)| evaluator.episode(&population[i], start, s).fitness).collect();
    let per = episodes.len().max(1);
    results.chunks(per).map(mean_score).collect()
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
