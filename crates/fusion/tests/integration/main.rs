//! The integration tests of `fusion` in one test binary (issue #17: one link instead of
//! 7, and the tests of every file share the test harness's threads). Each file is a
//! module: `cargo test -p fusion --test integration <file>::` runs one file's tests.

#[path = "../common/mod.rs"]
mod common;

mod bank;
mod classifier;
mod evaluate;
mod fuzzy;
mod imm;
mod modes;
mod traversal;
