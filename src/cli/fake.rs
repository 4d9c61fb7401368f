//! `yaks-rs fake-khepera`: a simulated Khepera on a pseudo-terminal (and TCP).

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::Args;

use super::{Failure, world::load};
use yaks::khepera::fake::{self, Clock, FakeServer, FaultSpec, ServeOptions};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::robot::MAX_SPEED_LIMIT;
use yaks::sim::{SimConfig, StartChoice};

/// Options of `yaks-rs fake-khepera`. The simulation options and their defaults are those of
/// `yaks-rs run`, so that `drive` against `fake-khepera --lockstep` reproduces a `run`.
#[derive(Debug, Args)]
pub struct FakeArgs {
    /// The world the simulated robot lives in.
    #[arg(long)]
    world: PathBuf,
    /// Start at the world's start K (0-based); default: one at random (from the seed).
    #[arg(long, value_name = "K")]
    start: Option<usize>,
    /// Seed of the start choice, sensor and motor noise, zone moves (as `run --seed`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Advance the world one 100 ms step at each D command instead of with the clock.
    #[arg(long)]
    lockstep: bool,
    /// The baud rate to pretend (for the pace fault); the pty itself does not care.
    #[arg(long, default_value_t = 38400)]
    baud: u32,
    /// Pretend 8N1 instead of 8N2 (for the pace fault).
    #[arg(long)]
    one_stop_bit: bool,
    /// Also serve on this TCP address, e.g. 127.0.0.1:4000 (port 0: any free port).
    #[arg(long, value_name = "ADDR")]
    tcp: Option<SocketAddr>,
    /// Faults to inject, e.g. pace,banner,drop=0.01 (see protocol/README.md).
    #[arg(long, value_name = "SPEC", default_value = "")]
    faults: String,
    /// Full speed of the simulated robot, pulse units (as `run --max-speed`).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(1..=i64::from(MAX_SPEED_LIMIT)))]
    max_speed: i32,
    /// Motor noise fraction (as `run --motor-noise`).
    #[arg(long, default_value_t = 0.05, value_name = "FRACTION")]
    motor_noise: f64,
    /// Move a zone when it is visited (what `run` does for the maze experiment).
    #[arg(long)]
    relocate_zones: bool,
    /// The IR model (as `run --ir`).
    #[command(flatten)]
    ir: super::ir::IrArgs,
}

pub(super) fn run(args: FakeArgs) -> Result<(), Failure> {
    if !BAUD_RATES.contains(&args.baud) {
        return Err(Failure::Input(format!("error: --baud must be one of {BAUD_RATES:?}, not {}", args.baud)));
    }
    if !(0.0..1.0).contains(&args.motor_noise) {
        return Err(Failure::Input(format!("error: --motor-noise must be in [0, 1), not {}", args.motor_noise)));
    }
    let faults: FaultSpec = args.faults.parse().map_err(|e| Failure::Input(format!("error: --faults: {e}")))?;
    let (world, _) = load(&args.world)?;
    let ir = args.ir.model()?;
    // Exactly the SimConfig `run` builds (model and anything else at their defaults).
    let config = SimConfig {
        max_speed: args.max_speed,
        motor_noise: args.motor_noise,
        relocate_zones: args.relocate_zones,
        ..SimConfig::default()
    };
    let start = args.start.map_or(StartChoice::Random, StartChoice::Index);
    let clock = if args.lockstep { Clock::Lockstep } else { Clock::RealTime };
    let brain = fake::simulated(world, ir, config, start, args.seed, clock)
        .map_err(|e| Failure::Input(format!("error: {}: {e}", args.world.display())))?;
    let stop_bits = if args.one_stop_bit { StopBits::One } else { StopBits::Two };
    let options = ServeOptions { faults, baud: args.baud, stop_bits, tcp: args.tcp };
    let server =
        FakeServer::start(brain, options).map_err(|e| Failure::Runtime(format!("error: cannot serve: {e}")))?;
    let mut first = server.pty_path().to_string();
    if let Some(addr) = server.tcp_addr() {
        first.push_str(&format!(" tcp:{addr}"));
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "{first}")
        .and_then(|()| out.flush())
        .map_err(|e| Failure::Runtime(format!("error: cannot write to standard output: {e}")))?;
    drop(out);
    eprintln!(
        "fake Khepera ({} mode) serving {first}; drive it with: yaks-rs drive --port {} NET; stop with Ctrl-C",
        if args.lockstep { "lockstep" } else { "real-time" },
        first.split(' ').next().unwrap_or_default()
    );
    // Serve until killed.
    loop {
        std::thread::park();
    }
}
