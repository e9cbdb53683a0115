#![no_main]
//! A parameter file: see `coaxsim_fuzz::files::params`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::on_text(data, coaxsim_fuzz::files::params));
