//! Fuzz target `ksim`: see `checks::ksim` in src/checks.rs.
#![no_main]

#[path = "../src/checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::ksim(data));
