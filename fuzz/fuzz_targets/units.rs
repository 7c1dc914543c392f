//! cargo-fuzz target: see `powerbond_fuzz::units` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| powerbond_fuzz::units(data));
