#![no_main]
//! MAVLink bytes into a live vehicle (link, codec, signing, protocol): see `coaxsim_fuzz::mav`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    coaxsim_fuzz::mav::run(data);
});
