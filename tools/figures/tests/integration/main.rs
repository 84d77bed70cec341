//! The integration tests of `adhesion-figures` in one test binary (issue #17: one link instead of
//! 7, and the tests of every file share the test harness's threads). Each file is a
//! module: `cargo test -p adhesion-figures --test integration <file>::` runs one file's tests.

mod check;
mod cli;
mod data;
mod errors;
mod no_panic;
mod render;
mod spec;
