#![no_main]
//! An HTTP request to the view: see `coaxsim_fuzz::web::http`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::web::http(data));
