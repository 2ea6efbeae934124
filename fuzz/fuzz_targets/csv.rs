//! Fuzz target `csv`: see `gearbox_fuzz::csv` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("csv", gearbox_fuzz::csv(data));
});
