#![no_main]
//! A QGroundControl .plan mission: see `coaxsim_fuzz::files::mission`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::on_text(
    data,
    coaxsim_fuzz::files::mission
));
