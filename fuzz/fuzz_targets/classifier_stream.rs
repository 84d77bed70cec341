//! libFuzzer entry point; the harness is [`adhesion_fuzz::classifier_stream`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::classifier_stream(data));
