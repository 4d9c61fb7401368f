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
use crate::sim::SimRng;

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

/// The best individual of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// Its weights.
    pub genome: Vec<f32>,
    /// Its fitness when it was evaluated.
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
    /// Evaluations so far in the run (population × trials per generation).
    pub evaluations: u64,
}

/// The `log.csv` header.
pub const LOG_HEADER: &str = "generation,best,mean,std,min,evaluations,seconds";

impl State {
    /// Generation 0: a random population drawn from the run's seed.
    pub fn new(params: &GaParams, genes: usize, seed: u64) -> Result<Self, GaError> {
        let mut rng = SimRng::seed_from_u64(splitmix(seed ^ 0x5EED_0000_0000_0001));
        let population = ga::initial_population(params.population, genes, params.init_range, &mut rng)?;
        Ok(Self { generation: 0, population, best: None, last_best: None })
    }

    /// Evaluate the current generation (on the current rayon pool), update the best, breed
    /// the next one. Returns the generation's statistics.
    pub fn advance(
        &mut self,
        evaluator: &Evaluator<'_>,
        params: &GaParams,
        seed: u64,
    ) -> Result<GenerationStats, GaError> {
        let g = self.generation;
        let fitness: Vec<f64> = self
            .population
            .par_iter()
            .enumerate()
            .map(|(i, genome)| evaluator.evaluate(genome, seed, u64::from(g), i as u64))
            .collect();
        let stats = statistics(g, &fitness, evaluator.config.trials.max(1));
        let top = ga::best(&fitness).unwrap_or(0);
        let champion = Best { genome: self.population[top].clone(), fitness: fitness[top], generation: g };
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
    }
}

/// A `log.csv` row (no line terminator); generations are numbered from 1 there.
pub fn log_row(s: &GenerationStats, seconds: f64) -> String {
    format!(
        "{},{:.6},{:.6},{:.6},{:.6},{},{:.3}",
        s.generation + 1,
        s.best,
        s.mean,
        s.std,
        s.min,
        s.evaluations,
        seconds
    )
}
