//! Prints a world's layout for the peer benchmark (`tools/enki-bench/`, `tools/bench-peer.py`):
//! `cargo run --release --example enki_layout -- WORLD [ROBOTS [SEED]]` (defaults: 1 robot,
//! seed 7, as `yaks-rs sim --seed 7`). The format is in `tools/enki-bench/layout.rs`.

use std::path::PathBuf;
use std::process::ExitCode;

#[path = "../tools/enki-bench/layout.rs"]
mod layout;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: enki_layout WORLD [ROBOTS [SEED]]";
    let (Some(path), Ok(robots), Ok(seed)) = (
        args.first(),
        args.get(1).map_or(Ok(1), |s| s.parse::<usize>()),
        args.get(2).map_or(Ok(7), |s| s.parse::<u64>()),
    ) else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    let world = match yaks::world::load(&PathBuf::from(path)) {
        Ok((w, _)) => w,
        Err(e) => {
            eprintln!("{path}: {e}");
            return ExitCode::FAILURE;
        }
    };
    match layout::layout(&world, robots, seed) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{path}: {e}");
            ExitCode::FAILURE
        }
    }
}
