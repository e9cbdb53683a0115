#![no_main]
//! A scenario file: see `coaxsim_fuzz::files::scenario`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::on_text(
    data,
    coaxsim_fuzz::files::scenario
));
