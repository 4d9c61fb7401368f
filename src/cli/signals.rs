//! The signals that ask a long command (`drive`, `transfer`, `calibrate`, `evolve`) to end:
//! SIGINT (Ctrl-C), SIGTERM (`kill`, `timeout`, `systemctl stop`), SIGHUP (a closed terminal
//! or ssh session) and SIGQUIT (Ctrl-\). Each command treats them alike, through
//! `super::robot_link::Stopper`: the first asks for a clean end (`drive` stops the robot,
//! `evolve` finishes the generation, or the evaluation on a robot, and checkpoints), a second
//! one gives up at once (writing `D,0,0` first to a robot that is open).
//!
//! **Why signal-hook and not `ctrlc`:** `ctrlc` catches SIGINT only, or SIGINT, SIGTERM and
//! SIGHUP with its `termination` feature, but never SIGQUIT, and its handler is not told which
//! signal arrived, so the exit code could not say it. signal-hook's iterator catches any set of
//! signals and runs the reaction on an ordinary thread (the real handler only writes to a
//! self-pipe), so the reaction may lock, print and write to the serial port, which code inside
//! a signal handler may not.
//!
//! **Exit codes:** a command ended by one of these signals exits, once it has cleaned up, with
//! 128 + the signal's number, as a shell reports a process killed by it: SIGHUP 129, SIGINT
//! 130, SIGQUIT 131, SIGTERM 143. A script can so tell an interrupted run from a finished one
//! (0) and a failure (1, 2); a failure while cleaning up (the robot did not confirm the stop)
//! is reported as that failure (1) instead.

use std::io::Write;

use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGXFSZ};
use signal_hook::iterator::Signals;

/// The signals that end `drive` and `evolve` cleanly.
pub const TERMINATION: [i32; 4] = [SIGINT, SIGTERM, SIGHUP, SIGQUIT];

/// The signal's usual name (`SIGTERM`), or its number for one not in [`TERMINATION`].
pub fn name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT (Ctrl-C)".to_string(),
        SIGTERM => "SIGTERM".to_string(),
        SIGHUP => "SIGHUP".to_string(),
        SIGQUIT => "SIGQUIT".to_string(),
        n => format!("signal {n}"),
    }
}

/// The exit code of a command ended by `signal`: 128 + its number (see the module
/// documentation).
pub fn exit_code(signal: i32) -> u8 {
    u8::try_from(128 + signal).unwrap_or(255)
}

/// Exit at once, as a command ended by `signal` does.
pub fn exit(signal: i32) -> ! {
    std::process::exit(i32::from(exit_code(signal)))
}

/// Run `react(signal, count)` on a thread of its own for each [`TERMINATION`] signal, in the
/// order they arrive; `count` is 1 for the first. From now on these signals no longer kill
/// the process: `react` decides.
pub fn watch(mut react: impl FnMut(i32, u32) + Send + 'static) -> std::io::Result<()> {
    let mut signals = Signals::new(TERMINATION)?;
    std::thread::Builder::new().name("signals".into()).spawn(move || {
        let mut count = 0u32;
        for signal in signals.forever() {
            count = count.saturating_add(1);
            react(signal, count);
        }
    })?;
    Ok(())
}

/// Catch SIGXFSZ, so that a write past the file-size limit (`ulimit -f`, systemd's
/// `LimitFSIZE`) fails with `EFBIG`, which the caller reports and reacts to, instead of
/// killing the process on the spot.
pub fn catch_file_size_limit() -> std::io::Result<()> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    signal_hook::flag::register(SIGXFSZ, flag).map(|_| ())
}

/// Print a line on standard error, ignoring failure: after SIGHUP the terminal may be gone,
/// and `eprintln!` would panic on the `EIO`.
pub fn note(message: &str) {
    let _ = writeln!(std::io::stderr(), "{message}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_are_128_plus_the_signal() {
        assert_eq!(exit_code(SIGHUP), 129);
        assert_eq!(exit_code(SIGINT), 130);
        assert_eq!(exit_code(SIGQUIT), 131);
        assert_eq!(exit_code(SIGTERM), 143);
        assert_eq!(name(SIGTERM), "SIGTERM");
    }
}
