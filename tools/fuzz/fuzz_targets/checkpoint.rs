//! Fuzz target `checkpoint`: see `checks::checkpoint` in src/checks.rs.
#![no_main]

#[path = "../src/checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::checkpoint(data));
