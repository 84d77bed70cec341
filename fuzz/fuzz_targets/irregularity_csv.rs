//! libFuzzer entry point; the harness is [`adhesion_fuzz::irregularity_csv`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::irregularity_csv(data));
