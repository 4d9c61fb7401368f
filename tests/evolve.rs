//! Evolution: fitness on hand-computed episodes, determinism across thread counts, resume
//! equivalence, and the `evolve` / `run` commands end to end.
#![cfg(feature = "cli")]

use std::path::{Path, PathBuf};
use std::process::Command;

use yaks::controller::{Inputs, NetFile, Network, sigmoid};
use yaks::evolve::evaluate::{EvalConfig, Evaluator};
use yaks::evolve::evolution::{self, Champions, State};
use yaks::evolve::fitness::{Experiment, FlockGain, GroupFitness, Member, Normalize, sensor_term_raw};
use yaks::evolve::run_folder::RunFolder;
use yaks::evolve::{checkpoint, ga::GaParams};
use yaks::experiment::ChampionScore;
use yaks::robot::ProximityRaw;
use yaks::sim::scene::Obstacle;
use yaks::sim::sensor::{GeometricIr, SensorModel, SensorUnits};
use yaks::sim::{Body, Pose, Scene, SimConfig, SimRng, StartChoice};
use yaks::world::{Halt, Point, Start, World, Zone};

/// Every sensor reads the same raw value: makes fitness computable by hand.
#[derive(Debug)]
struct Constant(u16);

impl SensorModel for Constant {
    fn proximity(&self, _: &Scene, _: &Body, _: &Pose, _: &mut SimRng, out: &mut ProximityRaw) {
        *out = [self.0; 8];
    }
    fn proximity_among(
        &self,
        scene: &Scene,
        _: &[Obstacle],
        body: &Body,
        pose: &Pose,
        _: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        self.proximity(scene, body, pose, rng, out);
    }
    fn range_mm(&self) -> f32 {
        50.0
    }
}

/// An 8-4-2 network whose outputs are σ(left_bias) and σ(right_bias), whatever it sees.
fn constant_net(left_bias: f32, right_bias: f32) -> Vec<f32> {
    let mut w = vec![0.0; Network::weight_count(&[8, 4, 2])];
    w[36] = left_bias;
    w[41] = right_bias;
    w
}

fn config(experiment: Experiment, steps: u64, normalize: Normalize) -> EvalConfig {
    EvalConfig {
        experiment,
        steps,
        trials: 1,
        normalize,
        layers: vec![8, 4, 2],
        inputs: Inputs::Ir,
        steepness: 1.0,
        network: Default::default(),
        sim: SimConfig::default(),
        robots: 1,
    }
}

/// Units the robot drives for a constant output σ(b): round((σ(b) − 0.5) · 2 · 10).
fn units(bias: f32) -> f64 {
    ((sigmoid(bias, 1.0) - 0.5) * 20.0).round() as f64
}

#[test]
fn avoid_walls_fitness_of_a_hand_computed_episode() {
    // Unequal wheels: a clockwise circle of about 115 mm radius, clear of the walls.
    let mut w = World::empty(1000.0, 600.0);
    w.starts.push(Start { position: Point::new(300.0, 350.0), heading_deg: 0.0 });
    let ir = Constant(256);
    let scene = Scene::new(&w, 90.0);
    let e =
        Evaluator { world: &w, scene: &scene, ir: &ir, config: config(Experiment::AvoidWalls, 50, Normalize::Taken) };
    let genome = constant_net(2.0, 1.0);
    let r = e.episode(&genome, StartChoice::Index(0), 1);
    let (l, rr) = (units(2.0) / 20.0, units(1.0) / 20.0);
    let i = 256.0 / 1023.0;
    let gain = (l.abs() + rr.abs()) * (1.0 - (l - rr).abs().sqrt()) * (1.0 - i);
    assert_eq!(r.steps, 50);
    assert!(!r.hit);
    assert!((r.fitness - gain).abs() < 1e-9, "{} vs {gain}", r.fitness);
}

#[test]
fn a_hit_ends_the_evaluation_and_normalisation_decides_what_it_costs() {
    let mut w = World::empty(400.0, 400.0);
    w.starts.push(Start { position: Point::new(300.0, 200.0), heading_deg: 0.0 });
    let ir = Constant(0);
    let scene = Scene::new(&w, 90.0);
    let genome = constant_net(5.0, 5.0); // σ(5) = 0.9933: 10 units, full speed straight
    let taken =
        Evaluator { world: &w, scene: &scene, ir: &ir, config: config(Experiment::AvoidWalls, 200, Normalize::Taken) };
    let r = taken.episode(&genome, StartChoice::Index(0), 1);
    // 65 mm to the wall at 8.33 mm per step: the 8th step ends in contact.
    assert!(r.hit && r.steps == 8, "{r:?}");
    assert!((r.fitness - 1.0).abs() < 1e-9, "every step lived scored 1: {}", r.fitness);
    let max = Evaluator { config: config(Experiment::AvoidWalls, 200, Normalize::Max), ..taken };
    let r = max.episode(&genome, StartChoice::Index(0), 1);
    assert!((r.fitness - 8.0 / 200.0).abs() < 1e-9, "{}", r.fitness);
}

#[test]
fn maze_fitness_adds_zone_visits() {
    let mut w = World::empty(2000.0, 400.0);
    w.starts.push(Start { position: Point::new(100.0, 200.0), heading_deg: 0.0 });
    w.zones.push(Zone { center: Point::new(200.0, 200.0), radius_mm: 30.0 });
    let ir = Constant(512);
    let scene = Scene::new(&w, 90.0);
    let e = Evaluator { world: &w, scene: &scene, ir: &ir, config: config(Experiment::Maze, 30, Normalize::Taken) };
    let r = e.episode(&constant_net(5.0, 5.0), StartChoice::Index(0), 1);
    // 30 steps of 8.33 mm go through the zone once (it then moves away at random).
    assert!(r.zone_visits >= 1, "{r:?}");
    assert!((r.fitness - ((1.0 - 512.0 / 1023.0) + f64::from(r.zone_visits))).abs() < 1e-9, "{r:?}");
}

/// Two robots driving straight at full speed (10 units, 8.33 mm a step) for up to 15 steps,
/// from `a` and `b`, every sensor reading 512, in a world halting them by `halt`: their
/// team's evaluation.
fn two_robots_halted(experiment: Experiment, halt: Halt, a: Start, b: Start) -> yaks::evolve::evaluate::Evaluation {
    let mut w = World { halt, ..World::empty(2000.0, 600.0) };
    w.starts.extend([a, b]);
    let ir = Constant(512);
    let scene = Scene::new(&w, 90.0);
    let config = EvalConfig { robots: 2, ..config(experiment, 15, Normalize::Max) };
    let e = Evaluator { world: &w, scene: &scene, ir: &ir, config };
    e.episode(&constant_net(5.0, 5.0), StartChoice::Index(0), 1)
}

/// [`two_robots_halted`] by the paper's rule, when they do not touch: the team's fitness.
fn two_robots(experiment: Experiment, a: Start, b: Start) -> f64 {
    let r = two_robots_halted(experiment, Halt::All, a, b);
    assert_eq!((r.steps, r.hit), (15, false), "{r:?}");
    r.fitness
}

/// Two robots 100 mm apart driving into each other: halted at the contact by the paper's
/// rule, so their aggregation stops paying; with `halt walls` they stay, pressed together,
/// alive, and the group's radius (35 mm of 50: C = 0.3) pays every step after the contact.
#[test]
fn with_halt_walls_robots_that_touch_each_other_stay_in_the_teams_fitness() {
    let start = |x: f64, heading_deg: f64| Start { position: Point::new(x, 300.0), heading_deg };
    let (a, b) = (start(250.0, 0.0), start(350.0, 180.0));
    let all = two_robots_halted(Experiment::Aggregation, Halt::All, a, b);
    let walls = two_robots_halted(Experiment::Aggregation, Halt::Walls, a, b);
    assert!(all.hit && walls.hit, "they touch: {all:?} {walls:?}");
    assert!(all.steps < 5 && walls.steps == 15, "{all:?} {walls:?}");
    // Halted: a few steps of C ≤ 0.3 over the 15. Pressed together: C = 0.3 (to the
    // contact's gap) in all but the first few of the 15.
    assert!(all.fitness < 0.3 * 4.0 / 15.0, "{all:?}");
    assert!(walls.fitness > 0.3 * 11.0 / 15.0 && walls.fitness < 0.3 + 1e-3, "{walls:?}");
}

#[test]
fn collective_fitness_of_hand_computed_team_episodes() {
    assert_eq!(units(5.0), 10.0);
    let step_mm = 10.0 * 100.0 / 12.0 * 0.1;
    let start = |x: f64, y: f64, heading_deg: f64| Start { position: Point::new(x, y), heading_deg };
    // Face to face, 400 mm apart: R_t = 200 − t·d, so C_t = t·d/200; both alive:
    // (1/15) Σ t·d/200 = d · 120 / 3000.
    let facing = [start(100.0, 300.0, 0.0), start(500.0, 300.0, 180.0)];
    let aggregation = two_robots(Experiment::Aggregation, facing[0], facing[1]);
    assert!((aggregation - step_mm * 120.0 / 3000.0).abs() < 1e-9, "{aggregation}");
    // The flock's centre does not move: nothing.
    assert!(two_robots(Experiment::Flock, facing[0], facing[1]).abs() < 1e-9);
    // Side by side, 100 mm apart, the same way: R = 50, C = 1 − 50/600, the centre at full
    // speed, i = 512/1023 for both.
    let side = [start(100.0, 250.0, 0.0), start(100.0, 350.0, 0.0)];
    let flock = two_robots(Experiment::Flock, side[0], side[1]);
    assert!((flock - (1.0 - 50.0 / 600.0) * (1.0 - 512.0 / 1023.0)).abs() < 1e-9, "{flock}");
    // Aggregation: the group never shrinks from its start.
    assert!(two_robots(Experiment::Aggregation, side[0], side[1]).abs() < 1e-9);
}

/// A pair side by side driving circles of about 70 mm radius in step, 300 steps, in a world
/// whose `centre-window` is 200 steps: the team's fitness is the flock's over 200-step
/// windows of the centre's travel (recomputed from the robots' poses), not over 50.
#[test]
fn the_worlds_centre_window_is_the_flocks() {
    let mut w = World { centre_window_steps: Some(200), ..World::empty(2000.0, 600.0) };
    w.starts.extend([250.0, 350.0].map(|y| Start { position: Point::new(1000.0, y), heading_deg: 0.0 }));
    let ir = Constant(512);
    let scene = Scene::new(&w, 90.0);
    let config = EvalConfig { robots: 2, ..config(Experiment::Flock, 300, Normalize::Max) };
    let e = Evaluator { world: &w, scene: &scene, ir: &ir, config };
    let mut steps: Vec<Vec<Member>> = vec![Vec::new(); 301];
    let i = sensor_term_raw(&[512; 8]);
    let r = e
        .team_episode_with(&constant_net(5.0, 1.0), StartChoice::Index(0), 1, |_, r| {
            steps[r.step as usize].push(Member { pose: r.pose, alive: true, i });
        })
        .expect("episode");
    assert_eq!((r.steps, r.hit), (300, false), "{r:?}");
    let fitness_over = |window_steps| {
        let start: Vec<Pose> = steps[0].iter().map(|m| m.pose).collect();
        let mut f =
            GroupFitness::new(Experiment::Flock, &start, 10.0 * 100.0 / 12.0 * 0.1, window_steps, FlockGain::Speed);
        steps[1..].iter().for_each(|members| f.step(members));
        f.finish(Normalize::Max, 300)
    };
    let (long, short) = (fitness_over(200), fitness_over(50));
    assert!((r.fitness - long).abs() < 1e-12, "{} {long}", r.fitness);
    assert!(long < 0.5 * short, "laps of about 450 mm earn less over 20 s: {long} {short}");
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name)
}

fn small_params() -> GaParams {
    GaParams { population: 16, ..GaParams::default() }
}

/// The post-evaluation of the small runs below.
const CHAMPIONS: Champions = Champions { top: 5, trials: 2 };

/// 60-step avoid-walls episodes with motor noise 0.05.
fn noisy_avoid_walls(normalize: Normalize) -> EvalConfig {
    EvalConfig {
        sim: SimConfig { motor_noise: 0.05, ..SimConfig::default() },
        ..config(Experiment::AvoidWalls, 60, normalize)
    }
}

/// `f` with an evaluator of [`noisy_avoid_walls`] episodes.
fn with_avoid_walls<R>(f: impl FnOnce(&Evaluator<'_>) -> R) -> R {
    let (world, _) = yaks::world::load(&shipped("avoid-walls.world")).expect("world");
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    let e = Evaluator { world: &world, scene: &scene, ir: &ir, config: noisy_avoid_walls(Normalize::Max) };
    f(&e)
}

/// [`Evaluator::episodes`] gives each job what [`Evaluator::episode`] gives it alone, bit for
/// bit, in the jobs' order: random networks whose episodes end at different steps, from the
/// world's starts and random ones, and a genome that fits no network (scored 0).
#[test]
fn episodes_run_together_score_as_each_alone() {
    use rand::{RngExt, SeedableRng};
    for (name, experiment) in [("avoid-walls.world", Experiment::AvoidWalls), ("maze.world", Experiment::Maze)] {
        let (world, _) = yaks::world::load(&shipped(name)).expect("world");
        let ir = GeometricIr::default();
        let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
        let config = EvalConfig {
            sim: SimConfig { motor_noise: 0.05, ..SimConfig::default() },
            ..config(experiment, 120, Normalize::Max)
        };
        let e = Evaluator { world: &world, scene: &scene, ir: &ir, config };
        let mut rng = SimRng::seed_from_u64(9);
        let mut genomes: Vec<Vec<f32>> = (0..11)
            .map(|_| (0..Network::weight_count(&[8, 4, 2])).map(|_| rng.random_range(-4.0..4.0)).collect())
            .collect();
        genomes[4].pop();
        let jobs: Vec<(&[f32], StartChoice, u64)> = genomes
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let start =
                    if k.is_multiple_of(3) { StartChoice::Random } else { StartChoice::Index(k % world.starts.len()) };
                (g.as_slice(), start, 100 + k as u64)
            })
            .collect();
        let together = e.episodes(&jobs);
        assert_eq!(together.len(), jobs.len());
        let steps: Vec<u64> = together.iter().map(|r| r.steps).collect();
        assert!(steps.iter().any(|&n| n > 0 && n < 120) && steps.contains(&120), "{name}: steps {steps:?}");
        for (k, (&(genome, start, seed), got)) in jobs.iter().zip(&together).enumerate() {
            let want = e.episode(genome, start, seed);
            assert_eq!(got.fitness.to_bits(), want.fitness.to_bits(), "{name}: job {k}");
            assert_eq!(got, &want, "{name}: job {k}");
        }
        assert_eq!(together[4].fitness, 0.0, "{name}: the genome that fits no network");
    }
}

/// `generations` generations on avoid-walls with `threads` threads: final state and log rows.
fn evolve(threads: usize, from: Option<State>, generations: u32) -> (State, Vec<String>) {
    evolve_with(threads, from, generations, false)
}

/// [`evolve`], with each generation's post-evaluation beside the next one's evaluation when
/// `overlapped` (as `yaks-rs evolve` runs them).
fn evolve_with(threads: usize, from: Option<State>, generations: u32, overlapped: bool) -> (State, Vec<String>) {
    with_avoid_walls(|e| {
        let params = small_params();
        let mut state = from.unwrap_or_else(|| State::new(&params, 46, 9).expect("state"));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        let mut rows = Vec::new();
        while state.generation < generations {
            let next = overlapped && state.generation + 1 < generations;
            let (s, _) = pool.install(|| state.advance_ranked(e, &params, CHAMPIONS, 9, 0, next)).expect("generation");
            rows.push(format!("{:?}", s));
        }
        (state, rows)
    })
}

/// The geometric IR model, counting its reads.
#[derive(Debug, Default)]
struct Counting {
    ir: GeometricIr,
    reads: std::sync::atomic::AtomicUsize,
}

impl Counting {
    fn reads(&self) -> usize {
        self.reads.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl SensorModel for Counting {
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        self.reads.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.ir.proximity(scene, body, pose, rng, out);
    }
    fn proximity_among(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        self.reads.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.ir.proximity_among(scene, others, body, pose, units, rng, out);
    }
    fn range_mm(&self) -> f32 {
        self.ir.range_mm()
    }
}

/// A genome met again among the candidates, in the same generation or the next, is
/// post-evaluated once: its score is a function of the genome and the run's fixed episodes.
#[test]
fn a_candidate_met_again_is_post_evaluated_once() {
    let (world, _) = yaks::world::load(&shipped("avoid-walls.world")).expect("world");
    let ir = Counting::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    let e =
        Evaluator { world: &world, scene: &scene, ir: &ir, config: config(Experiment::AvoidWalls, 30, Normalize::Max) };
    let params = small_params();
    let genome = State::new(&params, 46, 9).expect("state").population[0].clone();
    // Sixteen copies of one genome: the five candidates are one genome.
    let mut state = State { population: vec![genome.clone(); 16], ..State::new(&params, 46, 9).expect("state") };
    let before = ir.reads();
    let alone: Vec<f64> = (0..16).map(|i| e.evaluate(&genome, 9, 0, i)).collect();
    let evaluations = ir.reads() - before;
    let episodes = e.post_episodes(9, CHAMPIONS.trials);
    let score = evolution::post_score(&e, &genome, &episodes);
    let post = ir.reads() - before - evaluations;
    let before = ir.reads();
    let stats = state.advance(&e, &params, CHAMPIONS, 9).expect("generation");
    assert_eq!(ir.reads() - before, evaluations + post, "the post-evaluation of one genome, once");
    assert_eq!(stats.champion, Some(score));
    assert_eq!(stats.best, alone.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    // The next generation keeps the genome (two elites): its score is known.
    assert!(state.population.iter().filter(|g| **g == genome).count() >= 2);
    let next = state.clone();
    let before = ir.reads();
    let stats = state.advance(&e, &params, CHAMPIONS, 9).expect("generation");
    let with_memo = ir.reads() - before;
    let mut fresh = State { post_scores: Default::default(), ..next };
    let before = ir.reads();
    assert_eq!(fresh.advance(&e, &params, CHAMPIONS, 9).expect("generation"), stats);
    assert!(with_memo < ir.reads() - before, "{with_memo} reads with the scores known");
    assert_eq!(fresh, state);
}

/// Choosing a generation's champion needs only the champion's score: a candidate whose
/// score can no longer reach another's stops its post-evaluation, and the run is the same
/// as one that scores every candidate in full (which ranking them needs).
#[test]
fn a_candidate_that_cannot_be_the_champion_stops_its_post_evaluation() {
    let (world, _) = yaks::world::load(&shipped("avoid-walls.world")).expect("world");
    let ir = Counting::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    let params = small_params();
    let champions = Champions { top: 5, trials: 3 };
    // A good avoider among random ones: their scores fall short of its soon.
    let net = NetFile::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net"))
        .expect("champion");
    // Either score is bounded by the episodes left at their least and at their most.
    for champion_score in ChampionScore::ALL {
        let world = World { champion_score, ..world.clone() };
        let e = Evaluator { world: &world, scene: &scene, ir: &ir, config: noisy_avoid_walls(Normalize::Taken) };
        let mut cut = State::new(&params, 46, 9).expect("state");
        cut.population[3] = net.network.weights().to_vec();
        let mut full = cut.clone();
        let (mut cut_reads, mut full_reads) = (0, 0);
        for _ in 0..3 {
            let before = ir.reads();
            let stats = cut.advance(&e, &params, champions, 9).expect("generation");
            cut_reads += ir.reads() - before;
            let before = ir.reads();
            let (all, ranked) = full.advance_ranked(&e, &params, champions, 9, 16, false).expect("generation");
            full_reads += ir.reads() - before;
            assert_eq!(stats, all);
            assert_eq!(ranked.len(), champions.top, "every candidate scored");
            assert_eq!(Some(ranked[0].score), stats.champion);
        }
        assert_eq!(cut, full);
        assert!(cut_reads < full_reads, "{champion_score:?}: {cut_reads} reads cut short, {full_reads} in full");
    }
}

#[test]
fn a_worst_start_world_chooses_the_champion_good_from_every_start() {
    let (world, _) = yaks::world::load(&shipped("maze-room.world")).expect("world");
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    let trials = 2;
    // Two candidates' fitness in the post-evaluation's 8 starts × 2 trials (start by start):
    // the first scores 4 from every start but start 6 (0.5, then 0), the second 1.5 from all.
    let lucky: Vec<f64> = (0..16).map(|e| [4.0, 0.5, 0.0][if e / trials == 6 { 1 + e % trials } else { 0 }]).collect();
    let fair = vec![1.5; 16];
    let params = small_params();
    // They are the population's fittest, individuals 4 and 9: the candidates, in that order.
    let mut fitness = vec![0.0; params.population];
    (fitness[4], fitness[9]) = (3.0, 2.0);
    // By the mean the first is the champion; by the worst start, the second.
    for (champion_score, lucky_score, champion) in
        [(ChampionScore::Mean, 56.5 / 16.0, 4), (ChampionScore::WorstStart, 0.25, 9)]
    {
        let world = World { champion_score, ..world.clone() };
        let e =
            Evaluator { world: &world, scene: &scene, ir: &ir, config: config(Experiment::Maze, 10, Normalize::Max) };
        assert_eq!(e.post_episodes(1, trials as u32).len(), lucky.len());
        let scores = [e.post_score_of(&lucky), e.post_score_of(&fair)];
        assert_eq!(scores, [lucky_score, 1.5], "{champion_score:?}");
        let mut state = State::new(&params, 46, 9).expect("state");
        let population = state.population.clone();
        let champions = Champions { top: 2, trials: trials as u32 };
        let stats = state.finish(&fitness, Some(&scores), 2, &params, champions, 9).expect("generation");
        let best = state.best.expect("a champion");
        assert_eq!(best.genome, population[champion], "{champion_score:?}");
        assert_eq!(stats.champion, Some(scores[0].max(scores[1])));
    }
}

/// The next generation's population evaluated while this one is post-evaluated: the same
/// run, call by call, on any thread count; a population changed in between (as a caller of
/// the stepwise form may) is measured again, not taken from what was measured ahead.
#[test]
fn evaluating_the_next_population_beside_the_post_evaluation_changes_nothing() {
    let (plain, rows) = evolve(2, None, 4);
    for threads in [1, 2] {
        let (overlapped, overlapped_rows) = evolve_with(threads, None, 4, true);
        assert_eq!(overlapped_rows, rows, "{threads} threads");
        assert_eq!(overlapped, plain, "{threads} threads");
    }
    with_avoid_walls(|e| {
        let params = small_params();
        let mut ahead = State::new(&params, 46, 9).expect("state");
        ahead.advance_ranked(e, &params, CHAMPIONS, 9, 0, true).expect("generation");
        ahead.population.swap(0, 5);
        ahead.population[1][0] += 0.5;
        let mut fresh = State { ahead: Default::default(), ..ahead.clone() };
        let stats = ahead.advance(e, &params, CHAMPIONS, 9).expect("generation");
        assert_eq!(stats, fresh.advance(e, &params, CHAMPIONS, 9).expect("generation"));
        assert_eq!(ahead, fresh);
    });
}

#[test]
fn same_results_with_one_and_two_threads() {
    let (a, rows_a) = evolve(1, None, 4);
    let (b, rows_b) = evolve(2, None, 4);
    assert_eq!(rows_a, rows_b);
    assert_eq!(a, b);
}

/// The stepwise form (fitness and post-evaluation scores computed by the caller, in any
/// order, then `State::finish`) is `State::advance`: what `yaks.Evolution` and Ray rely on.
#[test]
fn finishing_with_fitness_computed_elsewhere_equals_advancing() {
    with_avoid_walls(|e| {
        let params = small_params();
        let (straight, rows) = evolve(2, None, 4);
        let mut state = State::new(&params, 46, 9).expect("state");
        let mut stepwise = Vec::new();
        while state.generation < 4 {
            let g = u64::from(state.generation);
            // Backwards, one at a time: the order does not matter, every episode has its seed.
            let mut fitness: Vec<f64> =
                state.population.iter().enumerate().rev().map(|(i, x)| e.evaluate(x, 9, g, i as u64)).collect();
            fitness.reverse();
            let episodes = e.post_episodes(9, CHAMPIONS.trials);
            let scores: Vec<f64> = evolution::candidates(&fitness, CHAMPIONS.top)
                .into_iter()
                .map(|i| evolution::post_score(e, &state.population[i], &episodes))
                .collect();
            let s = state.finish(&fitness, Some(&scores), e.config.trials, &params, CHAMPIONS, 9).expect("generation");
            stepwise.push(format!("{s:?}"));
        }
        assert_eq!(stepwise, rows);
        assert_eq!(state, straight);
        // A post-evaluating run needs the scores, of as many candidates as there are.
        let mut again = State::new(&params, 46, 9).expect("state");
        let zeros = vec![0.0; 16];
        assert!(again.finish(&zeros, None, 1, &params, CHAMPIONS, 9).is_err());
        assert!(again.finish(&zeros, Some(&[0.0; 4]), 1, &params, CHAMPIONS, 9).is_err());
        assert!(again.finish(&zeros[..15], Some(&[0.0; 5]), 1, &params, CHAMPIONS, 9).is_err());
        assert_eq!(again.generation, 0);
    });
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let (straight, rows) = evolve(2, None, 6);
    let (half, first) = evolve(2, None, 3);
    let saved = checkpoint::parse("c", &checkpoint::write(&half)).expect("checkpoint");
    let (resumed, second) = evolve(2, Some(saved), 6);
    assert_eq!(resumed, straight);
    assert_eq!([first, second].concat(), rows);
}

fn yaks(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(args).current_dir(dir).output().expect("run yaks-rs")
}

/// The log without its `seconds` column (the 7th), which differs between runs.
fn without_seconds(log: &str) -> Vec<String> {
    log.lines()
        .map(|l| l.split(',').enumerate().filter(|&(i, _)| i != 6).map(|(_, f)| f).collect::<Vec<_>>().join(","))
        .collect()
}

/// A new scratch folder `NAME-PID` in the temporary directory, and the path of the shipped
/// world `world`.
fn scratch(name: &str, world: &str) -> (PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    (dir, shipped(world).to_str().expect("utf-8 path").to_string())
}

#[test]
fn evolve_writes_a_run_folder_and_resume_continues_it_exactly() {
    let (dir, world) = scratch("yaks-evolve", "avoid-walls.world");
    let world = world.as_str();
    let common = ["--population", "12", "--steps", "40", "--seed", "5"];
    let run = |out: &str, generations: &str| {
        let mut a = vec!["evolve", world, "--generations", generations, "--out", out];
        a.extend(common);
        yaks(&a, &dir)
    };
    let out = run("straight", "4");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["log.csv", "best.net", "config", "checkpoint"] {
        assert!(dir.join("straight").join(f).is_file(), "{f}");
    }
    let log = std::fs::read_to_string(dir.join("straight/log.csv")).expect("log");
    assert_eq!(log.lines().next(), Some("generation,best,mean,std,min,evaluations,seconds,champion"));
    assert_eq!(log.lines().count(), 5);

    // A run stopped after 2 generations, resumed to 4: the same log and the same best.net.
    assert!(run("split", "2").status.success());
    let out = yaks(&["evolve", "--resume", "split", "--generations", "4"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let split = std::fs::read_to_string(dir.join("split/log.csv")).expect("log");
    assert_eq!(without_seconds(&split), without_seconds(&log));
    assert_eq!(
        std::fs::read_to_string(dir.join("split/best.net")).expect("net"),
        std::fs::read_to_string(dir.join("straight/best.net")).expect("net")
    );
    // Starting again in a used folder is refused with advice.
    let out = run("straight", "4");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));

    // The best network runs in the simulator and writes a trajectory.
    let out = yaks(&["run", world, "straight/best.net", "--start", "1", "--trajectory", "t.csv"], &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("fitness:") && stdout.contains("experiment:  avoid-walls"), "{stdout}");
    let t = std::fs::read_to_string(dir.join("t.csv")).expect("trajectory");
    assert!(t.starts_with(yaks::sim::episode::TRAJECTORY_HEADER));
    std::fs::remove_dir_all(&dir).ok();
}

/// A recurrent run: its genomes are the kind's length, its config and `best.net` name the
/// kind, a resumed run and a run on one thread are the same run, and `analyze` reads it.
#[test]
fn evolve_a_recurrent_network_resumes_and_runs_on_any_thread_count() {
    let (dir, world) = scratch("yaks-evolve-ctrnn", "maze.world");
    let world = world.as_str();
    let run = |out: &str, generations: &str, threads: &str| {
        let common = ["--population", "10", "--steps", "40", "--seed", "3", "--network", "ctrnn"];
        let mut a = vec!["evolve", world, "--generations", generations, "--threads", threads, "--out", out];
        a.extend(common);
        yaks(&a, &dir)
    };
    let out = run("two", "3", "2");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let net = std::fs::read_to_string(dir.join("two/best.net")).expect("net");
    assert!(net.starts_with("yaks-net 2\n") && net.contains("\nnetwork ctrnn\n"), "{net}");
    let config = std::fs::read_to_string(dir.join("two/config")).expect("config");
    assert!(config.contains("\nnetwork = ctrnn\n"), "{config}");
    assert!(run("one", "3", "1").status.success());
    assert_eq!(std::fs::read_to_string(dir.join("one/best.net")).expect("net"), net);
    assert!(run("split", "1", "2").status.success());
    assert!(yaks(&["evolve", "--resume", "split", "--generations", "3"], &dir).status.success());
    assert_eq!(std::fs::read_to_string(dir.join("split/best.net")).expect("net"), net);
    let out = yaks(&["analyze", world, "two/best.net", "--steps", "50", "--start", "0"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = yaks(&["analyze", world, "two", "--population", "--steps", "20", "--csv"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_rejects_bad_network_files_clearly() {
    let dir = std::env::temp_dir().join(format!("yaks-badnet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let world = shipped("arena.world");
    let world = world.to_str().expect("utf-8 path");
    std::fs::write(dir.join("short.net"), "yaks-net 1\nlayers 8 4 2\nweights\n1 2 3\n").expect("write");
    let out = yaks(&["run", world, "short.net"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("need 46 weights"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let weights = vec!["0.1"; Network::weight_count(&[9, 4, 2])].join(" ");
    std::fs::write(dir.join("nine.net"), format!("yaks-net 1\nlayers 9 4 2\nweights\n{weights}\n")).expect("write");
    let out = yaks(&["run", world, "nine.net"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("9 inputs"), "{}", String::from_utf8_lossy(&out.stderr));
    let out = yaks(&["run", world, "missing.net"], &dir);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

/// A signal to `evolve` (SIGINT, SIGTERM, SIGHUP: Ctrl-C, `kill`, a closed terminal) ends it
/// after the generation, with the checkpoint saved, the resume hint printed, and exit code
/// 128 + the signal's number.
fn a_signal_stops_after_a_generation_and_leaves_a_resumable_checkpoint(signal: &str, code: i32) {
    let dir = std::env::temp_dir().join(format!("yaks-signal-{signal}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let world = shipped("avoid-walls.world");
    // One thread: the three signal tests run side by side on a small machine.
    let child = Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(["evolve"])
        .arg(&world)
        .args(["--population", "20", "--steps", "100", "--generations", "100000", "--threads", "1", "--out", "r"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Killed if the test fails before it ends: it would run 100,000 generations.
    struct Guard(Option<std::process::Child>);
    impl Drop for Guard {
        fn drop(&mut self) {
            if let Some(c) = &mut self.0 {
                let _ = c.kill();
                let _ = c.wait();
            }
        }
    }
    let mut child = Guard(Some(child));
    let pid = child.0.as_ref().expect("child").id();
    let log = dir.join("r/log.csv");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&log).map_or(0, |l| l.lines().count()) < 3 {
        assert!(std::time::Instant::now() < deadline, "no two generations finished in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let st = Command::new("sh").arg("-c").arg(format!("kill -{signal} {pid}")).status().expect("kill");
    assert!(st.success());
    let out = child.0.take().expect("child").wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    assert!(stderr.contains("interrupted after generation") && stderr.contains("--resume"), "{stderr}");
    let state = checkpoint::load(&dir.join("r/checkpoint")).expect("checkpoint");
    let rows = std::fs::read_to_string(&log).expect("log").lines().count() - 1;
    assert_eq!(state.generation as usize, rows, "the checkpoint and the log agree");
    let resumed = yaks(&["evolve", "--resume", "r", "--generations", &(rows + 1).to_string()], &dir);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_eq!(std::fs::read_to_string(&log).expect("log").lines().count() - 1, rows + 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ctrl_c_stops_after_a_generation_and_leaves_a_resumable_checkpoint() {
    a_signal_stops_after_a_generation_and_leaves_a_resumable_checkpoint("INT", 130);
}

#[test]
fn sigterm_stops_after_a_generation_and_leaves_a_resumable_checkpoint() {
    a_signal_stops_after_a_generation_and_leaves_a_resumable_checkpoint("TERM", 143);
}

#[test]
fn sighup_stops_after_a_generation_and_leaves_a_resumable_checkpoint() {
    a_signal_stops_after_a_generation_and_leaves_a_resumable_checkpoint("HUP", 129);
}

#[test]
fn each_experiment_gets_its_own_defaults_and_flags_override_them() {
    let dir = std::env::temp_dir().join(format!("yaks-evolve-defaults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let config = |world: &str, out: &str, extra: &[&str]| -> String {
        let world = shipped(world);
        let mut a = vec!["evolve", world.to_str().expect("utf-8 path"), "--population", "4", "--generations", "1"];
        a.extend(["--champions", "1", "--out", out]);
        a.extend(extra);
        let output = yaks(&a, &dir);
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        std::fs::read_to_string(dir.join(out).join("config")).expect("config")
    };
    // The maze: 1000 steps, 2 episodes, mutation noise 1.5 (EXPERIMENTS.md); short here only
    // because the steps are overridden.
    let maze = config("maze.world", "maze", &["--steps", "30"]);
    for line in ["experiment = maze", "steps = 30", "trials = 2", "mutation-sigma = 1.5"] {
        assert!(maze.lines().any(|l| l == line), "{line} in\n{maze}");
    }
    // A recurrent network's longer genome: mutation noise 1 in the maze, unless given.
    let elman = config("maze-room.world", "elman", &["--steps", "30", "--network", "elman"]);
    assert!(elman.lines().any(|l| l == "mutation-sigma = 1"), "{elman}");
    // Its world asks for 5 post-evaluation episodes a start, against the maze's 2.
    assert!(elman.lines().any(|l| l == "champion-trials = 5"), "{elman}");
    assert!(maze.lines().any(|l| l == "champion-trials = 2"), "{maze}");
    let ctrnn = config(
        "maze-room.world",
        "ctrnn",
        &["--steps", "30", "--network", "ctrnn", "--mutation-sigma", "2", "--champion-trials", "3"],
    );
    assert!(ctrnn.lines().any(|l| l == "mutation-sigma = 2"), "{ctrnn}");
    assert!(ctrnn.lines().any(|l| l == "champion-trials = 3"), "the flag wins over the world: {ctrnn}");
    let aw = config("avoid-walls.world", "aw", &["--trials", "3"]);
    for line in ["experiment = avoid-walls", "steps = 200", "trials = 3", "mutation-sigma = 0.75"] {
        assert!(aw.lines().any(|l| l == line), "{line} in\n{aw}");
    }
    let defaults = yaks::evolve::fitness::ExperimentDefaults::MAZE;
    assert_eq!((defaults.steps, defaults.trials), (1000, 2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `evolve worlds/aggregation.world --robots 5`, tiny: the world names its experiment, the
/// run takes its defaults and scores a team; the flock's world likewise.
#[test]
fn the_collective_worlds_evolve_teams_at_their_experiments_defaults() {
    use yaks::evolve::fitness::ExperimentDefaults;
    let dir = empty_dir("collective");
    for (world, experiment, defaults) in [
        ("aggregation.world", "aggregation", ExperimentDefaults::AGGREGATION),
        ("flock.world", "flock", ExperimentDefaults::FLOCK),
    ] {
        let path = shipped(world);
        let args = [
            "evolve",
            path.to_str().expect("utf-8"),
            "--robots",
            "5",
            "--population",
            "6",
            "--generations",
            "2",
            "--steps",
            "40",
            "--champions",
            "1",
            "--threads",
            "1",
            "-q",
        ];
        let o = yaks(&args, &dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let run = dir.join(format!("runs/{experiment}-team5-1"));
        let config = std::fs::read_to_string(run.join("config")).expect("config");
        let sigma = format!("mutation-sigma = {}", defaults.mutation_sigma);
        let trials = format!("trials = {}", defaults.trials);
        for line in [&format!("experiment = {experiment}"), "robots = 5", "steps = 40", &trials, &sigma] {
            assert!(config.lines().any(|l| l == line), "{line} in\n{config}");
        }
        let log = std::fs::read_to_string(run.join("log.csv")).expect("log");
        let best: f64 =
            log.lines().nth(2).and_then(|l| l.split(',').nth(1)).and_then(|f| f.parse().ok()).expect("best");
        assert!((0.0..=1.0).contains(&best), "a collective fitness is in [0, 1]: {log}");
        let net = std::fs::read_to_string(run.join("best.net")).expect("best.net");
        assert!(net.contains(&format!("experiment {experiment}")), "{net}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A real checkpoint (after 2 generations) with any single byte changed, or cut short, is
/// refused: none resumes silently with a wrong population.
#[test]
fn corrupted_checkpoints_are_refused() {
    let (state, _) = evolve(2, None, 2);
    // The checkpoint keeps what a resume needs; the last champion is not part of it.
    let state = State { last_best: None, ..state };
    let text = checkpoint::write(&state);
    let bytes = text.as_bytes();
    assert_eq!(checkpoint::parse_bytes("c", bytes).expect("intact").state, state);
    // A fixed-seed LCG picks the 100 positions and new values.
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        x >> 33
    };
    for _ in 0..100 {
        let at = next() as usize % bytes.len();
        let mut bad = bytes.to_vec();
        bad[at] = bad[at].wrapping_add(1 + (next() % 255) as u8);
        let e = checkpoint::parse_bytes("c", &bad).expect_err("a changed byte is refused");
        // Past the first line, any change is reported as corruption.
        if at >= "yaks-checkpoint 2\n".len() {
            assert!(matches!(e, checkpoint::CheckpointError::Corrupted { .. }), "byte {at}: {e}");
        }
    }
    for _ in 0..100 {
        let len = next() as usize % bytes.len();
        assert!(checkpoint::parse_bytes("c", &bytes[..len]).is_err(), "cut to {len} bytes");
    }
}

/// A run started with a relative world path, in a folder that is later left: its run folder
/// holds a copy of the world, so `evolve --resume` works from anywhere.
fn relative_run(dir: &Path, generations: &str) -> std::process::Output {
    std::fs::create_dir_all(dir.join("worlds")).expect("dir");
    std::fs::copy(shipped("avoid-walls.world"), dir.join("worlds/avoid-walls.world")).expect("copy");
    let args = ["evolve", "worlds/avoid-walls.world", "--generations", generations];
    yaks(&[&args[..], &["--population", "12", "--steps", "40", "--seed", "5"]].concat(), dir)
}

#[test]
fn resume_works_from_any_directory_and_old_folders_still_resume() {
    let dir = std::env::temp_dir().join(format!("yaks-anywhere-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).expect("dir");
    let start = dir.join("start");
    let out = relative_run(&start, "2");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = start.join("runs/avoid-walls-5");
    assert_eq!(
        std::fs::read(run.join("avoid-walls.world")).expect("the copy"),
        std::fs::read(shipped("avoid-walls.world")).expect("world")
    );
    let config = std::fs::read_to_string(run.join("config")).expect("config");
    assert!(
        config.contains("world = worlds/avoid-walls.world\n") && config.contains("world-copy = avoid-walls.world\n")
    );
    // The world the run started from is gone; the copy carries on.
    std::fs::remove_dir_all(start.join("worlds")).expect("rm");
    let abs = run.to_str().expect("utf-8 path");
    let out = yaks(&["evolve", "--resume", abs, "--generations", "3"], &elsewhere);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // An uninterrupted run to 4 generations, to compare with.
    let straight = dir.join("straight");
    assert!(relative_run(&straight, "4").status.success());
    let straight_log = std::fs::read_to_string(straight.join("runs/avoid-walls-5/log.csv")).expect("log");

    // A run folder from before the copy: its world is looked for from here, then from the
    // run folder and the folders above it.
    std::fs::remove_file(run.join("avoid-walls.world")).expect("rm");
    std::fs::write(run.join("config"), config.replace("world-copy = avoid-walls.world\n", "")).expect("old config");
    let out = yaks(&["evolve", "--resume", abs, "--generations", "4"], &elsewhere);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the world `worlds/avoid-walls.world` is not found") && stderr.contains("older"),
        "{stderr}"
    );
    std::fs::create_dir_all(start.join("worlds")).expect("dir");
    std::fs::copy(shipped("avoid-walls.world"), start.join("worlds/avoid-walls.world")).expect("copy");
    let out = yaks(&["evolve", "--resume", abs, "--generations", "4"], &elsewhere);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(run.join("log.csv")).expect("log");
    assert_eq!(without_seconds(&log), without_seconds(&straight_log));
    // The config says how long the run now is.
    let config = std::fs::read_to_string(run.join("config")).expect("config");
    assert!(config.contains("\ngenerations = 4\n"), "{config}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A full disk (the checkpoint's temporary file is /dev/full) stops the run with the exact
/// command that continues it (from any directory), and leaves nothing partial: no temporary
/// file, no extra log row. Continuing gives the uninterrupted run.
#[test]
fn a_full_disk_stops_cleanly_with_a_resume_hint() {
    let dir = std::env::temp_dir().join(format!("yaks-full-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.join("runs/avoid-walls-5");
    assert!(relative_run(&dir, "2").status.success());
    std::os::unix::fs::symlink("/dev/full", run.join("checkpoint.tmp")).expect("symlink");
    let out = yaks(&["evolve", "--resume", "runs/avoid-walls-5", "--generations", "4"], &dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("checkpoint: No space left on device"), "{stderr}");
    assert!(stderr.contains("checkpoint (2 generations done)"), "{stderr}");
    // The folder by its absolute path: the command works from any directory.
    let resume = format!("continue with:\n  yaks-rs evolve --resume {}\n", run.display());
    assert!(stderr.ends_with(&resume), "{stderr}");
    assert!(!run.join("checkpoint.tmp").exists() && std::fs::symlink_metadata(run.join("checkpoint.tmp")).is_err());
    let log = std::fs::read_to_string(run.join("log.csv")).expect("log");
    assert_eq!(log.lines().count(), 3, "the header and 2 rows: {log}");
    assert_eq!(checkpoint::load(&run.join("checkpoint")).expect("checkpoint").generation, 2);

    let out = yaks(&["evolve", "--resume", "runs/avoid-walls-5", "--generations", "4"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let straight = dir.join("straight");
    assert!(relative_run(&straight, "4").status.success());
    assert_eq!(
        without_seconds(&std::fs::read_to_string(run.join("log.csv")).expect("log")),
        without_seconds(&std::fs::read_to_string(straight.join("runs/avoid-walls-5/log.csv")).expect("log"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A corrupted checkpoint is refused on resume with the command that redoes the run; that
/// command gives the same generations.
#[test]
fn a_corrupted_checkpoint_is_refused_with_the_command_that_redoes_the_run() {
    let dir = std::env::temp_dir().join(format!("yaks-corrupt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.join("runs/avoid-walls-5");
    assert!(relative_run(&dir, "2").status.success());
    let path = run.join("checkpoint");
    let mut bytes = std::fs::read(&path).expect("checkpoint");
    let at = bytes.len() / 2;
    bytes[at] ^= 0x01;
    std::fs::write(&path, bytes).expect("write");
    let out = yaks(&["evolve", "--resume", "runs/avoid-walls-5"], &dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("runs/avoid-walls-5/checkpoint is corrupted (checksum mismatch"), "{stderr}");
    let command = stderr.lines().last().expect("the command").trim();
    assert!(command.starts_with("yaks-rs evolve runs/avoid-walls-5/avoid-walls.world "), "{command}");
    assert!(command.ends_with(" --out runs/avoid-walls-5-again"), "{command}");
    let words: Vec<&str> = command.split(' ').skip(1).collect();
    let out = yaks(&words, &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        without_seconds(&std::fs::read_to_string(dir.join("runs/avoid-walls-5-again/log.csv")).expect("log")),
        without_seconds(&std::fs::read_to_string(run.join("log.csv")).expect("log"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An output that cannot be written in full (here: a file size limit, as a full disk would
/// do it) is removed, not left half written, and the message says so.
#[test]
fn a_trajectory_that_cannot_be_written_in_full_is_removed() {
    let dir = std::env::temp_dir().join(format!("yaks-partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    // Writes past 2 blocks fail with EFBIG; SIGXFSZ, ignored here, stays ignored across exec.
    let script = "trap '' XFSZ; ulimit -f 2; exec \"$0\" \"$@\"";
    for args in [
        vec!["run", shipped("avoid-walls.world").to_str().expect("utf-8"), net.to_str().expect("utf-8")],
        vec!["sim", shipped("avoid-walls.world").to_str().expect("utf-8")],
    ] {
        let out = Command::new("sh")
            .args(["-c", script, env!("CARGO_BIN_EXE_yaks-rs")])
            .args(&args)
            .args(["--trajectory", "t.csv"])
            .current_dir(&dir)
            .output()
            .expect("sh");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("cannot write t.csv: File too large") && stderr.contains("partial file is removed"));
        assert!(!dir.join("t.csv").exists(), "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_team_evolves_the_same_with_one_and_two_threads() {
    let dir = std::env::temp_dir().join(format!("yaks-evolve-team-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let world = shipped("maze.world");
    let world = world.to_str().expect("utf-8 path");
    let run = |threads: &str| {
        let out = format!("team-{threads}");
        let args = [
            "evolve",
            world,
            "--robots",
            "3",
            "--population",
            "8",
            "--generations",
            "2",
            "--steps",
            "120",
            "--champions",
            "2",
            "--champion-trials",
            "1",
            "--seed",
            "4",
            "--threads",
            threads,
            "--out",
            &out,
        ];
        let o = yaks(&args, &dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let log = std::fs::read_to_string(dir.join(&out).join("log.csv")).expect("log");
        let best = std::fs::read_to_string(dir.join(&out).join("best.net")).expect("best.net");
        let config = std::fs::read_to_string(dir.join(&out).join("config")).expect("config");
        assert!(config.contains("robots = 3"), "{config}");
        (without_seconds(&log), best)
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(one, two);
    assert_eq!(one.0.len(), 3, "a header and two generations: {:?}", one.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Sizes no experiment needs, but that would not fit in memory, are refused before anything
/// is allocated or written: exit code 2, the limit named, no run folder left.
#[test]
fn sizes_beyond_the_limits_are_refused_before_anything_is_written() {
    let dir = empty_dir("limits");
    let world = shipped("avoid-walls.world");
    let world = world.to_str().expect("utf-8");
    for (flags, limit) in [
        (&["--population", "1000000000"][..], "--population 1000000000 is more than the limit of 100000"),
        (&["--hidden", "100000000"], "--hidden 100000000 is more than the limit of 100000"),
        (&["--hidden", "50000,50000"], "more than the limit of 50000000: choose a smaller --population or --hidden"),
        (&["--champion-trials", "1000000000"], "--champion-trials 1000000000 is more than the limit of 10000"),
    ] {
        let out = yaks(&[&["evolve", world, "--out", "run"][..], flags].concat(), &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(limit), "{flags:?}: {stderr}");
        assert!(!dir.join("run").exists(), "{flags:?}: nothing is written");
    }
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let out = yaks(&["analyze", world, net.to_str().expect("utf-8"), "--trials", "10000000"], &dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("10000000 trials per start are more than the limit of 10000"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A new empty folder for a test, `yaks-NAME-PID` in the temporary directory.
fn empty_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("yaks-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

/// The folder `run`, made, where writing `file` fails as on a full disk: its temporary file
/// (see `checkpoint::write_atomically`) is /dev/full.
fn full_at(run: &Path, file: &str) -> PathBuf {
    std::fs::create_dir_all(run).expect("dir");
    std::os::unix::fs::symlink("/dev/full", run.join(format!("{file}.tmp"))).expect("symlink");
    run.to_path_buf()
}

/// The standard error of a run that failed (exit code 1) writing `file` on a full disk,
/// saying `what`.
fn full_disk_failure(out: &std::process::Output, file: &str, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&format!("{file}: No space left on device")) && stderr.contains(what), "{stderr}");
    stderr
}

/// The words of the command a message ends with (its last line; the paths here have no
/// spaces), without `yaks-rs`.
fn last_command(stderr: &str) -> Vec<String> {
    let line = stderr.lines().last().expect("a command").trim();
    assert!(line.starts_with("yaks-rs "), "{stderr}");
    line.split(' ').skip(1).map(String::from).collect()
}

/// A full disk before the first checkpoint (its temporary file is /dev/full): the run
/// removes what it wrote, so no folder is left that looks like a run but cannot be resumed,
/// and gives the command that starts it again, which works from any directory.
#[test]
fn a_full_disk_before_the_first_checkpoint_leaves_no_half_run() {
    let dir = empty_dir("full-start");
    let run = full_at(&dir.join("runs/avoid-walls-5"), "checkpoint");
    let stderr = full_disk_failure(&relative_run(&dir, "2"), "checkpoint", "Once there is room, start it again with:");
    let left: Vec<_> = std::fs::read_dir(&run).expect("dir").map(|e| e.expect("entry").file_name()).collect();
    assert!(left.is_empty(), "the files written are removed: {left:?}");
    let again = last_command(&stderr);
    assert!(again.ends_with(&["--out".into(), run.display().to_string()]), "{again:?}");
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).expect("dir");
    let words: Vec<&str> = again.iter().map(String::as_str).collect();
    let out = yaks(&words, &elsewhere);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(checkpoint::load(&run.join("checkpoint")).expect("checkpoint").generation, 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A full disk when the pictures are drawn (`best.svg`'s temporary file is /dev/full): the
/// run is complete, the message says so and how to draw them, and that command does.
#[test]
fn a_full_disk_at_the_pictures_says_the_run_is_complete_and_how_to_draw_them() {
    let dir = empty_dir("full-pictures");
    let run = full_at(&dir.join("runs/avoid-walls-5"), "best.svg");
    let stderr = full_disk_failure(&relative_run(&dir, "2"), "best.svg", "The run is complete");
    assert_eq!(checkpoint::load(&run.join("checkpoint")).expect("checkpoint").generation, 2);
    assert!(!run.join("best.svg").exists());
    let words = last_command(&stderr);
    assert_eq!(words, ["evolve", "--resume", &run.display().to_string()]);
    let out = yaks(&["evolve", "--resume", &run.display().to_string()], Path::new("/"));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(run.join("best.svg").is_file() && run.join("last.net").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `evolve` of avoid-walls in `dir` at small settings whose post-evaluation scores every
/// individual (`--champions` = the population), into `out`, with `extra` flags.
fn small_avoid_walls(dir: &Path, out: &str, generations: &str, extra: &[&str]) -> std::process::Output {
    let world = shipped("avoid-walls.world");
    let world = world.to_str().expect("utf-8");
    let common = ["--population", "10", "--steps", "50", "--champions", "10", "--champion-trials", "1", "--seed", "2"];
    yaks(&[&["evolve", world, "--generations", generations, "--out", out][..], &common, extra].concat(), dir)
}

/// The `champion` column of a log's generation `g` (1-based).
fn champion_of(log: &str, g: usize) -> f64 {
    let row = log.lines().nth(g).expect("a row");
    row.rsplit(',').next().and_then(|c| c.parse().ok()).expect("a champion score")
}

/// A champion's file fed back (`--init-network`) starts a run whose generation 0 holds it as
/// it is, beside mutated copies, so its champion scores at least what the champion scored
/// (the post-evaluation episodes are the run's seed's, the same in both runs); the run
/// folder keeps the network and names it in its config.
#[test]
fn a_champion_fed_back_starts_the_next_run_from_itself() {
    let dir = empty_dir("init-network");
    let out = small_avoid_walls(&dir, "first", "3", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let champion = NetFile::load(&dir.join("first/best.net")).expect("best.net");
    let score = champion.provenance.fitness.expect("its score");
    let first = std::fs::read_to_string(dir.join("first/log.csv")).expect("log");
    assert!(champion_of(&first, 1) < score, "the random generation 0 scores less: {first}");

    let out = small_avoid_walls(&dir, "again", "1", &["--init-network", "first/best.net"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let log = std::fs::read_to_string(dir.join("again/log.csv")).expect("log");
    assert!(champion_of(&log, 1) >= score - 5e-7, "generation 0's champion against {score}: {log}");
    assert_eq!(std::fs::read(dir.join("again/init.net")).ok(), std::fs::read(dir.join("first/best.net")).ok());
    let config = std::fs::read_to_string(dir.join("again/config")).expect("config");
    assert!(config.contains("\ninit-network = init.net\n"), "{config}");

    // Generation 0 itself: the network, then copies of it, each mutated.
    assert!(small_avoid_walls(&dir, "zero", "0", &["--init-network", "first/best.net"]).status.success());
    let state = checkpoint::load(&dir.join("zero/checkpoint")).expect("checkpoint");
    let genome = champion.network.weights();
    assert_eq!(state.population[0], genome);
    assert!(state.population[1..].iter().all(|g| g.len() == genome.len() && g != genome), "mutated copies");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run grown from a network is a function of its seed: the same bytes on one thread and
/// two, and the same resumed from its checkpoint (which `--init-network` cannot be given
/// with) or redone from its config's command line (which names the folder's copy).
#[test]
fn a_run_from_a_network_is_the_same_on_any_thread_count_and_resumed() {
    let dir = empty_dir("init-network-threads");
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let net = net.to_str().expect("utf-8");
    let files = |out: &str| {
        let read = |f: &str| std::fs::read_to_string(dir.join(out).join(f)).expect(f);
        (without_seconds(&read("log.csv")), read("best.net"), read("checkpoint"))
    };
    for (out, threads) in [("one", "1"), ("two", "2")] {
        let o = small_avoid_walls(&dir, out, "3", &["--init-network", net, "--threads", threads]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(files("one"), files("two"));
    assert!(small_avoid_walls(&dir, "split", "1", &["--init-network", net]).status.success());
    let out = yaks(&["evolve", "--resume", "split", "--init-network", net], &dir);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let out = yaks(&["evolve", "--resume", "split", "--generations", "3"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(files("split"), files("one"));
    // The command that redoes the run starts from the folder's copy of the network.
    let config = RunFolder::read_config(&dir.join("one")).expect("config");
    let line = config.command_line("one/avoid-walls.world", "redone");
    assert!(line.contains(" --init-network one/init.net "), "{line}");
    let words: Vec<&str> = line.split(' ').skip(1).collect();
    let out = yaks(&words, &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (log, _, checkpoint) = files("redone");
    assert_eq!((log, checkpoint), (files("one").0, files("one").2), "best.net names the world as given");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A network of another shape than the run's is refused before anything is written, with
/// both shapes and the flags that make the run's the network's.
#[test]
fn a_start_network_of_another_shape_is_refused_with_the_flags_that_fit_it() {
    let dir = empty_dir("init-network-shape");
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/avoid-walls-champion.net");
    let net = net.to_str().expect("utf-8");
    let out = small_avoid_walls(&dir, "run", "1", &["--init-network", net, "--hidden", "6", "--inputs", "both"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "its network is feedforward 8-4-2 (inputs ir, steepness 1); this run's is feedforward 16-6-2 (inputs \
             both, steepness 1): give --inputs ir --hidden 4 to evolve from it"
        ),
        "{stderr}"
    );
    let out = small_avoid_walls(&dir, "run", "1", &["--init-network", net, "--network", "elman"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("this run's is elman 8-4-2 (inputs ir, steepness 1): give --network feedforward to"),
        "{stderr}"
    );
    let out = small_avoid_walls(&dir, "run", "1", &["--init-network", "missing.net"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--init-network: cannot read missing.net"), "{stderr}");
    assert!(!dir.join("run").exists(), "nothing is written");
    let _ = std::fs::remove_dir_all(&dir);
}
