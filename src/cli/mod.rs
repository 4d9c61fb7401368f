//! The command line: a thin layer over the library. Each subcommand has its own file;
//! all of them report failures through [`Failure`], turned into one message and an exit code.

mod analyze;
mod calibrate;
mod drive;
mod evolve;
mod fake;
mod json;
mod plot;
mod render;
mod robot_flags;
mod robot_link;
mod run;
mod serve;
mod signals;
mod sim;
mod transfer;
mod view_flags;
mod world;

use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};

/// Evolve neural controllers for the Khepera robot in simulation, then drive the real robot.
#[derive(Debug, Parser)]
#[command(name = "yaks-rs", version, about, propagate_version = true)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count, value_parser = yaks::whole::parse_whole::<u8>)]
    pub verbose: u8,
    /// Only errors and each command's results: no progress, no status lines, no warnings.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check, summarise and convert world files (Yaks-style or KSim 2.0).
    #[command(subcommand)]
    World(world::WorldCommand),
    /// Evolve a network controller with the paper's genetic algorithm.
    Evolve(Box<evolve::EvolveArgs>),
    /// Run an evolved network in the simulator: fitness, episode summary, trajectory.
    Run(run::RunArgs),
    /// Measure what an evolved network does: survival, speed, wall side, zones, coverage.
    Analyze(analyze::AnalyzeArgs),
    /// Run one simulated episode and print steps, hits, distance and zone visits.
    Sim(sim::SimArgs),
    /// Drive the real Khepera (or a fake one) with an evolved network over a serial port.
    Drive(drive::DriveArgs),
    /// Run a network on the robot and in the simulator from the same start, and show both
    /// behaviours side by side.
    Transfer(transfer::TransferArgs),
    /// Measure a real Khepera (facing a wall) and write its robot file: sensor units, wheels, lag.
    Calibrate(calibrate::CalibrateArgs),
    /// Serve a simulated Khepera on a pseudo-terminal (and TCP) that speaks the serial protocol.
    FakeKhepera(fake::FakeArgs),
    /// Serve a team of simulated Kheperas over TCP with the Yaks protocol (`*n`, `#E`, `#G`, `#C`).
    Serve(serve::ServeArgs),
    /// Draw a world with trajectories (SVG or PNG), or write an animated replay page (HTML).
    Render(render::RenderArgs),
    /// Draw fitness curves from one or more log.csv (SVG or PNG).
    Plot(plot::PlotArgs),
}

/// Why a command failed, and so which exit code it gets. Messages are written without the
/// `error: ` that [`Failure::report`] puts before them, once, where they are printed.
#[derive(Debug)]
pub enum Failure {
    /// Bad input or usage (exit code 2): the message says what to fix.
    Input(String),
    /// Bad input whose text is the whole report, labels included (a world file's located
    /// `FILE:LINE:COL: error: ...` lines, `world check`'s count of bad files): exit code 2,
    /// printed as it is.
    Reported(String),
    /// Something went wrong while running (exit code 1).
    Runtime(String),
    /// A signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT) ended the command, which cleaned up: exit
    /// code 128 + the signal's number (see `signals`).
    Signal {
        /// What was done, and how to go on.
        message: String,
        /// The signal's number.
        signal: i32,
    },
}

impl Failure {
    /// Writing an output file failed: a runtime failure naming the file.
    pub fn cannot_write(path: &std::path::Path, e: &std::io::Error) -> Self {
        Failure::Runtime(format!("cannot write {}: {e}", path.display()))
    }

    /// Writing an output file failed part way: what was written is removed (a regular file
    /// only, never a device or a pipe), so no half file looks like a whole one.
    pub fn partial_write(path: &std::path::Path, e: &std::io::Error) -> Self {
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_file()) {
            let _ = std::fs::remove_file(path);
        }
        Failure::Runtime(format!("cannot write {}: {e} (the partial file is removed)", path.display()))
    }

    /// The failure as the user reads it: `error: ` and the message, or a whole report or
    /// the signal's message as they are.
    pub fn report(&self) -> String {
        match self {
            Failure::Input(m) | Failure::Runtime(m) => format!("error: {}", m.trim_end()),
            Failure::Reported(m) | Failure::Signal { message: m, .. } => m.trim_end().to_string(),
        }
    }

    fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Input(_) | Failure::Reported(_) => ExitCode::from(2),
            Failure::Runtime(_) => ExitCode::from(1),
            Failure::Signal { signal, .. } => ExitCode::from(signals::exit_code(*signal)),
        }
    }
}

/// Set once by `-q`: progress and status lines are left out (results and errors are not).
static QUIET: AtomicBool = AtomicBool::new(false);

/// Whether `-q` was given: commands ask before printing progress or status.
fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Run a parsed command line; prints the failure report, if any, and returns the exit code.
pub fn run(cli: Cli) -> ExitCode {
    QUIET.store(cli.quiet, Ordering::Relaxed);
    if !matches!(
        cli.command,
        Command::Drive(_) | Command::Transfer(_) | Command::Calibrate(_) | Command::FakeKhepera(_) | Command::Serve(_)
    ) {
        die_quietly_on_closed_pipe();
    }
    init_tracing(cli.verbose, cli.quiet);
    // A `YAKS_SIMD` the CPU cannot honour is refused before anything runs.
    if let Err(e) = yaks::sim::sensor::SimdLevel::configured() {
        let failure = Failure::Input(e.to_string());
        eprintln!("{}", failure.report());
        return failure.exit_code();
    }
    let result = match cli.command {
        Command::World(cmd) => world::run(cmd),
        Command::Evolve(args) => evolve::run(*args),
        Command::Run(args) => run::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Drive(args) => drive::run(args),
        Command::Transfer(args) => transfer::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::FakeKhepera(args) => fake::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Render(args) => render::run(args),
        Command::Plot(args) => plot::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            let report = failure.report();
            if !report.is_empty() {
                eprintln!("{report}");
            }
            failure.exit_code()
        }
    }
}

/// `yaks-rs sim … | head` closes the pipe early; Rust ignores SIGPIPE, so the next `println!`
/// would panic. A command that only reports ends quietly instead, as Unix tools do (and
/// evolve's files are written whole, so ending it there loses at most the generation running).
/// `drive`, `transfer`, `calibrate` and `fake-khepera` keep ignoring it: a closed stdout must
/// never end a drive before its motors are stopped (and `evolve` ignores it again once it has
/// a robot open: [`ignore_closed_pipe`]).
fn die_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_DFL at start-up, before any other thread
    // exists, has no memory-safety conditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// From now on a closed pipe (a standard output whose reader is gone) makes writes fail
/// instead of killing the process: a robot is open, and its motors must be stopped
/// first. (What a command prints then ignores a failure, as [`robot_link::say`] does.)
fn ignore_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: SIG_IGN as a signal's disposition runs no handler, so setting it, from any
    // thread, has no memory-safety conditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
}

fn init_tracing(verbose: u8, quiet: bool) {
    use tracing_subscriber::EnvFilter;
    let level = match (quiet, verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        _ => "trace",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    // Colour only for a person at a terminal: a redirected log gets plain text (and NO_COLOR is honoured).
    let ansi = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .without_time()
        .try_init();
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
