#![no_main]
//! A QGC WPL 110 mission: see `coaxsim_fuzz::files::mission`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::on_text(
    data,
    coaxsim_fuzz::files::mission
));
