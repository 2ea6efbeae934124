//! Fuzz target `mcap`: see `gearbox_fuzz::mcap` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("mcap", gearbox_fuzz::mcap(data));
});
