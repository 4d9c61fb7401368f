//! The genetic algorithm of the paper (§2.2, Algorithm 1, Table 4.1): real-valued genomes,
//! elitism, roulette-wheel selection, one-point crossover and biased mutation.
//!
//! One generation, [`next_generation`]:
//!
//! 1. the `E` best individuals go to the new population unchanged (step 3b);
//! 2. `N − E` individuals are chosen by roulette wheel into `P'` (step 3b);
//! 3. crossover step (3c-i): if `P'` has an odd count its first chromosome passes unchanged;
//!    then consecutive pairs cross with probability `p_c` (else they are copied);
//! 4. mutation step (3c-ii): each chromosome of `P''` is mutated with probability `p_m`;
//! 5. the new population is the elites followed by `P''`.
//!
//! Every random draw comes from the one `rng` passed in, in a fixed order (all selection
//! spins, then the crossover pass, then the mutation pass), so a generation is a pure
//! function of (population, fitness, parameters, RNG state), independent of how fitness was
//! computed in parallel.

use crate::math;
use rand::{Rng, RngExt};

/// A chromosome: a network's weights, in the order documented on
/// [`Network`](crate::controller::Network#weight-order).
pub type Genome = Vec<f32>;

/// Parameters of the genetic algorithm. The defaults are the paper's (Table 4.1) where it
/// gives a value, and documented choices where it does not.
#[derive(Debug, Clone, PartialEq)]
pub struct GaParams {
    /// Population size `N` (Table 4.1: 150).
    pub population: usize,
    /// Elites `E`, copied unchanged into the next generation. Algorithm 1 takes `E` as an
    /// input but Table 4.1 gives no value; the default 2 keeps the best individual (so the
    /// best fitness found can only be lost to evaluation noise, not to the operators), and a
    /// second one because a fitness measured from one random start can flatter an individual.
    /// It costs 1.3 % of the population and keeps `N − E` even, so no chromosome skips
    /// crossover. 0 is allowed (no elitism).
    pub elites: usize,
    /// Probability `p_c` that a pair of chromosomes is crossed (Table 4.1: 0.7).
    pub crossover_prob: f64,
    /// Probability `p_m` that a chromosome is mutated (Table 4.1: 0.7). The paper calls it
    /// "mutation probability" next to the per-pair crossover probability, and its Algorithm 1
    /// applies the mutation operator per chromosome, so this is a per-chromosome probability;
    /// which genes change is [`GaParams::mutation_rate`].
    pub mutation_prob: f64,
    /// Probability that each gene of a chromosome being mutated receives noise. Not in the
    /// paper. The default 1 (every weight of a mutated chromosome moves, as in Montana &
    /// Davis' (1989) biased mutation, which adds noise to each weight) was chosen by
    /// experiment (EXPERIMENTS.md): on `worlds/avoid-walls.world` at the paper's settings,
    /// over seeds 1–10, the best network of the run drove 200 steps without a hit from 58
    /// of the 60 (seed, start) pairs, against 21 of 60 with a per-gene rate of 0.1 and
    /// sd 0.3.
    pub mutation_rate: f64,
    /// Standard deviation of the Gaussian noise added to a mutated weight ("biased"
    /// mutation: noise is added to the weight, not a fresh value put in its place). Not in
    /// the paper; the default 0.5 was chosen with `mutation_rate` (0.2 and 0.3 evolved too
    /// slowly within 150 generations, 0.7 slightly worse than 0.5). It is below the spread
    /// of the initial weights' range, so it is a step, not a restart.
    pub mutation_sigma: f32,
    /// Initial weights are uniform in [−init_range, init_range] (the paper: "randomly
    /// initialized weights"; default 1).
    pub init_range: f32,
}

impl Default for GaParams {
    fn default() -> Self {
        Self {
            population: 150,
            elites: 2,
            crossover_prob: 0.7,
            mutation_prob: 0.7,
            mutation_rate: 1.0,
            mutation_sigma: 0.5,
            init_range: 1.0,
        }
    }
}

/// An invalid [`GaParams`] field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaParamsError {
    /// A population of 0.
    #[error("the population must have at least 1 individual")]
    EmptyPopulation,
    /// More elites than individuals.
    #[error("{elites} elites do not fit in a population of {population}")]
    TooManyElites {
        /// Elites asked for.
        elites: usize,
        /// Population size.
        population: usize,
    },
    /// A probability outside [0, 1] (or NaN).
    #[error("{name} must be a probability in [0, 1]; got {value}")]
    Probability {
        /// The field, e.g. `crossover_prob`.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A negative or non-finite mutation standard deviation.
    #[error("mutation_sigma must be a finite number ≥ 0; got {0}")]
    Sigma(f32),
    /// A negative or non-finite initial weight range.
    #[error("init_range must be a finite number ≥ 0; got {0}")]
    InitRange(f32),
}

impl GaParams {
    /// Check every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), GaParamsError> {
        if self.population == 0 {
            return Err(GaParamsError::EmptyPopulation);
        }
        if self.elites > self.population {
            return Err(GaParamsError::TooManyElites { elites: self.elites, population: self.population });
        }
        for (name, value) in [
            ("crossover_prob", self.crossover_prob),
            ("mutation_prob", self.mutation_prob),
            ("mutation_rate", self.mutation_rate),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(GaParamsError::Probability { name, value });
            }
        }
        if !(self.mutation_sigma.is_finite() && self.mutation_sigma >= 0.0) {
            return Err(GaParamsError::Sigma(self.mutation_sigma));
        }
        check_range(self.init_range)
    }
}

fn check_range(range: f32) -> Result<(), GaParamsError> {
    if range.is_finite() && range >= 0.0 { Ok(()) } else { Err(GaParamsError::InitRange(range)) }
}

/// Why a generation could not be produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaError {
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] GaParamsError),
    /// The previous population is empty.
    #[error("the population is empty")]
    EmptyPopulation,
    /// Fitness values and individuals do not pair up.
    #[error("{fitness} fitness values for {population} individuals")]
    FitnessCount {
        /// Individuals.
        population: usize,
        /// Fitness values.
        fitness: usize,
    },
    /// Genomes of different lengths (crossover needs equal lengths).
    #[error("genome {index} has {len} genes; genome 0 has {expected}")]
    GenomeLength {
        /// The first genome that differs.
        index: usize,
        /// Its length.
        len: usize,
        /// The length of genome 0.
        expected: usize,
    },
    /// Fewer individuals than elites to keep.
    #[error("{elites} elites cannot be taken from a population of {population}")]
    TooFewForElites {
        /// Elites asked for.
        elites: usize,
        /// Individuals available.
        population: usize,
    },
}

/// A standard normal deviate, N(0, 1), by the Box–Muller transform from two uniform draws
/// (`√(−2 ln u₁) · cos 2πu₂`, with `u₁ ∈ (0, 1]` so the logarithm is finite). Written out
/// rather than taken from `rand_distr`, so the stream is fixed by this code alone.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * math::ln(u1)).sqrt() * math::cos(std::f64::consts::TAU * u2)
}

/// The initial population `P(0)`: `n` genomes of `genes` weights each, uniform in
/// [−range, range] (step 1 of Algorithm 1; the paper: "randomly initialized weights").
/// `range` must be finite and ≥ 0 (0 gives all-zero genomes).
pub fn initial_population<R: Rng + ?Sized>(
    n: usize,
    genes: usize,
    range: f32,
    rng: &mut R,
) -> Result<Vec<Genome>, GaParamsError> {
    check_range(range)?;
    Ok((0..n).map(|_| (0..genes).map(|_| rng.random_range(-range..=range)).collect()).collect())
}

/// An initial population grown from one genome (incremental evolution, `evolve
/// --init-network`): `n` genomes, the first `genome` itself, each other a copy of it
/// mutated once by [`mutate`] at `rate` and `sigma` (the GA's own mutation), in order, so
/// the copies explore around the network while the network itself stays in the population.
/// `n` = 0 gives none.
pub fn seeded_population<R: Rng + ?Sized>(n: usize, genome: &[f32], rate: f64, sigma: f32, rng: &mut R) -> Vec<Genome> {
    (0..n)
        .map(|k| {
            let mut copy = genome.to_vec();
            if k > 0 {
                mutate(&mut copy, rate, sigma, rng);
            }
            copy
        })
        .collect()
}

/// The weight roulette gives one fitness value: itself if finite and positive, otherwise 0.
/// Negative fitness counts as 0 (it cannot have a negative share of the wheel); NaN and ±∞
/// also count as 0, so one broken evaluation cannot take over the population.
fn wheel_weight(f: f64) -> f64 {
    if f.is_finite() && f > 0.0 { f } else { 0.0 }
}

/// A roulette wheel built once per generation: individual `i` is drawn with probability
/// `w_i / Σ w` where `w_i` is its fitness, negative, NaN and infinite fitness counting as 0.
/// If no individual has a positive weight, every individual is equally likely.
///
/// A spin is one uniform draw and a binary search in the cumulative sums, O(log N).
#[derive(Debug, Clone, PartialEq)]
pub struct Roulette {
    /// Cumulative weights, scaled by the largest weight (so the sum cannot overflow);
    /// empty when all weights are 0 (uniform choice).
    cumulative: Vec<f64>,
    /// Number of individuals.
    len: usize,
}

impl Roulette {
    /// A wheel for these fitness values; `None` if there are none.
    pub fn new(fitness: &[f64]) -> Option<Self> {
        if fitness.is_empty() {
            return None;
        }
        let max = fitness.iter().copied().map(wheel_weight).fold(0.0, f64::max);
        let cumulative = if max > 0.0 {
            fitness
                .iter()
                .scan(0.0, |sum, &f| {
                    *sum += wheel_weight(f) / max;
                    Some(*sum)
                })
                .collect()
        } else {
            Vec::new()
        };
        Some(Self { cumulative, len: fitness.len() })
    }

    /// Number of individuals on the wheel.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a wheel has at least one individual.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Spin: the index of the chosen individual.
    pub fn spin<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let Some(&total) = self.cumulative.last() else {
            return rng.random_range(0..self.len);
        };
        let u = rng.random::<f64>() * total;
        // First i with cumulative[i] > u: zero-weight individuals own an empty interval.
        let i = self.cumulative.partition_point(|&c| c <= u);
        if i < self.len {
            i
        } else {
            // u rounded up to the total: the last individual with a positive weight.
            self.cumulative.windows(2).rposition(|w| w[1] > w[0]).map_or(0, |j| j + 1)
        }
    }
}

/// Fitness-proportional (roulette-wheel) selection of one index, as [`Roulette::spin`];
/// `None` for an empty slice. Builds the wheel each call (O(N)); to draw many, build one
/// [`Roulette`].
pub fn roulette<R: Rng + ?Sized>(fitness: &[f64], rng: &mut R) -> Option<usize> {
    Roulette::new(fitness).map(|w| w.spin(rng))
}

/// One-point crossover in place: a cut point `c` uniform in `1..len` (so each child keeps at
/// least one gene of each parent; 0 and `len`, which would just copy the parents, are never
/// drawn), then the tails `[c..]` are swapped. Returns `c`. Genomes shorter than 2 genes
/// cannot be cut: nothing changes, no random number is drawn, and `len` is returned.
///
/// # Panics
///
/// If the genomes have different lengths (a programming error: one population has one
/// network shape).
pub fn one_point_crossover<R: Rng + ?Sized>(a: &mut [f32], b: &mut [f32], rng: &mut R) -> usize {
    assert_eq!(a.len(), b.len(), "crossover of genomes of different lengths");
    let len = a.len();
    if len < 2 {
        return len;
    }
    let cut = rng.random_range(1..len);
    a[cut..].swap_with_slice(&mut b[cut..]);
    cut
}

/// Biased mutation (Montana & Davis): each gene, independently with probability `rate`,
/// gets Gaussian noise of standard deviation `sigma` added to its current value. Returns how
/// many genes were changed. One uniform draw per gene, plus two per mutated gene.
pub fn mutate<R: Rng + ?Sized>(genome: &mut [f32], rate: f64, sigma: f32, rng: &mut R) -> usize {
    let mut changed = 0;
    for g in genome.iter_mut() {
        if rng.random::<f64>() < rate {
            *g += (f64::from(sigma) * standard_normal(rng)) as f32;
            changed += 1;
        }
    }
    changed
}

/// What one reproduction step did: counts for logging and tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Reproduction {
    /// Pairs that were crossed.
    pub crossovers: usize,
    /// Pairs considered for crossover.
    pub pairs: usize,
    /// Chromosomes chosen for mutation.
    pub mutated: usize,
    /// Genes changed by mutation, over all chromosomes.
    pub genes_mutated: usize,
}

/// The reproduction step of Algorithm 1 (3c) on the selected chromosomes `P'`, in place,
/// turning them into `P''`: if their count is odd, the first is left out of crossover; then
/// pairs `(1, 2), (3, 4), …` (or `(0, 1), …` for an even count) are each crossed with
/// probability `crossover_prob` (one draw per pair, then the cut); then each chromosome is
/// mutated with probability `mutation_prob` (one draw per chromosome, then [`mutate`]).
///
/// # Panics
///
/// If two paired genomes have different lengths (see [`one_point_crossover`]).
pub fn reproduce<R: Rng + ?Sized>(selected: &mut [Genome], params: &GaParams, rng: &mut R) -> Reproduction {
    let mut stats = Reproduction::default();
    let skip = selected.len() % 2;
    for pair in selected[skip..].chunks_exact_mut(2) {
        stats.pairs += 1;
        if rng.random::<f64>() < params.crossover_prob {
            let (a, b) = pair.split_at_mut(1);
            one_point_crossover(&mut a[0], &mut b[0], rng);
            stats.crossovers += 1;
        }
    }
    for genome in selected.iter_mut() {
        if rng.random::<f64>() < params.mutation_prob {
            stats.genes_mutated += mutate(genome, params.mutation_rate, params.mutation_sigma, rng);
            stats.mutated += 1;
        }
    }
    stats
}

/// Sort key making NaN the worst fitness (the order of [`ranking`]).
pub fn rank_key(f: f64) -> f64 {
    if f.is_nan() { f64::NEG_INFINITY } else { f }
}

/// Indices from best to worst fitness; ties (equal fitness) keep the lower index first, NaN
/// counts as the worst. Deterministic.
pub fn ranking(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| rank_key(fitness[b]).total_cmp(&rank_key(fitness[a])).then(a.cmp(&b)));
    order
}

/// The index of the best individual: the highest fitness, the lowest index among equals,
/// NaN counting as the worst; `None` if there are none. (Step 3 of Algorithm 1 returns the
/// individual "with minimal value of fitness function": a slip in the paper, since both of
/// its fitness functions are maximised and its roulette favours high fitness.)
pub fn best(fitness: &[f64]) -> Option<usize> {
    ranking(fitness).first().copied()
}

/// One generation of Algorithm 1 (steps 3a–3c), producing `params.population` genomes:
/// the `params.elites` best of `population` (by [`ranking`]) unchanged, first, then
/// `population − elites` chromosomes chosen by [`Roulette`] and passed through
/// [`reproduce`]. The previous population may have a different size (e.g. on resume) but
/// must be non-empty, hold at least `elites` genomes of one length, and have one fitness
/// value per genome.
///
/// Randomness, in order: the `N − E` roulette spins, then the crossover pass, then the
/// mutation pass, all from `rng`.
pub fn next_generation<R: Rng + ?Sized>(
    population: &[Genome],
    fitness: &[f64],
    params: &GaParams,
    rng: &mut R,
) -> Result<Vec<Genome>, GaError> {
    next_generation_with_stats(population, fitness, params, rng).map(|(p, _)| p)
}

/// [`next_generation`], also returning what the reproduction step did.
pub fn next_generation_with_stats<R: Rng + ?Sized>(
    population: &[Genome],
    fitness: &[f64],
    params: &GaParams,
    rng: &mut R,
) -> Result<(Vec<Genome>, Reproduction), GaError> {
    params.validate()?;
    let Some(first) = population.first() else {
        return Err(GaError::EmptyPopulation);
    };
    if fitness.len() != population.len() {
        return Err(GaError::FitnessCount { population: population.len(), fitness: fitness.len() });
    }
    if let Some((index, g)) = population.iter().enumerate().find(|(_, g)| g.len() != first.len()) {
        return Err(GaError::GenomeLength { index, len: g.len(), expected: first.len() });
    }
    if params.elites > population.len() {
        return Err(GaError::TooFewForElites { elites: params.elites, population: population.len() });
    }
    let mut next: Vec<Genome> = Vec::with_capacity(params.population);
    next.extend(ranking(fitness).into_iter().take(params.elites).map(|i| population[i].clone()));
    let wheel = Roulette::new(fitness).ok_or(GaError::EmptyPopulation)?;
    let mut selected: Vec<Genome> =
        (0..params.population - params.elites).map(|_| population[wheel.spin(rng)].clone()).collect();
    let stats = reproduce(&mut selected, params, rng);
    next.append(&mut selected);
    Ok((next, stats))
}
