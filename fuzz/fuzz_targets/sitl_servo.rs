#![no_main]
//! ArduPilot SITL servo datagrams into the lockstep: see `coaxsim_fuzz::sitl`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| coaxsim_fuzz::sitl::run(data));
