#![no_main]
//! A page's WebSocket session with the view: see `coaxsim_fuzz::web::ws`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::web::ws(data));
