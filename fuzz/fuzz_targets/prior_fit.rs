//! libFuzzer entry point; the harness is [`adhesion_fuzz::prior_fit`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::prior_fit(data));
