//! A whole evolution: generations of evaluation (in parallel) and breeding (sequential),
//! with per-generation statistics and a resumable state.
//!
//! Reproducibility: an episode's seed is a hash of (run seed, generation, individual, trial),
//! and generation g breeds with a generator seeded from (run seed, g). The run's random
//! state is therefore the pair (seed, generation): a checkpoint that stores the generation
//! and the population resumes exactly, and the thread count changes nothing.
//!
//! A run evaluated on a robot (`evolve --evaluate-on`) measures one individual at a time
//! ([`State::record`]) and keeps the fitness measured so far in [`State::evaluated`], so its
//! checkpoint can be written after every evaluation; breeding is the same [`State::finish`],
//! so the selection and mutation of a generation depend on its fitness alone, never on
//! where the run was interrupted.

use std::collections::{HashMap, HashSet};

use rand::SeedableRng;
use rayon::prelude::*;

use super::evaluate::{EPISODES_TOGETHER, EvalError, Evaluation, Evaluator};
use super::fitness::Fitness;
use super::ga::{self, GaError, GaParams};
use crate::render::csv::LOG_HEADER;
use crate::seed::{Stream, stream_seed};
use crate::sim::episode::StepRecord;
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
    /// The fitness of the first individuals of this generation, in population order, when
    /// they are evaluated one at a time ([`State::record`]); empty otherwise, and again once
    /// the generation is finished. Checkpointed.
    pub evaluated: Vec<f64>,
    /// The post-evaluation scores of the last generation's candidates, so that a candidate
    /// met again is not run again; not checkpointed (see [`PostScores`]).
    pub post_scores: PostScores,
    /// The population's fitness, when it was measured while the generation before it was
    /// post-evaluated ([`State::advance_ranked`]); not checkpointed (see [`Ahead`]).
    pub ahead: Ahead,
}

/// The fitness of a generation's population measured ahead of its turn: while the generation
/// before it was post-evaluated, on the same threads, so that neither waits at its own ends
/// for its last episodes ([`State::advance_ranked`]).
///
/// Breeding needs only a generation's fitness, never its post-evaluation, so the next
/// population is known as soon as the fitness is; each of its episodes has its seed (run
/// seed, generation, individual, trial), so measuring it early gives the same numbers. Kept
/// with what it was measured for (generation, run seed, the population's bits), it is used
/// only for that population. A cache, not part of the run's state: any two compare equal,
/// and a resumed run measures its first population again.
#[derive(Debug, Clone, Default)]
pub struct Ahead {
    /// What the fitness was measured for: generation, run seed, the population's bits.
    key: Option<(u32, u64, Vec<Vec<u32>>)>,
    /// Each individual's fitness, in population order.
    fitness: Vec<f64>,
}

impl PartialEq for Ahead {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Ahead {
    /// The fitness measured ahead for `population` at `generation` of run `seed`, if it was;
    /// the cache is empty afterwards.
    fn take(&mut self, generation: u32, seed: u64, population: &[Vec<f32>]) -> Option<Vec<f64>> {
        let key = self.key.take()?;
        let fitness = std::mem::take(&mut self.fitness);
        let same = key.0 == generation
            && key.1 == seed
            && key.2.len() == population.len()
            && key.2.iter().zip(population).all(|(bits, genome)| {
                bits.len() == genome.len() && bits.iter().zip(genome).all(|(b, w)| *b == w.to_bits())
            });
        same.then_some(fitness)
    }
}

/// What a run knows of the post-evaluation of genomes still in its population: each one's
/// fitness in the episodes of [`Evaluator::post_episodes`] measured so far.
///
/// An episode's fitness is a pure function of the genome and of the episode, whose seeds
/// are fixed for the whole run. The candidates of a generation are often genomes met before
/// (the elites, copies that neither crossover nor mutation touched), so what was measured
/// of them is taken from here instead of being measured again: the same numbers, without
/// the episodes. A candidate whose post-evaluation was cut short (it could not be the
/// champion: see [`State::advance`]) keeps the episodes it ran, and runs only the others
/// if it is ever needed in full. Genomes that leave the population are forgotten. A cache,
/// not part of the run's state: any two compare equal, and a resumed run starts with an
/// empty one.
#[derive(Debug, Clone, Default)]
pub struct PostScores {
    /// The episodes the results were measured on.
    episodes: Vec<(StartChoice, u64)>,
    /// By genome, as bits (so `-0.0` and `0.0` differ): each episode's fitness, once run.
    results: HashMap<Vec<u32>, Vec<Option<f64>>>,
}

impl PartialEq for PostScores {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl PostScores {
    /// Forget every genome not in `population`: it can be a candidate again only if it
    /// comes back, which mutation makes all but impossible.
    fn keep_only(&mut self, population: &[Vec<f32>]) {
        if self.results.is_empty() {
            return;
        }
        let alive: HashSet<Vec<u32>> = population.iter().map(|g| genome_bits(g)).collect();
        self.results.retain(|genome, _| alive.contains(genome));
    }
}

/// A genome's weights as bits: equal genomes, and only they, give the same episodes.
fn genome_bits(genome: &[f32]) -> Vec<u32> {
    genome.iter().map(|w| w.to_bits()).collect()
}

/// How each generation's champion is chosen.
///
/// A fitness is one noisy episode (or a few) from a random start, so the individual with
/// the highest fitness is often a lucky one. With `top > 0` the `top` best of each
/// generation are re-evaluated (post-evaluation, standard practice in evolutionary
/// robotics) on every start of the world, `trials` times each, with seeds fixed for the
/// whole run ([`Evaluator::post_episodes`]); the champion is the one with the highest score
/// ([`Evaluator::post_score_of`]: the mean, or the worst start's mean where the world's
/// `champion-score` says so).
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
    /// Its score: the post-evaluation score when champions are post-evaluated, else its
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

impl State {
    /// Generation 0: a random population drawn from the run's seed.
    pub fn new(params: &GaParams, genes: usize, seed: u64) -> Result<Self, GaError> {
        let mut rng = SimRng::seed_from_u64(stream_seed(seed, Stream::InitialPopulation));
        let population = ga::initial_population(params.population, genes, params.init_range, &mut rng)?;
        Ok(Self::at_start(population))
    }

    /// Generation 0 grown from a saved network's `genome` ([`ga::seeded_population`], with
    /// the run's mutation rate and sigma, drawn from the run's seed as [`State::new`]'s
    /// random one): evolution goes on from the network (`evolve --init-network`).
    ///
    /// # Errors
    /// The parameters are invalid.
    pub fn from_genome(params: &GaParams, genome: &[f32], seed: u64) -> Result<Self, GaError> {
        params.validate()?;
        let mut rng = SimRng::seed_from_u64(stream_seed(seed, Stream::InitialPopulation));
        let population =
            ga::seeded_population(params.population, genome, params.mutation_rate, params.mutation_sigma, &mut rng);
        Ok(Self::at_start(population))
    }

    /// Generation 0 of `population`, nothing evaluated yet.
    fn at_start(population: Vec<Vec<f32>>) -> Self {
        Self {
            generation: 0,
            population,
            best: None,
            last_best: None,
            evaluated: Vec::new(),
            post_scores: PostScores::default(),
            ahead: Ahead::default(),
        }
    }

    /// The individual to evaluate next when they are evaluated one at a time: the first
    /// without a fitness in [`State::evaluated`]; `None` once all of them have one (then
    /// [`State::finish_recorded`] ends the generation).
    pub fn next_individual(&self) -> Option<usize> {
        let i = self.evaluated.len();
        (i < self.population.len()).then_some(i)
    }

    /// Record the fitness of [`State::next_individual`].
    ///
    /// # Errors
    /// Every individual of the generation has its fitness already.
    pub fn record(&mut self, fitness: f64) -> Result<(), GaError> {
        if self.next_individual().is_none() {
            return Err(GaError::FitnessCount { population: self.population.len(), fitness: self.evaluated.len() + 1 });
        }
        self.evaluated.push(fitness);
        Ok(())
    }

    /// End the generation from the fitness [`State::record`]ed, without post-evaluation
    /// (the champion is the highest fitness): [`State::finish`] with
    /// [`State::evaluated`].
    ///
    /// # Errors
    /// Not every individual has its fitness yet, or breeding fails ([`GaError`]).
    pub fn finish_recorded(&mut self, trials: u32, params: &GaParams, seed: u64) -> Result<GenerationStats, GaError> {
        let fitness = std::mem::take(&mut self.evaluated);
        let result = self.finish(&fitness, None, trials, params, Champions::NONE, seed);
        if result.is_err() {
            self.evaluated = fitness;
        }
        result
    }

    /// Evaluate the current generation (on the current rayon pool), choose its champion,
    /// update the best, breed the next one. Returns the generation's statistics.
    ///
    /// The same as [`State::finish`] given the population's fitness (each individual `i`
    /// scored by `evaluator.evaluate(genome, seed, generation, i)`) and, with post-evaluation,
    /// the [`post_score`] of each of the [`candidates`]: that is how evaluation can be done
    /// elsewhere (the Python package spreads it over Ray) with the same result. Only the
    /// champion's score is needed for that result: where an episode's fitness is bounded
    /// ([`Fitness::range`], avoid walls), a candidate stops its post-evaluation as soon as
    /// it cannot be the champion, and its score is not measured ([`State::advance_ranked`]
    /// with `keep > 0` measures every one).
    pub fn advance(
        &mut self,
        evaluator: &Evaluator<'_>,
        params: &GaParams,
        champions: Champions,
        seed: u64,
    ) -> Result<GenerationStats, GaError> {
        self.advance_ranked(evaluator, params, champions, seed, 0, false).map(|(stats, _)| stats)
    }

    /// [`State::advance`], also returning the generation's `keep` best individuals, best
    /// first, as [`ranked`] orders them: by their post-evaluation score, or by their fitness
    /// without post-evaluation. The run is the same whatever `keep` is.
    ///
    /// With `next` (another generation follows), the next generation's population is bred as
    /// soon as this one's fitness is known and evaluated while this one is post-evaluated, on
    /// the same threads, and kept in [`State::ahead`] for the next call, which must be with
    /// the same evaluator. The post-evaluation's
    /// rounds (each waits for its longest episode) and the population's last episodes then
    /// leave no thread idle while the other has work. The results are the same with or
    /// without `next`, call by call: an episode's fitness depends on its seed alone, and
    /// breeding on the fitness alone.
    ///
    /// # Errors
    /// As [`State::finish`].
    pub fn advance_ranked(
        &mut self,
        evaluator: &Evaluator<'_>,
        params: &GaParams,
        champions: Champions,
        seed: u64,
        keep: usize,
        next: bool,
    ) -> Result<(GenerationStats, Vec<Ranked>), GaError> {
        let g = self.generation;
        let fitness = match self.ahead.take(g, seed, &self.population) {
            Some(fitness) => fitness,
            None => evaluate_population(evaluator, &self.population, seed, g),
        };
        // In population order, after the parallel evaluation, so the log is the same whatever
        // the thread count (`yaks-rs -vv evolve`).
        for (individual, f) in fitness.iter().enumerate() {
            tracing::debug!(generation = g + 1, individual, fitness = f, "evaluated");
        }
        // Ranking candidates needs all their scores; choosing the champion does not.
        let cut = keep == 0;
        let post = |known: &mut PostScores| {
            (champions.top > 0)
                .then(|| post_evaluate(&self.population, &fitness, evaluator, champions, seed, known, cut))
        };
        let mut known = std::mem::take(&mut self.post_scores);
        let (scores, bred) = if next {
            // Breeding needs the fitness only: the next population is evaluated beside the
            // post-evaluation, which then has work for any thread its rounds leave idle.
            let (scores, bred) = rayon::join(
                || post(&mut known),
                || {
                    let population = breed(&self.population, &fitness, params, seed, g)?;
                    let fitness = evaluate_population(evaluator, &population, seed, g + 1);
                    Ok::<_, GaError>((population, fitness))
                },
            );
            (scores, Some(bred))
        } else {
            (post(&mut known), None)
        };
        self.post_scores = known;
        if let Some(scores) = &scores {
            for (individual, &score) in candidates(&fitness, champions.top).iter().zip(scores) {
                if score.is_nan() {
                    tracing::debug!(
                        generation = g + 1,
                        individual,
                        "post-evaluation cut short: cannot be the champion"
                    );
                } else {
                    tracing::debug!(generation = g + 1, individual, score, "post-evaluated");
                }
            }
        }
        let best: Vec<Ranked> = ranked(&fitness, scores.as_deref(), champions.top)
            .into_iter()
            .take(keep)
            .map(|(individual, score)| Ranked { individual, genome: self.population[individual].clone(), score })
            .collect();
        let (stats, champion) = self.champion(&fitness, scores.as_deref(), evaluator.config.trials, champions)?;
        let population = match bred {
            Some(bred) => {
                let (population, fitness) = bred?;
                self.ahead =
                    Ahead { key: Some((g + 1, seed, population.iter().map(|p| genome_bits(p)).collect())), fitness };
                population
            }
            None => breed(&self.population, &fitness, params, seed, g)?,
        };
        self.conclude(champion, population);
        self.post_scores.keep_only(&self.population);
        Ok((stats, best))
    }

    /// End the current generation from its fitness (one per individual, in order) and, with
    /// post-evaluation (`champions.top > 0`), the post-evaluation score of each of the
    /// [`candidates`] (in their order; a `NaN` score, a candidate whose post-evaluation was
    /// cut short, is never the champion): choose its champion, update the best, breed the
    /// next generation. `trials` is the episodes per evaluation (for the evaluation count).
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
        let (stats, champion) = self.champion(fitness, scores, trials, champions)?;
        let population = breed(&self.population, fitness, params, seed, self.generation)?;
        self.conclude(champion, population);
        Ok(stats)
    }

    /// The statistics and the champion of the current generation, as [`State::finish`]
    /// chooses it.
    fn champion(
        &self,
        fitness: &[f64],
        scores: Option<&[f64]>,
        trials: u32,
        champions: Champions,
    ) -> Result<(GenerationStats, Best), GaError> {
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
        Ok((stats, champion))
    }

    /// The generation ends with `champion` (the best if it beats it) and `population` next.
    fn conclude(&mut self, champion: Best, population: Vec<Vec<f32>>) {
        if self.best.as_ref().is_none_or(|b| champion.fitness > b.fitness) {
            self.best = Some(champion.clone());
        }
        self.last_best = Some(champion);
        self.population = population;
        self.generation += 1;
        self.evaluated.clear();
    }
}

/// Each individual's fitness in generation `g` of run `seed`, on the current rayon pool.
/// The same as each individual's [`Evaluator::evaluate`], with the episodes run together.
fn evaluate_population(evaluator: &Evaluator<'_>, population: &[Vec<f32>], seed: u64, g: u32) -> Vec<f64> {
    let trials = evaluator.config.trials.max(1);
    let jobs: Vec<(&[f32], StartChoice, u64)> = population
        .iter()
        .enumerate()
        .flat_map(|(i, genome)| {
            evaluator
                .evaluation_seeds(seed, u64::from(g), i as u64)
                .map(|s| (genome.as_slice(), StartChoice::Random, s))
        })
        .collect();
    run_jobs(evaluator, &jobs)
        .chunks(trials as usize)
        .map(|r| r.iter().map(|e| e.fitness).sum::<f64>() / f64::from(trials))
        .collect()
}

/// The most episodes handed to one thread at a time: enough for [`Evaluator::episodes`] to
/// keep [`EPISODES_TOGETHER`] running as some end before others.
const JOBS_PER_TASK: usize = EPISODES_TOGETHER;

/// Every job's [`Evaluation`], in order, on the current rayon pool. A short list (a round of
/// post-evaluation) goes out in smaller parts, at least two for each thread, so that no
/// thread is left with most of it.
fn run_jobs(evaluator: &Evaluator<'_>, jobs: &[(&[f32], StartChoice, u64)]) -> Vec<Evaluation> {
    let per_task = (jobs.len() / (2 * rayon::current_num_threads())).clamp(1, JOBS_PER_TASK);
    jobs.par_chunks(per_task).flat_map_iter(|c| evaluator.episodes(c)).collect()
}

/// The population after generation `g` (of `population` with `fitness`): its breeding, with
/// the generator of (run seed, `g`).
fn breed(
    population: &[Vec<f32>],
    fitness: &[f64],
    params: &GaParams,
    seed: u64,
    g: u32,
) -> Result<Vec<Vec<f32>>, GaError> {
    let mut rng = SimRng::seed_from_u64(stream_seed(seed, Stream::Breeding { generation: g }));
    ga::next_generation(population, fitness, params, &mut rng)
}

/// One individual of an evaluated generation, as [`State::advance_ranked`] returns it.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    /// Its index in the generation's population.
    pub individual: usize,
    /// Its weights.
    pub genome: Vec<f32>,
    /// Its score: the post-evaluation score when champions are post-evaluated, else its
    /// fitness (as [`Best::fitness`]).
    pub score: f64,
}

/// A generation's individuals from best to worst with their scores: with post-evaluation
/// (`top > 0` and `scores` those of the [`candidates`]), the candidates alone, by score,
/// ties in candidate order, so the first is the generation's champion; without, every
/// individual by fitness (ties by the lower index, NaN last).
pub fn ranked(fitness: &[f64], scores: Option<&[f64]>, top: usize) -> Vec<(usize, f64)> {
    match scores {
        Some(scores) if top > 0 => {
            let mut order: Vec<(usize, f64)> =
                candidates(fitness, top).into_iter().zip(scores.iter().copied()).collect();
            // A stable sort: equal scores keep the candidates' order, as the champion's choice does.
            order.sort_by(|a, b| ga::rank_key(b.1).total_cmp(&ga::rank_key(a.1)));
            order
        }
        _ => ga::ranking(fitness).into_iter().map(|i| (i, fitness[i])).collect(),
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

/// The paths a run's best network (`genome`) drives, as `best.svg` draws them, each with its
/// label: one episode from each start of the evaluator's world (from a random place, chosen
/// by `seed`, if it has none); a team's (`robots` > 1) one episode from the first start, a
/// path per robot. Step 0 of each path is its start.
///
/// # Errors
/// The genome does not fit the network, or a start is not usable.
pub fn best_paths(
    evaluator: &Evaluator<'_>,
    genome: &[f32],
    seed: u64,
) -> Result<Vec<(String, Vec<StepRecord>)>, EvalError> {
    let starts: Vec<(String, StartChoice)> = match evaluator.world.starts.len() {
        0 => vec![("random place".into(), StartChoice::Random)],
        n => (0..n).map(|k| (format!("start {k}"), StartChoice::Index(k))).collect(),
    };
    let robots = evaluator.config.robots;
    if robots > 1 {
        let (name, start) = &starts[0];
        let mut records = vec![Vec::new(); robots];
        let e = evaluator.team_episode_with(genome, *start, seed, |i, r| records[i].push(r.clone()))?;
        return Ok(records
            .into_iter()
            .enumerate()
            .map(|(i, r)| (format!("robot {i}, {name} (team fitness {:.3})", e.fitness), r))
            .collect());
    }
    starts
        .into_iter()
        .map(|(name, start)| {
            let mut records = Vec::new();
            let e = evaluator.episode_with(genome, start, seed, |r| records.push(r.clone()))?;
            Ok((format!("{name} (fitness {:.3})", e.fitness), records))
        })
        .collect()
}

/// A candidate's post-evaluation score over `episodes` (from [`Evaluator::post_episodes`]):
/// [`Evaluator::post_score_of`] its fitness in each.
pub fn post_score(evaluator: &Evaluator<'_>, genome: &[f32], episodes: &[(StartChoice, u64)]) -> f64 {
    let results: Vec<f64> = episodes.iter().map(|&(start, s)| evaluator.episode(genome, start, s).fitness).collect();
    evaluator.post_score_of(&results)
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

/// How far below another candidate's least possible score a candidate's greatest possible
/// score must be for its post-evaluation to stop: far more than the rounding of a mean of
/// [`MAX_TRIALS`](super::limits::MAX_TRIALS) × starts episodes, so a candidate stopped
/// could not have been the champion whatever the order of the sums.
const CUT_MARGIN: f64 = 1e-9;

/// The post-evaluation score of each of the [`candidates`], in their order; `NaN` for a
/// candidate whose post-evaluation was cut short, which cannot be the champion.
///
/// The episodes of a candidate (a distinct genome) not in `known` run on the pool, and
/// each score is [`Evaluator::post_score_of`] its episodes in their order, so the scores do
/// not depend on the thread count, nor on what `known` held. With `cut`, when the
/// experiment's episode fitness is bounded ([`Fitness::range`]), a candidate stops as soon
/// as its greatest possible score (its episodes so far, the best for the rest) falls below
/// another's least possible one. The candidates run one trial from every start at a time;
/// after the first, unless one is complete already, the best so far runs all its episodes,
/// so that its score bounds the others soonest. The champion
/// and its score are those of the full post-evaluation: only the scores of candidates that
/// could not win are missing. `known` is left with what this generation measured.
fn post_evaluate(
    population: &[Vec<f32>],
    fitness: &[f64],
    evaluator: &Evaluator<'_>,
    champions: Champions,
    seed: u64,
    known: &mut PostScores,
    cut: bool,
) -> Vec<f64> {
    let order = candidates(fitness, champions.top);
    let episodes = evaluator.post_episodes(seed, champions.trials);
    if known.episodes != episodes {
        *known = PostScores { episodes: episodes.clone(), results: HashMap::new() };
    }
    let genomes: Vec<Vec<u32>> = order.iter().map(|&i| genome_bits(&population[i])).collect();
    // The first candidate of each genome, and what is known of it.
    let distinct: Vec<usize> = (0..order.len()).filter(|&k| !genomes[..k].contains(&genomes[k])).collect();
    let mut results: Vec<Vec<Option<f64>>> = distinct
        .iter()
        .map(|&k| known.results.remove(&genomes[k]).unwrap_or_else(|| vec![None; episodes.len()]))
        .collect();
    let range = if cut { Fitness::range(evaluator.config.experiment) } else { None };
    // Episodes in the order they run: one trial from every start, then the next trial.
    let trials = champions.trials.max(1) as usize;
    let mut sequence: Vec<usize> = (0..episodes.len()).collect();
    sequence.sort_by_key(|&e| e % trials);
    let per_round = (episodes.len() / trials).max(1);
    let missing = |r: &[Option<f64>]| sequence.iter().copied().filter(|&e| r[e].is_none()).collect::<Vec<usize>>();
    let complete = |r: &[Option<f64>]| r.iter().all(Option::is_some);
    // The sum and the count of the episodes run.
    let ran = |r: &[Option<f64>]| r.iter().flatten().fold((0.0, 0), |(s, n), f| (s + f, n + 1));
    let mut open: Vec<usize> = (0..distinct.len()).filter(|&d| !complete(&results[d])).collect();
    let mut run = 0;
    loop {
        if let Some((least, most)) = range {
            // A score grows with each episode's fitness: the episodes not run yet at their
            // least and at their most bound it.
            let bounds: Vec<(f64, f64)> = results
                .iter()
                .map(|r| {
                    let filled = |v: f64| r.iter().map(|x| x.unwrap_or(v)).collect::<Vec<f64>>();
                    (evaluator.post_score_of(&filled(least)), evaluator.post_score_of(&filled(most)))
                })
                .collect();
            let floor = bounds.iter().map(|b| b.0).fold(f64::NEG_INFINITY, f64::max);
            open.retain(|&d| bounds[d].1 + CUT_MARGIN >= floor);
        }
        if open.is_empty() {
            break;
        }
        let jobs: Vec<(usize, usize)> = match range {
            Some(_)
                if !results.iter().any(|r| complete(r)) && open.iter().all(|&d| ran(&results[d]).1 >= per_round) =>
            {
                // The best so far (the first of them) runs in full: its score bounds the others.
                let mean = |d: usize| {
                    let (sum, count) = ran(&results[d]);
                    sum / count as f64
                };
                let leader = open.iter().copied().rev().max_by(|&a, &b| mean(a).total_cmp(&mean(b))).unwrap_or(open[0]);
                missing(&results[leader]).into_iter().map(|e| (leader, e)).collect()
            }
            Some(_) => open
                .iter()
                .flat_map(|&d| missing(&results[d]).into_iter().take(per_round).map(move |e| (d, e)))
                .collect(),
            None => open.iter().flat_map(|&d| missing(&results[d]).into_iter().map(move |e| (d, e))).collect(),
        };
        let episode_jobs: Vec<(&[f32], StartChoice, u64)> = jobs
            .iter()
            .map(|&(d, e)| {
                let (start, s) = episodes[e];
                (population[order[distinct[d]]].as_slice(), start, s)
            })
            .collect();
        let measured: Vec<f64> = run_jobs(evaluator, &episode_jobs).into_iter().map(|e| e.fitness).collect();
        run += jobs.len();
        for (&(d, e), f) in jobs.iter().zip(measured) {
            results[d][e] = Some(f);
        }
        open.retain(|&d| !complete(&results[d]));
    }
    let scores: Vec<f64> = genomes
        .iter()
        .map(|g| {
            let d = distinct.iter().position(|&k| genomes[k] == *g).unwrap_or(0);
            let complete: Option<Vec<f64>> = results[d].iter().copied().collect();
            complete.map_or(f64::NAN, |r| evaluator.post_score_of(&r))
        })
        .collect();
    tracing::debug!(episodes = run, of = order.len() * episodes.len(), "post-evaluation episodes run");
    for (d, r) in results.into_iter().enumerate() {
        known.results.insert(genomes[distinct[d]].clone(), r);
    }
    scores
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

/// `log.csv` cut back to the header and the rows of the first `generations` generations: what
/// a run resumed from a checkpoint at that generation continues, so that a crash between the
/// log and the checkpoint never leaves a row twice.
pub fn log_up_to(log: &str, generations: u32) -> String {
    let mut text = format!("{LOG_HEADER}\n");
    for row in log.lines().skip(1).take(generations as usize) {
        text.push_str(row);
        text.push('\n');
    }
    text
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

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> GaParams {
        GaParams { population: 6, ..GaParams::default() }
    }

    #[test]
    fn recording_one_at_a_time_breeds_as_finishing_at_once() {
        let fitness = [0.3, 0.1, 0.7, 0.2, 0.7, 0.0];
        let start = State::new(&params(), 5, 9).expect("state");
        let mut at_once = start.clone();
        let stats = at_once.finish(&fitness, None, 1, &params(), Champions::NONE, 9).expect("finish");
        let mut one_by_one = start.clone();
        for (i, &f) in fitness.iter().enumerate() {
            assert_eq!(one_by_one.next_individual(), Some(i));
            one_by_one.record(f).expect("record");
        }
        assert_eq!(one_by_one.next_individual(), None);
        assert!(one_by_one.record(0.5).is_err(), "a seventh fitness for six individuals");
        // Interrupted and resumed anywhere: the state is all there is, so the result is the same.
        let mut resumed = State { evaluated: one_by_one.evaluated.clone(), ..start };
        assert_eq!(one_by_one.finish_recorded(1, &params(), 9).expect("finish"), stats);
        assert_eq!(one_by_one, at_once);
        assert!(one_by_one.evaluated.is_empty());
        resumed.finish_recorded(1, &params(), 9).expect("finish");
        assert_eq!(resumed, at_once);
        // The champion is the first of the highest fitness.
        assert_eq!(at_once.best.as_ref().map(|b| b.fitness), Some(0.7));
        let mut short = State::new(&params(), 5, 9).expect("state");
        short.record(0.5).expect("record");
        assert!(short.finish_recorded(1, &params(), 9).is_err());
        assert_eq!(short.evaluated, [0.5], "a failed finish keeps what was measured");
    }

    #[test]
    fn ranking_follows_the_post_evaluation_scores_and_starts_with_the_champion() {
        let fitness = [0.3, 0.9, 0.5, 0.8];
        // Candidates by fitness: 1, 3, 2; their scores put 2 first, then 1 and 3 tied.
        let scores = [0.4, 0.4, 0.6];
        assert_eq!(ranked(&fitness, Some(&scores), 3), [(2, 0.6), (1, 0.4), (3, 0.4)]);
        assert_eq!(choose(&candidates(&fitness, 3), &scores), (2, 0.6));
        assert_eq!(ranked(&fitness, None, 0), [(1, 0.9), (3, 0.8), (2, 0.5), (0, 0.3)]);
    }
}
