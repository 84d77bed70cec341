//! libFuzzer entry point; the harness is [`adhesion_fuzz::csv_table`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::csv_table(data));
