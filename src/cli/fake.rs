//! `yaks-rs fake-khepera`: a simulated Khepera on a pseudo-terminal (and TCP).

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Args;

use super::{Failure, world::load};
use yaks::experiment::Experiment;
use yaks::khepera::fake::{self, Brain, Clock, FakeKhepera, FakeServer, FaultSpec, ServeOptions};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::robot::MAX_SPEED_LIMIT;
use yaks::robot::STEP_S;
use yaks::sim::episode::StepRecord;
use yaks::sim::{Body, RobotSpec, SimRobot, Variation};
use yaks::view::{Page, Publisher, Scenery, View};

/// Options of `yaks-rs fake-khepera`. The simulation options and their defaults are those of
/// `yaks-rs run`, so that `drive` against `fake-khepera --lockstep` reproduces a `run`; but
/// no `--max-speed`: full speed is the controller's (`drive --max-speed`), and the fake,
/// like a Khepera, takes any speed up to ±127.
#[derive(Debug, Args)]
pub struct FakeArgs {
    /// The world the simulated robot lives in.
    #[arg(required_unless_present = "world_flag")]
    world: Option<PathBuf>,
    /// The world as a flag, for older scripts (the positional argument is the one to use).
    #[arg(long = "world", value_name = "WORLD", hide = true, conflicts_with = "world")]
    world_flag: Option<PathBuf>,
    /// Where the episode starts, and its seed.
    #[command(flatten)]
    episode: super::robot_flags::EpisodeFlags,
    /// Advance the world one 100 ms step at each D command instead of with the clock (by
    /// default the world moves continuously, by the wall time before every command).
    #[arg(long)]
    lockstep: bool,
    /// The baud rate to pretend (for the pace fault); the pty itself does not care.
    #[arg(long, default_value_t = 38400, value_parser = yaks::whole::parse_whole::<u32>)]
    baud: u32,
    /// Pretend 8N1 instead of 8N2 (for the pace fault).
    #[arg(long)]
    one_stop_bit: bool,
    /// Also serve on this TCP address, e.g. 127.0.0.1:4000 (port 0: any free port). One TCP
    /// host at a time, as on a serial line: one that connects while another is served gets
    /// the line `z,busy: ...` and is disconnected.
    #[arg(long, value_name = "ADDR")]
    tcp: Option<SocketAddr>,
    /// Drop a TCP host that has sent nothing for S seconds (after a line `z,idle ...`), so a
    /// forgotten client or a stale socat does not hold the robot for ever; 0: never.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_TCP_IDLE_S, value_parser = yaks::whole::parse_whole::<u64>)]
    tcp_idle_timeout_s: u64,
    /// Faults to inject, e.g. pace,banner,drop=0.01 (see protocol/README.md).
    #[arg(long, value_name = "SPEC", default_value = "")]
    faults: String,
    /// Move a zone when it is visited. Default: as `run` does, by the world's experiment (a
    /// world with zones is the maze's, whose zones move); `--relocate-zones=false` keeps
    /// them in place, `--relocate-zones` moves them in any world.
    #[arg(long, value_name = "BOOL", num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    relocate_zones: Option<bool>,
    /// The simulated robot.
    #[command(flatten)]
    robot_flags: super::robot_flags::HardwareFlags,
    #[command(flatten)]
    view: super::view_flags::ViewFlags,
}

/// `--tcp-idle-timeout-s`'s default: a minute, far longer than any pause of a control loop.
const DEFAULT_TCP_IDLE_S: u64 = 60;

pub(super) fn run(args: FakeArgs) -> Result<(), Failure> {
    let world_path = args
        .world
        .clone()
        .or_else(|| args.world_flag.clone())
        .ok_or_else(|| Failure::Input("fake-khepera needs a world: yaks-rs fake-khepera WORLD".to_string()))?;
    if !BAUD_RATES.contains(&args.baud) {
        return Err(Failure::Input(format!("--baud must be one of {BAUD_RATES:?}, not {}", args.baud)));
    }
    // Exactly the SimConfig `run` builds.
    // The robot takes any speed up to its limit: full speed is the driver's.
    let spec = RobotSpec { max_speed: MAX_SPEED_LIMIT, ..args.robot_flags.spec()? };
    let faults: FaultSpec = args.faults.parse().map_err(|e| Failure::Input(format!("--faults: {e}")))?;
    let (world, _) = load(&world_path)?;
    let relocate = args.relocate_zones.unwrap_or(world.intended_experiment() == Experiment::Maze);
    let config = spec.sim_config(relocate, Variation::NONE);
    let ir = super::robot_flags::sensor_model(&spec)?;
    let start = args.episode.start_choice();
    let clock = if args.lockstep { Clock::Lockstep } else { Clock::RealTime };
    let view = args.view.start(
        || Page {
            title: format!("fake-khepera: {}", world_path.display()),
            scenery: Scenery::World {
                world: Box::new(world.clone()),
                body: Body::new(config.model),
                range_mm: ir.range_mm(),
            },
            fitness: false,
        },
        None,
    )?;
    let brain = fake::simulated(world, ir, config, start, args.episode.seed, clock)
        .map_err(|e| Failure::Input(format!("{}: {e}", world_path.display())))?;
    let brain = Watched { fake: brain, view: view.as_ref().map(View::publisher), hits: 0 };
    let stop_bits = if args.one_stop_bit { StopBits::One } else { StopBits::Two };
    let tcp_idle = (args.tcp_idle_timeout_s > 0).then(|| Duration::from_secs(args.tcp_idle_timeout_s));
    let options = ServeOptions { faults, baud: args.baud, stop_bits, tcp: args.tcp, concurrent_tcp: false, tcp_idle };
    let server = FakeServer::start(brain, options).map_err(|e| Failure::Runtime(format!("cannot serve: {e}")))?;
    let mut first = server.pty_path().to_string();
    if let Some(addr) = server.tcp_addr() {
        first.push_str(&format!(" tcp:{addr}"));
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "{first}")
        .and_then(|()| out.flush())
        .map_err(|e| Failure::Runtime(format!("cannot write to standard output: {e}")))?;
    drop(out);
    eprintln!(
        "fake Khepera ({} mode) serving {first}; drive it with: yaks-rs drive --port {} NET; stop with Ctrl-C",
        if args.lockstep { "lockstep" } else { "real-time" },
        first.split(' ').next().unwrap_or_default()
    );
    // Serve until killed (the view, if any, with it).
    let _view = view;
    loop {
        std::thread::park();
    }
}

/// The simulated robot, shown in the live view after every command.
struct Watched {
    fake: FakeKhepera<SimRobot<'static>>,
    view: Option<Publisher>,
    /// Contacts seen so far.
    hits: u64,
}

impl Brain for Watched {
    fn answer_on(&mut self, connection: u64, line: &[u8], now: Instant) -> Option<Vec<u8>> {
        let reply = self.fake.answer_on(connection, line, now);
        if let Some(view) = &mut self.view {
            let robot = self.fake.robot();
            let hits = robot.hits();
            let steps = self.fake.steps();
            view.step(&[StepRecord {
                step: steps,
                time_s: steps as f64 * STEP_S,
                pose: robot.pose(),
                // In real-time mode, what the host last read (the robot's step reading
                // is never taken then: it stays the start's).
                proximity: self.fake.last_read().unwrap_or_else(|| robot.proximity()),
                units: self.fake.speeds(),
                hit: hits > self.hits,
                zone_visits: robot.zones().total_visits(),
                zones_entered: robot.zones().entered(0).to_vec(),
            }]);
            self.hits = hits;
        }
        reply
    }

    fn hang_up_on(&mut self, connection: u64) {
        self.fake.hang_up_on(connection);
    }

    fn steps(&self) -> u64 {
        Brain::steps(&self.fake)
    }

    fn speeds(&self) -> (i32, i32) {
        Brain::speeds(&self.fake)
    }
}
