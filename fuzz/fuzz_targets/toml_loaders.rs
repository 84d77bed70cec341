//! libFuzzer entry point; the harness is [`adhesion_fuzz::toml_loaders`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adhesion_fuzz::toml_loaders(data));
