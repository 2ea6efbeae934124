//! Fuzz target `config`: see `gearbox_fuzz::config` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("config", gearbox_fuzz::config(data));
});
