//! `yaks-rs serve`: a team of simulated Kheperas in one world over TCP, speaking the Khepera
//! protocol of `fake-khepera` plus the Yaks commands (protocol/README.md §14).

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::Args;

use super::{Failure, world::load};
use yaks::experiment::Experiment;
use yaks::khepera::fake::{self, Clock, FakeServer, ServeOptions};
use yaks::robot::MAX_SPEED_LIMIT;
use yaks::sim::{RobotSpec, Variation};

/// Options of `yaks-rs serve`. The simulation options are those of `fake-khepera` (and so of
/// `run`): with one robot, `drive` against `serve --lockstep` reproduces a `run`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The world the robots live in.
    world: PathBuf,
    /// The TCP address to serve, e.g. 127.0.0.1:4000 (port 0: any free port). Every host
    /// that connects is served at once, each with its own selected robot (`*n`).
    #[arg(long, value_name = "ADDR")]
    tcp: SocketAddr,
    /// Robots in the world (selected with `*0` .. `*N-1`).
    #[arg(long, default_value_t = 1, value_parser = super::sim::robots_in_range)]
    robots: usize,
    /// Step the world 100 ms when every robot has been given its speeds (`D`) for the step,
    /// instead of with the clock.
    #[arg(long)]
    lockstep: bool,
    /// Where robot 0 starts, and the seed.
    #[command(flatten)]
    episode: super::robot_flags::EpisodeFlags,
    /// Move a zone when it is visited. Default: as `run` does, by the world's experiment (a
    /// world with zones is the maze's, whose zones move); `--relocate-zones=false` keeps
    /// them in place, `--relocate-zones` moves them in any world.
    #[arg(long, value_name = "BOOL", num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    relocate_zones: Option<bool>,
    /// The simulated robots.
    #[command(flatten)]
    robot_flags: super::robot_flags::HardwareFlags,
    /// The robots' lamps, which the others' ambient sensors (`O`) see.
    #[command(flatten)]
    lamps: super::robot_flags::LampFlags,
}

pub(super) fn run(args: ServeArgs) -> Result<(), Failure> {
    // The robot takes any speed up to its limit: full speed is the driver's.
    let spec = RobotSpec { max_speed: MAX_SPEED_LIMIT, ..args.robot_flags.spec()? };
    let (mut world, _) = load(&args.world)?;
    args.lamps.apply(&mut world)?;
    let relocate = args.relocate_zones.unwrap_or(world.intended_experiment() == Experiment::Maze);
    let config = spec.sim_config(relocate, Variation::NONE);
    let ir = super::robot_flags::sensor_model(&spec)?;
    let clock = if args.lockstep { Clock::Lockstep } else { Clock::RealTime };
    let team = fake::team(world, ir, config, args.robots, args.episode.start_choice(), args.episode.seed, clock)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let options = ServeOptions { tcp: Some(args.tcp), concurrent_tcp: true, ..ServeOptions::default() };
    let server = FakeServer::start(team, options).map_err(|e| Failure::Runtime(format!("cannot serve: {e}")))?;
    let addr = server.tcp_addr().map_or_else(String::new, |a| a.to_string());
    let mut out = std::io::stdout().lock();
    writeln!(out, "tcp:{addr}")
        .and_then(|()| out.flush())
        .map_err(|e| Failure::Runtime(format!("cannot write to standard output: {e}")))?;
    drop(out);
    eprintln!(
        "{} robot{} ({} mode) serving tcp:{addr} (and {}); select one with *n (0-based); stop with Ctrl-C",
        args.robots,
        if args.robots == 1 { "" } else { "s" },
        if args.lockstep { "lockstep" } else { "real-time" },
        server.pty_path()
    );
    loop {
        std::thread::park();
    }
}
