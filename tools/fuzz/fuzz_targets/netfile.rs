//! Fuzz target `netfile`: see `checks::netfile` in src/checks.rs.
#![no_main]

#[path = "../src/checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::netfile(data));
