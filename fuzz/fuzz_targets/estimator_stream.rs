//! libFuzzer entry point; the harness is [`adhesion_fuzz::estimator_stream`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::estimator_stream(data));
