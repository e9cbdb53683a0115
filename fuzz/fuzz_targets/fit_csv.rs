#![no_main]
//! A `coaxsim fit` recording: see `coaxsim_fuzz::files::fit_csv`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::on_text(
    data,
    coaxsim_fuzz::files::fit_csv
));
