//! Fuzz target `ros_args`: see `gearbox_fuzz::ros_args` and docs/fuzzing.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gearbox_fuzz::check("ros_args", gearbox_fuzz::ros_args(data));
});
