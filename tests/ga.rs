//! The genetic-algorithm operators: parameters, initial population, roulette-wheel
//! selection, one-point crossover, biased mutation, and one generation of Algorithm 1.
//! Statistical checks are seeded (so they never flake) and allow 5 standard errors.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use yaks::evolve::ga::{
    self, GaError, GaParams, GaParamsError, Genome, Roulette, best, initial_population, mutate, next_generation,
    next_generation_with_stats, one_point_crossover, ranking, reproduce, roulette, standard_normal,
};

fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

/// |count − n·p| within 5 binomial standard errors.
fn assert_binomial(count: usize, n: usize, p: f64, what: &str) {
    let mean = n as f64 * p;
    let se = (n as f64 * p * (1.0 - p)).sqrt();
    assert!((count as f64 - mean).abs() <= 5.0 * se.max(1.0), "{what}: {count} vs {mean:.1} ± {se:.1}");
}

fn counts(fitness: &[f64], draws: usize, seed: u64) -> Vec<usize> {
    let wheel = Roulette::new(fitness).expect("non-empty");
    let mut r = rng(seed);
    let mut c = vec![0; fitness.len()];
    for _ in 0..draws {
        c[wheel.spin(&mut r)] += 1;
    }
    c
}

// ---------------------------------------------------------------- parameters

#[test]
fn defaults_are_table_4_1() {
    let p = GaParams::default();
    assert_eq!((p.population, p.crossover_prob, p.mutation_prob), (150, 0.7, 0.7));
    assert_eq!((p.elites, p.mutation_rate, p.mutation_sigma, p.init_range), (2, 1.0, 0.5, 1.0));
    p.validate().expect("defaults are valid");
}

#[test]
fn params_validation() {
    let with = |f: fn(&mut GaParams)| {
        let mut p = GaParams::default();
        f(&mut p);
        p.validate()
    };
    assert_eq!(with(|p| p.population = 0), Err(GaParamsError::EmptyPopulation));
    assert_eq!(with(|p| p.elites = 151), Err(GaParamsError::TooManyElites { elites: 151, population: 150 }));
    with(|p| p.elites = 150).expect("all elites is allowed");
    with(|p| p.elites = 0).expect("no elites is allowed");
    assert_eq!(
        with(|p| p.crossover_prob = 1.5),
        Err(GaParamsError::Probability { name: "crossover_prob", value: 1.5 })
    );
    assert!(matches!(with(|p| p.mutation_prob = -0.1), Err(GaParamsError::Probability { name: "mutation_prob", .. })));
    assert!(matches!(
        with(|p| p.mutation_rate = f64::NAN),
        Err(GaParamsError::Probability { name: "mutation_rate", .. })
    ));
    assert!(matches!(with(|p| p.mutation_sigma = -1.0), Err(GaParamsError::Sigma(_))));
    assert!(matches!(with(|p| p.mutation_sigma = f32::INFINITY), Err(GaParamsError::Sigma(_))));
    assert!(matches!(with(|p| p.init_range = f32::NAN), Err(GaParamsError::InitRange(_))));
    assert_eq!(
        with(|p| p.crossover_prob = 2.0).expect_err("bad").to_string(),
        "crossover_prob must be a probability in [0, 1]; got 2"
    );
}

// ---------------------------------------------------------------- initial population

#[test]
fn initial_population_is_uniform_in_range() {
    let pop = initial_population(150, 46, 1.0, &mut rng(1)).expect("valid");
    assert_eq!(pop.len(), 150);
    assert!(pop.iter().all(|g| g.len() == 46));
    let all: Vec<f32> = pop.iter().flatten().copied().collect();
    assert!(all.iter().all(|w| (-1.0..=1.0).contains(w)));
    let mean = all.iter().map(|&w| f64::from(w)).sum::<f64>() / all.len() as f64;
    let var = all.iter().map(|&w| (f64::from(w) - mean).powi(2)).sum::<f64>() / all.len() as f64;
    assert!(mean.abs() < 0.03, "{mean}");
    assert!((var - 1.0 / 3.0).abs() < 0.02, "variance of U[-1,1] is 1/3: {var}");
    assert!(all.iter().any(|&w| w > 0.99) && all.iter().any(|&w| w < -0.99));
    let narrow = initial_population(10, 5, 0.25, &mut rng(2)).expect("valid");
    assert!(narrow.iter().flatten().all(|w| w.abs() <= 0.25));
    let zero = initial_population(3, 4, 0.0, &mut rng(3)).expect("valid");
    assert!(zero.iter().flatten().all(|&w| w == 0.0));
    assert_eq!(initial_population(3, 4, -1.0, &mut rng(3)), Err(GaParamsError::InitRange(-1.0)));
    assert_eq!(initial_population(5, 7, 1.0, &mut rng(9)), initial_population(5, 7, 1.0, &mut rng(9)));
}

// ---------------------------------------------------------------- roulette

#[test]
fn roulette_frequencies_match_fitness_shares() {
    let fitness = [1.0, 2.0, 3.0, 4.0, 0.0];
    let n = 100_000;
    let c = counts(&fitness, n, 11);
    for (i, &f) in fitness.iter().enumerate() {
        assert_binomial(c[i], n, f / 10.0, &format!("individual {i}"));
    }
    assert_eq!(c[4], 0, "zero fitness is never chosen");
}

#[test]
fn roulette_counts_negative_and_broken_fitness_as_zero() {
    let n = 100_000;
    let c = counts(&[-5.0, 1.0, -1.0, 3.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY], n, 12);
    assert_eq!((c[0], c[2], c[4], c[5], c[6]), (0, 0, 0, 0, 0));
    assert_binomial(c[1], n, 0.25, "1 of 4");
    assert_binomial(c[3], n, 0.75, "3 of 4");
    let only = counts(&[0.0, 0.0, 2.5, 0.0], 1000, 13);
    assert_eq!(only, vec![0, 0, 1000, 0]);
}

#[test]
fn roulette_without_positive_fitness_is_uniform() {
    let n = 100_000;
    for (seed, fitness) in [(14, vec![0.0; 5]), (15, vec![-1.0, -2.0, 0.0, -0.5, f64::NAN])] {
        let c = counts(&fitness, n, seed);
        for &ci in &c {
            assert_binomial(ci, n, 0.2, "uniform");
        }
    }
}

#[test]
fn roulette_handles_huge_and_tiny_fitness() {
    // The sum of these overflows f64; the wheel scales by the largest first.
    let c = counts(&[f64::MAX, f64::MAX, 0.0], 10_000, 16);
    assert_binomial(c[0], 10_000, 0.5, "huge");
    let c = counts(&[1e-300, 3e-300], 10_000, 17);
    assert_binomial(c[1], 10_000, 0.75, "tiny");
}

#[test]
fn roulette_function_and_empty() {
    assert_eq!(roulette(&[], &mut rng(0)), None);
    assert!(Roulette::new(&[]).is_none());
    assert_eq!(roulette(&[0.0, 1.0], &mut rng(0)), Some(1));
    let w = Roulette::new(&[1.0, 2.0]).expect("non-empty");
    assert_eq!((w.len(), w.is_empty()), (2, false));
}

// ---------------------------------------------------------------- crossover

#[test]
fn crossover_swaps_tails_position_wise() {
    let mut r = rng(20);
    let len = 10;
    let mut cuts = vec![0; len + 1];
    for _ in 0..2000 {
        let a0: Vec<f32> = (0..len).map(|i| i as f32).collect();
        let b0: Vec<f32> = (0..len).map(|i| 100.0 + i as f32).collect();
        let (mut a, mut b) = (a0.clone(), b0.clone());
        let cut = one_point_crossover(&mut a, &mut b, &mut r);
        cuts[cut] += 1;
        assert!((1..len).contains(&cut), "cut {cut}");
        for i in 0..len {
            // Each child gene comes from one parent at that position; together they hold both.
            let mut pair = [a[i], b[i]];
            pair.sort_by(f32::total_cmp);
            assert_eq!(pair, [a0[i], b0[i]]);
            let (from_a, from_b) = if i < cut { (a0[i], b0[i]) } else { (b0[i], a0[i]) };
            assert_eq!((a[i], b[i]), (from_a, from_b));
        }
    }
    assert_eq!((cuts[0], cuts[len]), (0, 0), "0 and len would copy the parents");
    for (c, &k) in cuts.iter().enumerate().take(len).skip(1) {
        assert_binomial(k, 2000, 1.0 / 9.0, &format!("cut {c}"));
    }
}

#[test]
fn crossover_of_short_genomes_does_nothing() {
    let mut r = rng(21);
    let (mut a, mut b) = (vec![1.0], vec![2.0]);
    assert_eq!(one_point_crossover(&mut a, &mut b, &mut r), 1);
    assert_eq!((a, b), (vec![1.0], vec![2.0]));
    let (mut a, mut b): (Vec<f32>, Vec<f32>) = (vec![], vec![]);
    assert_eq!(one_point_crossover(&mut a, &mut b, &mut r), 0);
    let (mut a, mut b) = (vec![1.0, 2.0], vec![3.0, 4.0]);
    assert_eq!(one_point_crossover(&mut a, &mut b, &mut r), 1);
    assert_eq!((a, b), (vec![1.0, 4.0], vec![3.0, 2.0]));
}

fn distinct(n: usize, genes: usize) -> Vec<Genome> {
    (0..n).map(|i| (0..genes).map(|j| (i * 1000 + j) as f32).collect()).collect()
}

#[test]
fn crossover_happens_at_the_configured_rate() {
    let params = GaParams { mutation_prob: 0.0, ..GaParams::default() };
    let original = distinct(1000, 8);
    let mut p = original.clone();
    let stats = reproduce(&mut p, &params, &mut rng(22));
    assert_eq!(stats.pairs, 500);
    assert_binomial(stats.crossovers, 500, 0.7, "crossed pairs");
    let changed = p.chunks(2).zip(original.chunks(2)).filter(|(new, old)| new != old).count();
    assert_eq!(changed, stats.crossovers, "every crossed pair of distinct parents changes");
    assert_eq!((stats.mutated, stats.genes_mutated), (0, 0));
    // Pairs are consecutive: a child only holds genes of its partner.
    for (k, pair) in p.chunks(2).enumerate() {
        for g in pair.iter().flatten() {
            let parent = (*g as usize) / 1000;
            assert!(parent == 2 * k || parent == 2 * k + 1, "pair {k} holds a gene of {parent}");
        }
    }
}

#[test]
fn odd_count_leaves_the_first_out_of_crossover() {
    let params = GaParams { crossover_prob: 1.0, mutation_prob: 0.0, ..GaParams::default() };
    let original = distinct(7, 6);
    let mut p = original.clone();
    let stats = reproduce(&mut p, &params, &mut rng(23));
    assert_eq!((stats.pairs, stats.crossovers), (3, 3));
    assert_eq!(p[0], original[0]);
    for k in 0..3 {
        let (i, j) = (1 + 2 * k, 2 + 2 * k);
        assert_ne!(p[i], original[i]);
        let mut genes: Vec<f32> = p[i].iter().chain(&p[j]).copied().collect();
        let mut expected: Vec<f32> = original[i].iter().chain(&original[j]).copied().collect();
        genes.sort_by(f32::total_cmp);
        expected.sort_by(f32::total_cmp);
        assert_eq!(genes, expected, "the children hold exactly the parents' genes");
    }
}

// ---------------------------------------------------------------- mutation

#[test]
fn standard_normal_moments() {
    let mut r = rng(30);
    let n = 100_000;
    let z: Vec<f64> = (0..n).map(|_| standard_normal(&mut r)).collect();
    let mean = z.iter().sum::<f64>() / n as f64;
    let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "{mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(), "{var}");
    let within = z.iter().filter(|x| x.abs() < 1.0).count();
    assert_binomial(within, n, 0.682_689_5, "within 1 sd");
    assert!(z.iter().all(|x| x.is_finite()));
}

#[test]
fn mutation_adds_gaussian_noise_to_a_fraction_of_genes() {
    let mut r = rng(31);
    let n = 100_000;
    let base: Vec<f32> = (0..n).map(|i| (i % 7) as f32 - 3.0).collect();
    let mut g = base.clone();
    let changed = mutate(&mut g, 0.1, 0.3, &mut r);
    assert_binomial(changed, n, 0.1, "mutated genes");
    let noise: Vec<f64> = g.iter().zip(&base).filter(|(a, b)| a != b).map(|(a, b)| f64::from(a - b)).collect();
    assert_eq!(noise.len(), changed, "the other genes are unchanged");
    let mean = noise.iter().sum::<f64>() / noise.len() as f64;
    let sd = (noise.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / noise.len() as f64).sqrt();
    assert!(mean.abs() < 5.0 * 0.3 / (changed as f64).sqrt(), "{mean}");
    assert!((sd - 0.3).abs() < 0.3 * 5.0 / (2.0 * changed as f64).sqrt(), "{sd}");
    // Rate 0 changes nothing; rate 1 changes every gene.
    let mut h = base.clone();
    assert_eq!(mutate(&mut h, 0.0, 0.3, &mut r), 0);
    assert_eq!(h, base);
    assert_eq!(mutate(&mut h, 1.0, 0.3, &mut r), n);
}

#[test]
fn chromosomes_are_mutated_with_the_configured_probability() {
    let params = GaParams { crossover_prob: 0.0, mutation_rate: 1.0, ..GaParams::default() };
    let original = distinct(2000, 4);
    let mut p = original.clone();
    let stats = reproduce(&mut p, &params, &mut rng(32));
    assert_binomial(stats.mutated, 2000, 0.7, "mutated chromosomes");
    assert_eq!(stats.genes_mutated, 4 * stats.mutated);
    assert_eq!(p.iter().zip(&original).filter(|(a, b)| a != b).count(), stats.mutated);
}

// ---------------------------------------------------------------- one generation

fn population_with_fitness(seed: u64) -> (Vec<Genome>, Vec<f64>) {
    let mut r = rng(seed);
    let pop = initial_population(150, 46, 1.0, &mut r).expect("valid");
    let fitness = (0..150).map(|_| r.random::<f64>()).collect();
    (pop, fitness)
}

#[test]
fn ranking_and_best() {
    let f = [0.3, 0.9, f64::NAN, 0.9, -1.0, 0.5];
    assert_eq!(ranking(&f), vec![1, 3, 5, 0, 4, 2], "ties by lower index, NaN last");
    assert_eq!(best(&f), Some(1));
    assert_eq!(best(&[]), None);
    assert_eq!(best(&[f64::NAN, f64::NAN]), Some(0));
    assert_eq!(best(&[-3.0, -2.0]), Some(1), "highest, even when negative");
}

#[test]
fn next_generation_keeps_elites_in_front_and_the_size() {
    let (pop, fitness) = population_with_fitness(40);
    let params = GaParams::default();
    let (next, stats) = next_generation_with_stats(&pop, &fitness, &params, &mut rng(41)).expect("valid");
    assert_eq!(next.len(), 150);
    assert!(next.iter().all(|g| g.len() == 46));
    let order = ranking(&fitness);
    assert_eq!(next[0], pop[order[0]]);
    assert_eq!(next[1], pop[order[1]]);
    assert_eq!(stats.pairs, 74);
    assert_binomial(stats.crossovers, 74, 0.7, "crossovers");
    assert_binomial(stats.mutated, 148, 0.7, "mutations");
    // Ties in the elite choice go to the lower index.
    let flat = vec![1.0; 150];
    let next = next_generation(&pop, &flat, &params, &mut rng(42)).expect("valid");
    assert_eq!((&next[0], &next[1]), (&pop[0], &pop[1]));
}

#[test]
fn next_generation_is_deterministic_for_a_seed() {
    let (pop, fitness) = population_with_fitness(50);
    let params = GaParams::default();
    let a = next_generation(&pop, &fitness, &params, &mut rng(51)).expect("valid");
    let b = next_generation(&pop, &fitness, &params, &mut rng(51)).expect("valid");
    let c = next_generation(&pop, &fitness, &params, &mut rng(52)).expect("valid");
    assert_eq!(a, b);
    assert_ne!(a[2..], c[2..]);
    assert_eq!(a[..2], c[..2], "elites do not depend on the RNG");
}

#[test]
fn next_generation_without_operators_copies_selected_parents() {
    // p_c = p_m = 0: the new population is elites plus roulette picks, unchanged.
    let params = GaParams { crossover_prob: 0.0, mutation_prob: 0.0, elites: 1, ..GaParams::default() };
    let pop = distinct(150, 5);
    let mut fitness = vec![0.0; 150];
    fitness[7] = 1.0;
    fitness[9] = 3.0;
    let next = next_generation(&pop, &fitness, &params, &mut rng(60)).expect("valid");
    assert_eq!(next[0], pop[9]);
    assert!(next[1..].iter().all(|g| *g == pop[7] || *g == pop[9]));
    let sevens = next[1..].iter().filter(|g| **g == pop[7]).count();
    assert_binomial(sevens, 149, 0.25, "roulette picks of individual 7");
}

#[test]
fn next_generation_may_change_the_population_size() {
    let pop = distinct(10, 3);
    let fitness: Vec<f64> = (0..10).map(f64::from).collect();
    let next = next_generation(&pop, &fitness, &GaParams::default(), &mut rng(70)).expect("valid");
    assert_eq!(next.len(), 150);
    assert_eq!(next[0], pop[9]);
    let all_elites = GaParams { population: 3, elites: 3, ..GaParams::default() };
    let next = next_generation(&pop, &fitness, &all_elites, &mut rng(71)).expect("valid");
    assert_eq!(next, vec![pop[9].clone(), pop[8].clone(), pop[7].clone()]);
}

#[test]
fn next_generation_errors() {
    let p = GaParams::default();
    let pop = distinct(4, 3);
    let mut r = rng(80);
    assert_eq!(next_generation(&[], &[], &p, &mut r), Err(GaError::EmptyPopulation));
    assert_eq!(next_generation(&pop, &[1.0; 3], &p, &mut r), Err(GaError::FitnessCount { population: 4, fitness: 3 }));
    let mut ragged = pop.clone();
    ragged[2].push(0.0);
    assert_eq!(
        next_generation(&ragged, &[1.0; 4], &p, &mut r),
        Err(GaError::GenomeLength { index: 2, len: 4, expected: 3 })
    );
    let many = GaParams { elites: 5, ..GaParams::default() };
    assert_eq!(
        next_generation(&pop, &[1.0; 4], &many, &mut r),
        Err(GaError::TooFewForElites { elites: 5, population: 4 })
    );
    let bad = GaParams { mutation_prob: 7.0, ..GaParams::default() };
    assert!(matches!(next_generation(&pop, &[1.0; 4], &bad, &mut r), Err(GaError::Params(_))));
}

/// Pins the random streams: a change here means runs with the same seed no longer
/// reproduce (a rand/rand_pcg upgrade or a change in the order of draws). The mutation
/// noise goes through libm `ln`/`cos`, so another platform's libm could differ in the last bit.
#[test]
fn pinned_streams() {
    assert_eq!(Pcg64Mcg::seed_from_u64(0).random::<u64>(), 0x5603_f242_407d_eca2);
    let mut r = rng(2024);
    let pop = initial_population(6, 4, 1.0, &mut r).expect("valid");
    let fitness = [0.1, 0.5, 0.2, 0.0, 0.9, 0.3];
    let params = GaParams { population: 6, elites: 1, mutation_rate: 0.1, mutation_sigma: 0.3, ..GaParams::default() };
    let next = ga::next_generation(&pop, &fitness, &params, &mut r).expect("valid");
    let checksum = next.iter().flatten().fold(0u64, |h, w| h.rotate_left(5) ^ u64::from(w.to_bits()));
    assert_eq!(checksum, 0x98fb_d641_cdef_8c16, "pinned checksum of one generation: {checksum:#x}");
}
