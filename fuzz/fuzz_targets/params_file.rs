//! Fuzz target `params_file`: see `gearbox_fuzz::params_file` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("params_file", gearbox_fuzz::params_file(data));
});
