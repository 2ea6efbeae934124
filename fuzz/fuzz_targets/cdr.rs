//! Fuzz target `cdr`: see `gearbox_fuzz::cdr` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("cdr", gearbox_fuzz::cdr(data));
});
