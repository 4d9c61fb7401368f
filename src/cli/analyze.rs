//! `yaks-rs analyze`: what an evolved network does, measured over long episodes from every
//! start (see [`yaks::analysis`]): a table, JSON or CSV on stdout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

mod team;

use super::Failure;
use super::evolve::ExperimentArg;
use serde_json::{Value, json};

use super::json::report;
use rayon::prelude::*;
use yaks::analysis::{self, Aggregate, AnalysisOptions, EpisodeMeasures, Report};
use yaks::controller::NetController;
use yaks::evolve::checkpoint;
use yaks::evolve::fitness::Experiment;
use yaks::evolve::run_folder::RunFolder;
use yaks::robot::IR_RAW_MAX;
use yaks::sim::{Body, RobotSpec, Scene, SimConfig, Variation};

/// Options of `yaks-rs analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The world file.
    world: PathBuf,
    /// The network (`best.net` or `last.net` of a run); with `--population`, the run folder.
    net: PathBuf,
    /// Steps per episode (100 ms each); episodes go on after contacts.
    #[arg(long, default_value_t = 3000, value_parser = yaks::whole::parse_whole::<u64>)]
    steps: u64,
    /// Episodes per start, each with its own seed (at most 10000).
    #[arg(long, default_value_t = 1, value_parser = yaks::whole::parse_whole::<u32>)]
    trials: u32,
    /// Master seed: each episode's seed is a hash of (seed, start, trial).
    #[arg(long, default_value_t = 1, value_parser = yaks::whole::parse_whole::<u64>)]
    seed: u64,
    /// Analyse only start K (0-based, file order); repeat it or give a list (`--start 0,3`).
    /// Default: every start.
    #[arg(long = "start", value_name = "K", value_delimiter = ',')]
    starts: Vec<usize>,
    /// For a world without starts: how many random free starts to draw (by --seed).
    #[arg(long, default_value_t = 6, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    random_starts: u64,
    /// The experiment (maze relocates visited zones); default: the network's, else by the world.
    #[arg(long, value_enum)]
    experiment: Option<ExperimentArg>,
    /// A step is active when its strongest raw proximity reading (0..1023) exceeds this.
    #[arg(long, default_value_t = 50, value_name = "RAW", value_parser = clap::value_parser!(u16).range(0..=i64::from(IR_RAW_MAX)))]
    active_threshold: u16,
    /// A side is in contact with an obstacle within this distance of the body's edge, mm.
    #[arg(long, default_value_t = analysis::DEFAULT_CONTACT_MM, value_name = "MM")]
    contact_mm: f64,
    /// A place is covered when the robot's centre came within this distance, mm (default: one
    /// Khepera II diameter).
    #[arg(long, default_value_t = analysis::DEFAULT_COVERAGE_MM, value_name = "MM")]
    coverage_mm: f64,
    /// Cell side of the coverage grid, mm.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    grid_mm: f64,
    /// Print one JSON object: options, every episode, per-start summaries and totals.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV: a header and one row per episode (with `--population`: per robot).
    #[arg(long)]
    csv: bool,
    /// NET is a run folder (`evolve --out`): measure every robot of the population its
    /// checkpoint holds (the last generation's elites and offspring), each over the same
    /// episodes, on the run's own robot (its config; the robot flags are not used), and
    /// print how the measures spread over the population.
    #[arg(long, conflicts_with = "json")]
    population: bool,
    /// The simulated robot.
    #[command(flatten)]
    robot_flags: super::robot_flags::RobotFlags,
    /// Robots in the world, each a clone of the network (a team, as `evolve --robots`
    /// evaluates it): robot 0 on the analysed start, the others on the world's next starts,
    /// then on random free poses. Above 1, adds the group measures.
    #[arg(long, default_value_t = 1, value_parser = super::sim::robots_in_range, conflicts_with = "population")]
    robots: usize,
    /// The window of the group measures: the last K steps of each episode (default: the
    /// last third).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    window_steps: Option<u64>,
    /// Robots whose centres are at most this far apart are linked into one cluster, mm
    /// (default: two body diameters).
    #[arg(long, default_value_t = analysis::group::DEFAULT_LINK_MM, value_name = "MM")]
    link_mm: f64,
    /// Draw the first episode's paths, one colour per robot, over the world: SVG, or PNG by
    /// the name (`.png`). Reports the group measures, even for one robot.
    #[arg(long, value_name = "FILE", conflicts_with = "population")]
    svg: Option<PathBuf>,
    /// The robots' lamps.
    #[command(flatten)]
    lamps: super::robot_flags::LampFlags,
}

pub(super) fn run(args: AnalyzeArgs) -> Result<(), Failure> {
    if args.population {
        return population(&args);
    }
    if args.net.is_dir() {
        return Err(Failure::Input(format!(
            "{} is a folder: give a network (e.g. {}), or --population to measure the run's population",
            args.net.display(),
            args.net.join("best.net").display()
        )));
    }
    let (world, file, experiment) =
        super::run::load_world_and_net(&args.world, &args.net, args.experiment, &args.lamps)?;
    let relocate = experiment == Experiment::Maze;
    let spec = args.robot_flags.spec()?;
    let sim = spec.sim_config(relocate, Variation::NONE);
    let ir = super::robot_flags::sensor_model(&spec)?;
    let ir = ir.as_ref();
    let scene = Scene::new(&world, Body::new(sim.model).scene_reach_mm(ir));
    let opts = options(&args, relocate);
    let controller = file.controller().map_err(|e| Failure::Input(format!("{}: {e}", args.net.display())))?;
    if args.robots > 1 || args.svg.is_some() {
        let context = Context { world: &args.world, net: &args.net, experiment, opts: &opts, spec: &spec };
        return team::run(&args, &context, &world, &scene, ir, sim, &controller);
    }
    let began = Instant::now();
    let report = analysis::analyze_controller(&world, &scene, ir, sim.clone(), &controller, &opts)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let seconds = began.elapsed().as_secs_f64();
    tracing::info!("analysed {} episodes in {seconds:.3} s", report.episodes.len());
    let context = Context { world: &args.world, net: &args.net, experiment, opts: &opts, spec: &spec };
    let text = if args.json {
        json(&context, &report)
    } else if args.csv {
        csv(&report)
    } else {
        table(&context, &report, seconds)
    };
    print!("{text}");
    Ok(())
}

/// The analysis options the flags give.
fn options(args: &AnalyzeArgs, relocate_zones: bool) -> AnalysisOptions {
    AnalysisOptions {
        steps: args.steps,
        trials: args.trials,
        seed: args.seed,
        starts: (!args.starts.is_empty()).then(|| args.starts.clone()),
        random_starts: args.random_starts as usize,
        relocate_zones,
        active_threshold_raw: args.active_threshold,
        contact_mm: args.contact_mm,
        coverage_mm: args.coverage_mm,
        grid_mm: args.grid_mm,
    }
}

/// `--population`: every robot of a run's checkpoint, measured as one network would be.
fn population(args: &AnalyzeArgs) -> Result<(), Failure> {
    let dir = &args.net;
    let not_a_run = |what: &str, e: &dyn std::fmt::Display| {
        Failure::Input(format!(
            "{}: {e}: with --population, NET must be a run folder (`yaks-rs evolve --out DIR`) with its {what}",
            dir.display()
        ))
    };
    let config = RunFolder::read_config(dir).map_err(|e| not_a_run("config", &e))?;
    let state = checkpoint::load(&dir.join("checkpoint")).map_err(|e| not_a_run("checkpoint", &e))?;
    let (mut world, _) = super::world::load(&args.world)?;
    if let Some(lamp) = config.robot_lamp {
        world.robot_lamp = Some(lamp);
    }
    args.lamps.apply(&mut world)?;
    let experiment = args.experiment.map_or(config.experiment, Experiment::from);
    let relocate = experiment == Experiment::Maze;
    let sim = SimConfig { relocate_zones: relocate, ..config.eval_config().sim };
    let ir = super::evolve::ir_model(&config)?;
    let ir = ir.as_ref();
    let scene = Scene::new(&world, Body::new(sim.model).scene_reach_mm(ir));
    let opts = options(args, relocate);
    let networks = state
        .population
        .iter()
        .map(|genome| NetController::with_inputs(config.eval_config().build_network(genome)?, config.inputs))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| not_a_run("checkpoint", &e))?;
    let began = Instant::now();
    let totals = networks
        .par_iter()
        .map(|net| analysis::analyze_controller(&world, &scene, ir, sim.clone(), net, &opts).map(|r| r.total))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let seconds = began.elapsed().as_secs_f64();
    if args.csv {
        print!("{}", population_csv(&totals));
    } else {
        print!("{}", population_table(args, &opts, experiment, state.generation, &totals, seconds));
    }
    Ok(())
}

/// One row per robot of the population: its totals over the episodes.
fn population_csv(totals: &[Aggregate]) -> String {
    let mut out = String::from(
        "robot,episodes,episodes_without_hit,mean_steps_lived,hits,active_share,mean_wheel_speed,full_speed_share,forward_speed,right_contact_share,left_contact_share,zone_visits,mean_coverage,distance_mm,mean_net_displacement_mm,mean_farthest_from_start_mm,episodes_in_place\n",
    );
    for (i, a) in totals.iter().enumerate() {
        let _ = writeln!(
            out,
            "{i},{},{},{:.1},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{:.4},{:.1},{:.1},{:.1},{}",
            a.episodes,
            a.episodes_without_hit,
            a.mean_steps_lived,
            a.hits,
            a.active_share,
            a.mean_wheel_speed,
            a.full_speed_share,
            a.forward_speed,
            a.right_contact_share,
            a.left_contact_share,
            a.zone_visits,
            a.mean_coverage,
            a.distance_mm,
            a.mean_net_displacement_mm,
            a.mean_farthest_from_start_mm,
            a.episodes_in_place
        );
    }
    out
}

/// One number of a robot's totals.
type Measure = fn(&Aggregate) -> f64;

/// How each measure spreads over the population: min, quartiles, max.
fn population_table(
    args: &AnalyzeArgs,
    o: &AnalysisOptions,
    experiment: Experiment,
    generation: u32,
    totals: &[Aggregate],
    seconds: f64,
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "world:      {}", args.world.display());
    let _ = writeln!(
        out,
        "population: {} robots of {} (the checkpoint after generation {generation})",
        totals.len(),
        args.net.display()
    );
    let _ = writeln!(out, "experiment: {}", experiment.name());
    let _ = writeln!(
        out,
        "episodes:   each robot from {} start(s) x {} trial(s) x {} steps, seed {}",
        totals.first().map_or(0, |a| a.episodes) / o.trials.max(1) as usize,
        o.trials,
        o.steps,
        o.seed
    );
    let _ = writeln!(out);
    let measures: [(&str, Measure); 8] = [
        ("episodes without a hit %", |a| 100.0 * a.episodes_without_hit as f64 / a.episodes.max(1) as f64),
        ("steps lived", |a| a.mean_steps_lived),
        ("active %", |a| 100.0 * a.active_share),
        ("wheel speed", |a| a.mean_wheel_speed),
        ("full speed %", |a| 100.0 * a.full_speed_share),
        ("forward speed", |a| a.forward_speed),
        ("zones", |a| a.zone_visits as f64),
        ("farthest from start m", |a| a.mean_farthest_from_start_mm / 1000.0),
    ];
    let width = measures.iter().map(|(name, _)| name.len()).max().unwrap_or(0);
    let _ = writeln!(
        out,
        "{:<width$}  {:>8}  {:>8}  {:>8}  {:>8}  {:>8}",
        "measure", "min", "25 %", "median", "75 %", "max"
    );
    for (name, f) in measures {
        let mut v: Vec<f64> = totals.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v.get(((v.len().max(1) - 1) as f64 * p).round() as usize).copied().unwrap_or(0.0);
        let _ = writeln!(
            out,
            "{name:<width$}  {:>8.2}  {:>8.2}  {:>8.2}  {:>8.2}  {:>8.2}",
            q(0.0),
            q(0.25),
            q(0.5),
            q(0.75),
            q(1.0)
        );
    }
    let always_full = totals.iter().filter(|a| a.full_speed_share >= 1.0).count();
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "full speed: {always_full} of {} robots have both wheels at full speed forward in every step",
        totals.len()
    );
    let _ = writeln!(out, "time:       {seconds:.3} s");
    out
}

/// What the outputs say besides the report.
struct Context<'a> {
    world: &'a Path,
    net: &'a Path,
    experiment: Experiment,
    opts: &'a AnalysisOptions,
    spec: &'a RobotSpec,
}

fn percent(share: f64) -> String {
    format!("{:.1}", 100.0 * share)
}

/// The aligned table: one row per start, then the totals.
fn table(c: &Context<'_>, r: &Report, seconds: f64) -> String {
    let o = c.opts;
    let mut out = String::new();
    let _ = writeln!(out, "world:      {}", c.world.display());
    let _ = writeln!(out, "network:    {}", c.net.display());
    let _ = writeln!(
        out,
        "experiment: {}{}",
        c.experiment.name(),
        if o.relocate_zones { " (zones relocate when visited)" } else { "" }
    );
    let _ = writeln!(
        out,
        "episodes:   {} start{} x {} trial{} x {} steps, seed {}{}",
        r.starts.len(),
        if r.starts.len() == 1 { "" } else { "s" },
        o.trials,
        if o.trials == 1 { "" } else { "s" },
        o.steps,
        o.seed,
        if r.random_starts { " (random starts: the world has none)" } else { "" }
    );
    let _ = writeln!(
        out,
        "measures:   active > {} raw, contact within {} mm of the body, coverage within {} mm, {} mm grid ({} free cells)",
        o.active_threshold_raw, o.contact_mm, o.coverage_mm, o.grid_mm, r.grid.free_cells
    );
    if o.trials > 1 {
        let _ = writeln!(out, "per start:  means over trials; hits, zones and distance are sums");
    }
    let _ = writeln!(out);
    let header = [
        "start",
        "steps lived",
        "hits",
        "active %",
        "wheel speed",
        "full speed %",
        "forward speed",
        "right %",
        "left %",
        "side",
        "zones",
        "coverage %",
        "distance m",
        "net m",
        "farthest m",
    ];
    let row = |label: String, a: &Aggregate| -> Vec<String> {
        vec![
            label,
            format!("{:.0}", a.mean_steps_lived),
            a.hits.to_string(),
            percent(a.active_share),
            format!("{:.2}", a.mean_wheel_speed),
            percent(a.full_speed_share),
            format!("{:.2}", a.forward_speed),
            percent(a.right_contact_share),
            percent(a.left_contact_share),
            a.wall_side.name().to_string(),
            a.zone_visits.to_string(),
            percent(a.mean_coverage),
            format!("{:.2}", a.distance_mm / 1000.0),
            format!("{:.2}", a.mean_net_displacement_mm / 1000.0),
            format!("{:.2}", a.mean_farthest_from_start_mm / 1000.0),
        ]
    };
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    rows.extend(r.starts.iter().map(|s| row(s.index.to_string(), &s.summary)));
    rows.push(row("total".into(), &r.total));
    aligned(&mut out, &rows, Some(9));
    let t = &r.total;
    let _ = writeln!(out);
    let _ = writeln!(out, "coverage:   mean {} %, min {} %", percent(t.mean_coverage), percent(t.min_coverage));
    let _ = writeln!(
        out,
        "episodes:   {} of {} without a hit; right-wall followers {}, left-wall followers {} (side: >= {:.0} % of steps on that side, <= {:.0} % on the other)",
        t.episodes_without_hit,
        t.episodes,
        t.right_followers,
        t.left_followers,
        100.0 * analysis::FOLLOW_SHARE,
        100.0 * analysis::OTHER_SIDE_MAX_SHARE
    );
    let _ = writeln!(
        out,
        "in place:   {} of {} episodes never got a body diameter ({} mm) from their start: they follow no wall (net: start to end, farthest: from the start)",
        t.episodes_in_place,
        t.episodes,
        Body::new(c.spec.model).diameter_mm
    );
    let _ = writeln!(out, "time:       {seconds:.3} s");
    out
}

/// `rows` (a header, rows, a total) as aligned columns, right-aligned but for column `left`,
/// with a rule under the header and above the total.
fn aligned(out: &mut String, rows: &[Vec<String>], left: Option<usize>) {
    let columns = rows.first().map_or(0, Vec::len);
    let widths: Vec<usize> =
        (0..columns).map(|i| rows.iter().map(|row| row[i].chars().count()).max().unwrap_or(0)).collect();
    for (k, cells) in rows.iter().enumerate() {
        let line: Vec<String> = cells
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (cell, &w))| if Some(i) == left { format!("{cell:<w$}") } else { format!("{cell:>w$}") })
            .collect();
        let _ = writeln!(out, "{}", line.join("  ").trim_end());
        if k == 0 || k == rows.len() - 2 {
            let total: usize = widths.iter().sum::<usize>() + 2 * (widths.len() - 1);
            let _ = writeln!(out, "{}", "-".repeat(total));
        }
    }
}

/// The CSV columns, one row per episode.
const CSV_HEADER: &str = "start,trial,seed,steps,steps_lived,hits,contact_steps,active_share,mean_wheel_speed,\
full_speed_share,forward_speed,right_contact_share,left_contact_share,wall_side,zone_visits,coverage,covered_cells,reachable_cells,distance_mm,\
net_displacement_mm,farthest_from_start_mm,stays_in_place";

fn csv(r: &Report) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for e in &r.episodes {
        let reachable = r.starts.iter().find(|s| s.index == e.start).map_or(0, |s| s.reachable_cells);
        let _ = writeln!(out, "{}", csv_row(e, reachable));
    }
    out
}

/// An episode's CSV row (no terminator), `reachable` cells from its start.
fn csv_row(e: &EpisodeMeasures, reachable: usize) -> String {
    format!(
        "{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{:.4},{},{},{:.1},{:.1},{:.1},{}",
        e.start,
        e.trial,
        e.seed,
        e.steps,
        e.steps_lived,
        e.hits,
        e.contact_steps,
        e.active_share,
        e.mean_wheel_speed,
        e.full_speed_share,
        e.forward_speed,
        e.right_contact_share,
        e.left_contact_share,
        e.wall_side.name(),
        e.zone_visits,
        e.coverage,
        e.covered_cells,
        reachable,
        e.distance_mm,
        e.net_displacement_mm,
        e.farthest_from_start_mm,
        u8::from(e.stays_in_place)
    )
}

fn aggregate_json(a: &Aggregate) -> Value {
    json!({
        "episodes": a.episodes,
        "steps": a.steps,
        "mean_steps_lived": a.mean_steps_lived,
        "hits": a.hits,
        "contact_steps": a.contact_steps,
        "episodes_without_hit": a.episodes_without_hit,
        "active_share": a.active_share,
        "mean_wheel_speed": a.mean_wheel_speed,
        "full_speed_share": a.full_speed_share,
        "forward_speed": a.forward_speed,
        "right_contact_share": a.right_contact_share,
        "left_contact_share": a.left_contact_share,
        "wall_side": a.wall_side.name(),
        "right_followers": a.right_followers,
        "left_followers": a.left_followers,
        "zone_visits": a.zone_visits,
        "mean_coverage": a.mean_coverage,
        "min_coverage": a.min_coverage,
        "distance_mm": a.distance_mm,
        "mean_net_displacement_mm": a.mean_net_displacement_mm,
        "mean_farthest_from_start_mm": a.mean_farthest_from_start_mm,
        "episodes_in_place": a.episodes_in_place,
    })
}

fn episode_json(e: &EpisodeMeasures, reachable: usize) -> Value {
    json!({
        "start": e.start,
        "trial": e.trial,
        "seed": e.seed,
        "steps": e.steps,
        "steps_lived": e.steps_lived,
        "hits": e.hits,
        "contact_steps": e.contact_steps,
        "active_share": e.active_share,
        "mean_wheel_speed": e.mean_wheel_speed,
        "full_speed_share": e.full_speed_share,
        "forward_speed": e.forward_speed,
        "right_contact_share": e.right_contact_share,
        "left_contact_share": e.left_contact_share,
        "wall_side": e.wall_side.name(),
        "zone_visits": e.zone_visits,
        "coverage": e.coverage,
        "covered_cells": e.covered_cells,
        "reachable_cells": reachable,
        "distance_mm": e.distance_mm,
        "net_displacement_mm": e.net_displacement_mm,
        "farthest_from_start_mm": e.farthest_from_start_mm,
        "stays_in_place": e.stays_in_place,
    })
}

fn json(c: &Context<'_>, r: &Report) -> String {
    report(&json_value(c, r))
}

/// [`json()`]'s object.
fn json_value(c: &Context<'_>, r: &Report) -> Value {
    let o = c.opts;
    let options = json!({
        "steps": o.steps,
        "trials": o.trials,
        "seed": o.seed,
        "starts": o.starts,
        "random_starts": o.random_starts,
        "relocate_zones": o.relocate_zones,
        "active_threshold_raw": o.active_threshold_raw,
        "contact_mm": o.contact_mm,
        "coverage_mm": o.coverage_mm,
        "grid_mm": o.grid_mm,
        "max_speed": c.spec.max_speed,
        "motor_noise": c.spec.motor_noise,
        "ir": c.spec.ir.name(),
    });
    let grid = json!({
        "cell_mm": r.grid.cell_mm,
        "cols": r.grid.cols,
        "rows": r.grid.rows,
        "free_cells": r.grid.free_cells,
    });
    let reachable = |start: usize| r.starts.iter().find(|s| s.index == start).map_or(0, |s| s.reachable_cells);
    let episodes: Vec<Value> = r.episodes.iter().map(|e| episode_json(e, reachable(e.start))).collect();
    let starts: Vec<Value> = r
        .starts
        .iter()
        .map(|s| {
            json!({
                "start": s.index,
                "x_mm": s.start.position.x_mm,
                "y_mm": s.start.position.y_mm,
                "heading_deg": s.start.heading_deg,
                "reachable_cells": s.reachable_cells,
                "summary": aggregate_json(&s.summary),
            })
        })
        .collect();
    json!({
        "world": c.world.display().to_string(),
        "network": c.net.display().to_string(),
        "experiment": c.experiment.name(),
        "options": options,
        "grid": grid,
        "starts_drawn_at_random": r.random_starts,
        "episodes": episodes,
        "starts": starts,
        "totals": aggregate_json(&r.total),
    })
}
