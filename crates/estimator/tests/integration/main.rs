//! The integration tests of `estimator` in one test binary (issue #17: one link instead of
//! 9, and the tests of every file share the test harness's threads). Each file is a
//! module: `cargo test -p estimator --test integration <file>::` runs one file's tests.

#[path = "../common/mod.rs"]
mod common;

mod acceptance;
mod expm;
mod filter;
mod modes;
mod prior;
mod prop_filter;
mod reference;
mod riccati;
mod schedule;
