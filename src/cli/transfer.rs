//! `yaks-rs transfer`: one network, run on the robot and in the simulator from the same
//! start, and the two behaviours side by side: does what was evolved in simulation do the
//! same on the robot?
//!
//! The simulator runs first (a bad world, network or robot file fails before the robot
//! moves): `--steps` steps of the robot of `--robot-file` (or the robot flags) from world
//! start `--start` with `--seed`, going on after contacts. Then the robot, as `drive` drives
//! it, the same number of steps, reading its position counters (`H`) after every step. Each
//! side's steps become step records and are measured by the same code
//! ([`yaks::analysis::EpisodeMeter`]); the robot's poses are dead reckoning from its
//! counters, from the start's pose, and its hits are steps with a saturated reading or a
//! stalled wheel ([`yaks::analysis::odometry`]): a real robot reports no contacts. The
//! fitness is the experiment's over each side's steps.
//!
//! The motors are stopped with `D,0,0` on every way out, as `drive` stops them
//! (`super::robot_link`); a run a signal or an error ends early is reported over the steps
//! the robot took, on both sides.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use super::Failure;
use super::evolve::ExperimentArg;
use serde_json::{Value, json};

use super::json::report;
use super::robot_flags::{EpisodeFlags, RobotFlags, sensor_model};
use super::robot_link::{Ending, PortFlags, Stopper, say};
use yaks::analysis::coverage::Reachable;
use yaks::analysis::coverage::{FreeGrid, MAX_CELLS};
use yaks::analysis::odometry::{HitSigns, Odometry, RobotStep, SATURATED_RAW, STALL_SHARE};
use yaks::analysis::{AnalysisOptions, EpisodeMeasures, EpisodeMeter};
use yaks::controller::{NetController, control_step, sense_and_act};
use yaks::evolve::fitness::{Experiment, Fitness, Normalize};
use yaks::khepera::driver::{DriverError, KheperaRobot};
use yaks::robot::{IR_RAW_MAX, Robot, STEP_S, normalise};
use yaks::sim::episode::StepRecord;
use yaks::sim::{Body, Pose, Scene, SimRobot, Variation};
use yaks::world::World;

/// Options of `yaks-rs transfer`.
#[derive(Debug, Args)]
#[command(after_help = "\
On the robot, a hit is a step with a reading saturated (>= 1023) or a wheel stalled against \
its command (it turned less than a quarter of what the command asks, the command the same way \
two steps running): a real Khepera reports no contacts over the serial line. In the simulator \
a hit is a contact. The robot's poses are dead reckoning from its position counters (H), from \
the start's pose: put the robot there.")]
pub struct TransferArgs {
    /// The world file: the simulator's, and where the robot stands.
    world: PathBuf,
    /// The network (`best.net` of a run).
    net: PathBuf,
    /// The robot's port and how to talk to it.
    #[command(flatten)]
    link: PortFlags,
    /// Where both episodes start (put the robot there), and the simulator's seed.
    #[command(flatten)]
    episode: EpisodeFlags,
    /// Steps on each side (100 ms each); both go on after contacts. Default: the
    /// experiment's evaluation length (200 for avoid-walls, 1000 for the maze).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Which fitness to report; default: the one the network was evolved for, else by the world.
    #[arg(long, value_enum)]
    experiment: Option<ExperimentArg>,
    /// A step is active when its strongest raw proximity reading (0..1023) exceeds this.
    #[arg(long, default_value_t = 50, value_name = "RAW", value_parser = clap::value_parser!(u16).range(0..=i64::from(IR_RAW_MAX)))]
    active_threshold: u16,
    /// Print one JSON object: the options and both sides' measures.
    #[arg(long)]
    json: bool,
    /// The simulated robot (`--robot-file`: the robot you drive, as measured), and the
    /// controller's full speed on both sides.
    #[command(flatten)]
    robot_flags: RobotFlags,
}

/// Why the robot's loop ended.
enum End {
    Done,
    /// A signal (its number).
    Interrupted(i32),
    Failed(DriverError),
}

/// One side's steps: the records (the start first) and each step's hit signs.
struct Steps {
    records: Vec<StepRecord>,
    signs: Vec<HitSigns>,
}

/// One side's measures.
struct Side {
    m: EpisodeMeasures,
    saturated_steps: usize,
    stalled_steps: usize,
    fitness: f64,
}

/// What both sides are measured with.
struct Measuring<'a> {
    scene: &'a Scene,
    grid: &'a FreeGrid,
    /// The free cells reachable from the start: coverage's denominator.
    reachable: &'a Reachable,
    radius_mm: f32,
    max_speed: i32,
    opts: AnalysisOptions,
    experiment: Experiment,
}

pub(super) fn run(args: TransferArgs) -> Result<(), Failure> {
    let spec = args.robot_flags.spec()?;
    let config = args.link.driver_config(spec.max_speed)?;
    let (world, file, experiment) =
        super::run::load_world_and_net(&args.world, &args.net, args.experiment, &Default::default())?;
    let steps = args.steps.unwrap_or(experiment.defaults().steps);
    let sim = spec.sim_config(experiment == Experiment::Maze, Variation::NONE);
    let ir = sensor_model(&spec)?;
    let ir = ir.as_ref();
    let body = Body::new(spec.model);
    let scene = Scene::new(&world, body.scene_reach_mm(ir));
    let controller = file.controller().map_err(|e| Failure::Input(format!("{}: {e}", args.net.display())))?;

    let mut robot = SimRobot::new(&world, &scene, ir, sim, args.episode.start_choice(), args.episode.seed)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let start_index = robot.start_index();
    let simulated = simulate(&mut robot, &mut controller.clone(), steps);
    let start = simulated.records[0].pose;
    let grid = coverage_grid(&scene, body.radius_mm());
    let reachable = grid.reachable_from(start.x_mm, start.y_mm).ok_or_else(|| {
        Failure::Input(format!("{}: no place in the arena is free for the robot's body", args.world.display()))
    })?;
    let measuring = Measuring {
        scene: &scene,
        grid: &grid,
        reachable: &reachable,
        radius_mm: body.radius_mm(),
        max_speed: spec.max_speed,
        opts: AnalysisOptions { active_threshold_raw: args.active_threshold, ..AnalysisOptions::default() },
        experiment,
    };

    // Signals are caught before the port is opened, so one during the handshake still ends
    // with the robot stopped.
    let stopper = Stopper::watch("transfer", Ending::AfterTheStep);
    let (mut khepera, firmware) = stopper.open(&args.link.port, config)?;
    let step_s = match args.link.period_ms() {
        0 => STEP_S,
        ms => ms as f64 / 1000.0,
    };
    let (driven, end) = match khepera.read_position() {
        Ok(counters) => {
            let odometry = Odometry::new(start, f64::from(body.wheel_base_mm), counters, step_s);
            drive(&mut khepera, &mut controller.clone(), &stopper, odometry, steps)
        }
        Err(e) => (Steps { records: Vec::new(), signs: Vec::new() }, End::Failed(e)),
    };
    let stopped = khepera.stop();
    stopper.disarm();
    let end = match end {
        End::Failed(e) => End::Failed(khepera.explain(e)),
        end => end,
    };

    // Both sides over the steps the robot took.
    let taken = driven.signs.len();
    let sim_side = measure(&measuring, &simulated.records[..=taken], &simulated.signs[..taken], start_index);
    let robot_side = (taken > 0).then(|| measure(&measuring, &driven.records, &driven.signs, start_index));
    let report = Report {
        args: &args,
        world: &world,
        experiment,
        steps,
        start,
        start_index,
        firmware: &firmware,
        max_speed: spec.max_speed,
        sim: &sim_side,
        robot: robot_side.as_ref(),
        stopped: stopped.is_ok(),
        ended: match &end {
            End::Done => "done",
            End::Interrupted(_) => "signal",
            End::Failed(_) => "error",
        },
    };
    say(if args.json { report.json() } else { report.table() }.trim_end());
    match (end, stopped) {
        (End::Failed(e), _) => Err(Failure::Runtime(e.to_string())),
        (_, Err(e)) => Err(Failure::Runtime(format!("the motors may still be running: {e}"))),
        (End::Interrupted(signal), Ok(())) => Err(stopper.signal_failure(signal)),
        (End::Done, Ok(())) => Ok(()),
    }
}

/// `steps` steps of the simulated robot, going on after contacts, with the hit signs the
/// robot's rule would see in them (its wheels' travel is what the encoders would count).
fn simulate(robot: &mut SimRobot<'_>, controller: &mut NetController, steps: u64) -> Steps {
    let Ok(proximity) = robot.proximity_raw();
    let mut records = vec![StepRecord::start(robot.pose(), proximity)];
    let mut signs = Vec::new();
    let (mut travel, mut before) = (robot.wheel_travel_pulses(), (0, 0));
    for step in 1..=steps {
        let Ok(s) = control_step(robot, controller);
        let now = robot.wheel_travel_pulses();
        signs.push(HitSigns::of(&s.raw, s.units, before, (now.0 - travel.0, now.1 - travel.1), STEP_S));
        (travel, before) = (now, s.units);
        records.push(StepRecord::after(step, robot, &s));
    }
    Steps { records, signs }
}

/// Up to `steps` control steps on the robot, each followed by a read of its counters; the
/// loop ends early at a signal or an error. A step whose speeds were sent counts if its
/// counters were read, even when a signal cut its wait short (its travel is then that of
/// part of a step); one whose counters could not be read does not. The caller stops the
/// motors.
fn drive(
    robot: &mut KheperaRobot,
    controller: &mut NetController,
    stopper: &Stopper,
    mut odometry: Odometry,
    steps: u64,
) -> (Steps, End) {
    let mut records = vec![odometry.start_record()];
    let mut signs = Vec::new();
    robot.restart_clock();
    let end = loop {
        if signs.len() as u64 >= steps {
            break End::Done;
        }
        if stopper.interrupted() {
            break End::Interrupted(stopper.signal());
        }
        // A signal before the speeds leave refuses them (no `D` after a signal): that step
        // was not driven, and is not counted.
        let s = match sense_and_act(robot, controller) {
            Ok(s) => s,
            Err(DriverError::Interrupted) => break End::Interrupted(stopper.signal()),
            Err(e) => break End::Failed(e),
        };
        // The speeds were sent: the step counts, with the counters where its wait ended,
        // even when a signal cut that wait short (reading the counters is no motion).
        let waited = robot.step();
        let counters = match robot.read_position() {
            Ok(c) => c,
            Err(e) => break End::Failed(e),
        };
        let RobotStep { record, signs: step_signs } = odometry.step(s.raw, s.units, counters);
        records.push(record);
        signs.push(step_signs);
        match waited {
            Ok(_) => {}
            Err(DriverError::Interrupted) => break End::Interrupted(stopper.signal()),
            Err(e) => break End::Failed(e),
        }
    };
    (Steps { records, signs }, end)
}

/// The coverage grid: 10 mm cells, as `analyze`'s default, coarser for a huge arena.
fn coverage_grid(scene: &Scene, radius_mm: f32) -> FreeGrid {
    let mut cell_mm = 10.0;
    while {
        let (cols, rows) = FreeGrid::cells_for(scene, cell_mm);
        cols.saturating_mul(rows) > MAX_CELLS
    } {
        cell_mm *= 2.0;
    }
    FreeGrid::new(scene, radius_mm, cell_mm)
}

/// One side's records measured: the analysis's measures, the rule's signs, the fitness.
fn measure(c: &Measuring<'_>, records: &[StepRecord], signs: &[HitSigns], start_index: Option<usize>) -> Side {
    let zone_visits = records.last().map_or(0, |r| r.zone_visits);
    let mut meter = EpisodeMeter::new(c.scene, c.grid, c.reachable, c.radius_mm, c.max_speed, &c.opts);
    let mut fitness = Fitness::new(c.experiment);
    for r in records {
        meter.observe(r);
        if r.step > 0 {
            fitness.step_units(&normalise(&r.proximity), r.units, c.max_speed);
        }
    }
    let path_mm = meter.path_mm();
    let m = meter.finish(start_index.unwrap_or(0), 0, 0, zone_visits, path_mm);
    Side {
        m,
        saturated_steps: signs.iter().filter(|s| s.saturated).count(),
        stalled_steps: signs.iter().filter(|s| s.stalled).count(),
        fitness: fitness.finish(Normalize::Taken, records.len() as u64 - 1, zone_visits),
    }
}

/// Everything the report says.
struct Report<'a> {
    args: &'a TransferArgs,
    world: &'a World,
    experiment: Experiment,
    steps: u64,
    start: Pose,
    start_index: Option<usize>,
    firmware: &'a str,
    /// Full speed on both sides, pulse units.
    max_speed: i32,
    sim: &'a Side,
    robot: Option<&'a Side>,
    stopped: bool,
    ended: &'static str,
}

/// How a step counts as a hit on each side.
const HITS_NOTE: &str = "simulator: steps ending in contact; robot: steps with a reading saturated (>= 1023) \
or a wheel stalled against its command (a real robot reports no contacts)";

/// Where the robot's poses come from.
const POSES_NOTE: &str = "robot: dead reckoning from the position counters (H) from the start's pose; \
its wall side, speeds and displacement are measured on them in the world";

impl Report<'_> {
    fn start_text(&self) -> String {
        let p = &self.start;
        let which = self.start_index.map_or_else(|| "a random pose".to_string(), |k| format!("start {k}"));
        format!(
            "{which} at ({:.0}, {:.0}) mm, heading {:.0} deg, seed {}",
            p.x_mm,
            p.y_mm,
            p.heading_rad.to_degrees(),
            self.args.episode.seed
        )
    }

    fn simulated_robot(&self) -> String {
        self.args
            .robot_flags
            .hardware
            .robot_file
            .as_ref()
            .map_or_else(|| "the robot flags' (no --robot-file)".to_string(), |p| p.display().to_string())
    }

    fn table(&self) -> String {
        let a = self.args;
        let mut out = String::new();
        let _ = writeln!(out, "world:       {} ({} starts)", a.world.display(), self.world.starts.len());
        let _ = writeln!(out, "start:       {}", self.start_text());
        let _ = writeln!(out, "network:     {}", a.net.display());
        let _ = writeln!(out, "experiment:  {}", self.experiment.name());
        let _ = writeln!(out, "simulated:   {}", self.simulated_robot());
        let _ = writeln!(out, "robot:       {}", self.firmware);
        let _ = writeln!(out);
        let (s, r) = (self.sim, self.robot);
        let both = |f: &dyn Fn(&Side) -> String| (f(s), r.map_or_else(|| "-".to_string(), f));
        let pct = |x: f64| format!("{:.1}", 100.0 * x);
        let rows: Vec<(String, (String, String))> = vec![
            ("steps".into(), both(&|x| x.m.steps.to_string())),
            ("hits".into(), both(&|x| x.m.hits.to_string())),
            ("steps to the first hit".into(), both(&|x| x.m.steps_lived.to_string())),
            ("hit steps".into(), both(&|x| x.m.contact_steps.to_string())),
            (format!("saturated steps (>= {SATURATED_RAW})"), both(&|x| x.saturated_steps.to_string())),
            ("stalled steps".into(), both(&|x| x.stalled_steps.to_string())),
            (format!("active % (> {} raw)", a.active_threshold), both(&|x| pct(x.m.active_share))),
            ("max reading raw".into(), both(&|x| x.m.max_reading_raw.to_string())),
            ("forward speed".into(), both(&|x| format!("{:.2}", x.m.forward_speed))),
            ("|speed|".into(), both(&|x| format!("{:.2}", x.m.path_speed))),
            ("wheel speed (commands)".into(), both(&|x| format!("{:.2}", x.m.mean_wheel_speed))),
            ("turning deg/s (+ left)".into(), both(&|x| format!("{:.1}", x.m.turn_deg_s))),
            ("|turning| deg/s".into(), both(&|x| format!("{:.1}", x.m.abs_turn_deg_s))),
            ("right %".into(), both(&|x| pct(x.m.right_contact_share))),
            ("left %".into(), both(&|x| pct(x.m.left_contact_share))),
            ("side".into(), both(&|x| x.m.wall_side.name().to_string())),
            ("coverage %".into(), both(&|x| pct(x.m.coverage))),
            ("distance m".into(), both(&|x| format!("{:.2}", x.m.distance_mm / 1000.0))),
            ("net displacement m".into(), both(&|x| format!("{:.2}", x.m.net_displacement_mm / 1000.0))),
            ("farthest from start m".into(), both(&|x| format!("{:.2}", x.m.farthest_from_start_mm / 1000.0))),
            ("zone visits".into(), (s.m.zone_visits.to_string(), "-".into())),
            ("fitness".into(), both(&|x| format!("{:.4}", x.fitness))),
        ];
        let label_w = rows.iter().map(|(l, _)| l.chars().count()).max().unwrap_or(0);
        let col_w = rows.iter().map(|(_, (x, y))| x.len().max(y.len())).max().unwrap_or(0).max("simulator".len());
        let _ = writeln!(out, "{:<label_w$}  {:>col_w$}  {:>col_w$}", "measure", "simulator", "robot");
        let _ = writeln!(out, "{}", "-".repeat(label_w + 2 * col_w + 4));
        for (label, (x, y)) in &rows {
            let _ = writeln!(out, "{label:<label_w$}  {x:>col_w$}  {y:>col_w$}");
        }
        let _ = writeln!(out);
        let _ = writeln!(out, "hits:        {HITS_NOTE}");
        let _ = writeln!(
            out,
            "stalled:     a wheel commanded the same way two steps running that turned under {:.0} % of its command",
            100.0 * STALL_SHARE
        );
        let _ = writeln!(out, "poses:       {POSES_NOTE}");
        let _ = writeln!(
            out,
            "fitness:     {}, over each side's {} steps, going on after hits{}",
            self.experiment.name(),
            s.m.steps,
            if self.experiment == Experiment::Maze {
                "; the robot's zone visits are not measured (counted 0)"
            } else {
                ""
            }
        );
        if s.m.steps < self.steps {
            let _ = writeln!(out, "ended:       after {} of {} steps ({})", s.m.steps, self.steps, self.ended);
        }
        let _ = writeln!(
            out,
            "motors:      {}",
            if self.stopped { "stopped (D,0,0 acknowledged)" } else { "STOP NOT CONFIRMED" }
        );
        out
    }

    fn json(&self) -> String {
        let a = self.args;
        let p = &self.start;
        let start = json!({
            "index": self.start_index,
            "x_mm": p.x_mm,
            "y_mm": p.y_mm,
            "heading_deg": p.heading_rad.to_degrees(),
        });
        let options = json!({
            "active_threshold_raw": a.active_threshold,
            "contact_mm": AnalysisOptions::default().contact_mm,
            "saturated_raw": SATURATED_RAW,
            "stall_share": STALL_SHARE,
            "period_ms": a.link.period_ms(),
            "max_speed": self.max_speed,
        });
        let robot_file = a.robot_flags.hardware.robot_file.as_ref().map(|p| p.display().to_string());
        report(&json!({
            "world": a.world.display().to_string(),
            "network": a.net.display().to_string(),
            "experiment": self.experiment.name(),
            "start": start,
            "seed": a.episode.seed,
            "steps_asked": self.steps,
            "robot_file": robot_file,
            "robot_firmware": self.firmware,
            "options": options,
            "simulator": side_json(self.sim, true),
            "robot": self.robot.map(|r| side_json(r, false)),
            "ended": self.ended,
            "motors_stopped": self.stopped,
            "hits": HITS_NOTE,
            "poses": POSES_NOTE,
        }))
    }
}

fn side_json(s: &Side, simulator: bool) -> Value {
    let m = &s.m;
    json!({
        "steps": m.steps,
        "hits": m.hits,
        "steps_lived": m.steps_lived,
        "hit_steps": m.contact_steps,
        "saturated_steps": s.saturated_steps,
        "stalled_steps": s.stalled_steps,
        "active_share": m.active_share,
        "max_reading_raw": m.max_reading_raw,
        "forward_speed": m.forward_speed,
        "path_speed": m.path_speed,
        "mean_wheel_speed": m.mean_wheel_speed,
        "turn_deg_s": m.turn_deg_s,
        "abs_turn_deg_s": m.abs_turn_deg_s,
        "right_contact_share": m.right_contact_share,
        "left_contact_share": m.left_contact_share,
        "wall_side": m.wall_side.name(),
        "coverage": m.coverage,
        "distance_mm": m.distance_mm,
        "net_displacement_mm": m.net_displacement_mm,
        "farthest_from_start_mm": m.farthest_from_start_mm,
        "stays_in_place": m.stays_in_place,
        "zone_visits": simulator.then_some(m.zone_visits),
        "fitness": s.fitness,
    })
}
